# Default parameters of wear_node (ranges: docs/twin.md).
#   wear_node --ros-args --params-file ros_ws/src/wear_reducer/config/wear_node.yaml
# Keyed by /** (any namespace, any node name), so it applies to a renamed or namespaced node too.
/**:
  ros__parameters:
    wear_acceleration: 1000000.0  # a finite number in [1, 1e+15]
    max_cycles: 0.0  # 0 (off) or a finite number in [1, 1e+16]
    n_blocks: 1  # an integer in [1, 1000]
    n_harmonics: 10  # an integer in [1, 200]
    coefficient_m2_per_n: 1.3e-21  # a finite number in [0, 1e-12] m^2/N
    sun_torque_nm: 333.3333333333333  # a finite number in [1e-06, 1e+06] N m
    use_measured_load: true  # true or false
    base_backlash_m: 5.0e-06  # a finite number in [0, 0.01] m
    initial_cycles: 0.0  # a finite number in [0, 1e+16]
    ready_subscribers: 1  # 0 (off) or an integer in [0, 100]
    autostart: true  # true or false (read-only); false: unconfigured until ~/change_state (a managed node)
