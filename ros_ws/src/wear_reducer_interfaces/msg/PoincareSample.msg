# One point of the stroboscopic Poincare map, taken once per excitation period.
# SI units (REP 103).

std_msgs/Header header           # stamp: simulation time of the section crossing; frame_id unused
uint64 period_index              # [1] excitation periods since the start of the run
float64 excitation_period        # s, excitation (mesh) period T_ex
float64 section_phase            # rad, excitation phase at which the section is taken
ReducerState state               # no unit; the state at the crossing (num_samples = 1)
