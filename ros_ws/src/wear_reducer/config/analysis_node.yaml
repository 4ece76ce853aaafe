# Default parameters of analysis_node (ranges: docs/twin.md).
#   analysis_node --ros-args --params-file ros_ws/src/wear_reducer/config/analysis_node.yaml
# Keyed by /** (any namespace, any node name), so it applies to a renamed or namespaced node too.
/**:
  ros__parameters:
    signal: "sun_planet_displacement"  # 'sun_planet_displacement' or 'planet_ring_displacement' or 'sun_planet_velocity' or 'planet_ring_velocity'
    window_periods: 500  # an integer in [20, 100000]
    estimate_every_periods: 1000  # an integer in [1, 1000000000]
    dimension: 5  # an integer in [1, 50]
    delay: 0  # 0 (off) or an integer in [1, 100000]
    theiler: 0  # 0 (off) or an integer in [1, 1000000]
    horizon: 0  # 0 (off) or an integer in [2, 1000000]
    min_samples_per_period: 6.0  # a finite number in [1, 1000]
    units: "1/s"  # '1/s' or '1/T_ex'
    chaos_threshold: 0.01  # a finite number in [0, 10] 1/T_ex
    period_rtol: 0.001  # a finite number in [1e-09, 0.5]
    confirm_windows: 2  # an integer in [1, 100]
    analysis_samples_per_period: 8.0  # 0 (off) or a finite number in [4, 1000]
    max_pending_windows: 2  # 0 (off) or an integer in [0, 1000]
    when_behind: "wait"  # 'wait' or 'skip'
    operating_point_input: false  # true or false (read-only)
    steady_speed_rtol: 0.01  # a finite number in [1e-06, 10]
    steady_torque_rtol: 0.1  # a finite number in [1e-06, 10]
    steady_torque_floor_nm: 10.0  # a finite number in [1e-06, 1e+06] N m
    ready_subscribers: 0  # 0 (off) or an integer in [0, 100]
    autostart: true  # true or false (read-only); false: unconfigured until ~/change_state (a managed node)
