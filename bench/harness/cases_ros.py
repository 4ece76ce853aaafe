"""Cases: wear_reducer without a ROS graph (recordings, messages, the twin's configuration, seal,
parameters, profiles, settings), figures.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from harness.cases_vehicle import _chunk, _hyst, _rev
from harness.core import ROOT, A, call, case, err, lazy, public_attributes, quiet, surface
from harness.fixtures import P

# ---------------------------------------------------------------------------------------------
# wear_reducer without a ROS graph: twin recordings decoded, the report's analyses, messages
# built and read back, the twin's configuration, topics, run outcome
# ---------------------------------------------------------------------------------------------

W = "wear_reducer."
FIXTURE_RECORDINGS = ROOT / "tests" / "fixtures" / "recordings"
_FORMATS = ("format1", "format2", "format3")
_recs = {f: lazy(lambda f=f: A(W + "replay:read_recording")(FIXTURE_RECORDINGS / f)) for f in _FORMATS}
_twins = {f: lazy(lambda f=f: A(W + "replay:decode_twin")(_recs[f]())) for f in _FORMATS}
for _f in _FORMATS:
    case(W + "replay:read_recording", _f, lambda f, x=_f: f(FIXTURE_RECORDINGS / x))
    case(W + "recording.read:read_recording", _f + "-file", lambda f, x=_f: f(FIXTURE_RECORDINGS / x / "mcap_0.mcap"))
    case(W + "replay:decode_twin", _f, lambda f, x=_f: f(_recs[x]()))
    case(W + "recording.read:decode_twin", _f + "-state-only",
         lambda f, x=_f: f(_recs[x](), topics=("/reducer/state",)))
    case(W + "recording.compare:physics", _f, lambda f, x=_f: f(_twins[x]()))
    case(W + "recording.read:decimated", _f, lambda f, x=_f: f(_recs[x]()))
    case(W + "recording.read:profile_text", _f, lambda f, x=_f: f(_recs[x]()))
    case(W + "recording.read:full_rate_runs", _f, lambda f, x=_f: f(_twins[x]().state["time"]))
    for _fn in ("spectra", "live_vs_truth"):
        case(W + "recording.report:" + _fn, _f, lambda f, x=_f: err(lambda: f(_twins[x]())))
    case(W + "recording.report:sliding_mle", _f, lambda f, x=_f: err(lambda: f(_twins[x](), max_windows=3)))
    case(W + "recording.report:run_outcome_of", _f, lambda f, x=_f: f(FIXTURE_RECORDINGS / x))
    for _mod, _fn in (("condition_trend", "condition_trend"), ("drive_cycle", "drive_cycle_summary"),
                      ("observer", "observer_summary"), ("motion_map", "windows_of"), ("motion_map", "motion_shares"),
                      ("motion_map", "motion_map_points"), ("figures", "poincare_points"), ("figures", "wear_series")):
        case(W + f"recording.{_mod}:{_fn}", _f, lambda f, x=_f: err(lambda: f(_twins[x]())))
case(W + "recording.compare:first_difference", "format2-format3",
     lambda f: f(A(W + "recording.compare:physics")(_twins["format2"]()),
                 A(W + "recording.compare:physics")(_twins["format3"]())))
case(W + "recording.fields:tvms_curve", "3h", lambda f: f(4e8, [1e7, 2e6, 5e5], [0.1, -0.4, 2.0], 50))
case(W + "recording.read:full_rate_runs", "synthetic", lambda f: f(np.r_[np.arange(0, 1, 0.01), np.arange(1, 2, 0.1)]))

# messages built from a stepper chunk and read back (the message types of the ROS workspace)
def _msgs(f: Any) -> Any:
    c = _chunk()
    s = c.samples
    st = f(s.t_s, s.sun_planet_m, s.sun_planet_m_s, s.planet_ring_m, s.planet_ring_m_s, s.shaft_rad, s.shaft_rad_s,
           ("input", "output"), c.motor_speed_rad_s, c.mesh_frequency_hz)
    back = A(W + "msg_convert:reducer_state_from_msg")(st)
    fo = A(W + "msg_convert:mesh_forces_to_msg")(s.t_s, c.sun_planet_force_n, c.planet_ring_force_n,
                                                c.sun_planet_stiffness_n_per_m, c.planet_ring_stiffness_n_per_m)
    pb = A(W + "msg_convert:poincare_batch_to_msg")(c.poincare, 1, 1, 1.0 / c.mesh_frequency_hz, 0.0, ("input", "output"),
                                                    c.motor_speed_rad_s, c.mesh_frequency_hz)
    return (st, back, fo, A(W + "msg_convert:mesh_forces_from_msg")(fo), pb, A(W + "msg_convert:poincare_batch_from_msg")(pb))
case(W + "msg_convert:reducer_state_to_msg", "chunk", _msgs)
case(W + "msg_convert:lyapunov_to_msg", "roundtrip", lambda f: (lambda m: (m, A(W + "msg_convert:lyapunov_from_msg")(m)))(
    f(1.5, 0.31, motion_class="chaotic", window_duration=0.2, window_samples=2000, period=0)))
case(W + "msg_convert:wear_load_to_msg", "roundtrip", lambda f: (lambda m: (m, A(W + "msg_convert:wear_load_from_msg")(m)))(
    f(3, 0.5, 0.7, 1.2e5, 1970.0, 1970.0, flank_loads={"sun_planet": np.ones((2, 8)), "planet_ring": np.zeros((2, 8))})))
case(W + "msg_convert:stamp_from_seconds", "values", lambda f: [(f(t), A(W + "msg_convert:seconds_from_stamp")(f(t)))
                                                                for t in (0.0, 1.5, 1234.000000001, 1e-9)])
case(W + "msg_convert:operating_point_to_msg", "roundtrip", lambda f: err(lambda: (lambda m: (
    m, A(W + "msg_convert:operating_point_from_msg")(m)))(f(0.25, 100.0, 50.0))))
case(W + "msg_sensors:sensor_samples_to_msg", "reversal",
     lambda f: (lambda m: (m, A(W + "msg_sensors:sensor_samples_from_msg")(m)))(f(_rev())))
case(W + "msg_sensors:wear_estimate_to_msg", "hysteresis",
     lambda f: f(A(P + "observer:estimate_wear")(_hyst(1, 15.0)), 16.5, 0.0))
case(W + "gear_set:gear_set", "default", lambda f: f())

# the twin's configuration, as `wear-reducer twin` builds it (no process started)
def _twin_cfg(f: Any, *argv: str) -> Any:

    p = argparse.ArgumentParser()
    A(W + "twin:add_arguments")(p)
    cfg = f(p.parse_args(list(argv)))
    A(W + "scenarios:wire")(cfg["params"], "--no-record" not in argv)
    return cfg
for _sc in ("wear-story", "steady", "drive-cycle"):
    case(W + "scenarios:build_config", _sc, lambda f, s=_sc: err(lambda: _twin_cfg(f, "--scenario", s, "--sim-duration", "2.0")))
case(W + "scenarios:build_config", "set-no-record", lambda f: err(lambda: _twin_cfg(
    f, "--scenario", "wear-story", "--set", "sim_node.wear_block_periods=300", "--no-record")))
for _c in ("SCENARIOS", "NODES", "OBSERVER", "CONDITION", "READERS"):
    case(W + "scenarios:" + _c, run=lambda v: v)
for _t in ("1.5", "true", "[1, 2]", "abc", "1e-3"):
    call(W + "scenarios:parse_value", _t, _t)
for _n in ("/reducer/state", "reducer/state", "/car2/reducer/lyapunov", "/clock"):
    call(W + "topics:rel", _n, _n)
    call(W + "topics:canonical", _n, _n)
for _ns in ("", "car2"):
    call(W + "topics:namespace_remappings", _ns or "root", _ns)
    call(W + "topics:namespace_args", _ns or "root", _ns)
    call(W + "topics:namespace_args", (_ns or "root") + "-own-domain", _ns, False)
for _code in (0, 1, 2, 3, 4, None, 99):
    call(W + "run_outcome:code_text", str(_code), _code)
call(W + "run_outcome:recording_rate", "10k-3", 10000.0, 3, None)
for _p in (None, {"ended": "done", "error": ""}, {"ended": "error", "error": "x"}):
    call(W + "run_outcome:report_status", str(_p), _p)
case(W + "recording_profile:describe", "none", lambda f: f(None))
case(W + "recording_profile:PROFILES", run=lambda v: v)
case(W + "sim_params:PARAMS", run=lambda v: v)

# ---------------------------------------------------------------------------------------------
# figures: the data the figure functions return and the files they write (names; the PNG
# bytes depend on matplotlib and its fonts, and are not hashed)
# ---------------------------------------------------------------------------------------------

def _figures(f: Any, **kw: Any) -> Any:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        out = f(d, **kw)
        files = sorted(os.listdir(d))
        summaries = {n: json.loads((Path(d) / n).read_text()) for n in files if n.endswith(".json")}
        return json.loads(json.dumps(out, default=str).replace(d, "<out>")), files, summaries
case(P + "figures.mesh_figures:write_mesh_figures", "default", _figures)
case(P + "figures.paper_figures:write_paper_figures", "tiny", lambda f: _figures(f, points=6, transient=20, record=10,
                                                                                  mle_periods=20))
case(P + "figures:pyplot", "backend", lambda f: f().get_backend())
case(P + "commands._common:Progress", "disabled", lambda f: quiet(lambda: public_attributes(f("x", enabled=False)))[0])

# more of wear_reducer's pure parts: seal, parameters, recording profiles, recorder and sink
# settings, message definitions, run outcome, gear set
_KEY = "0123456789abcdef0123456789abcdef"

def _seal(f: Any) -> Any:
    s = f(_KEY)
    toks = [s.token("sim_node", 3, c) for c in (1, 2, 99)]
    return (s.check_raw(b"x" * 80, "/a"), toks, s.check_token(toks[1], "sim_node", 3, 1),
            s.check_token(toks[1], "sim_node", 3, 5), s.check_token(toks[1], "wear_node", 3, 0),
            s.check_token("garbage", "sim_node", 3, 0), s.enforced, f(None).enforced)
case(W + "seal:Seal", "fixed-key", _seal)
case(W + "seal:Seal", "from_env", lambda f: f.from_env({}).enforced)

def _params(f: Any) -> Any:
    specs = A(W + "sim_params:PARAMS")
    out = [A(W + "params:param_table")(specs)]
    P0 = {p.name: p for p in specs}
    for name, v in (("omega_m", 0.3), ("omega_m", -1.0), ("omega_m", "x"), ("wear_block_periods", 300),
                    ("wear_block_periods", 0.5)):
        out.append(err(lambda n=name, x=v: f(P0[n], x)) if name in P0 else None)
    return out
case(W + "params:check", "sim_params", _params)
case(W + "params:param_table", "analysis_node", lambda f: f(A(W + "analysis_node:PARAMS")))
case(W + "params:param_table", "condition_node", lambda f: f(A(W + "condition_node:PARAMS")))
case(W + "params:param_table", "drive_cycle_node", lambda f: f(A(W + "drive_cycle_node:PARAMS")))

def _profile(f: Any) -> Any:
    full, ev = f(), f("events", decimation=5)
    out = [surface(full), surface(ev), f.describe_settings()]
    flt = A(W + "recording_profile:ProfileFilter")(ev)
    got: list[Any] = []
    for i in range(20):
        t0 = 0.05 * i
        got += flt.offer("/reducer/state", t0, t0 + 0.05, ("state", i))
        got += flt.offer("/reducer/lyapunov", t0, t0 + 0.05, ("lyap", i))
        if i == 8:
            flt.event(t0, t0 + 0.05, "class_change")
    got += flt.close()
    det = A(W + "recording_profile:EventDetector")(ev)
    evs = [det.lyapunov(0.5, 0.2, 1), det.lyapunov(0.7, 0.2, 3), det.operating_point(0.8, 10.0), det.operating_point(0.9, 50.0),
           det.mesh_forces(1.0, 1.1, 2000.0), det.mesh_forces(1.1, 1.2, 2500.0), det.wear(1.3), det.sim_status(1.4, "running"),
           det.sim_status(1.5, "ended")]
    return out, got, flt.buffered, flt.summary(), evs
case(W + "recording_profile:RecordingProfile", "filter-events", lambda f: err(lambda: _profile(f)))
case(W + "recording_profile:RecordingProfile", "invalid", lambda f: err(lambda: f("nope")))
case(W + "recording_profile:describe", "events", lambda f: f({"profile": "events", "decimation": 5}))
case(W + "recording_profile:DRIVE_CYCLE_PROFILE", run=lambda v: v)
case(W + "recorder_config:parse_topic_specs", "mixed", lambda f: err(lambda: f(["/reducer/state", "/a:std_msgs/msg/String",
                                                                               "/reducer/lyapunov"])))
case(W + "recorder_config:parse_topic_specs", "invalid", lambda f: err(lambda: f([":x"])))
for _lbl, _kw in (("ok", {"max_bytes": 10 ** 8, "max_duration": 0, "chunk_size": 2 ** 20, "compression": "zstd"}),
                  ("bad-compression", {"max_bytes": 0, "max_duration": 0, "chunk_size": 2 ** 20, "compression": "rar"}),
                  ("bad-size", {"max_bytes": -5, "max_duration": 0, "chunk_size": 2 ** 20, "compression": "none"})):
    case(W + "mcap_sink:validate_sink_settings", _lbl, lambda f, kw=_kw: err(lambda: f(**kw)))
case(W + "mcap_sink:COMPRESSIONS", run=lambda v: v)
for _t in ("wear_reducer_interfaces/msg/ReducerState", "wear_reducer_interfaces/WearState", "std_msgs/msg/String"):
    case(W + "ros2msg:normalize_type", _t, lambda f, t=_t: err(lambda: f(t)))  # (the definitions need AMENT_PREFIX_PATH)
case(W + "ros2msg:normalize_type", "invalid", lambda f: err(lambda: f("not a type")))

def _outcome(f: Any) -> Any:
    E = A(W + "run_outcome:Ending")
    sims = [{}, {"sim_time": 2.0, "status": "ended"}, {"sim_time": 0.4}]
    endings = [E("done"), E("child", "sim_node", 1, "boom"), E("signal", message="SIGINT"), E("stalled", "recorder_node")]
    return [[err(lambda e=e, s=s: f(e, s, 2.0)) for s in sims] for e in endings]
case(W + "run_outcome:outcome", "grid", _outcome)
case(W + "run_outcome:is_disk_full", "errors", lambda f: [f(None), f(OSError(28, "No space left on device")), f(ValueError("x"))])
case(W + "run_outcome:space_problem", "given-free",
     lambda f: [f(ROOT, 1e6, 10.0, free=10 ** 9), f(ROOT, 1e6, 10.0, free=10 ** 6)])
for _c in ("EXIT_OK", "EXIT_FAILED", "EXIT_REFUSED", "EXIT_STALLED", "EXIT_DISK_FULL", "MIN_FREE_SIM_S"):
    case(W + "run_outcome:" + _c, run=lambda v: v)

def _defaults(params: str) -> dict:
    return {p.name: p.default for p in A(W + params)}

def _gear(f: Any) -> Any:
    cfg = _defaults("sim_params:PARAMS")
    base = f(cfg)
    return base, A(W + "gear_set:deflection_limit_m")(cfg, base), A(W + "gear_set:reducer_model")(cfg)
case(W + "gear_set:base_dynamics", "sim_node-defaults", lambda f: err(lambda: _gear(f)))
case(W + "drive_cycle_node:reversal_trace", "defaults", lambda f: err(lambda: f(_defaults("drive_cycle_node:PARAMS"))))
# CASES-END
