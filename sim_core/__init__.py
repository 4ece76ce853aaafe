"""sim_core: physics and analysis of the wheel-side planetary reducer with tooth wear.

A plain Python package (no ROS).  Modules, in the order of the data flow:

* :mod:`sim_core.params`    frozen, validated parameter sets (SI units)
* :mod:`sim_core.geometry`  involute geometry, line of action, contact zones
* :mod:`sim_core.stiffness` potential-energy mesh stiffness, healthy or worn
* :mod:`sim_core.wear`      Archard wear along the profiles
* :mod:`sim_core.backlash`  dead zone and its growth with wear
"""

__version__ = "0.1.0"
