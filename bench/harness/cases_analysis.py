"""Cases: the analysis package, the live windows, the wear-reducer command line.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from harness.cases_vehicle import _hyst
from harness.core import A, call, case, err, lazy, quiet, surface
from harness.fixtures import SERIES, P, dyn, dyn_worn, op, pset, s_worn, settings, sim_chaos, sim_p1

# ---------------------------------------------------------------------------------------------
# analysis
# ---------------------------------------------------------------------------------------------

AN = P + "analysis."
_xchaos = lazy(lambda: sim_chaos().X["sp"][:, 0] if np.ndim(sim_chaos().X["sp"]) == 2 else sim_chaos().X["sp"])
_xp1 = lazy(lambda: sim_p1().X["sp"][:, 0] if np.ndim(sim_p1().X["sp"]) == 2 else sim_p1().X["sp"])
SERIES["sim-chaos"] = _xchaos
SERIES["sim-p1"] = _xp1
_dt = {"henon": 1.0, "sine": 0.05, "torus": 0.05, "sim-chaos": 1.0, "sim-p1": 1.0}
for _s in SERIES:
    case(AN + "lyapunov:rosenstein", _s, lambda f, s=_s: f(SERIES[s]()[:2000], _dt[s], 4))
    case(AN + "kantz:kantz", _s, lambda f, s=_s: f(SERIES[s]()[:2000], _dt[s], 4, references=300))
    case(AN + "lyapunov_estimate:estimate_mle", _s, lambda f, s=_s: f(SERIES[s]()[:2000], _dt[s], 4, references=300))
    case(AN + "series_verdict:series_verdict", _s, lambda f, s=_s: f(SERIES[s]()[:2000], _dt[s], 4, references=300))
    case(AN + "lyapunov:autocorrelation_delay", _s, lambda f, s=_s: f(SERIES[s]()))
    case(AN + "lyapunov:mean_period", _s, lambda f, s=_s: f(SERIES[s]()))
    case(AN + "spectrum:spectrum", _s, lambda f, s=_s: (f(SERIES[s](), _dt[s]), f(SERIES[s](), _dt[s], "boxcar", False)))
    case(AN + "zero_one:zero_one_k", _s, lambda f, s=_s: f(SERIES[s]()[::3][:600], 40, 1))
    case(AN + "series_verdict:zero_one_series", _s, lambda f, s=_s: err(lambda: f(SERIES[s]()[:1500], 6.0)))
case(AN + "lyapunov:rosenstein", "henon-fit-blocks", lambda f: f(SERIES["henon"](), 1.0, 3, 1, 10, 20, (1, 6), blocks=4))
case(AN + "lyapunov:rosenstein", "short", lambda f: err(lambda: f(np.arange(10.0))))
call(AN + "lyapunov:check_series", "ok", np.arange(5.0))
case(AN + "lyapunov:check_series", "nan", lambda f: err(lambda: f(np.array([1.0, np.nan, 2.0]))))
case(AN + "lyapunov:SeriesError", "raise", lambda f: str(f("bad series")))
call(AN + "lyapunov:embed", "henon", lazy(lambda: SERIES["henon"]()[:200]), 3, 2)
_Yemb = lazy(lambda: A(AN + "lyapunov:embed")(SERIES["henon"]()[:600], 3, 1))
for _fn in ("nearest_neighbours", "nearest_neighbours_bruteforce"):
    call(AN + "lyapunov:" + _fn, "henon", _Yemb, 10, 580)
    call(AN + "lyapunov:" + _fn, "henon-mind", _Yemb, 10, 580, 1e-3)
case(AN + "lyapunov:divergence_curve", "henon", lambda f: f(_Yemb(), A(AN + "lyapunov:nearest_neighbours")(_Yemb(), 10, 580), 15))
call(AN + "lyapunov:to_per_period", "x", 0.3, 2.5)
for _y in ("lin", "exp"):
    case(AN + "lyapunov:linear_region", _y, lambda f, y=_y: f(np.r_[np.linspace(-8, -2, 15), np.full(10, -1.9)] if y == "lin"
                                                               else np.log1p(np.arange(30.0))))
case(AN + "lyapunov:block_slopes", "curves", lambda f: f(np.cumsum(np.random.default_rng(2).random((4, 20)), axis=1), (2, 10)))
case(AN + "lyapunov:LinearRegion", "fields", lambda f: [x.name for x in dataclasses.fields(f)])

_sec = lazy(lambda: sim_chaos().poincare)
_secp1 = lazy(lambda: sim_p1().poincare)
for _lbl, _pts in (("chaos", _sec), ("p1", _secp1)):
    call(AN + "classify:detect_period", _lbl, _pts)
    call(AN + "classify:classify", _lbl, _pts)
    call(AN + "classify:classify", _lbl + "-mle", _pts, 0.25, exact=False)
    call(AN + "verdict:assess_motion", _lbl, _pts)
    call(AN + "verdict:assess_motion", _lbl + "-exp", _pts, 0.2, zero_one=0.9)
    call(AN + "verdict:settled_from", _lbl, _pts)
case(AN + "classify:motion_of", "none", lambda f: f(None, 0.3))
case(AN + "classify:motion_of", "p1", lambda f: f(A(AN + "classify:classify")(_secp1()), -0.1))
case(AN + "verdict:MOTIONS", run=lambda v: v)
case(AN + "verdict:ExponentEvidence", "point", lambda f: (f.point(0.3), f.point(-0.1, True), surface(f(0.1, 0.0, 0.2, True))))

def _vf(f: Any) -> Any:
    vf = f(confirm=2)
    out = []
    for pts in (_secp1, _secp1, _sec, _sec, _sec, _secp1):
        out.append(vf.update(A(AN + "verdict:assess_motion")(pts())))
    vf.reset()
    out.append(vf.update(A(AN + "verdict:assess_motion")(_sec())))
    return out
case(AN + "verdict:VerdictFilter", "sequence", _vf)

call(AN + "bifurcation:poincare_section", "chaos", lazy(lambda: sim_chaos().t_s), lazy(lambda: sim_chaos().state),
     lazy(lambda: float(sim_chaos().t_s[20] - sim_chaos().t_s[0])), 0.25)
case(AN + "bifurcation:PARAMETERS", run=lambda v: v)
for _n in ("X_sp", "V_rp", "X_ms"):
    call(AN + "bifurcation:coordinate_index", _n, _n)
case(AN + "bifurcation:coordinate_index", "bad", lambda f: err(lambda: f("nope")))
case(AN + "bifurcation:bifurcation", "omega-5", lambda f: f("omega_m", np.linspace(0.2, 0.6, 5), dyn(), None, settings(30, 10)))
case(AN + "bifurcation:bifurcation", "omega-up", lambda f: f("omega_m", np.linspace(0.3, 0.4, 4), dyn(), None, settings(20, 8),
                                                            continuation="up"))
case(AN + "bifurcation:bifurcation", "backlash-both", lambda f: f("backlash", np.linspace(0.8, 2.0, 3), dyn(), op(0.3),
                                                                 settings(20, 8), continuation="both"))
case(AN + "bifurcation:bifurcation", "torque", lambda f: f("motor_torque_nm", [200.0, 400.0], dyn(), op(0.3), settings(20, 6)))
case(AN + "bifurcation:bifurcation", "damping", lambda f: f("damping_ratio", [0.03, 0.07], dyn(), op(0.3), settings(20, 6)))
case(AN + "bifurcation:bifurcation", "bad", lambda f: err(lambda: f("nope", [1.0])))

for _w in (0.16, 0.371):
    case(AN + "tangent:benettin", f"{_w}", lambda f, w=_w: f(dyn(), op(w), settings(), 60, 20))
case(AN + "tangent:benettin", "worn-seed", lambda f: f(dyn_worn(), op(0.21), settings(), 40, 10, seed=3))
case(AN + "tangent:benettin_sweep", "3", lambda f: f(dyn(), np.array([0.16, 0.3, 0.371]), settings(), 30))

_smap = lazy(lambda: A(P + "stroboscopic:StroboscopicMap")(dyn(), op(0.16), settings()))
_smap2 = lazy(lambda: A(P + "stroboscopic:StroboscopicMap")(dyn(), op(0.3), settings()))
case(AN + "floquet:pseudo_fixed_points", "p1", lambda f: f(_smap(), None, 1, 60, 10, 3))
case(AN + "floquet:pseudo_fixed_points", "p2", lambda f: f(_smap2(), None, 2, 60, 20, 3))
case(AN + "floquet:find_periodic_orbit", "p1", lambda f: f(
    _smap(), A(AN + "floquet:pseudo_fixed_points")(_smap(), None, 1, 80, 40, 1)[0], 1))
case(AN + "floquet:find_periodic_orbits", "p1-p2", lambda f: f(_smap2(), (1, 2), None, 1e-10, 40, 40))
case(AN + "floquet:liouville_determinant", "p1", lambda f: f(
    _smap(), A(P + "equilibrium:static_equilibrium")(dyn(), op(0.16)), 2))

_lin = lazy(lambda: A(AN + "parametric:linear_system")(dyn()))
case(AN + "parametric:linear_system", "default", lambda f: surface(_lin()))
case(AN + "parametric:jacobian_table", "100", lambda f: f(dyn(), 100))
case(AN + "parametric:mean_frequencies", "default", lambda f: f(dyn()))
case(AN + "parametric:mean_frequencies", "worn", lambda f: f(dyn_worn()))
case(AN + "parametric:floquet_scan", "5", lambda f: f(np.linspace(0.2, 0.6, 5), dyn(), 100))
case(AN + "parametric:floquet_scan", "driveline", lambda f: f(np.linspace(0.2, 0.4, 3), dyn(), 100, A(P + "models:DRIVELINE")))
case(AN + "parametric:instability_tongues", "coarse", lambda f: f(np.linspace(0.3, 0.9, 7), dyn(), 80, refine_step=0.01,
                                                                   orders=2))

# live analysis windows as analysis_node takes them
def _live_inputs(which: Any) -> Any:
    r = which()
    T = float(r.t_s[20] - r.t_s[0])  # 20 samples per period
    x = r.X["sp"][:, 0] if np.ndim(r.X["sp"]) == 2 else r.X["sp"]
    return r.t_s, x, T, r.poincare, r.t_s[::20][: len(r.poincare)]
for _lbl, _src in (("chaos", sim_chaos), ("p1", sim_p1)):
    def _wv(f: Any, src: Any = _src, changed: bool = False) -> Any:
        t, x, T, pts, pt = _live_inputs(src)
        s = A(AN + "live:WindowSettings")(references=300) if "references" in {
            x.name for x in dataclasses.fields(A(AN + "live:WindowSettings"))} else A(AN + "live:WindowSettings")()
        r = f(t[:2000], x[:2000], T, pts[:100], pt[:100], changed=changed, settings=s)
        return r, A(AN + "live:published_exponent")(r, T), A(AN + "live:published_exponent")(r, T, "chaotic")
    case(AN + "live:window_verdict", _lbl, _wv)
    case(AN + "live:window_verdict", _lbl + "-changed", lambda f, w=_wv: w(f, changed=True))

    def _pl(f: Any, src: Any = _src) -> Any:
        t, x, T, pts, pt = _live_inputs(src)
        return f(t[:2000], x[:2000], T, float(t[0]), 8.0)
    case(AN + "live:phase_locked", _lbl, _pl)

    def _sw(f: Any, src: Any = _src) -> Any:
        t, x, T, pts, pt = _live_inputs(src)
        return f(t, x, 1.0 / T, (pt, pts), max_windows=3, window_periods=60)
    case(AN + "windows:sliding_window_mle", _lbl, _sw)

    def _us(f: Any, src: Any = _src) -> Any:
        t, x, T, pts, pt = _live_inputs(src)
        return f(t[::3], x[::3])
    case(AN + "windows:uniform_series", _lbl, _us)
case(AN + "live:changing_verdict", "x", lambda f: f("operating point changing"))
case(AN + "live:WindowSettings", "default", lambda f: surface(f()))
for _args in ((8.0, 4.0, ""), (3.0, 4.0, "sim_node"), (float("nan"), 4.0, "x")):
    call(AN + "live:samples_per_period_error", "-".join(map(str, _args)), *_args)

def _sb(f: Any) -> Any:
    t = np.arange(20000) / 10000.0
    x = np.cos(2 * np.pi * 600 * t) * (1 + 0.2 * np.cos(2 * np.pi * 12.5 * t)) + 0.01 * np.sin(2 * np.pi * 37 * t)
    return f(t, x, 600.0, 3 * 12.5 * 2 * np.pi)
case(AN + "spectrum:sideband_spectra", "synthetic", _sb)
for _mf, _ms in ((600.0, 78.5), (600.0, 0.0), (1200.0, 300.0)):
    call(AN + "spectrum:carrier_frequency", f"{_mf}-{_ms}", _mf, _ms)

def _ow(f: Any, tol: Any = None) -> Any:
    t = np.linspace(0, 1, 101)
    w = 100 + 5 * t
    tq = 200 + 50 * np.sin(3 * t)
    return f(t, w, tq, 0.2, 0.4, tol), f(t, w, tq, 0.0, 1.0, tol), f(t, np.full(101, 100.0), np.full(101, 200.0), 0.1, 0.9, tol)
case(AN + "steady:operating_window", "default", _ow)
case(AN + "steady:operating_window", "loose", lambda f: _ow(f, A(AN + "steady:SteadyTolerance")(0.1, 0.5, 5.0)))
case(AN + "steady:CHANGING", run=lambda v: v)

def _agr(f: Any) -> Any:
    lt = np.arange(0.0, 10.0, 0.5)
    live = ["periodic"] * 8 + ["chaotic"] * 12
    tt = np.arange(0.0, 10.0, 0.25)
    truth = ["periodic"] * 14 + ["chaotic"] * 26
    return f(lt, live, tt, truth, 0.01), f(lt, live, tt, truth, 0.01, after_s=2.0)
case(AN + "agreement:class_agreement", "step", _agr)
case(AN + "series_verdict:VERDICTS", run=lambda v: v)

# ---------------------------------------------------------------------------------------------
# the wear-reducer command line: JSON outputs of cheap, deterministic commands
# ---------------------------------------------------------------------------------------------

def _cli(argv: list[str], files: dict[str, Any] | None = None) -> Any:
    """``wear-reducer ARGV`` in process: (exit code, parsed JSON of stdout or the text)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        args = []
        for a in argv:
            if a.startswith("@"):  # a file argument made here: @name -> d/name
                name = a[1:]
                obj = (files or {})[name]()
                p = Path(d) / name
                if name.endswith(".npy"):
                    np.save(p, obj)
                elif name.endswith(".csv") and not isinstance(obj, str):
                    A(P + "observer:samples_to_csv")(obj, str(p))
                else:
                    p.write_text(obj)
                a = str(p)
            args.append(a)
        code, out = quiet(lambda: A(P + "cli:main")(args))
        out = out.replace(d, "<tmp>")  # the temporary folder's name is not behaviour
    try:
        return code, json.loads(out)
    except ValueError:
        return code, out


