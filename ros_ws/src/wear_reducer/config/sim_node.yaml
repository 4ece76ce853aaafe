# Default parameters of sim_node (ranges: docs/twin.md).
#   sim_node --ros-args --params-file ros_ws/src/wear_reducer/config/sim_node.yaml
# Keyed by /** (any namespace, any node name), so it applies to a renamed or namespaced node too.
/**:
  ros__parameters:
    omega_m: 0.251  # a finite number in [0.001, 20]
    motor_speed_rpm: 0.0  # 0 (off) or a finite number in [1, 100000] rpm
    motor_torque_nm: 333.3333333333333  # a finite number in [-1e+06, 1e+06] N m
    wheel_torque_nm: 1000.0  # a finite number in [-1e+06, 1e+06] N m
    damping_ratio: 0.05  # a finite number in [0, 1]
    te_amplitude: 1.5  # a finite number in [0, 100]
    backlash_sun_planet: 1.0  # a finite number in [0, 1000]
    backlash_planet_ring: 1.0  # a finite number in [0, 1000]
    steps_per_period: 200  # an integer in [8, 100000]
    divergence_bound: 10000.0  # a finite number in [1.0001, 1e+12]
    publish_rate_hz: 25000.0  # a finite number in [1, 1e+07] Hz
    samples_per_message: 4000  # an integer in [1, 100000]
    chunk_periods: 128  # an integer in [1, 100000]
    publish_forces: true  # true or false
    publish_stiffness: true  # true or false
    poincare_every: 1  # 0 (off) or an integer in [1, 1000000]
    wear_block_periods: 0  # 0 (off) or an integer in [1, 1000000000]
    wear_lag_blocks: 1  # an integer in [0, 100]
    wait_for: ""  # a string
    max_in_flight: 32  # an integer in [1, 10000]
    start_timeout_s: 60.0  # a finite number in [0.1, 3600] s
    finish_timeout_s: 30.0  # a finite number in [0, 3600] s
    real_time_factor: 0.0  # 0 (off) or a finite number in [0.0001, 10000]
    duration_s: 0.0  # 0 (off) or a finite number in [1e-06, 1e+09] s
    paused: false  # true or false
    diagnostics_period_s: 1.0  # a finite number in [0.05, 60] s
    ground_truth_every_periods: 0  # 0 (off) or an integer in [10, 1000000000]
    ground_truth_periods: 500  # an integer in [40, 100000]
    ground_truth_transient_periods: 1000  # 0 (off) or an integer in [0, 1000000]
    lyapunov_units: "1/s"  # '1/s' or '1/T_ex'
    autostart: true  # true or false (read-only); false: unconfigured until ~/change_state (a managed node)
