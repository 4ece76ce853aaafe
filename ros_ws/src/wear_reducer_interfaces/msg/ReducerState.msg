# Relative displacements and velocities of every mesh and shaft of the planetary
# reducer, for one or more consecutive integration samples (batched when the
# publish rate is high). SI units (REP 103).
#
# Layout: per-mesh arrays are row-major [sample][planet], length
# num_samples * num_planets; per-shaft arrays are row-major [sample][shaft],
# length num_samples * len(shaft_names); time has length num_samples.
# Mesh displacements are the relative displacement along the line of action,
# positive when the driving flank is loaded (the argument of the backlash
# dead zone). sun_planet: mesh of the sun with planet i; planet_ring: mesh of
# planet i with the ring.

std_msgs/Header header           # stamp: simulation time of the last sample; frame_id unused
uint32 num_planets               # [1] planets N
uint32 num_samples               # [1] samples in this message (>= 1)
float64[] time                   # s, simulation time of each sample
float64[] sun_planet_displacement   # m, relative displacement of each sun-planet mesh
float64[] sun_planet_velocity       # m/s, its time derivative
float64[] planet_ring_displacement  # m, relative displacement of each planet-ring mesh
float64[] planet_ring_velocity      # m/s, its time derivative
string[] shaft_names             # no unit; e.g. "input" (motor to sun), "output" (carrier to wheel)
float64[] shaft_displacement     # rad, relative twist of each shaft
float64[] shaft_velocity         # rad/s, relative twist rate of each shaft
float64 motor_speed              # rad/s, input (motor) speed of the operating point
float64 mesh_frequency           # Hz, mesh frequency of the operating point
