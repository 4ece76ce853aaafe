"""sim_core: physics and analysis of the wheel-side planetary reducer with tooth wear.

Modules:

* ``analysis/``      What a trajectory or a model does: Poincare sections and bifurcation, the largest Lyapunov ...
* ``cli``            The ``wear-reducer`` command line
* ``commands/``      The subcommands of ``wear-reducer`` (sim_core.cli), one module each
* ``dynamics/``      The torsional model in time: parameters and scaling, the equations and their numba kernels, ...
* ``figures/``       Figures equivalent to the paper's, one module per group, each a function from results to files
* ``mesh/``          The gear physics of one mesh and of the planetary set, static (no time integration): ...
* ``monitoring/``    What a car can know of its reducer: sensors, the housing transducer and its anti-aliasing, ...
* ``paper``          The paper's published numbers, in one place (Shi et al., Mathematics 2025, 13, 2885)
* ``validate``       What every parameter set of sim_core raises on bad input, and the two range checks they use
* ``vehicle/``       A car around the reducer: drive cycles through FASTSim, the operating-point schedule and its ...

A plain Python package (no ROS), in layers that are folders; a module imports only its own
layer and the layers below (tests/unit/test_import_graph.py; docs/architecture.md), bottom up:
paper and validate, mesh/, dynamics/, analysis/, vehicle/, monitoring/, figures/, commands/, cli.
"""

__version__ = "0.1.0"
