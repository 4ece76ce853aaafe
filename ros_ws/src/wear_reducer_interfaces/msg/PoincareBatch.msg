# Points of the stroboscopic Poincare map (the state at one excitation phase, once per
# excitation period) for consecutive periods: one message per integration chunk.
# SI units (REP 103). Replaces one PoincareSample per period (format 2, docs/ros.md).

std_msgs/Header header           # stamp: simulation time of the last crossing; frame_id unused
uint64 first_period_index        # [1] index of the first point: the point that closes period p has index p
uint32 period_stride             # [1] periods between consecutive points (sim_node's poincare_every)
float64 excitation_period        # s, excitation (mesh) period T_ex
float64 section_phase            # rad, excitation phase at which the section is taken
ReducerState states              # no unit; the states at the crossings (states.time: crossing times, s)
uint32 model_revision            # [1] revision of the model's parameters the points were computed with: 0 at the start, +1 at every change (a wear update, a parameter set)
uint64 model_since_period        # [1] period index from which that revision holds (the points before it belong to an older model)
