# Accumulated tooth wear of the reducer. SI units (REP 103). Published with
# reliable, transient-local QoS so that late joiners get the current state.

std_msgs/Header header           # stamp: simulation time of this state (end of its wear block); frame_id unused
int64 block_index                # [1] wear block whose load produced this state; -1: the initial state
float64 mesh_cycles              # [1] mesh cycles seen by each mesh since the healthy state
float64 wear_acceleration        # [1] wear acceleration factor (mesh cycles per simulated mesh cycle)
float64 sun_contacts             # [1] contacts seen by one sun tooth
float64 planet_sun_flank_contacts   # [1] contacts seen by the sun-side flank of one planet tooth
float64 planet_ring_flank_contacts  # [1] contacts seen by the ring-side flank of one planet tooth
float64 ring_contacts            # [1] contacts seen by one ring tooth
MeshWear[] meshes                # no unit; one entry per mesh (see MeshWear)
