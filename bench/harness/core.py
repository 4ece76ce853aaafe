"""Resolution through MOVED, canonical bit-exact hashing, the case registry and fixtures' Lazy.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import array
import contextlib
import dataclasses
import enum
import hashlib
import importlib
import inspect
import io
import struct
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

# This checkout first: the venv's editable install may point at another worktree.
ROOT = Path(__file__).resolve().parents[2]
ROOT_STR = str(ROOT)
for _p in (ROOT / "ros_ws" / "src" / "wear_reducer", ROOT):
    if str(_p) not in sys.path[:2]:
        sys.path.insert(0, str(_p))

import numpy as np  # noqa: E402

# ---------------------------------------------------------------------------------------------
# The import map
# ---------------------------------------------------------------------------------------------

#: Old module path -> new module path, as the issue-21 restructure moved them (the case ids keep
#: the paths of bench-before; one entry per moved module or package, e.g. ``"sim_core.stiffness":
#: "sim_core.mesh.stiffness"``, ``"sim_core.analysis": "sim_core.analysis"`` needs no entry).
#: The resolver maps a case's module through the longest matching key (a key also maps its
#: submodules: ``"sim_core.models"`` maps ``"sim_core.models.base"`` to ``<new>.base`` unless
#: ``"sim_core.models.base"`` has its own entry), so the case ids, which keep today's paths,
#: resolve after the move.  A name that moved on its own is in :data:`MOVED_NAMES`; any other renamed
#: function is a change of behaviour the check reports (``missing``).
MOVED: dict[str, str] = {
    "sim_core.params": "sim_core.mesh.params",
    "sim_core.geometry": "sim_core.mesh.geometry",
    "sim_core.stiffness": "sim_core.mesh.stiffness",
    "sim_core.wear": "sim_core.mesh.wear",
    "sim_core.backlash": "sim_core.mesh.backlash",
    "sim_core.transmission_error": "sim_core.mesh.transmission_error",
    "sim_core.excitation": "sim_core.mesh.excitation",
    "sim_core.phase_load": "sim_core.mesh.phase_load",
    "sim_core.fourier": "sim_core.mesh.fourier",
    "sim_core.dynamics_params": "sim_core.dynamics.params",
    "sim_core.model": "sim_core.dynamics.equations",
    "sim_core.driveline": "sim_core.dynamics.driveline_equations",
    "sim_core.scaling": "sim_core.dynamics.scaling",
    "sim_core.tables": "sim_core.dynamics.tables",
    "sim_core.kernels": "sim_core.dynamics.kernels",
    "sim_core.kernels_general": "sim_core.dynamics.kernels_general",
    "sim_core.coupling": "sim_core.dynamics.coupling",
    "sim_core.schedule": "sim_core.dynamics.schedule",
    "sim_core.stepper": "sim_core.dynamics.stepper",
    "sim_core.stream": "sim_core.dynamics.stream",
    "sim_core.simulate": "sim_core.dynamics.simulate",
    "sim_core.sweep": "sim_core.dynamics.sweep",
    "sim_core.distributed": "sim_core.dynamics.distributed",
    "sim_core.stroboscopic": "sim_core.dynamics.stroboscopic",
    "sim_core.divergence": "sim_core.dynamics.divergence",
    "sim_core.models": "sim_core.dynamics.models",
    "sim_core.equilibrium": "sim_core.dynamics.models.equilibrium",
    "sim_core.vehicle": "sim_core.vehicle.drive_cycle",
    "sim_core.schedule_run": "sim_core.vehicle.schedule_run",
    "sim_core.operating_limits": "sim_core.vehicle.operating_limits",
    "sim_core.sensors": "sim_core.monitoring.sensors",
    "sim_core.housing": "sim_core.monitoring.housing",
    "sim_core.antialias": "sim_core.monitoring.antialias",
    "sim_core.observer": "sim_core.monitoring.observer",
    "sim_core.observer_checks": "sim_core.monitoring.observer_checks",
    "sim_core.condition": "sim_core.monitoring.condition",
    "sim_core.condition_stream": "sim_core.monitoring.condition_stream",
    "sim_core.reversal_test": "sim_core.monitoring.active_reversal",
    "sim_core.commands._common": "sim_core.commands.common",
    "wear_reducer.topics": "wear_reducer.messages.topics",
    "wear_reducer.msg_convert": "wear_reducer.messages.convert",
    "wear_reducer.msg_sensors": "wear_reducer.messages.sensors",
    "wear_reducer.recording.fields": "wear_reducer.messages.fields",
    "wear_reducer.recording.decode": "wear_reducer.messages.decode",
    "wear_reducer.ros2msg": "wear_reducer.messages.ros2msg",
    "wear_reducer.seal": "wear_reducer.messages.seal",
    "wear_reducer.sim_status": "wear_reducer.messages.status",
    "wear_reducer.recording_profile": "wear_reducer.messages.recording_profile",
    "wear_reducer.runtime": "wear_reducer.framework.runtime",
    "wear_reducer.managed": "wear_reducer.framework.managed",
    "wear_reducer.params": "wear_reducer.framework.params",
    "wear_reducer.flow": "wear_reducer.framework.flow",
    "wear_reducer.diagnostics": "wear_reducer.framework.diagnostics",
    "wear_reducer.run_outcome": "wear_reducer.framework.run_outcome",
    "wear_reducer.gear_set": "wear_reducer.framework.gear_set",
    "wear_reducer.sim_input": "wear_reducer.sim.input",
    "wear_reducer.sim_lifecycle": "wear_reducer.sim.lifecycle",
    "wear_reducer.sim_params": "wear_reducer.sim.params",
    "wear_reducer.sim_reports": "wear_reducer.sim.reports",
    "wear_reducer.sim_services": "wear_reducer.sim.services",
    "wear_reducer.wear_checks": "wear_reducer.sim.wear_checks",
    "wear_reducer.scenarios": "wear_reducer.orchestration.scenarios",
    "wear_reducer.twin_children": "wear_reducer.orchestration.children",
    "wear_reducer.twin_manager": "wear_reducer.orchestration.manager",
    "wear_reducer.recorder_config": "wear_reducer.recorder.config",
    "wear_reducer.recorder_managed": "wear_reducer.recorder.managed",
    "wear_reducer.recorder_params": "wear_reducer.recorder.params",
    "wear_reducer.recorder_profile": "wear_reducer.recorder.profile",
    "wear_reducer.mcap_sink": "wear_reducer.recorder.mcap_sink",
    "wear_reducer.rerun_motion": "wear_reducer.viewing.motion",
    "wear_reducer.rerun_readers": "wear_reducer.viewing.readers",
    "wear_reducer.view": "wear_reducer.viewing.view",
}

#: Names that moved to another module or were renamed (a private building block made public, a
#: compatibility shim's re-export replaced by the module that holds the name):
#: ``"old.module:name" -> "new.module:new_name"``, looked up before MOVED.
MOVED_NAMES: dict[str, str] = {
    "sim_core.analysis.lyapunov:_block_stderr": "sim_core.analysis.lyapunov:block_stderr",
    "sim_core.analysis.parametric:jacobian_table": "sim_core.dynamics.models.symmetric:jacobian_table",
    "sim_core.analysis.parametric:linear_system": "sim_core.dynamics.models.base:linear_system",
    "sim_core.analysis.parametric:mean_frequencies": "sim_core.dynamics.models.symmetric:mean_frequencies",
    "sim_core.commands._common:_row": "sim_core.commands.common:table_row",
    "sim_core.integrate:BLOCK": "sim_core.dynamics.kernels:BLOCK",
    "sim_core.integrate:DivergenceError": "sim_core.dynamics.divergence:DivergenceError",
    "sim_core.integrate:GENERAL": "sim_core.dynamics.models:GENERAL",
    "sim_core.integrate:GeneralModel": "sim_core.dynamics.models:GeneralModel",
    "sim_core.integrate:PS_ROWS": "sim_core.dynamics.kernels:PS_ROWS",
    "sim_core.integrate:ReducerModel": "sim_core.dynamics.models:ReducerModel",
    "sim_core.integrate:SYMMETRIC": "sim_core.dynamics.models:SYMMETRIC",
    "sim_core.integrate:SimulationResult": "sim_core.dynamics.simulate:SimulationResult",
    "sim_core.integrate:Stepper": "sim_core.dynamics.stepper:Stepper",
    "sim_core.integrate:SweepResult": "sim_core.dynamics.sweep:SweepResult",
    "sim_core.integrate:SymmetricModel": "sim_core.dynamics.models:SymmetricModel",
    "sim_core.integrate:_SHARED_ROWS": "sim_core.dynamics.kernels:SHARED_ROWS",
    "sim_core.integrate:_block_steps": "sim_core.dynamics.kernels:block_steps",
    "sim_core.integrate:_block_steps_shared": "sim_core.dynamics.kernels:block_steps_shared",
    "sim_core.integrate:_comb8": "sim_core.dynamics.kernels:comb8",
    "sim_core.integrate:_gen_forces_series": "sim_core.dynamics.kernels_general:gen_forces_kernel",
    "sim_core.integrate:_gen_step": "sim_core.dynamics.kernels_general:gen_step",
    "sim_core.integrate:_lane_steps": "sim_core.dynamics.kernels:lane_steps",
    "sim_core.integrate:_lin8": "sim_core.dynamics.kernels:lin8",
    "sim_core.integrate:_row": "sim_core.dynamics.kernels:table_row",
    "sim_core.integrate:_rows_shared": "sim_core.dynamics.kernels:rows_shared",
    "sim_core.integrate:_sane": "sim_core.dynamics.kernels_general:sane",
    "sim_core.integrate:_sane8": "sim_core.dynamics.kernels:sane8",
    "sim_core.integrate:_sym_forces_series": "sim_core.dynamics.kernels:sym_forces_kernel",
    "sim_core.integrate:_sym_step": "sim_core.dynamics.kernels:sym_step",
    "sim_core.integrate:_tab_step": "sim_core.dynamics.kernels:tab_step",
    "sim_core.integrate:divergence_params": "sim_core.dynamics.divergence:divergence_params",
    "sim_core.integrate:gen_excitation_at": "sim_core.dynamics.tables:gen_excitation_at",
    "sim_core.integrate:gen_run": "sim_core.dynamics.kernels_general:gen_run",
    "sim_core.integrate:gen_tables": "sim_core.dynamics.tables:gen_tables",
    "sim_core.integrate:resolve_model": "sim_core.dynamics.models:resolve_model",
    "sim_core.integrate:simulate": "sim_core.dynamics.simulate:simulate",
    "sim_core.integrate:static_equilibrium": "sim_core.dynamics.models.equilibrium:static_equilibrium",
    "sim_core.integrate:sweep": "sim_core.dynamics.sweep:sweep",
    "sim_core.integrate:sym_excitation_at": "sim_core.dynamics.tables:sym_excitation_at",
    "sim_core.integrate:sym_forces_series": "sim_core.dynamics.kernels:sym_forces_series",
    "sim_core.integrate:sym_monodromy": "sim_core.dynamics.kernels:sym_monodromy",
    "sim_core.integrate:sym_run": "sim_core.dynamics.kernels:sym_run",
    "sim_core.integrate:sym_step_tangent": "sim_core.dynamics.kernels:sym_step_tangent",
    "sim_core.integrate:sym_sweep_kernel": "sim_core.dynamics.kernels:sym_sweep_kernel",
    "sim_core.integrate:sym_tables": "sim_core.dynamics.tables:sym_tables",
    "sim_core.kernels:_SHARED_ROWS": "sim_core.dynamics.kernels:SHARED_ROWS",
    "sim_core.kernels:_block_steps": "sim_core.dynamics.kernels:block_steps",
    "sim_core.kernels:_block_steps_shared": "sim_core.dynamics.kernels:block_steps_shared",
    "sim_core.kernels:_comb8": "sim_core.dynamics.kernels:comb8",
    "sim_core.kernels:_gen_forces_series": "sim_core.dynamics.kernels_general:gen_forces_kernel",
    "sim_core.kernels:_gen_step": "sim_core.dynamics.kernels_general:gen_step",
    "sim_core.kernels:_lane_steps": "sim_core.dynamics.kernels:lane_steps",
    "sim_core.kernels:_lin8": "sim_core.dynamics.kernels:lin8",
    "sim_core.kernels:_row": "sim_core.dynamics.kernels:table_row",
    "sim_core.kernels:_rows_shared": "sim_core.dynamics.kernels:rows_shared",
    "sim_core.kernels:_sane": "sim_core.dynamics.kernels_general:sane",
    "sim_core.kernels:_sane8": "sim_core.dynamics.kernels:sane8",
    "sim_core.kernels:_sym_forces_series": "sim_core.dynamics.kernels:sym_forces_kernel",
    "sim_core.kernels:_sym_step": "sim_core.dynamics.kernels:sym_step",
    "sim_core.kernels:_tab_step": "sim_core.dynamics.kernels:tab_step",
    "sim_core.kernels:gen_forces_kernel": "sim_core.dynamics.kernels_general:gen_forces_kernel",
    "sim_core.kernels:gen_run": "sim_core.dynamics.kernels_general:gen_run",
    "sim_core.kernels:gen_step": "sim_core.dynamics.kernels_general:gen_step",
    "sim_core.kernels:sane": "sim_core.dynamics.kernels_general:sane",
    "sim_core.params:ParameterError": "sim_core.validate:ParameterError",
    "sim_core.params:_check_int": "sim_core.validate:check_int",
    "sim_core.params:_check_range": "sim_core.validate:check_range",
    "sim_core.scaling:general_parameters": "sim_core.dynamics.models.general:general_parameters",
    "sim_core.scaling:symmetric_parameters": "sim_core.dynamics.models.symmetric:symmetric_parameters",
    "wear_reducer.drive_cycle_node:PARAMS": "wear_reducer.sim.drive_cycle_source:PARAMS",
    "wear_reducer.drive_cycle_node:reversal_trace": "wear_reducer.sim.drive_cycle_source:reversal_trace",
    "wear_reducer.msg_convert:_f64": "wear_reducer.messages.convert:to_float64_field",
    "wear_reducer.msg_convert:_np": "wear_reducer.messages.convert:from_float64_field",
    "wear_reducer.recorder_node:RecorderConfig": "wear_reducer.recorder.config:RecorderConfig",
    "wear_reducer.recorder_node:RecorderConfigError": "wear_reducer.recorder.config:RecorderConfigError",
    "wear_reducer.recorder_node:RecorderNode": "wear_reducer.recorder.node:RecorderNode",
    "wear_reducer.recorder_node:parse_topic_specs": "wear_reducer.recorder.config:parse_topic_specs",
    "wear_reducer.recording.decode:_FAST_FIELDS": "wear_reducer.messages.decode:FAST_FIELDS",
    "wear_reducer.recording.decode:_FastCdr": "wear_reducer.messages.decode:FastCdr",
    "wear_reducer.recording.fields:TWIN_TYPES": "wear_reducer.messages.topics:TWIN_TYPES",
    "wear_reducer.recording.fields:T_COND": "wear_reducer.messages.topics:TYPE_COND",
    "wear_reducer.recording.fields:T_EST": "wear_reducer.messages.topics:TYPE_EST",
    "wear_reducer.recording.fields:T_FORCES": "wear_reducer.messages.topics:TYPE_FORCES",
    "wear_reducer.recording.fields:T_LOAD": "wear_reducer.messages.topics:TYPE_LOAD",
    "wear_reducer.recording.fields:T_LYAP": "wear_reducer.messages.topics:TYPE_LYAP",
    "wear_reducer.recording.fields:T_OP": "wear_reducer.messages.topics:TYPE_OP",
    "wear_reducer.recording.fields:T_POINCARE": "wear_reducer.messages.topics:TYPE_POINCARE",
    "wear_reducer.recording.fields:T_POINCARE_BATCH": "wear_reducer.messages.topics:TYPE_POINCARE_BATCH",
    "wear_reducer.recording.fields:T_STATE": "wear_reducer.messages.topics:TYPE_STATE",
    "wear_reducer.recording.fields:T_WEAR": "wear_reducer.messages.topics:TYPE_WEAR",
    "wear_reducer.replay:ChannelDesc": "wear_reducer.recording.read:ChannelDesc",
    "wear_reducer.replay:FileReport": "wear_reducer.recording.read:FileReport",
    "wear_reducer.replay:MCAP_MAGIC": "wear_reducer.recording.read:MCAP_MAGIC",
    "wear_reducer.replay:MESHES": "wear_reducer.recording.fields:MESHES",
    "wear_reducer.replay:MOTION_NAMES": "wear_reducer.recording.fields:MOTION_NAMES",
    "wear_reducer.replay:PROG": "wear_reducer.recording:PROG",
    "wear_reducer.replay:Recording": "wear_reducer.recording.read:Recording",
    "wear_reducer.replay:ReplayError": "wear_reducer.recording.read:ReplayError",
    "wear_reducer.replay:TWIN_TYPES": "wear_reducer.recording.fields:TWIN_TYPES",
    "wear_reducer.replay:T_FORCES": "wear_reducer.recording.fields:T_FORCES",
    "wear_reducer.replay:T_LOAD": "wear_reducer.recording.fields:T_LOAD",
    "wear_reducer.replay:T_LYAP": "wear_reducer.recording.fields:T_LYAP",
    "wear_reducer.replay:T_POINCARE": "wear_reducer.recording.fields:T_POINCARE",
    "wear_reducer.replay:T_POINCARE_BATCH": "wear_reducer.recording.fields:T_POINCARE_BATCH",
    "wear_reducer.replay:T_STATE": "wear_reducer.recording.fields:T_STATE",
    "wear_reducer.replay:T_WEAR": "wear_reducer.recording.fields:T_WEAR",
    "wear_reducer.replay:TwinData": "wear_reducer.recording.read:TwinData",
    "wear_reducer.replay:_FAST_FIELDS": "wear_reducer.messages.decode:FAST_FIELDS",
    "wear_reducer.replay:_FastCdr": "wear_reducer.messages.decode:FastCdr",
    "wear_reducer.replay:decode_twin": "wear_reducer.recording.read:decode_twin",
    "wear_reducer.replay:fast_decoder": "wear_reducer.recording.decode:fast_decoder",
    "wear_reducer.replay:forces_fields": "wear_reducer.recording.fields:forces_fields",
    "wear_reducer.replay:lyapunov_fields": "wear_reducer.recording.fields:lyapunov_fields",
    "wear_reducer.replay:main": "wear_reducer.recording.cli:main",
    "wear_reducer.replay:make_decoder": "wear_reducer.recording.decode:make_decoder",
    "wear_reducer.replay:play": "wear_reducer.recording.play:play",
    "wear_reducer.replay:poincare_batch_fields": "wear_reducer.recording.fields:poincare_batch_fields",
    "wear_reducer.replay:poincare_fields": "wear_reducer.recording.fields:poincare_fields",
    "wear_reducer.replay:read_recording": "wear_reducer.recording.read:read_recording",
    "wear_reducer.replay:register": "wear_reducer.recording.cli:register",
    "wear_reducer.replay:run": "wear_reducer.recording.cli:run",
    "wear_reducer.replay:sliding_mle": "wear_reducer.recording.report:sliding_mle",
    "wear_reducer.replay:spectra": "wear_reducer.recording.report:spectra",
    "wear_reducer.replay:stamp_seconds": "wear_reducer.recording.fields:stamp_seconds",
    "wear_reducer.replay:state_fields": "wear_reducer.recording.fields:state_fields",
    "wear_reducer.replay:tvms_curve": "wear_reducer.recording.fields:tvms_curve",
    "wear_reducer.replay:wear_fields": "wear_reducer.recording.fields:wear_fields",
    "wear_reducer.replay:wear_load_fields": "wear_reducer.recording.fields:wear_load_fields",
    "wear_reducer.replay:write_report": "wear_reducer.recording.report:write_report",
    "wear_reducer.rerun_sink:APPLICATION_ID": "wear_reducer.viewing.logger:APPLICATION_ID",
    "wear_reducer.rerun_sink:ENTITIES": "wear_reducer.viewing.logger:ENTITIES",
    "wear_reducer.rerun_sink:MESHES": "wear_reducer.viewing.logger:MESHES",
    "wear_reducer.rerun_sink:MLE_ENTITY": "wear_reducer.viewing.logger:MLE_ENTITY",
    "wear_reducer.rerun_sink:RrdConversion": "wear_reducer.viewing.logger:RrdConversion",
    "wear_reducer.rerun_sink:TIMELINE": "wear_reducer.viewing.timeline:TIMELINE",
    "wear_reducer.rerun_sink:TWIN_SUBSCRIPTIONS": "wear_reducer.viewing.logger:TWIN_SUBSCRIPTIONS",
    "wear_reducer.rerun_sink:TwinRerunLogger": "wear_reducer.viewing.logger:TwinRerunLogger",
    "wear_reducer.rerun_sink:_close_recording": "wear_reducer.viewing.logger:close_recording",
    "wear_reducer.rerun_sink:_ns": "wear_reducer.viewing.timeline:ns",
    "wear_reducer.rerun_sink:_recording": "wear_reducer.viewing.logger:open_recording",
    "wear_reducer.rerun_sink:blueprint": "wear_reducer.viewing.logger:blueprint",
    "wear_reducer.rerun_sink:check_grpc_url": "wear_reducer.viewing.logger:check_grpc_url",
    "wear_reducer.rerun_sink:decode_twin": "wear_reducer.recording.read:decode_twin",
    "wear_reducer.rerun_sink:mcap_to_rrd": "wear_reducer.viewing.logger:mcap_to_rrd",
    "wear_reducer.sim_input:T_OPERATING_POINT": "wear_reducer.messages.topics:TOPIC_OPERATING_POINT",
    "wear_reducer.sim_node:state_samples_now": "sim_core.dynamics.stepper:state_samples_now",
    "wear_reducer.twin:ENV_MARK": "wear_reducer.framework.ros_env:ENV_MARK",
    "wear_reducer.twin:NODE_COMMON_PARAMS": "wear_reducer.orchestration.children:NODE_COMMON_PARAMS",
    "wear_reducer.twin:PROCESS_NODES": "wear_reducer.orchestration.children:PROCESS_NODES",
    "wear_reducer.twin:RECORDER": "wear_reducer.orchestration.children:RECORDER",
    "wear_reducer.twin:RERUN_SINK": "wear_reducer.orchestration.children:RERUN_SINK",
    "wear_reducer.twin:SCENARIOS": "wear_reducer.orchestration.scenarios:SCENARIOS",
    "wear_reducer.twin:_root": "wear_reducer.framework.ros_env:repository_root",
    "wear_reducer.twin:ready_topics": "wear_reducer.orchestration.children:ready_topics",
    "wear_reducer.twin:recorder_arguments": "wear_reducer.orchestration.children:recorder_arguments",
    "wear_reducer.twin:rerun_arguments": "wear_reducer.orchestration.children:rerun_arguments",
    "wear_reducer.twin:ros_environment": "wear_reducer.framework.ros_env:ros_environment",
    "wear_reducer.twin_children:reader_node": "wear_reducer.twin:reader_node",
    "wear_reducer.twin:window_counts": "wear_reducer.orchestration.session:window_counts",
    "wear_reducer.twin:rejected_of": "wear_reducer.orchestration.session:rejected_of",
    "wear_reducer.msg_convert:reducer_state_from_msg": "wear_reducer.messages.fields:state_fields",
    "wear_reducer.msg_convert:mesh_forces_from_msg": "wear_reducer.messages.fields:forces_fields",
    "wear_reducer.msg_convert:poincare_from_msg": "wear_reducer.messages.fields:poincare_fields",
    "wear_reducer.msg_convert:poincare_batch_from_msg": "wear_reducer.messages.fields:poincare_batch_arrays",
    "wear_reducer.msg_convert:seconds_from_stamp": "wear_reducer.messages.fields:stamp_seconds",
    "wear_reducer.msg_convert:MessageLayoutError": "wear_reducer.messages.fields:MessageLayoutError",
    "wear_reducer.msg_convert:lyapunov_from_msg": "wear_reducer.messages.fields:lyapunov_estimate_fields",
    "wear_reducer.msg_convert:wear_load_from_msg": "wear_reducer.messages.fields:wear_load_fields",
    "wear_reducer.msg_convert:wear_state_from_msg": "wear_reducer.messages.fields:wear_state_fields",
    "wear_reducer.msg_convert:mesh_wear_from_msg": "wear_reducer.messages.fields:mesh_wear_msg_fields",
}


class Missing(Exception):
    """A case's object (or one its inputs need) cannot be resolved."""


