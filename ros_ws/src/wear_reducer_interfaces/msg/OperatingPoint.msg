# One sample of a time-varying operating point for sim_node (reducer/operating_point): what
# an inverter knows, motor speed and motor torque, at a simulation time.  sim_node follows
# the samples as a schedule in simulated time (monotone cubic between stamps; the wheel
# load from the rigid-body balance T_w = i T_m - J_eq alpha_w; docs/model.md "A varying
# operating point").  Any source will do: drive_cycle_node, a vehicle's bag, a test.
# SI units (REP 103).

std_msgs/Header header           # stamp: the simulation time the sample belongs to; frame_id unused
float64 motor_speed              # rad/s, motor (sun) speed, >= 0
float64 motor_torque             # N m, motor torque on the sun; negative: regeneration
float64 speed_demand             # m/s, the vehicle speed the driver asks for (information only); NaN: none
bool last                        # no unit; true: no samples follow (the schedule is final up to this one)