_CLI = {
    "mesh-json": ["mesh", "--json", "--points", "100", "--harmonics", "3"],
    "mesh-worn": ["mesh", "--json", "--points", "100", "--cycles", "2e12"],
    "mesh-pair": ["mesh", "--json", "--pair", "20", "40", "--module-mm", "3", "--face-width-mm", "20", "--points", "100"],
    "mesh-internal": ["mesh", "--json", "--pair", "24", "96", "--internal", "--points", "100"],
    "wear-json": ["wear", "--json", "--cycles", "2e10", "2e11", "--blocks", "4", "--profiles"],
    "simulate-json": ["simulate", "--json", "--omega-m", "0.371", "--periods", "20", "--transient-periods", "20"],
    "simulate-general": ["simulate", "--json", "--model", "general", "--periods", "10", "--transient-periods", "10",
                         "--decimation", "4"],
    "floquet-json": ["floquet", "--json", "--omega-m", "0.16", "--orbit-periods", "1", "--trace-periods", "40",
                     "--transient-periods", "40"],
    "sweep-json": ["sweep", "--json", "--points", "4", "--transient-periods", "20", "--periods", "6"],
    "lyapunov-model": ["lyapunov", "--json", "--omega-m", "0.371", "--transient-periods", "50", "--periods", "100",
                       "--dimension", "4"],
    "lyapunov-series": ["lyapunov", "--json", "--series", "@h.npy", "--dt", "1", "--dimension", "3"],
    "estimate-wear": ["estimate-wear", "--json", "--signals", "@s.csv"],
    "cycle-json": ["cycle", "--json", "--vehicle", "leaf", "--cycle", "hwfet"],
    "bad-args": ["mesh", "--points", "-5", "--json"],
}
_FILES = {"h.npy": lambda: SERIES["henon"]()[:1500], "s.csv": lambda: _hyst(1, 15.0)}
for _lbl, _argv in _CLI.items():
    case(P + "cli:main", _lbl, lambda f, a=_argv: _cli(a, _FILES))
