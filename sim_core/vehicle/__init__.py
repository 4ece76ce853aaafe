"""vehicle/: a car around the reducer: drive cycles through FASTSim, the operating-point schedule
and its limits, following a schedule chunk by chunk.

Modules:

* ``drive_cycle``         Drive-cycle source: the operating point of one in-wheel reducer along a vehicle's drive cycle
* ``operating_limits``    What an operating-point sample may say: a vehicle's limits and the source's look-ahead ...
* ``schedule_run``        Following a schedule chunk by chunk: the one set of decisions (motion, standstill, rolling ...
"""
