# What the meshes carried during one wear block (sim_node -> wear_node): the input of one
# Archard update. Block b spans excitation periods [b P, (b + 1) P) of the run, P =
# sim_node's wear_block_periods. SI units (REP 103).

std_msgs/Header header           # stamp: simulation time at the end of the block; frame_id unused
uint64 block_index               # [1] block b
float64 start_time               # s, simulation time at the start of the block
float64 end_time                 # s, simulation time at the end of the block
float64 mesh_cycles              # [1] simulated mesh cycles in the block (excitation periods; not accelerated)
float64 mean_sun_planet_force    # N, mean sun-planet mesh force over every RK4 step of the block and every planet
float64 mean_planet_ring_force   # N, mean planet-ring mesh force, likewise
# The dynamic load where on the profile it acts (issue 13; sim_core.phase_load): per
# mesh-phase bin k / n of one mesh cycle (n = RK4 steps per excitation period; the phase
# counted from the drive flank's pitch passage, each planet on its own mesh phase), the
# block's mean over every step and planet of max(F, 0) (drive flank) and max(-F, 0) (coast
# flank).  Empty in recordings older than these fields.
float64[] sun_planet_drive_load  # N
float64[] sun_planet_coast_load  # N
float64[] planet_ring_drive_load # N
float64[] planet_ring_coast_load # N