case(P + "cli:build_parser", "commands", lambda f: sorted(
    a for act in f()._actions if getattr(act, "choices", None) for a in act.choices))
case(P + "cli:COMMANDS", run=lambda v: v)
for _mod in ("mesh", "wear", "figures", "simulate", "sweep", "lyapunov", "floquet", "estimate_wear", "cycle"):
    for _fn in ("register", "run"):
        case(P + f"commands.{_mod}:{_fn}", "resolves", lambda v: v.__qualname__)

def _common(f: Any) -> Any:

    ap = argparse.ArgumentParser()
    for n in ("add_gearset_arguments", "add_wear_arguments", "add_dynamics_arguments", "add_integration_arguments"):
        A(P + "commands._common:" + n)(ap)
    a = ap.parse_args(["--zs", "40", "--zp", "20", "--zr", "80", "--backlash", "1.4", "--k-sp", "4e8", "--periods", "7"])
    return (surface(A(P + "commands._common:gearset_from_args")(a)), surface(A(P + "commands._common:wear_params_from_args")(a)),
            surface(A(P + "commands._common:dynamics_from_args")(a)), surface(A(P + "commands._common:settings_from_args")(a)))
case(P + "commands._common:gearset_from_args", "parsed", _common)
case(P + "commands._common:emit_json", "values", lambda f: quiet(lambda: f({"a": np.float64(1.5), "b": np.arange(3),
                                                                           "c": float("nan"), "d": (1, 2)}))[1])
case(P + "commands.lyapunov:load_series", "csv", lambda f: _cli_file(f, "t,x\n0,1.5\n1,2.5\n2,-1\n3,0.25\n", column=1))
case(P + "commands.wear:flank_profiles", "2e12", lambda f: f(pset(), s_worn()))


def _cli_file(f: Any, text: str, **kw: Any) -> Any:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "x.csv"
        p.write_text(text)
        return err(lambda: f(str(p), **kw))
