"""Behaviour harness: the public API of sim_core and wear_reducer, its outputs hashed bit for bit, before and after a restructure.

What it checks
--------------
About 1730 short *cases* (``--list``; the saved file counts them by module).  Each case names
one public object by its dotted path as of today (``"sim_core.stiffness:tooth_compliance"``)
and hashes what it gives:

* sim_core (about 820 cases): every public function and class of every module called on
  representative inputs: the paper's gear set, the default dynamics, the operating points of
  tests/fixtures/operating_points.json (period-1 0.16, period-2 0.3, chaotic 0.371,
  quasi-periodic 0.56), healthy and worn wear states (``advance_wear`` to 2e11 and 2e12 mesh
  cycles), the symmetric, general and drive-line models; geometry, stiffness, wear, backlash,
  excitations, transmission errors, phase loads, coupling, scaling, the numba right-hand
  sides and kernels (directly and through their wrappers), tables, equilibria, simulations,
  stepper chunks (``advance_periods``, ``follow``, ``advance_standstill``, parameter changes),
  sweeps, schedules, FASTSim drive cycles (offline), sensors, housing, anti-aliasing,
  observer, reversal test, condition indicators, every analysis (Rosenstein, Kantz, the MLE
  estimate, 0-1 test, spectra, Poincare and bifurcation on tiny grids, tangent space,
  Floquet and periodic orbits, instability tongues, verdicts, live windows), the data the
  figure functions return, and the JSON output of cheap ``wear-reducer`` commands (mesh,
  wear, simulate, sweep, floquet, lyapunov, estimate-wear, cycle, an error);
* wear_reducer without a ROS graph (about 145): the three fixture recordings
  (tests/fixtures/recordings) read, decoded and analysed as the replay report does, messages
  built from a stepper chunk and read back, the twin's configuration of each scenario,
  topics, run outcome, seal tokens, node parameter tables and checks, recording profiles
  and their event filter, recorder and sink settings, the gear set of sim_node's defaults;
* the import map (:data:`API`, 765 cases): one ``[api]`` case per public name of every
  module of both packages, as of this harness's commit: it must resolve, and its signature,
  dataclass fields, own members or value are hashed (an API change shows here).

The hash is canonical and bit-exact (:func:`digest`): arrays by dtype, shape and raw bytes,
floats by their IEEE-754 bytes, dataclasses, named tuples, ROS messages, dicts and lists
recursively with their field names, other objects by their public attributes; class *names*
are hashed, their *modules* are not, so a class that moves keeps its hash; the checkout's
folder is left out of strings and paths; wall times and ids (:data:`SKIP_NAMES`) are not
hashed (sim_core's outputs have none today).  An exception raised by a case is its output
(type and message), hashed like any other.  The cases are independent of their order
(checked: a shuffled run gives the same hashes).

    python bench/behaviour_harness.py --save before.json    # every case: {id: sha256, summary, status}
    python bench/behaviour_harness.py --check before.json   # recompute; print what differs; exit 1 if any
    python bench/behaviour_harness.py --list                # the case ids
    python bench/behaviour_harness.py --only stiffness      # with --save/--check/--list: ids containing it (or a glob: * ?)
    python bench/behaviour_harness.py -v --check f.json     # every case with its time and summary
    python bench/behaviour_harness.py --suggest-moved       # after the move: proposed MOVED entries
    python bench/behaviour_harness.py --recording A.mcap B.mcap   # two twin recordings, physics bit for bit

Run it from the repository root with the project's venv: ``.venv/bin/python
bench/behaviour_harness.py ...`` (PYTHONPATH need not be set: the script puts its own
checkout and ros_ws/src/wear_reducer first on ``sys.path``, before the venv's editable
install, which may point at another checkout, and prints which ``sim_core`` it imported).
About 35 s on the 2-core machine with the numba cache warm; with a cold cache (a fresh
checkout, or the first run after the move: numba's cache is keyed by the source file) the
first run compiles the kernels and takes about 3.5 min; the hashes are the same either way
(checked).  It needs the project's venv as scripts/setup.sh makes it (numba, FASTSim, rclpy
and the workspace's wear_reducer_interfaces for the message cases): a case whose module does
not import there is ``missing``.

How the issue-21 restructure uses it
------------------------------------
1. On main, before the move: ``--save bench-before.json``.  Optionally record a twin
   run too (``wear-reducer twin --scenario wear-story --sim-duration 2 --no-report ...``).
2. Move the modules; fill :data:`MOVED` below, ``old module path -> new module path``
   (``--suggest-moved`` proposes the entries: for each old module of :data:`API` that no
   longer imports, the new module that holds most of its names).  Every case id keeps its old
   path; the resolver maps each module through MOVED first, so the same ids resolve.
3. After the move, on the same machine and environment: ``--check bench-before.json``.
   Every case must be bit-identical.  A case whose object (or an input it needs) cannot be
   resolved -- a name removed, or moved without a MOVED entry, or a module this checkout
   lacks that the venv's editable install finds in another checkout (:func:`import_here`)
   -- is ``missing``, never skipped; a case in the file that this run does not have is ``absent``; both fail the
   check, as a differing hash does.  A case this run has and the file has not is ``new``
   (reported, not a failure).  Then ``--recording`` on the twin runs of before and after.

Limits (what it does not cover)
-------------------------------
* One machine, one environment: chaotic trajectories are compared before/after on the same
  machine, numpy, numba and CPU; across machines they need not agree.  The saved file
  records the versions and the host, and ``--check`` warns when they differ.
* wear_reducer's nodes, lifecycle, services, launch files, recorder, Rerun sink, viewer and
  the ``twin``/``replay``/``view`` commands are not run (they need a ROS graph and minutes):
  their names and signatures are in :data:`API`, their physics through ``--recording`` on two
  twin runs; the ROS tests cover the rest.
* PNG bytes (they depend on matplotlib and its fonts): the figure functions' returned data
  and the names of the files they write are hashed, the images are not; plots, progress
  bars and console tables (text for people) are not.
* The Dask path of ``distributed_sweep`` (a cluster's start costs more than the harness):
  its local path is hashed (the module documents the Dask path as bit-identical to it).
* ``wear-reducer`` commands that run for minutes at their defaults run here with small
  arguments only; ``figures`` (the command) only through the figure functions.
* The inputs are small grids and short series chosen for speed, not for every branch (the
  unit tests do that); a default argument is covered where a case uses it.
* :data:`API` is today's list: a name added later has no case, and is not checked.
* Exception messages are hashed: a message that names a module path would change its hash
  (none of sim_core's do today).
* ``[api]`` cases hash signatures as text: a reworded annotation (``"Gear"`` to
  ``"params.Gear"``) is reported as a difference, to be read and accepted by hand.

``--recording A B`` compares the physics of two twin recordings (MCAP files or recording
folders): it reads both with :func:`wear_reducer.replay.read_recording` /
:func:`~wear_reducer.replay.decode_twin` and compares them with
:func:`wear_reducer.recording.compare.first_difference` on
:func:`wear_reducer.recording.compare.physics` (the comparison of tests/ros/test_twin_time.py,
which uses the same functions), and prints the first differing topic/field (exit 1) or
"identical" (exit 0).  The reader decodes from the schemas stored in the file (mcap,
mcap_ros2, never rclpy), so it runs in the plain venv (checked on tests/fixtures/recordings);
making the recordings needs the ROS workspace (``source scripts/ros-env.sh``, after
scripts/setup.sh).
"""