def map_module(name: str, moved: Mapping[str, str] | None = None) -> str:
    """The module path ``name`` has now, through ``moved`` (default :data:`MOVED`)."""
    moved = MOVED if moved is None else moved
    best = None
    for old in moved:
        if (name == old or name.startswith(old + ".")) and (best is None or len(old) > len(best)):
            best = old
    return name if best is None else moved[best] + name[len(best):]


OWN_PACKAGES = ("sim_core", "wear_reducer")


def import_here(name: str) -> Any:
    """``importlib.import_module(name)``, refusing a module of this project's packages that
    comes from another checkout: the venv's editable install finds a submodule that this
    checkout lacks in the checkout it was installed from (a module moved away here would
    still import from there)."""
    mod = importlib.import_module(name)
    f = getattr(mod, "__file__", None)
    if f and name.split(".")[0] in OWN_PACKAGES:
        try:
            Path(f).resolve().relative_to(ROOT)
        except ValueError:
            raise ImportError(f"{name} comes from {f}, outside this checkout {ROOT}") from None
    return mod


def resolve(path: str, moved: Mapping[str, str] | None = None) -> Any:
    """The object at ``"package.module:Qual.name"`` (or ``"package.module"``), through MOVED."""
    mod_name, _, qual = path.partition(":")
    head, _, rest = qual.partition(".")
    if moved is None and f"{mod_name}:{head}" in MOVED_NAMES:
        mod_name, _, head = MOVED_NAMES[f"{mod_name}:{head}"].partition(":")
        qual = head + ("." + rest if rest else "")
        new = map_module(mod_name)  # a name's new module may itself have moved since
    else:
        new = map_module(mod_name, moved)
    try:
        obj: Any = import_here(new)
    except ImportError as exc:
        raise Missing(f"{path}: module {new} does not import ({exc})") from exc
    for part in qual.split(".") if qual else ():
        try:
            obj = getattr(obj, part)
        except AttributeError as exc:
            raise Missing(f"{path}: {new} has no {qual}") from exc
    return obj


