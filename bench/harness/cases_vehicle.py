"""Cases: schedules, drive line, vehicle, operating limits, FASTSim drive cycles, sensors, housing,
anti-aliasing, observer, reversal test, condition monitoring.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import dataclasses
import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from harness.core import A, call, case, err, lazy, public_attributes, surface
from harness.fixtures import P, dyn, dyn_worn, op

# ---------------------------------------------------------------------------------------------
# schedule, schedule_run, driveline, vehicle, operating_limits
# ---------------------------------------------------------------------------------------------

def _sched() -> Any:
    d = dyn()
    w0, w1 = (A(P + "scaling:motor_speed_from_omega_m")(d, w) for w in (0.12, 0.16))
    return A(P + "schedule:OperatingSchedule")((0.0, 0.05, 0.15, 0.2), (w0, w0, w1, w1), (120.0, 150.0, 150.0, 100.0))
sched = lazy(_sched)
sched_stop = lazy(lambda: A(P + "schedule:OperatingSchedule")((0.0, 0.02, 0.05, 0.08), (
    A(P + "scaling:motor_speed_from_omega_m")(dyn(), 0.05), 0.0, 0.0, A(P + "scaling:motor_speed_from_omega_m")(dyn(), 0.05)),
    (50.0, 0.0, 20.0, 50.0)))
case(P + "schedule:rigid_body_balance", "default", lambda f: surface(f()))
case(P + "schedule:rigid_body_balance", "worn", lambda f: surface(f(dyn_worn())))
case(P + "schedule:RigidBody", "wheel_torque", lambda f: f(3.0, 0.8).wheel_torque_nm(np.array([100.0, -20.0]),
                                                                                 np.array([2.0, 0.5])))

def _os(f: Any, which: Any) -> Any:
    s = which()
    t = np.linspace(-0.01, 0.21, 23)
    sc = A(P + "scaling:scales")(dyn())
    return {"surface": surface(s), "speed": s.motor_speed(t), "accel": s.motor_acceleration(t), "torque": s.motor_torque(t),
            "rate": s.motor_torque_rate(t), "angle": s.motor_angle(t), "omega_m": s.omega_m(sc, t),
            "standstill": [s.is_standstill(dyn(), x) for x in (0.0, 0.03, 0.1)],
            "plan": s.plan(dyn(), 0.0, 5), "plan-until": s.plan(dyn(), 0.01, 50, until_s=0.06),
            "next_stop": s.next_stop(dyn(), 0.0, 0.2), "standstill_until": err(lambda: s.standstill_until(dyn(), 0.03, 1e-3))}
case(P + "schedule:OperatingSchedule", "ramp", lambda f: _os(f, sched))
case(P + "schedule:OperatingSchedule", "stop", lambda f: _os(f, sched_stop))
case(P + "schedule:OperatingSchedule", "invalid", lambda f: [err(lambda: f((0.0,), (1.0,), (1.0,))),
                                                            err(lambda: f((0.0, 1.0), (-1.0, 1.0), (0.0, 0.0)))])

def _buf(f: Any) -> Any:
    b = f()
    out = [b.last, err(lambda: b.final_until), b.schedule]
    for t, w, tq in ((0.0, 50.0, 100.0), (0.01, 52.0, 110.0), (0.005, 1.0, 1.0), (0.02, 55.0, 120.0), (0.03, 56.0, 115.0)):
        out.append(b.add(t, w, tq))
    out += [b.last, b.final_until, surface(b.schedule)]
    b.discard_before(0.015)
    out += [public_attributes(b), surface(b.schedule) if b.schedule else None]
    return out
case(P + "schedule:ScheduleBuffer", "stream", _buf)
case(P + "schedule:PeriodPlan", "fields", lambda f: [x.name for x in dataclasses.fields(f)])

def _follow(f: Any, model: str = "symmetric") -> Any:
    st = f(dyn(), op(0.12, motor_torque_nm=120.0, wheel_torque_nm=360.0), model=model)
    out = [st.follow(sched(), 8, 5), st.follow(sched(), 6, 3, until_s=0.1)]
    plan = sched().plan(dyn(), st.time_s, 4)
    out += [st.follow(sched(), 4, 2, plan=plan), public_attributes(st)]
    return out
for _m in ("symmetric", "general", "driveline"):
    case(P + "stepper:Stepper", f"follow-{_m}", lambda f, m=_m: _follow(f, m))

def _run_sched(f: Any, which: Any, model: str, until: Any) -> Any:
    st = A(P + "stepper:Stepper")(dyn(), op(0.12, motor_torque_nm=120.0, wheel_torque_nm=360.0), model=model)
    chunks: list[Any] = []
    n = f(st, which(), until_s=until, periods=16, decimation=4, on_chunk=lambda c: chunks.append(c) and None)
    return n, chunks, public_attributes(st)
case(P + "schedule_run:run_schedule", "ramp-symmetric", lambda f: _run_sched(f, sched, "symmetric", 0.08))
case(P + "schedule_run:run_schedule", "stop-symmetric", lambda f: _run_sched(f, sched_stop, "symmetric", None))
case(P + "schedule_run:run_schedule", "stop-driveline", lambda f: _run_sched(f, sched_stop, "driveline", None))
case(P + "schedule_run:run_schedule", "ramp-general", lambda f: _run_sched(f, sched, "general", 0.05))

def _decide(f: Any) -> Any:
    st = A(P + "stepper:Stepper")(dyn(), op(0.12, motor_torque_nm=120.0, wheel_torque_nm=360.0))
    d1 = f(st, sched(), 16, 0.1, False)
    c = A(P + "schedule_run:advance_chunk")(st, sched(), d1, 4)
    d2 = f(st, sched(), 16, 0.2, True)
    st2 = A(P + "stepper:Stepper")(dyn(), op(0.05, motor_torque_nm=50.0, wheel_torque_nm=150.0))
    d3 = f(st2, sched_stop(), 16, 0.08, True)
    return d1, c, d2, d3, A(P + "schedule_run:advance_chunk")(st2, sched_stop(), d3, 4)
case(P + "schedule_run:decide_chunk", "sequence", _decide)
for _c in ("MAX_CHUNK_S", "STOP_SEARCH_S"):
    case(P + "schedule_run:" + _c, run=lambda v: v)
case(P + "schedule_run:ChunkDecision", "fields", lambda f: surface(f("end", 1.0)))

for _c in ("DL_STATE", "DL_PARAMS", "MOTOR_CONTROLS"):
    case(P + "driveline:" + _c, run=lambda v: v)
for _mc in ("ideal", "torque", "speed"):
    case(P + "driveline:DriveLine", _mc, lambda f, mc=_mc: surface(f(motor_control=mc)))
case(P + "driveline:DriveLine", "invalid", lambda f: err(lambda: f(motor_control="nope")))

def _dlv(f: Any) -> Any:
    s = A(P + "scaling:scales")(dyn())
    return f(A(P + "driveline:DriveLine")(), s.R_s, s.R_c, s.M_d, s.k_ref, s.omega_d, 0.01, 0.05)
case(P + "driveline:driveline_vector", "default", _dlv)

def _dl_parts() -> Any:
    m = A(P + "models:DRIVELINE")
    d, o = dyn(), op(0.15, motor_torque_nm=100.0, wheel_torque_nm=300.0)
    prm = m.parameters(d, o)
    tab = m.tables(d, 40)
    y = m.static_state(d, o)
    return m, d, o, prm, tab, y
dl_parts = lazy(_dl_parts)

def _dlrhs(f: Any) -> Any:
    m, d, o, prm, tab, y = dl_parts()
    p, dd = prm
    return f(tuple(y), tuple(tab[3]), tuple(p), tuple(dd), 0.15)
case(P + "driveline:dl_rhs", "static", lambda f: err(lambda: _dlrhs(f)))

def _dl_run_inputs(rows: int) -> tuple[Any, Any, Any, Any, Any]:
    """(tab, p, dd, y, out) for a drive-line run kernel: a fresh copy of the static state (the
    kernel advances it in place) and ``rows`` recorded rows."""
    m, d, o, prm, tab, y = dl_parts()
    p, dd = prm
    return tab, p, dd, y.copy(), np.zeros((rows, y.size))

def _dlrun(f: Any) -> Any:
    tab, p, dd, y, out = _dl_run_inputs(20)
    return f(y, tab, p, dd, 40, 0, 80, 4, 1e4, out), y, out
case(P + "driveline:dl_run", "80-steps", lambda f: err(lambda: _dlrun(f)))

def _dlrunp(f: Any) -> Any:
    tab, p, dd, y, out = _dl_run_inputs(80)
    return f(y, tab, p, dd, 40, np.array([0.15, 0.151]), np.array([1.0, 1.0]), np.array([0.0, 0.0]),
             np.array([0.5, 0.5]), 1e4, out), y, out
case(P + "driveline:dl_run_periods", "2", lambda f: err(lambda: _dlrunp(f)))

def _dljac(f: Any) -> Any:
    m, d, o, prm, tab, y = dl_parts()
    p, dd = prm
    J = np.zeros((y.size, y.size))
    f(y, tab[0], p, dd, 0.15, 1e-6, J)
    return J
case(P + "driveline:dl_jacobian", "static", lambda f: err(lambda: _dljac(f)))

# FASTSim drive cycles (offline: the vehicles and cycles ship with fastsim)
_trace = lazy(lambda: A(P + "vehicle:run_drive_cycle")(A(P + "vehicle:DriveCycleSpec")()))
for _c in ("FASTSIM_VERSION", "VEHICLES", "VEHICLE_ALIASES", "SHIPPED_CYCLES", "CSV_TIME_COLUMNS", "CSV_SPEED_COLUMNS",
           "CSV_GRADE_COLUMNS"):
    case(P + "vehicle:" + _c, run=lambda v: v)
for _v, _cy, _r in (("zoe", "udds", 1), ("leaf", "hwfet", 1), ("zoe", "hwfet", 2)):
    case(P + "vehicle:run_drive_cycle", f"{_v}-{_cy}-{_r}",
         lambda f, v=_v, cy=_cy, r=_r: f(A(P + "vehicle:DriveCycleSpec")(vehicle=v, cycle=cy, repeat=r)))
case(P + "vehicle:DriveCycleSpec", "surface", lambda f: surface(f(vehicle="leaf", cycle="hwfet"), skip=("pset",)))
case(P + "vehicle:DriveCycleSpec", "invalid", lambda f: err(lambda: f(vehicle="nope")))

def _tr(f: Any) -> Any:
    tr = _trace()
    t = np.linspace(0, 1369, 11)
    return {"at": tr.at(t), "duration": tr.duration_s, "limits": surface(tr.operating_limits(2.0)),
            "schedule": surface(tr.schedule()), "torque_limit": tr.torque_limit_nm(np.linspace(0, 1200, 7)),
            "torque_limit_regen": tr.torque_limit_nm(np.linspace(0, 1200, 7), regen=True), "base": tr.base_speed_rad_s,
            "mesh_hz": tr.mesh_frequency_hz, "omega_m": tr.omega_m(), "energies": tr.step_energies_j(),
            "summary": tr.summary(), "summary-worn": tr.summary(dyn_worn())}
case(P + "vehicle:DriveCycleTrace", "udds-zoe", _tr)
for _dt, _n in (("FWD", 4), ("RWD", 4), ("AWD", 4), ("FWD", 2)):
    case(P + "vehicle:driven_wheels", f"{_dt}-{_n}", lambda f, dt=_dt, n=_n: err(lambda: f(dt, n)))

def _csv(f: Any) -> Any:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "c.csv"
        p.write_text("time_s,speed_km_h,grade\n0,0,0\n1,3.6,0.01\n2,7.2,0.0\n3,3.6,-0.01\n4,0,0\n")
        c = f(p, "mine")
        return surface(c), c.repeated(2), c.to_fastsim_csv()
case(P + "vehicle:read_cycle_csv", "km_h", _csv)
case(P + "vehicle:CycleSamples", "fields", lambda f: [x.name for x in dataclasses.fields(f)])
case(P + "vehicle:CycleSample", "fields", lambda f: [x.name for x in dataclasses.fields(f)])

def _follow_trace(f: Any) -> Any:
    tr = _trace()
    t = np.asarray(tr.time_s)
    k = (t >= 100.0) & (t <= 101.0)
    sch = A(P + "schedule:OperatingSchedule")(tuple((t[k] - 100.0).tolist()), tuple(np.asarray(tr.motor_speed_rad_s)[k].tolist()),
                                              tuple(np.asarray(tr.motor_torque_nm)[k].tolist()))
    w = max(A(P + "scaling:omega_m_from_motor_speed")(dyn(), float(sch.motor_speed(0.0))), 0.01)
    st = A(P + "stepper:Stepper")(dyn(), op(w, motor_torque_nm=float(sch.motor_torque(0.0))), model="driveline")
    chunks: list[Any] = []
    f(st, sch, until_s=0.06, periods=32, decimation=8, on_chunk=lambda c: chunks.append(c) and None)
    return chunks
case(P + "schedule_run:run_schedule", "udds-segment-driveline", _follow_trace)

case(P + "operating_limits:UNLIMITED", run=lambda v: surface(v))
case(P + "operating_limits:top_speed_m_s", "zoe", lambda f: f(80e3, 1600.0, 0.75, 0.009))
case(P + "operating_limits:top_speed_m_s", "rho", lambda f: f(40e3, 1200.0, 0.6, 0.01, 1.1))

def _lim(f: Any) -> Any:
    lim = f.of_vehicle(ratio=3.0, wheel_radius_m=0.31, top_speed_m_s=38.0, torque_limit_nm=250.0, power_limit_w=80e3,
                       friction_coef=1.0, lookahead_max_s=2.0)
    checks = [lim.check(t, w, tq, now, prev) for t, w, tq, now, prev in (
        (1.0, 100.0, 50.0, 0.9, None), (1.0, 1e4, 50.0, 0.9, None), (1.0, 100.0, 900.0, 0.9, None),
        (5.0, 100.0, 50.0, 0.9, None), (1.0, 100.0, 50.0, 0.9, (0.99, 10.0)), (1.0, float("nan"), 0.0, 0.9, None))]
    return surface(lim), checks, surface(f())
case(P + "operating_limits:OperatingLimits", "vehicle", _lim)

# ---------------------------------------------------------------------------------------------
# sensors, housing, antialias, observer, reversal test, condition monitoring
# ---------------------------------------------------------------------------------------------

_chunk = lazy(lambda: A(P + "stepper:Stepper")(dyn_worn(), op(0.21)).advance_periods(60, 2))
case(P + "sensors:SENSOR_COLUMNS", run=lambda v: v)
for _cls in ("ResolverSpec", "WheelSpeedSpec", "TorqueEstimateSpec", "SensorSpec"):
    case(P + "sensors:" + _cls, "default", lambda f: surface(f()))
for _lbl, _kw in (("default", {}), ("seed3-5khz", {"seed": 3, "sample_rate_hz": 5000.0}),
                  ("housing", {"housing": "H"})):
    def _bank(f: Any, kw: dict = _kw) -> Any:
        kw = dict(kw)
        if kw.get("housing"):
            kw["housing"] = A(P + "housing:HousingSensor")(noise_rms_n=2.0, seed=4, anti_alias_hz=4000.0)
        b = f(A(P + "sensors:SensorSpec")(**kw))
        c = _chunk()
        s1 = b.measure(c.signals, c.planet_ring_force_n)
        return s1, public_attributes(b)
    case(P + "sensors:SensorBank", _lbl, _bank)
case(P + "sensors:SensorSpec", "invalid", lambda f: err(lambda: f(sample_rate_hz=-1.0)))
case(P + "sensors:SensorSamples", "fields", lambda f: [x.name for x in dataclasses.fields(f)])

_carrier = lazy(lambda: np.linspace(0.0, 8 * np.pi, 4001))
_prf = lazy(lambda: 2000.0 + 150.0 * np.cos(96 * _carrier()[:, None] + np.array([0.0, 2.1, 4.2])[None, :]))
for _lbl, _kw in (("default", {}), ("narrow", {"window_half_width_rad": 0.6, "position_rad": 0.4}),
                  ("noise", {"noise_rms_n": 5.0, "seed": 2})):
    case(P + "housing:housing_signal", _lbl, lambda f, kw=_kw: f(_prf(), _carrier(), A(P + "housing:HousingSensor")(**kw)))
call(P + "housing:transfer_window", "grid", np.linspace(-4, 4, 17), 1.2)
for _k in (0, 1, 3, 7):
    call(P + "housing:window_coefficient", f"k{_k}", _k, 1.3)
call(P + "housing:housing_line_amplitudes", "h1", 1, 96, np.array([0.0, 1 / 3, 2 / 3]), 100.0, 1.5707963267948966, range(-6, 7))
call(P + "housing:housing_line_amplitudes", "h2-default-orders", 2, 96, np.array([0.0, 0.25, 0.5]), 50.0, 0.8)
call(P + "housing:planet_angles_rad", "3", np.linspace(0, 7, 5), 3)
case(P + "housing:HousingSensor", "invalid", lambda f: err(lambda: f(window_half_width_rad=-1.0)))

case(P + "antialias:DAQ_RATIO", run=lambda v: v)
for _o in (2, 4, 8):
    call(P + "antialias:butterworth_modes", f"o{_o}", _o, 1000.0)
    call(P + "antialias:gain", f"o{_o}", np.array([0.0, 100.0, 1000.0, 5000.0]), _o, 1000.0)

def _aa(f: Any) -> Any:
    s = f(A(P + "antialias:AntiAlias")(800.0, 6))
    t = np.cumsum(np.r_[0.0, 1e-4 + 3e-5 * np.sin(np.arange(399))])
    u = np.sin(2 * np.pi * 300 * t) + 0.5 * np.sin(2 * np.pi * 3000 * t)
    return s.apply(t[:200], u[:200]), s.apply(t[200:], u[200:]), public_attributes(s)
case(P + "antialias:AntiAliasState", "two-batches", _aa)
case(P + "antialias:AntiAlias", "invalid", lambda f: err(lambda: f(-1.0)))

_rev = lazy(lambda: A(P + "reversal_test:run_reversal_test")(dyn_worn(), "symmetric",
                                                               A(P + "reversal_test:ReversalTest")(cycles=3, lead_s=0.2)))
case(P + "reversal_test:ReversalTest", "default", lambda f: surface(f()))
case(P + "reversal_test:reversal_schedule", "default", lambda f: surface(f()))
case(P + "reversal_test:reversal_schedule", "3-cycles", lambda f: surface(f(A(P + "reversal_test:ReversalTest")(cycles=3))))
case(P + "reversal_test:run_reversal_test", "worn-3-cycles", lambda f: _rev())
case(P + "reversal_test:run_reversal_test", "general-2-cycles", lambda f: f(
    dyn(), "general", A(P + "reversal_test:ReversalTest")(cycles=2, lead_s=0.2, frequency_hz=1.0),
    A(P + "sensors:SensorSpec")(seed=3), 4))

for _lbl, _kw in (("default", {}), ("level-0.5", {"level": 0.5, "min_reversals": 2})):
    case(P + "observer:estimate_wear", "reversal-" + _lbl, lambda f, kw=_kw: f(_rev(), A(P + "observer:ObserverSettings")(**kw)))

def _hyst(seed: int, knee: float | None = None) -> Any:
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    fs = 2000.0
    t = np.arange(int((0.5 + 16) * fs)) / fs
    T = 20 * np.sin(2 * math.pi * 0.5 * (t - 0.5)) * (t >= 0.5)
    D = 0.01 + 4e-4 * T + 0.5 * 3.5e-4 * np.sign(T)
    if knee is not None:
        D -= 0.3 * 4e-4 * np.sign(T) * np.clip(np.abs(T) - knee, 0, None)
    a = math.exp(-1 / (fs * 0.02))
    D = D + 3e-5 * lfilter([math.sqrt(1 - a * a)], [1, -a], rng.standard_normal(t.size))
    z = np.zeros(t.size)
    return A(P + "sensors:SensorSamples")(t, D, z, z, z, T + 0.1 * rng.standard_normal(t.size))
for _seed, _knee in ((1, None), (1, 15.0), (5, None)):
    case(P + "observer:estimate_wear", f"hysteresis-{_seed}-{_knee}", lambda f, s=_seed, k=_knee: f(_hyst(s, k)))
case(P + "observer:WearEstimate", "as_dict", lambda f: A(P + "observer:estimate_wear")(_hyst(1, 15.0)).as_dict())
case(P + "observer:ObserverSettings", "default", lambda f: surface(f()))
case(P + "observer:CSV_COLUMNS", run=lambda v: v)

def _csvrt(f: Any) -> Any:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = str(Path(d) / "s.csv")
        f(_hyst(2), p)
        text = Path(p).read_text()
        return hashlib.sha256(text.encode()).hexdigest(), A(P + "observer:samples_from_csv")(p)
case(P + "observer:samples_to_csv", "roundtrip", _csvrt)

def _cr2(f: Any) -> Any:
    rng = np.random.default_rng(3)
    Xs = [np.c_[np.ones(30), rng.standard_normal(30)] for _ in range(3)]
    ys = [X @ np.array([1.0, 2.0]) + 0.1 * rng.standard_normal(30) for X in Xs]
    return f(Xs, ys)
case(P + "observer_checks:cr2_covariance", "3-clusters", _cr2)
case(P + "observer_checks:KneeTest", "fields", lambda f: [x.name for x in dataclasses.fields(f)])
case(P + "observer_checks:load_sharing", "knee", lambda f: f(
    A(P + "observer_checks:KneeTest")(0.3, 0.05, 6.0, 40, 1e-6, 0.3, 5.0, 20.0, 15.0), 0.01, 0.1))
case(P + "observer_checks:load_sharing", "no-knee", lambda f: f(
    A(P + "observer_checks:KneeTest")(0.01, 0.05, 0.2, 40, 0.4, 0.01, 5.0, 20.0, math.nan), 0.01, 0.1))

# condition indicators on synthetic gear signals (mesh order 96, planet-pass sidebands)
def _cond_signal(revs: int = 12, n: int = 2048 * 12) -> Any:
    th = np.linspace(0, 2 * np.pi * revs, n, endpoint=False)
    t = th / (2 * np.pi * 12.5)
    x = 1000.0 * np.cos(96 * th) * (1 + 0.3 * np.cos(3 * th)) + 50.0 * np.cos(th) + \
        5.0 * np.random.default_rng(1).standard_normal(n)
    return t, th, x
_cs = lazy(_cond_signal)
_cset = lazy(lambda: A(P + "condition:ConditionSettings")())
case(P + "condition:INDICATOR_NAMES", run=lambda v: v)
case(P + "condition:ConditionSettings", "default", lambda f: surface(f()))
case(P + "condition:ConditionSettings", "invalid", lambda f: err(lambda: f(samples_per_revolution=3)))
call(P + "condition:whole_revolutions", "12.3", np.linspace(0, 2 * np.pi * 12.3, 500))
case(P + "condition:synchronous_average", "4-revs", lambda f: f(_cs()[2], _cs()[1], 2048, 4, 1, _cs()[0]))
case(P + "condition:synchronous_average", "all", lambda f: f(_cs()[2], _cs()[1], 1024))
case(P + "condition:synchronous_average", "invalid", lambda f: err(lambda: f(np.zeros(5), np.linspace(0.1, 3.0, 5))))
_tsa = lazy(lambda: A(P + "condition:synchronous_average")(_cs()[2], _cs()[1], 2048, 4).average)
call(P + "condition:order_amplitudes", "tsa", _tsa)
call(P + "condition:signal_parts", "tsa", _tsa, _cset)
call(P + "condition:kurtosis", "tsa", _tsa)
call(P + "condition:kurtosis", "gauss", lazy(lambda: np.random.default_rng(0).standard_normal(1000)))
call(P + "condition:indicators", "tsa", _tsa, _cset)
call(P + "condition:indicators", "baseline", _tsa, _cset, 12.5)
case(P + "condition:condition_windows", "12-revs", lambda f: f(_cs()[0], _cs()[2], _cs()[1], _cset()))
case(P + "condition:condition_windows", "baseline", lambda f: f(_cs()[0], _cs()[2], _cs()[1], _cset(), 30.0))
case(P + "condition:dynamic_transmission_error", "chunk", lambda f: f(_chunk().signals, 3.0))
case(P + "condition_stream:CONDITION_SIGNALS", run=lambda v: v)

def _mon(f: Any, signals: tuple, batch: int) -> Any:
    t, th, x = _cs()
    z = np.zeros(t.size)
    S = A(P + "sensors:SensorSamples")
    m = f(A(P + "condition:ConditionSettings")(revolutions_per_window=2), 3.0, signals)
    recs = []
    for a in range(0, t.size, batch):
        sl = slice(a, a + batch)
        recs += m.feed(S(t[sl], 3.0 * th[sl] + 1e-5 * x[sl], z[sl], th[sl], z[sl], z[sl], x[sl]))
    return recs
case(P + "condition_stream:ConditionMonitor", "housing-batches", lambda f: _mon(f, ("housing",), 5000))
case(P + "condition_stream:ConditionMonitor", "dte-housing-one", lambda f: _mon(f, ("dte", "housing"), 10 ** 6))
case(P + "condition_stream:ConditionMonitor", "invalid", lambda f: err(lambda: f(signals=("nope",))))
case(P + "condition_stream:ConditionRecord", "fields", lambda f: [x.name for x in dataclasses.fields(f)])
