# What a car's sensors read of the reducer (reducer/sensors, sim_node with sensor_rate_hz > 0;
# issue #15): the motor's position sensor (resolver and RDC), an ABS-class wheel-speed sensor
# (tone-ring edges), the torque estimated from the phase currents, each with its resolution,
# noise and latency (sim_core.sensors), on one clock (the inverter's). Batched like ReducerState.
# SI units (REP 103). Angles from the start of the run.

std_msgs/Header header           # stamp: simulation time of the last sample; frame_id unused
float64[] time                   # s, simulation time of each sample
float64[] motor_angle            # rad, motor (sun) angle, the resolver's reading
float64[] motor_speed            # rad/s, motor speed, the converter's
float64[] wheel_angle            # rad, wheel angle, tone-ring edges x pitch
float64[] wheel_speed            # rad/s, wheel speed from the last edge interval (0 at rest)
float64[] motor_torque           # N m, motor torque estimated from the phase currents
float64[] housing                # N, the ring transducer's weighted planet-ring force (McFadden-Smith); empty without one
