"""sim_node's parameters (docs/twin.md, the sim_node table): names, types, defaults, ranges
and units, validated once (wear_reducer.framework.params)."""

from __future__ import annotations

from wear_reducer.framework.params import Param

__all__ = ["PARAMS"]

PARAMS: tuple[Param, ...] = (
    Param("omega_m", "float", 0.251, "operating point: dimensionless mesh frequency Omega_m = w_mesh / w_d "
          "(used unless motor_speed_rpm > 0)", 1e-3, 20.0, "1"),
    Param("motor_speed_rpm", "float", 0.0, "operating point as motor (sun) speed; 0 = use omega_m; setting "
          "omega_m afterwards switches back to omega_m", 1.0, 1e5, "rpm", zero_ok=True),
    Param("motor_torque_nm", "float", 1000.0 / 3.0, "motor torque on the sun Tm", -1e6, 1e6, "N m"),
    Param("wheel_torque_nm", "float", 1000.0, "load torque on the wheel Tw", -1e6, 1e6, "N m"),
    Param("damping_ratio", "float", 0.05, "mesh damping ratio xi", 0.0, 1.0, "1"),
    Param("te_amplitude", "float", 1.5, "transmission error amplitude E / b_d", 0.0, 100.0, "1"),
    Param("backlash_sun_planet", "float", 1.0, "healthy dimensionless half clearance b / b_d of the sun-planet "
          "mesh (wear adds its gap on top)", 0.0, 1000.0, "1"),
    Param("backlash_planet_ring", "float", 1.0, "healthy dimensionless half clearance of the planet-ring mesh",
          0.0, 1000.0, "1"),
    Param("steps_per_period", "int", 200, "RK4 steps per excitation period (T_ex / n)", 8, 100000, "1",
          read_only=True),
    Param("divergence_bound", "float", 1e4, "|dimensionless displacement| beyond which the motion counts as "
          "diverged", 1.0001, 1e12, "1", read_only=True),
    Param("publish_rate_hz", "float", 25000.0, "sample rate of /reducer/state and /reducer/mesh_forces in "
          "simulation time (decimated from the RK4 steps; at most the step rate)", 1.0, 1e7, "Hz"),
    Param("min_samples_per_period", "float", 12.0, "fewest samples per excitation period on /reducer/state: "
          "at high speed the publish rate rises above publish_rate_hz to keep them (sim_core.dynamics.stream."
          "publish_decimation; analysis_node needs its own min_samples_per_period)", 1.0, 100000.0, "1"),
    Param("model_change_rtol", "float", 1e-6, "a wear update that changes the model (excitation table, parameter "
          "vector) by at most this, relatively, keeps the model revision: the analysis windows across it are "
          "judged whole (sim_core.dynamics.stepper.model_change)", 0.0, 1.0, "1"),
    Param("samples_per_message", "int", 4000, "most samples batched into one state/force message", 1, 100000, "1"),
    Param("operating_point_input", "bool", False, "follow the OperatingPoint samples of reducer/operating_point "
          "(motor speed and torque against simulation time; omega_m / motor_speed_rpm and the torques are then the "
          "start only): a drive cycle, a vehicle's bag", read_only=True),
    Param("operating_point_max_speed_rad_s", "float", 0.0, "operating_point_input: the vehicle's top motor speed "
          "(sim_core.vehicle.operating_limits; a faster sample is rejected and counted); 0 = no bound", 1e-3, 1e6, "rad/s",
          zero_ok=True, read_only=True),
    Param("operating_point_max_torque_nm", "float", 0.0, "operating_point_input: the largest |motor torque|; 0 = no "
          "bound", 1e-3, 1e7, "N m", zero_ok=True, read_only=True),
    Param("operating_point_max_power_w", "float", 0.0, "operating_point_input: the largest |motor torque x speed|; 0 = "
          "no bound", 1e-3, 1e9, "W", zero_ok=True, read_only=True),
    Param("operating_point_max_accel_rad_s2", "float", 0.0, "operating_point_input: the largest |motor acceleration| "
          "between two samples (the tyre's adhesion); 0 = no bound", 1e-3, 1e9, "rad/s^2", zero_ok=True,
          read_only=True),
    Param("operating_point_max_lookahead_s", "float", 0.0, "operating_point_input: how far ahead of the simulation "
          "a sample may be stamped (more than the source's own look-ahead; a sample stamped further would make every "
          "later genuine sample too old; the twin sets twice drive_cycle_node's lookahead_s); 0 = no bound", 0.01,
          1e9, "s", zero_ok=True, read_only=True),
    Param("stall_timeout_s", "float", 120.0, "wall-clock time any wait of the integration (readers, a WearState, "
          "operating-point samples) may last; then the run ends 'stalled' (ERROR on /diagnostics)", 0.1, 1e6, "s"),
    Param("chunk_periods", "int", 128, "excitation periods integrated per chunk (one message per topic per chunk "
          "and one /clock; sets the granularity of parameter changes)", 1, 100000, "1"),
    Param("publish_forces", "bool", True, "publish /reducer/mesh_forces"),
    Param("publish_stiffness", "bool", True, "include the instantaneous mesh stiffness in MeshForces"),
    Param("poincare_every", "int", 1, "publish the Poincare point of every n-th excitation period; 0 = off",
          1, 1000000, "1", zero_ok=True),
    Param("wear_block_periods", "int", 0, "excitation periods per wear block (one WearLoad per block, the "
          "answering WearState applied wear_lag_blocks later); 0 = no wear coupling", 1, 10**9, "1",
          zero_ok=True, read_only=True),
    Param("wear_lag_blocks", "int", 1, "blocks between the end of a wear block and the start of the block "
          "that runs on its wear (0: wait for every update; 1: wear_node computes during the next block)",
          0, 100, "1", read_only=True),
    Param("wait_for", "str", "", "comma-separated reader nodes (e.g. 'recorder,wear_node') that must be ready "
          "before integration starts and that the node never runs more than max_in_flight messages ahead of; "
          "empty: none"),
    Param("max_in_flight", "int", 32, "messages per topic the node may be ahead of the slowest gated reader",
          1, 10000, "1", read_only=True),
    Param("start_timeout_s", "float", 60.0, "wall-clock time to wait for the readers of wait_for; then the node "
          "reports which did not come up and does not start", 0.1, 3600.0, "s"),
    Param("finish_timeout_s", "float", 30.0, "wall-clock time to wait at duration_s for the gated readers to "
          "take the last messages", 0.0, 3600.0, "s"),
    Param("real_time_factor", "float", 0.0, "target simulated seconds per wall second; 0 = as fast as possible",
          1e-4, 1e4, "1", zero_ok=True),
    Param("duration_s", "float", 0.0, "stop integrating after this much simulation time; 0 = run until stopped",
          1e-6, 1e9, "s", zero_ok=True),
    Param("paused", "bool", False, "hold the integration (the state is kept); also set by the ~/pause service"),
    Param("wear_coupling", "str", "symmetric", "how a WearState enters the model: 'symmetric' (the paper's: one "
          "stiffness, the clearance grows by the mean worn gap) or 'flanks' (per-flank stiffness and profile errors, "
          "docs/model.md 'Flanks')", choices=("symmetric", "flanks"), read_only=True),
    Param("reset_keeps_wear", "bool", True, "~/reset keeps the model's wear state (false: back to the healthy "
          "meshes)"),
    Param("diagnostics_period_s", "float", 1.0, "wall-clock period of /diagnostics", 0.05, 60.0, "s"),
    Param("report_file", "str", "", "write the last diagnostics as JSON to this file when the run ends (finished, "
          "diverged, failed or stopped): what a supervisor reads after the process is gone; empty: none",
          read_only=True),
    Param("ground_truth_every_periods", "int", 0, "excitation periods between tangent-space MLE estimates on "
          "/reducer/lyapunov_ground_truth (simulation time); 0 = off", 10, 10**9, "1", zero_ok=True),
    Param("ground_truth_periods", "int", 500, "excitation periods of each tangent-space estimate and of the "
          "Poincare points it is classified on", 40, 100000, "1"),
    Param("ground_truth_transient_periods", "int", 1000, "excitation periods integrated before each ground "
          "truth (from a copy of the current state), so that it tells the attractor, not the transient", 0, 10**6,
          "1", zero_ok=True),
    Param("lyapunov_units", "str", "1/s", "units of the ground-truth estimate", choices=("1/s", "1/T_ex")),
    Param("drive_line", "str", "paper", "the reducer's boundaries: 'paper' (constant motor and wheel torques, one "
          "rigid wheel: the reproduction's) or 'vehicle' (hub, tyre belt on the sidewall, tyre-road slip with a "
          "relaxation length, the inverter's torque: sim_core.dynamics.driveline_equations, docs/model.md 'The drive line')",
          choices=("paper", "vehicle"), read_only=True),
    Param("motor_control", "str", "torque", "with drive_line vehicle: the motor's torque 'ideal' (the reference), "
          "'torque' (current loop, 1 kHz) or 'speed' (PI speed loop, 30 Hz, reference torque fed forward)",
          choices=("ideal", "torque", "speed"), read_only=True),
    Param("tyre_rolling_radius_m", "float", 0.31045, "with drive_line vehicle: the tyre's rolling radius (the "
          "drive cycle's vehicle sets it)", 0.05, 2.0, "m", read_only=True),
    Param("sensor_rate_hz", "float", 0.0, "publish reducer/sensors (SensorSamples: what a car's resolver, ABS "
          "wheel-speed sensor and torque estimate read, sim_core.monitoring.sensors) at this rate in simulation time; 0 = off",
          1.0, 1e6, "Hz", zero_ok=True, read_only=True),
    Param("housing_sensor", "bool", False, "with sensor_rate_hz: a vibration transducer on the ring (McFadden-Smith, "
          "sim_core.monitoring.housing) in SensorSamples.housing, what condition_node's indicators need", read_only=True),
    Param("housing_noise_n", "float", 0.0, "white noise of the housing transducer (weighted force at the transducer)",
          0.0, 1e6, "N", zero_ok=True, read_only=True),
    Param("housing_anti_alias_order", "int", 8, "order of the housing channel's Butterworth anti-aliasing filter "
          "(sim_core.monitoring.antialias); 0 = none (the signal is read as it is and folds)", 1, 12, "1", zero_ok=True,
          read_only=True),
    Param("housing_anti_alias_hz", "float", 0.0, "its cutoff, below half of sensor_rate_hz; 0 = sensor_rate_hz / 2.56 "
          "(the acquisition convention)", 1.0, 5e5, "Hz", zero_ok=True, read_only=True,
          zero_means="sensor_rate_hz / 2.56"),
    Param("sensor_seed", "int", 0, "seed of the sensors' noise (a run is reproducible)", 0, 2**31 - 1, "1",
          zero_ok=True, read_only=True),
    Param("deflection_limit", "float", 0.0, "stop the run, reporting why, where a mesh deflection |X| exceeds the "
          "clearance plus this multiple of the static sun-planet deflection under the paper's nominal load "
          "(T_m = 1000/3 N m); 0 = no limit (only divergence_bound)", 1.0, 1e6, "1", zero_ok=True, read_only=True),
)
