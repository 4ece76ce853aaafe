"""framework/: what every node shares: the runtime (start, spin, signals, close), managed
(lifecycle) nodes, parameters, the start-up handshake and back-pressure, diagnostics, the
run's outcome, the gear set and the ROS environment.

Modules:

* ``diagnostics``    /diagnostics of a node, for people: one DiagnosticStatus about once a second (wall clock)
* ``flow``           Start-up handshake and back-pressure between sim_node and the readers that must not miss a ...
* ``gear_set``       The one gear set of the twin: sim_node's dynamics and wear_node's Archard state are built on ...
* ``managed``        Managed (lifecycle) nodes: what sim_node, wear_node, analysis_node and the recorder share
* ``params``         Parameter descriptors and validation shared by the twin's nodes (no physics here)
* ``ros_env``        The ROS 2 environment of this checkout: what ``scripts/ros-env.sh`` sets, for the commands ...
* ``run_outcome``    How a twin run ended, and the disk space around its output (issue 24, items 4 and 5)
* ``runtime``        The one node runtime of the twin: start, signals, spin, graceful close, worker threads
"""