A = resolve  # short name for the case bodies: every API object they use goes through MOVED


# ---------------------------------------------------------------------------------------------
# Canonical, bit-exact hashing
# ---------------------------------------------------------------------------------------------

#: Field / attribute / key names never hashed: wall times and object identities (none in
#: sim_core's outputs today; the list is here for the restructure's additions).
SKIP_NAMES = frozenset({"wall_s", "wall_time_s", "elapsed_s", "elapsed_wall_s", "runtime_s", "timestamp_wall",
                        "created", "pid", "id"})


def _feed(h: Any, obj: Any, depth: int = 0, seen: set[int] | None = None) -> None:
    """Write a canonical, type-tagged encoding of ``obj`` into the hash ``h``."""
    if seen is None:
        seen = set()
    if depth > 40:
        raise ValueError("object nested more than 40 levels")

    def tag(t: str) -> None:
        b = t.encode()
        h.update(struct.pack("<I", len(b)) + b)

    def rec(x: Any) -> None:
        _feed(h, x, depth + 1, seen)

    if obj is None:
        tag("None")
    elif isinstance(obj, bool) or isinstance(obj, np.bool_):
        tag("bool"); tag(str(bool(obj)))  # noqa: E702
    elif isinstance(obj, enum.Enum):
        tag("enum:" + type(obj).__name__); tag(obj.name)  # noqa: E702
    elif isinstance(obj, int):
        tag("int"); tag(str(int(obj)))  # noqa: E702
    elif isinstance(obj, float) and not isinstance(obj, np.generic):
        tag("float"); h.update(struct.pack("<d", obj))  # noqa: E702  IEEE bytes, NaN payloads included
    elif isinstance(obj, complex) and not isinstance(obj, np.generic):
        tag("complex"); h.update(struct.pack("<dd", obj.real, obj.imag))  # noqa: E702
    elif isinstance(obj, np.generic):
        a = np.asarray(obj)
        tag("npscalar:" + a.dtype.str); h.update(a.tobytes())  # noqa: E702
    elif isinstance(obj, str):
        tag("str"); tag(obj.replace(ROOT_STR, "<root>"))  # noqa: E702  (the checkout's folder is not behaviour)
    elif isinstance(obj, array.array):
        b = obj.tobytes()
        tag("array:" + obj.typecode); h.update(struct.pack("<Q", len(b)) + b)  # noqa: E702
    elif hasattr(type(obj), "get_fields_and_field_types") and hasattr(type(obj), "__slots__"):  # a ROS message
        tag("msg:" + type(obj).__qualname__)
        for k in type(obj).get_fields_and_field_types():
            tag(k); rec(getattr(obj, k))  # noqa: E702
    elif isinstance(obj, (bytes, bytearray, memoryview)):
        b = bytes(obj)
        tag("bytes"); h.update(struct.pack("<Q", len(b)) + b)  # noqa: E702
    elif isinstance(obj, np.ndarray):
        tag("ndarray:" + obj.dtype.str + ":" + ",".join(map(str, obj.shape)))
        if obj.dtype.hasobject:
            for x in obj.ravel(order="C"):
                rec(x)
        else:
            b = np.ascontiguousarray(obj).tobytes()
            h.update(struct.pack("<Q", len(b)) + b)
    elif isinstance(obj, Path):
        tag("path"); tag(str(obj).replace(ROOT_STR, "<root>"))  # noqa: E702
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if id(obj) in seen:
            tag("cycle"); return  # noqa: E702
        seen.add(id(obj))
        tag("dc:" + type(obj).__qualname__)
        for f in dataclasses.fields(obj):
            if f.name in SKIP_NAMES:
                continue
            tag(f.name); rec(getattr(obj, f.name))  # noqa: E702
        seen.discard(id(obj))
    elif isinstance(obj, tuple) and hasattr(obj, "_fields"):
        tag("nt:" + type(obj).__qualname__)
        for k, v in zip(obj._fields, obj):
            if k not in SKIP_NAMES:
                tag(k); rec(v)  # noqa: E702
    elif isinstance(obj, (list, tuple)):
        tag(("list:" if isinstance(obj, list) else "tuple:") + str(len(obj)))
        for x in obj:
            rec(x)
    elif isinstance(obj, Mapping):
        items = [(k, v) for k, v in obj.items() if k not in SKIP_NAMES]
        tag("dict:" + str(len(items)))
        for k, v in sorted(items, key=lambda kv: (type(kv[0]).__name__, repr(kv[0]))):
            rec(k); rec(v)  # noqa: E702
    elif isinstance(obj, (set, frozenset)):
        parts = sorted(digest(x) for x in obj)
        tag("set:" + str(len(parts)))
        for p in parts:
            tag(p)
    elif isinstance(obj, type):
        tag("type:" + obj.__qualname__)
    elif inspect.isroutine(obj) or callable(obj) and not hasattr(obj, "__dict__"):
        tag("callable:" + getattr(obj, "__qualname__", type(obj).__qualname__))
    elif isinstance(obj, BaseException):
        tag("exc:" + type(obj).__qualname__); tag(str(obj))  # noqa: E702
    elif hasattr(obj, "__dict__") or hasattr(type(obj), "__slots__"):
        if id(obj) in seen:
            tag("cycle"); return  # noqa: E702
        seen.add(id(obj))
        tag("obj:" + type(obj).__qualname__)
        for k, v in sorted(public_attributes(obj).items()):
            tag(k); rec(v)  # noqa: E702
        seen.discard(id(obj))
    else:
        tag("repr:" + type(obj).__qualname__); tag(repr(obj))  # noqa: E702


