# Dynamic mesh forces of every mesh and planet, for one or more consecutive
# samples. SI units (REP 103). Arrays are row-major [sample][planet], length
# num_samples * num_planets; time has length num_samples.

std_msgs/Header header           # stamp: simulation time of the last sample; frame_id unused
uint32 num_planets               # [1] planets N
uint32 num_samples               # [1] samples in this message (>= 1)
float64[] time                   # s, simulation time of each sample
float64[] sun_planet_force       # N, force of each sun-planet mesh along its line of action (elastic + damping)
float64[] planet_ring_force      # N, force of each planet-ring mesh along its line of action (elastic + damping)
float64[] sun_planet_stiffness   # N/m, instantaneous mesh stiffness of each sun-planet mesh (empty if not published)
float64[] planet_ring_stiffness  # N/m, instantaneous mesh stiffness of each planet-ring mesh (empty if not published)
