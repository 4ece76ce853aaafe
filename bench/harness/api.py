"""The import map: today's public names of sim_core and wear_reducer, one [api] case each.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import dataclasses
import inspect
import re
from typing import Any

from harness.core import case

# CASES-BEGIN
# ---------------------------------------------------------------------------------------------
# The public names, module by module, as of this harness's commit (sim_core and wear_reducer:
# every __all__ name and every public function/class a module defines).  One "api" case per
# name: it resolves through MOVED, and its signature / fields / members / value are hashed.
# The restructure must keep every one resolvable (a new name is fine: it has no case).
# ---------------------------------------------------------------------------------------------

API: dict[str, tuple[str, ...]] = {
    "sim_core.analysis.agreement": ("Agreement", "class_agreement",),
    "sim_core.analysis.bifurcation": ("PARAMETERS", "Bifurcation", "bifurcation", "poincare_section", "coordinate_index",),
    "sim_core.analysis.classify": ("Classification", "detect_period", "classify", "motion_of",),
    "sim_core.analysis.floquet": (
        "PeriodicOrbit", "StroboscopicMap", "pseudo_fixed_points", "find_periodic_orbit", "find_periodic_orbits",
        "liouville_determinant",
    ),
    "sim_core.analysis.kantz": ("KantzResult", "kantz",),
    "sim_core.analysis.live": (
        "WindowSettings", "WindowVerdict", "window_verdict", "changing_verdict", "PublishedExponent", "published_exponent",
        "samples_per_period_error", "phase_locked",
    ),
    "sim_core.analysis.lyapunov": (
        "SeriesError", "check_series", "RosensteinResult", "rosenstein", "embed", "nearest_neighbours",
        "nearest_neighbours_bruteforce", "divergence_curve", "autocorrelation_delay", "mean_period", "to_per_period",
        "LinearRegion", "linear_region", "block_slopes",
    ),
    "sim_core.analysis.lyapunov_estimate": ("MLEEstimate", "estimate_mle",),
    "sim_core.analysis.parametric": (
        "FloquetScan", "Tongue", "TongueScan", "linear_system", "jacobian_table", "mean_frequencies", "floquet_scan",
        "instability_tongues",
    ),
    "sim_core.analysis.series_verdict": ("SeriesVerdict", "series_verdict", "zero_one_series", "VERDICTS",),
    "sim_core.analysis.spectrum": ("Spectrum", "spectrum", "carrier_frequency", "sideband_spectra",),
    "sim_core.analysis.steady": ("CHANGING", "SteadyTolerance", "OperatingWindow", "operating_window",),
    "sim_core.analysis.tangent": ("TangentLyapunov", "benettin", "benettin_sweep",),
    "sim_core.analysis.verdict": (
        "ExponentEvidence", "MotionVerdict", "assess_motion", "settled_from", "VerdictFilter", "MOTIONS",
    ),
    "sim_core.analysis.windows": ("uniform_series", "sliding_window_mle",),
    "sim_core.analysis.zero_one": ("zero_one_k",),
    "sim_core.antialias": ("AntiAlias", "AntiAliasState", "butterworth_modes", "gain", "DAQ_RATIO",),
    "sim_core.backlash": (
        "dead_zone", "dead_zone_slope", "dead_zone_array", "flank_force", "flank_force_slope", "worn_backlash",
    ),
    "sim_core.cli": ("build_parser", "main",),
    "sim_core.commands._common": (
        "add_gearset_arguments", "add_wear_arguments", "add_output_arguments", "gearset_from_args",
        "wear_params_from_args", "emit_json", "add_dynamics_arguments", "dynamics_from_args", "add_integration_arguments",
        "settings_from_args", "Progress",
    ),
    "sim_core.commands.cycle": ("register", "run",),
    "sim_core.commands.estimate_wear": ("register", "run",),
    "sim_core.commands.figures": ("register", "run",),
    "sim_core.commands.floquet": ("register", "run",),
    "sim_core.commands.lyapunov": ("register", "load_series", "run",),
    "sim_core.commands.mesh": ("register", "run",),
    "sim_core.commands.simulate": ("register", "run",),
    "sim_core.commands.sweep": ("register", "run", "plot_bifurcation",),
    "sim_core.commands.wear": ("register", "flank_profiles", "run", "plot_profiles",),
    "sim_core.condition": (
        "ConditionSettings", "SynchronousAverage", "ConditionIndicators", "ConditionWindow", "dynamic_transmission_error",
        "whole_revolutions", "synchronous_average", "order_amplitudes", "signal_parts", "kurtosis", "indicators",
        "condition_windows", "INDICATOR_NAMES",
    ),
    "sim_core.condition_stream": ("ConditionMonitor", "ConditionRecord", "CONDITION_SIGNALS",),
    "sim_core.coupling": (
        "MESHES", "COUPLINGS", "COAST_PITCH_OFFSET_CYCLES", "FlankSeries", "flank_series", "dynamics_at_wear",
        "apply_mesh_wear", "dynamics_with_means",
    ),
    "sim_core.distributed": ("distributed_sweep", "GRID_KEYS",),
    "sim_core.divergence": ("DivergenceError", "divergence_params", "DivergenceParams",),
    "sim_core.driveline": (
        "DriveLine", "DL_STATE", "DL_PARAMS", "MOTOR_CONTROLS", "driveline_vector", "dl_rhs", "dl_run", "dl_run_periods",
        "dl_jacobian",
    ),
    "sim_core.dynamics_params": (
        "Inertias", "Shafts", "OperatingPoint", "TransmissionError", "Backlash", "StiffnessSeries", "ProfileErrorSeries",
        "MeshFlanks", "Flanks", "PlanetMesh", "IntegrationSettings", "ReducerDynamics", "PAPER_K_SUN_PLANET",
        "PAPER_K_PLANET_RING", "paper_stiffness",
    ),
    "sim_core.equilibrium": ("static_equilibrium",),
    "sim_core.excitation": ("MeshExcitation", "PlanetaryExcitation", "planetary_excitation",),
    "sim_core.figures": ("pyplot",),
    "sim_core.figures.mesh_figures": ("write_mesh_figures",),
    "sim_core.figures.paper_figures": ("write_paper_figures",),
    "sim_core.fourier": ("cosine_series", "fourier_coefficients",),
    "sim_core.geometry": (
        "involute", "MeshGeometry", "mesh_geometry", "tooth_half_angle", "force_angle", "profile_radius_range",
        "MeshPhases", "planet_mesh_phases",
    ),
    "sim_core.housing": (
        "HousingSensor", "transfer_window", "window_coefficient", "housing_signal", "housing_line_amplitudes",
        "planet_angles_rad",
    ),
    "sim_core.integrate": (
        "DivergenceError", "SimulationResult", "SweepResult", "Stepper", "simulate", "sweep", "static_equilibrium",
        "sym_tables", "gen_tables", "sym_excitation_at", "gen_excitation_at", "sym_run", "gen_run", "sym_sweep_kernel",
        "sym_step_tangent", "sym_monodromy", "sym_forces_series",
    ),
    "sim_core.kernels": (
        "BLOCK", "PS_ROWS", "SHARED_PARAMS", "sym_run", "sym_run_periods", "gen_run", "sym_sweep_kernel",
        "sym_step_tangent", "sym_monodromy", "sym_forces_series",
    ),
    "sim_core.kernels_general": ("gen_run_periods",),
    "sim_core.model": (
        "SYM_STATE", "SYM_ROW", "GEN_ROWS", "GEN_STATE_NAMES", "gen_state_size", "sym_row", "sym_ptuple", "sym_forces",
        "sym_rhs", "sym_rhs_loaded", "sym_rhs_array", "sym_jacobian", "gen_mesh", "gen_rhs", "gen_jacobian", "gen_forces",
        "sym_to_general", "general_relative",
    ),
    "sim_core.models": (
        "ReducerModel", "ModelParams", "ModelSeries", "EquilibriumProblem", "SymmetricModel", "GeneralModel", "SYMMETRIC",
        "GENERAL", "DriveLineModel", "DRIVELINE", "register_model", "resolve_model", "model_names",
    ),
    "sim_core.models.base": (
        "ModelParams", "ModelSeries", "EquilibriumProblem", "ReducerModel", "register_model", "resolve_model",
        "model_names",
    ),
    "sim_core.models.driveline": ("DriveLineModel", "DRIVELINE",),
    "sim_core.models.general": ("GeneralModel", "GENERAL", "general_parameters", "GEN_PLANET_PARAMS", "GEN_TABLE_ROWS",),
    "sim_core.models.symmetric": ("SymmetricModel", "SYMMETRIC", "symmetric_parameters", "SYM_FORCES",),
    "sim_core.observer": (
        "ObserverSettings", "WearEstimate", "estimate_wear", "samples_from_csv", "samples_to_csv", "CSV_COLUMNS",
    ),
    "sim_core.observer_checks": ("KneeTest", "knee_test", "load_sharing", "cr2_covariance",),
    "sim_core.operating_limits": ("OperatingLimits", "UNLIMITED", "top_speed_m_s",),
    "sim_core.paper": (
        "K_SUN_PLANET_N_PER_M", "K_PLANET_RING_N_PER_M", "TABLE4_MEAN_STIFFNESS_N_PER_M", "TABLE5_BACKLASH",
        "WEAR_CHECKPOINTS",
    ),
    "sim_core.params": ("ParameterError", "Material", "Gear", "MeshPair", "PlanetarySet", "WearParams", "STEEL",),
    "sim_core.phase_load": ("flank_load_sums", "phase_of_path", "load_on_path", "FlankLoadBlock",),
    "sim_core.reversal_test": ("ReversalTest", "reversal_schedule", "run_reversal_test",),
    "sim_core.scaling": (
        "Scales", "scales", "mesh_damping", "symmetric_parameters", "general_parameters", "stiffness_ratio",
        "omega_m_from_motor_speed", "motor_speed_from_omega_m", "N_PARAMS", "PARAM_NAMES", "PARAM_INDEX",
        "common_parameters", "motor_torque_bar", "wheel_torque_bar",
    ),
    "sim_core.schedule": ("RigidBody", "rigid_body_balance", "OperatingSchedule", "PeriodPlan", "ScheduleBuffer",),
    "sim_core.schedule_run": (
        "MAX_CHUNK_S", "STOP_SEARCH_S", "ChunkDecision", "decide_chunk", "advance_chunk", "run_schedule",
    ),
    "sim_core.sensors": (
        "ResolverSpec", "WheelSpeedSpec", "TorqueEstimateSpec", "SensorSpec", "SensorSamples", "SensorBank",
        "SENSOR_COLUMNS",
    ),
    "sim_core.simulate": ("SimulationResult", "simulate", "widen",),
    "sim_core.stepper": ("Stepper", "MeshForcesN", "model_change",),
    "sim_core.stiffness": (
        "SAINSOT_COEFFS", "FlankWear", "ToothCompliance", "hertz_compliance", "tooth_compliance", "fillet_coefficients",
        "pair_stiffness", "MeshStiffness", "mesh_stiffness", "fourier_coefficients", "contact_compliance_per_pa",
    ),
    "sim_core.stream": ("StateSamples", "Chunk", "SHAFT_NAMES", "state_samples_si", "publish_decimation", "DriveSignals",),
    "sim_core.stroboscopic": ("StroboscopicMap",),
    "sim_core.sweep": ("SweepResult", "sweep",),
    "sim_core.tables": ("sym_excitation_at", "gen_excitation_at", "sym_tables", "gen_tables", "table_phases",),
    "sim_core.transmission_error": (
        "FLANKS", "MESHES", "MeshFlankWear", "TransmissionError", "LoadedTransmissionError", "Harmonics",
        "mesh_flank_wear", "transmission_error", "planetary_transmission_errors", "solve_approach",
        "transmission_error_report",
    ),
    "sim_core.vehicle": (
        "FASTSIM_VERSION", "VEHICLES", "VEHICLE_ALIASES", "SHIPPED_CYCLES", "CSV_TIME_COLUMNS", "CSV_SPEED_COLUMNS",
        "CSV_GRADE_COLUMNS", "CycleSamples", "read_cycle_csv", "DriveCycleSpec", "CycleSample", "DriveCycleTrace",
        "run_drive_cycle", "driven_wheels",
    ),
    "sim_core.wear": (
        "MeshWear", "ContactState", "WearState", "contact_state", "load_sharing", "nominal_mesh_load",
        "initial_wear_state", "wear_rates", "advance_wear", "simulate_wear", "calibrate_wear_coefficient",
        "TABLE4_COEFFICIENT_M2_PER_N", "worn_mesh_stiffness",
    ),
    "wear_reducer.analysis_node": ("AnalysisNode", "PARAMS", "SIGNALS", "main",),
    "wear_reducer.condition_node": ("ConditionNode", "PARAMS", "main", "condition_to_msg",),
    "wear_reducer.diagnostics": ("NodeDiagnostics", "WorkMargin",),
    "wear_reducer.drive_cycle_node": ("DriveCycleNode", "PARAMS", "main", "reversal_trace",),
    "wear_reducer.flow": (
        "PROGRESS_TOPIC", "ProgressReporter", "FlowGate", "ReaderView", "sensor_reader", "subscriptions_matched",
    ),
    "wear_reducer.gear_set": (
        "gear_set", "base_dynamics", "dynamics_from_wear_message", "reducer_model", "deflection_limit_m",
    ),
    "wear_reducer.managed": ("AUTOSTART", "ManagedNode", "lifecycle_state",),
    "wear_reducer.mcap_sink": (
        "SinkError", "ChannelInfo", "McapSink", "RecoveredMcap", "recover_mcap", "COMPRESSIONS", "MIN_SPLIT_BYTES",
        "validate_sink_settings",
    ),
    "wear_reducer.msg_convert": (
        "MessageLayoutError", "stamp_from_seconds", "seconds_from_stamp", "reducer_state_to_msg", "reducer_state_from_msg",
        "mesh_forces_to_msg", "mesh_forces_from_msg", "mesh_wear_to_msg", "mesh_wear_from_msg", "wear_state_to_msg",
        "wear_state_from_msg", "lyapunov_to_msg", "lyapunov_from_msg", "poincare_to_msg", "poincare_from_msg",
        "poincare_batch_to_msg", "poincare_batch_from_msg", "wear_load_to_msg", "wear_load_from_msg",
        "operating_point_to_msg", "operating_point_from_msg", "reader_progress_to_msg", "reader_progress_from_msg",
        "MOTION_CLASSES",
    ),
    "wear_reducer.msg_sensors": (
        "SENSOR_FIELDS", "sensor_samples_to_msg", "sensor_samples_from_msg", "wear_estimate_to_msg",
    ),
    "wear_reducer.params": ("Param", "ParamError", "declare", "checked_values", "on_set", "check", "param_table",),
    "wear_reducer.recorder_config": ("RecorderConfigError", "RecorderConfig", "parse_topic_specs",),
    "wear_reducer.recorder_managed": ("ManagedRecorder", "run_managed",),
    "wear_reducer.recorder_node": ("RecorderConfig", "RecorderConfigError", "RecorderNode", "parse_topic_specs", "main",),
    "wear_reducer.recorder_params": ("declare_parameters", "read_parameters", "config_summary", "profile_settings",),
    "wear_reducer.recorder_profile": ("ProfileGate", "METADATA_NAME",),
    "wear_reducer.recording.cli": ("register", "main", "run",),
    "wear_reducer.recording.compare": ("physics", "first_difference",),
    "wear_reducer.recording.condition_trend": (
        "condition_trend", "fig_condition", "MOVES_RHO", "MOVES_SPREADS", "MOVES_FRACTION",
    ),
    "wear_reducer.recording.decode": ("Decoder", "fast_decoder", "make_decoder", "live_decoder",),
    "wear_reducer.recording.drive_cycle": ("EXTRAPOLATE_KM", "drive_cycle_summary", "fig_drive_cycle",),
    "wear_reducer.recording.fields": (
        "FLANK_SERIES_FIELDS", "flank_fields", "flank_loads_of", "MeshWearMsgFields", "GearContacts", "WearStateFields",
        "LyapunovEstimateFields", "PoincareBatchFields", "ReaderProgressFields", "T_STATE", "T_FORCES", "T_WEAR", "T_LYAP",
        "T_POINCARE", "T_POINCARE_BATCH", "T_LOAD", "TWIN_TYPES", "T_OP", "operating_point_fields", "T_EST",
        "wear_estimate_fields", "T_COND", "condition_fields", "MESHES", "MOTION_NAMES", "verdict_fields", "class_name",
        "VerdictFields", "WEAR_FLOATS", "StateFields", "ForcesFields", "PoincareFields", "MeshWearFields", "MeshKey",
        "WearTotals", "WearFields", "LyapunovFields", "WearLoadValues", "WearLoadFields", "stamp_seconds", "state_fields",
        "forces_fields", "wear_fields", "lyapunov_fields", "poincare_fields", "poincare_batch_fields", "wear_load_fields",
        "tvms_curve",
    ),
    "wear_reducer.recording.figures": (
        "fig_time", "poincare_points", "fig_poincare", "fig_mle", "fig_spectrum", "wear_series", "fig_wear", "fig_tvms",
    ),
    "wear_reducer.recording.motion_map": (
        "CATEGORIES", "window_label", "window_category", "windows_of", "motion_shares", "motion_map_points",
        "fig_motion_map",
    ),
    "wear_reducer.recording.observer": ("clearance", "clearance_truth", "held_at", "observer_summary", "fig_observer",),
    "wear_reducer.recording.play": ("PlayResult", "play",),
    "wear_reducer.recording.read": (
        "MCAP_MAGIC", "ReplayError", "FileReport", "ChannelDesc", "Recording", "read_recording", "TwinData", "decode_twin",
        "profile_text", "decimated", "full_rate_runs",
    ),
    "wear_reducer.recording.report": ("write_report", "sliding_mle", "spectra", "live_vs_truth", "run_outcome_of",),
    "wear_reducer.recording.sensors_export": ("export_sensors",),
    "wear_reducer.recording_profile": (
        "METADATA_NAME", "PROFILES", "DECIMATED_TOPICS", "EVENT_KINDS", "ProfileError", "RecordingProfile",
        "DRIVE_CYCLE_PROFILE", "ProfileFilter", "EventDetector", "describe",
    ),
    "wear_reducer.replay": (
        "ReplayError", "Recording", "read_recording", "TwinData", "write_report", "play", "register", "main",
        "state_fields", "forces_fields", "wear_fields", "lyapunov_fields", "poincare_fields", "stamp_seconds",
        "tvms_curve",
    ),
    "wear_reducer.rerun_motion": ("MotionLog", "CLASS_RGB",),
    "wear_reducer.rerun_readers": ("ReaderLog",),
    "wear_reducer.rerun_sink": (
        "TIMELINE", "ENTITIES", "TwinRerunLogger", "RerunSinkNode", "RrdConversion", "mcap_to_rrd", "check_grpc_url",
        "main", "blueprint",
    ),
    "wear_reducer.ros2msg": (
        "TypeNameError", "normalize_type", "import_message", "msg_definition", "schema_text", "nested_types",
    ),
    "wear_reducer.run_outcome": (
        "EXIT_OK", "EXIT_FAILED", "EXIT_REFUSED", "EXIT_STALLED", "EXIT_DISK_FULL", "Ending", "outcome", "report_status",
        "code_text", "is_disk_full", "free_bytes", "recording_rate", "space_problem", "atomic_write_text", "sweep",
        "MIN_FREE_SIM_S",
    ),
    "wear_reducer.runtime": (
        "StopFlag", "Worker", "run_nodes", "run_node", "make_executor", "install_signal_handlers", "ros_session",
        "spin_until", "drain", "node_command_line", "serve_until_stopped", "wall_timer", "close_nodes", "take_waiting",
        "no_signal_handlers", "flush_publishers",
    ),
    "wear_reducer.scenarios": (
        "SCENARIOS", "NODES", "OBSERVER", "CONDITION", "READERS", "build_config", "wire", "parse_value", "record_profile",
    ),
    "wear_reducer.seal": (
        "CALLER", "ENV_KEY", "Rejected", "admit", "Seal", "SealedPublisher", "SEALED_TOPICS", "guard", "guard_lifecycle",
        "new_key", "refuse_remote_control", "sealed_publisher", "sealed_subscription",
    ),
    "wear_reducer.sim_input": ("SimInput", "T_OPERATING_POINT",),
    "wear_reducer.sim_lifecycle": ("SimLifecycle",),
    "wear_reducer.sim_node": (
        "SimNode", "PARAMS", "main", "base_dynamics", "dynamics_from_wear_message", "state_samples_now",
    ),
    "wear_reducer.sim_params": ("PARAMS",),
    "wear_reducer.sim_reports": ("SimReports",),
    "wear_reducer.sim_services": ("SimServices",),
    "wear_reducer.sim_status": ("ENDED", "ERRORS",),
    "wear_reducer.topics": (
        "TopicSpec", "rel", "canonical", "namespace_remappings", "namespace_args", "keep_last", "qos_profile",
    ),
    "wear_reducer.twin": (
        "register", "run", "main", "SCENARIOS", "ros_environment", "PROCESS_NODES", "RECORDER", "RERUN_SINK",
        "NODE_COMMON_PARAMS", "ready_topics", "recorder_arguments", "rerun_arguments", "add_arguments", "window_counts",
        "rejected_of",
    ),
    "wear_reducer.twin_children": (
        "Child", "Recorders", "Monitor", "ros_args_of", "with_ros_args", "without_param", "PROCESS_NODES", "RECORDER",
        "RERUN_SINK", "NODE_COMMON_PARAMS", "ready_topics", "recorder_arguments", "rerun_arguments", "reader_node",
        "last_error_line",
    ),
    "wear_reducer.twin_manager": ("Manager", "Target",),
    "wear_reducer.view": (
        "ViewError", "ViewServer", "resolve_rrd", "serve_rrd", "viewer_url", "rerun_cli", "register", "main", "run",
    ),
    "wear_reducer.wear_checks": ("wear_state_problem",),
    "wear_reducer.wear_node": ("WearNode", "PARAMS", "main", "mesh_wear_fields",),
    "wear_reducer.wear_observer_node": ("WearObserverNode", "PARAMS", "main",),
}


def api_of(obj: Any) -> Any:
    """What a public name is, for its "api" case: a function's signature, a class's signature,
    bases, fields and own public members, a constant's value (object addresses left out)."""
    def sig(o: Any) -> str:
        try:
            return re.sub(r" at 0x[0-9a-fA-F]+", "", str(inspect.signature(o)))
        except (TypeError, ValueError):
            return "?"
    if inspect.ismodule(obj):
        return ("module",)
    if inspect.isclass(obj):
        fields = [(f.name, re.sub(r" at 0x[0-9a-fA-F]+", "", repr(f.default))) for f in dataclasses.fields(obj)] \
            if dataclasses.is_dataclass(obj) else list(getattr(obj, "_fields", ()))
        return {"kind": "class", "name": obj.__qualname__, "bases": [b.__qualname__ for b in obj.__bases__],
                "signature": sig(obj), "fields": fields,
                "members": sorted((n, type(v).__name__, sig(v) if callable(v) else "")
                                  for n, v in vars(obj).items() if not n.startswith("_"))}
    if callable(obj) and (inspect.isroutine(obj) or hasattr(obj, "py_func")):
        return {"kind": "function", "name": getattr(obj, "__qualname__", type(obj).__name__), "signature": sig(obj)}
    return {"kind": "value", "type": type(obj).__qualname__, "value": obj}


for _mod, _names in API.items():
    for _n in _names:
        case(f"{_mod}:{_n}", "api", api_of)