def public_attributes(obj: Any) -> dict[str, Any]:
    """An object's public instance attributes (``__dict__`` and ``__slots__``), callables and
    SKIP_NAMES left out: the state a plain object is hashed by."""
    out: dict[str, Any] = {}
    names = list(getattr(obj, "__dict__", {}))
    for klass in type(obj).__mro__:
        s = klass.__dict__.get("__slots__", ())
        names += [s] if isinstance(s, str) else list(s)
    for k in names:
        if k.startswith("_") or k in SKIP_NAMES or k in out:
            continue
        try:
            v = getattr(obj, k)
        except AttributeError:
            continue
        if inspect.isroutine(v):
            continue
        out[k] = v
    return out


def digest(obj: Any) -> str:
    """sha256 hex of the canonical encoding of ``obj``."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def summarize(obj: Any, width: int = 90) -> str:
    """A short readable view of an output, for people reading a difference."""
    def one(x: Any) -> str:
        if isinstance(x, (float, np.floating)):
            return repr(float(x))
        if isinstance(x, np.ndarray):
            if x.dtype.kind in "fc" and x.size:
                f = x.ravel()
                return f"{x.dtype}{list(x.shape)} first={f[0]!r} sum={np.nansum(f)!r}"
            return f"{x.dtype}{list(x.shape)}" + (f" first={x.ravel()[0]!r}" if x.size else "")
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            parts = []
            for f in dataclasses.fields(x)[:3]:
                v = getattr(x, f.name)
                parts.append(f"{f.name}={one(v) if not dataclasses.is_dataclass(v) else type(v).__name__}")
            return f"{type(x).__name__}({', '.join(parts)})"
        if isinstance(x, Mapping):
            return "{" + ", ".join(f"{k}: ..." for k in list(x)[:4]) + ("}" if len(x) <= 4 else ", ...}")
        if isinstance(x, (list, tuple)):
            return f"{type(x).__name__}[{len(x)}]" + (f" first={one(x[0])}" if x else "")
        return repr(x)
    s = one(obj)
    return s if len(s) <= width else s[: width - 3] + "..."


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Case:
    """One hashed call: ``id`` is ``target`` plus a label; ``run(obj)`` gets the resolved target."""

    id: str
    target: str
    run: Callable[[Any], Any]


CASES: dict[str, Case] = {}


def case(target: str, label: str = "", run: Callable[[Any], Any] | None = None) -> Any:
    """Register a case (as a call or, without ``run``, as a decorator)."""
    def add(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
        cid = f"{target}[{label}]" if label else target
        if cid in CASES:
            raise ValueError(f"duplicate case id {cid}")
        CASES[cid] = Case(cid, target, fn)
        return fn
    return add(run) if run is not None else add


def call(target: str, label: str = "", *args: Any, **kwargs: Any) -> None:
    """A case that calls the target with arguments; an argument that is a zero-argument
    function of :class:`Lazy` is evaluated at run time (fixtures are not built at registration)."""
    def run(f: Any) -> Any:
        a = [x() if isinstance(x, Lazy) else x for x in args]
        k = {n: (v() if isinstance(v, Lazy) else v) for n, v in kwargs.items()}
        return f(*a, **k)
    case(target, label, run)


FIXTURES: list[Lazy] = []  # every fixture made, for reset_fixtures


class Lazy:
    """A fixture: built on first use, then shared by every case (the harness never mutates one)."""

    def __init__(self, fn: Callable[[], Any]) -> None:
        self.fn = fn
        self.done = False
        self.value: Any = None
        FIXTURES.append(self)

    def __call__(self) -> Any:
        if not self.done:
            self.value = self.fn()
            self.done = True
        return self.value


def lazy(fn: Callable[[], Any]) -> Lazy:
    return Lazy(fn)


def reset_fixtures() -> None:
    """Forget every built fixture (the next case builds its inputs again): for a second run in one process."""
    for v in FIXTURES:
        v.done, v.value = False, None


def surface(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """An object's public surface: its dataclass fields / attributes, every property and every
    public method that needs no argument, each evaluated (an exception is recorded as its output)."""
    out: dict[str, Any] = {}
    if dataclasses.is_dataclass(obj):
        out.update({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    for name, member in inspect.getmembers(type(obj)):
        if name.startswith("_") or name in skip or name in out:
            continue
        try:
            if isinstance(member, property):
                out[name] = getattr(obj, name)
            elif inspect.isfunction(member):
                sig = inspect.signature(member)
                params = list(sig.parameters.values())[1:]
                if all(p.default is not p.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params):
                    out[name + "()"] = getattr(obj, name)()
        except Missing:
            raise
        except Exception as exc:  # noqa: BLE001 - an exception is this member's output
            out[name] = exc
    return out


def err(fn: Callable[[], Any]) -> Any:
    """The exception ``fn`` raises (type and message), or its value: for the validation cases."""
    try:
        return fn()
    except Missing:
        raise
    except Exception as exc:  # noqa: BLE001 - the exception is the output
        return exc


def quiet(fn: Callable[[], Any]) -> Any:
    """``fn()`` with stdout and stderr captured; returns (value, stdout)."""
    out, errb = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(errb):
        v = fn()
    return v, out.getvalue()
