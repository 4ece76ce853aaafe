"""sim_core: physics and analysis of the wheel-side planetary reducer with tooth wear.

A plain Python package (no ROS).  Modules, in the order of the data flow:

* :mod:`sim_core.mesh.params`          frozen, validated gear-set parameters (SI units)
* :mod:`sim_core.mesh.geometry`        involute geometry, line of action, contact zones, mesh phasing
* :mod:`sim_core.mesh.stiffness`       potential-energy mesh stiffness, healthy or worn
* :mod:`sim_core.mesh.wear`            Archard wear along the profiles
* :mod:`sim_core.mesh.backlash`        dead zone and its growth with wear
* :mod:`sim_core.mesh.excitation`      TVMS Fourier series handed to the dynamics
* :mod:`sim_core.dynamics.params` frozen parameters of the torsional model
* :mod:`sim_core.dynamics.scaling`         every dimensional <-> dimensionless conversion
* :mod:`sim_core.dynamics.equations`           the right-hand sides and Jacobians (numba), written once
* :mod:`sim_core.dynamics.models`          the models as objects (symmetric, general): what the integrator asks of a model
* :mod:`sim_core.integrate`       RK4: simulate, streaming Stepper, parallel sweep (re-exports of
                                  tables, kernels, simulate, stepper, sweep, equilibrium, divergence)
* :mod:`sim_core.dynamics.stroboscopic`    the stroboscopic map and its monodromy matrix
* :mod:`sim_core.dynamics.coupling`        wear state -> stiffness and backlash of the model
* :mod:`sim_core.analysis`        Poincare/bifurcation, Lyapunov (Rosenstein, tangent space),
                                  periodic orbits and Floquet, classification, spectrum
* :mod:`sim_core.dynamics.distributed`     the sweep on a Dask cluster
* :mod:`sim_core.figures`         the paper-equivalent figures
* :mod:`sim_core.cli`             the ``wear-reducer`` command
"""

__version__ = "0.1.0"
