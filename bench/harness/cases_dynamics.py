"""Cases: dynamics_params, scaling, the model's right-hand sides, models, tables, kernels,
equilibrium, divergence, simulate, stepper, stream, sweep, stroboscopic.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from harness.core import A, call, case, err, lazy, public_attributes, surface
from harness.fixtures import DYNS, OMEGAS, P, dyn, dyn_flanks, dyn_worn, op, pset, settings

# ---------------------------------------------------------------------------------------------
# dynamics_params, scaling
# ---------------------------------------------------------------------------------------------

for _k in DYNS:
    case(P + "dynamics_params:ReducerDynamics", _k, lambda f, k=_k: surface(DYNS[k]()))
case(P + "dynamics_params:ReducerDynamics", "planets-unequal", lambda f: surface(f(planets=(
    A(P + "dynamics_params:PlanetMesh")(backlash_sun=1.4), A(P + "dynamics_params:PlanetMesh")(phase_cycles=0.2),
    A(P + "dynamics_params:PlanetMesh")()))))
case(P + "dynamics_params:ReducerDynamics", "invalid-damping", lambda f: err(lambda: f(damping_ratio=-1.0)))
for _cls in ("Inertias", "Shafts", "OperatingPoint", "TransmissionError", "Backlash", "ProfileErrorSeries", "MeshFlanks",
             "Flanks", "PlanetMesh", "IntegrationSettings"):
    case(P + "dynamics_params:" + _cls, "default", lambda f: surface(f()))
case(P + "dynamics_params:Inertias", "resolved", lambda f: f().resolved(pset()))
case(P + "dynamics_params:Inertias", "given", lambda f: f(sun_kg_m2=0.01, planet_kg_m2=0.002,
                                                             planet_mass_kg=1.1).resolved(pset()))
for _w in OMEGAS:
    case(P + "dynamics_params:OperatingPoint", f"{_w}", lambda f, w=_w: surface(f(omega_m=w, motor_torque_nm=200.0)))
case(P + "dynamics_params:OperatingPoint", "invalid", lambda f: err(lambda: f(omega_m=-0.1)))
case(P + "dynamics_params:IntegrationSettings", "invalid", lambda f: err(lambda: f(steps_per_period=3)))

def _ss(f: Any) -> Any:
    tau = np.linspace(0, 2 * np.pi, 21)
    c = f.constant(4e8)
    r = f.rectangular(4e8)
    r2 = f.rectangular(7.9e8, 1.8, 1.4, 6)
    e = f.from_excitation(A(P + "excitation:planetary_excitation")(pset(), None, 6, 200)["sun_planet"])
    e2 = f.from_excitation(A(P + "excitation:planetary_excitation")(pset(), None, 6, 200)["planet_ring"], 7e8, 4)
    return [(surface(x), x.evaluate(tau), surface(x.scaled(5e8)), surface(x.shifted(0.3))) for x in (c, r, r2, e, e2)]
case(P + "dynamics_params:StiffnessSeries", "constructors", _ss)

def _pes(f: Any) -> Any:
    x = f(1e-6, (2e-7, 5e-8), (0.3, -1.0))
    return surface(x), x.evaluate(np.linspace(0, 7, 15)), surface(x.shifted(0.25)), surface(f())
case(P + "dynamics_params:ProfileErrorSeries", "ops", _pes)
case(P + "dynamics_params:paper_stiffness", "paper", lambda f: f())
case(P + "dynamics_params:paper_stiffness", "h4", lambda f: f(pset(), 4))
case(P + "dynamics_params:PAPER_K_SUN_PLANET", run=lambda v: v)
case(P + "dynamics_params:PAPER_K_PLANET_RING", run=lambda v: v)
case(P + "dynamics_params:ReducerDynamics", "planet_meshes-worn", lambda f: dyn_flanks().planet_meshes())

for _k in DYNS:
    case(P + "scaling:scales", _k, lambda f, k=_k: f(DYNS[k]()))
    for _w in (0.16, 0.371):
        case(P + "scaling:symmetric_parameters", f"{_k}-{_w}", lambda f, k=_k, w=_w: f(DYNS[k](), op(w)))
        case(P + "scaling:general_parameters", f"{_k}-{_w}", lambda f, k=_k, w=_w: f(DYNS[k](), op(w)))
        case(P + "scaling:common_parameters", f"{_k}-{_w}",
             lambda f, k=_k, w=_w: f(DYNS[k](), op(w), A(P + "scaling:scales")(DYNS[k]())))
    case(P + "scaling:mesh_damping", _k, lambda f, k=_k: f(DYNS[k](), A(P + "scaling:scales")(DYNS[k]()), 4e8, 8e8))
    case(P + "scaling:stiffness_ratio", _k,
         lambda f, k=_k: (f(DYNS[k]().sun_planet, A(P + "scaling:scales")(DYNS[k]())),
                          f(DYNS[k]().planet_ring, A(P + "scaling:scales")(DYNS[k]()))))
for _v in (0.0, 10.0, 244.9, 800.0):
    case(P + "scaling:omega_m_from_motor_speed", f"{_v}", lambda f, v=_v: f(dyn(), v))
for _w in (0.002, 0.251, 1.0):
    case(P + "scaling:motor_speed_from_omega_m", f"{_w}", lambda f, w=_w: f(dyn(), w))
for _n in ("motor_torque_bar", "wheel_torque_bar"):
    case(P + "scaling:" + _n, "values", lambda f: (f(333.3, A(P + "scaling:scales")(dyn())),
                                                   f(np.array([-50.0, 0.0, 1000.0]), A(P + "scaling:scales")(dyn()))))
for _c in ("N_PARAMS", "PARAM_NAMES", "PARAM_INDEX"):
    case(P + "scaling:" + _c, run=lambda v: v)
case(P + "scaling:Scales", "fields", lambda f: [x.name for x in dataclasses.fields(f)])

# ---------------------------------------------------------------------------------------------
# model (numba right-hand sides), models, tables, kernels
# ---------------------------------------------------------------------------------------------

for _c in ("SYM_STATE", "SYM_ROW", "GEN_ROWS"):
    case(P + "model:" + _c, run=lambda v: v)
for _n in (1, 3, 5):
    call(P + "model:GEN_STATE_NAMES", f"n{_n}", _n)
    call(P + "model:gen_state_size", f"n{_n}", _n)
call(P + "model:sym_row", "stiff", 1.2, 0.9)
call(P + "model:sym_row", "with-error", 1.2, 0.9, 0.3, -0.2)
_yeq = {k: lazy(lambda k=k: A(P + "equilibrium:static_equilibrium")(DYNS[k](), op(0.3))) for k in DYNS}
_psym = {k: lazy(lambda k=k: A(P + "scaling:symmetric_parameters")(DYNS[k](), op(0.3))) for k in DYNS}
_rows = {k: lazy(lambda k=k: A(P + "tables:sym_excitation_at")(DYNS[k](), np.array([0.0, 0.13, 0.61]))) for k in DYNS}
_Y = lazy(lambda: np.array([[0.1, 0.2, 1.5, -0.3, 1.1, 0.4, 0.02, -0.01], [0.0, 0.0, -1.2, 0.0, 0.5, 0.0, 0.0, 0.0],
                            [0.3, -0.1, 0.2, 0.1, -1.5, 0.2, 0.01, 0.0]]))
for _k in DYNS:
    case(P + "model:sym_ptuple", _k, lambda f, k=_k: f(_psym[k]()))
    for _i in range(3):
        for _fn in ("sym_forces", "sym_rhs"):
            case(P + "model:" + _fn, f"{_k}-{_i}", lambda f, k=_k, i=_i: (f(_Y()[i], _rows[k]()[i], _psym[k]()),
                                                                          f(_yeq[k](), _rows[k]()[i], _psym[k]())))
        case(P + "model:sym_rhs_loaded", f"{_k}-{_i}", lambda f, k=_k, i=_i: f(_Y()[i], _rows[k]()[i], _psym[k](), 0.8, 2.1))

        def _arr(f: Any, k: str = _k, i: int = _i) -> Any:
            dy = np.zeros(8)
            f(_Y()[i], _rows[k]()[i], _psym[k](), dy)
            return dy
        case(P + "model:sym_rhs_array", f"{_k}-{_i}", _arr)

        def _jac(f: Any, k: str = _k, i: int = _i) -> Any:
            J = np.zeros((8, 8))
            f(_Y()[i], _rows[k]()[i], _psym[k](), J)
            return J
        case(P + "model:sym_jacobian", f"{_k}-{_i}", _jac)

_gen = {k: lazy(lambda k=k: (A(P + "scaling:general_parameters")(DYNS[k](), op(0.3)),
                             A(P + "tables:gen_excitation_at")(DYNS[k](), np.array([0.0, 0.37])),
                             A(P + "equilibrium:static_equilibrium")(DYNS[k](), op(0.3), "general")))
        for k in ("default", "flanks")}
for _k in _gen:
    def _genf(f: Any, k: str = _k, what: str = "rhs") -> Any:
        (p, q), ex, y = _gen[k]()
        y = y + 0.05 * np.sin(np.arange(y.size))
        n = y.size
        if what == "mesh":
            return [f(y, ex[1], p, q, j) for j in range(3)]
        out = np.zeros((n, n)) if what == "jac" else np.zeros(n if what == "rhs" else 2 + 2 * q.shape[1])
        try:
            f(y, ex[1], p, q, out)
        except Exception as exc:  # noqa: BLE001 - the layout of ``out`` is the function's
            return exc
        return out
    case(P + "model:gen_rhs", _k, lambda f, g=_genf: g(f, what="rhs"))
    case(P + "model:gen_jacobian", _k, lambda f, g=_genf: g(f, what="jac"))
    case(P + "model:gen_mesh", _k, lambda f, g=_genf: g(f, what="mesh"))
    case(P + "model:gen_forces", _k, lambda f, g=_genf: g(f, what="forces"))
call(P + "model:sym_to_general", "eq", lazy(lambda: _yeq["default"]()), 3)
call(P + "model:sym_to_general", "with-error", lazy(lambda: _yeq["default"]()), 3, 0.1, 0.01, -0.2, 0.0)
case(P + "model:general_relative", "roundtrip", lambda f: f(
    A(P + "model:sym_to_general")(_yeq["default"](), 3, 0.1, 0.01, -0.2, 0.0), 3, 0.1, 0.01, -0.2, 0.0))

for _mn in ("SYMMETRIC", "GENERAL", "DRIVELINE"):
    def _model(f: Any, mn: str = _mn) -> Any:
        d, o = dyn(), op(0.3)
        out: dict[str, Any] = {"name": f.name, "state_size": f.state_size(d), "state_names": f.state_names(d),
                               "parameters": f.parameters(d, o), "excitation_at": f.excitation_at(d, np.array([0.0, 0.2])),
                               "tables": f.tables(d, 20), "step_size": f.step_size(o, 200),
                               "static_state": f.static_state(d, o), "natural_frequencies": err(lambda: f.natural_frequencies(d))}
        eq = f.equilibrium_problem(d, o)
        out["equilibrium_problem"] = (eq.y, eq.rhs(eq.y), eq.jacobian(eq.y))
        tab = f.tables(d, 50)
        prm = f.parameters(d, o)
        y = A(P + "equilibrium:static_equilibrium")(d, o, f).copy()
        rec = np.zeros((50, y.size))
        out["run"] = (f.run(y, tab, prm, 50, 0, 100, 2, 1e4, rec), y, rec)
        kidx = np.arange(50) % 50
        out["series"] = f.series(rec, kidx, tab, prm)
        out["stiffness"] = f.stiffness(kidx, tab)
        out["windup"] = err(lambda: f.windup(rec, kidx, tab, 0.01))
        out["wheel_deviation"] = f.wheel_deviation(rec, d)
        out["motor_torque_nm"] = f.motor_torque_nm(rec, np.full(50, 333.3), d)
        out["standstill_rows"] = f.standstill_rows(tab, 7)
        out["boundary_work"] = err(lambda: f.boundary_work(rec, np.full(50, 1e-5), np.full(50, 0.3), np.full(50, 333.3),
                                                         np.full(50, 1000.0), d))
        return out
    case(P + "models:" + _mn, "methods", _model)
case(P + "models:model_names", run=lambda f: f())
for _n in ("symmetric", "general", "driveline"):
    case(P + "models:resolve_model", _n, lambda f, n=_n: f(n).name)
case(P + "models:resolve_model", "unknown", lambda f: err(lambda: f("nope")))
for _mod, _names in (("models.base", ("ModelSeries", "EquilibriumProblem", "ReducerModel", "register_model",
                                       "resolve_model", "model_names")),
                     ("models.symmetric", ("SymmetricModel", "SYMMETRIC", "symmetric_parameters", "SYM_FORCES")),
                     ("models.general", ("GeneralModel", "GENERAL", "general_parameters", "GEN_PLANET_PARAMS",
                                         "GEN_TABLE_ROWS")),
                     ("models.driveline", ("DriveLineModel", "DRIVELINE"))):
    for _n in _names:  # the re-exports and constants: each resolves, and its name / value
        case(P + _mod + ":" + _n, "resolves", lambda v: v if isinstance(v, tuple)
             else getattr(v, "__qualname__", type(v).__name__))
case(P + "models.symmetric:symmetric_parameters", "0.371", lambda f: f(dyn_worn(), op(0.371)))
case(P + "models.general:general_parameters", "0.371", lambda f: f(dyn_flanks(), op(0.371)))

def _dlm(f: Any) -> Any:
    m = f(A(P + "driveline:DriveLine")(motor_control="speed"))
    d = dyn()
    out = {"hub": surface(m.hub_dynamics(d)), "wheel": surface(m.wheel_dynamics(d)), "nf": m.natural_frequencies(d, 0.2),
           "jac_tables": m.jacobian_tables(d, 20), "static": m.static_state(d, op(0.15, motor_torque_nm=100.0,
                                                                                     wheel_torque_nm=300.0))}
    y = out["static"]
    out["jacobian"] = m.jacobian(y, m.tables(d, 20)[0], m.parameters(d, op(0.15)), 0.15)
    out["tyre_force"] = m.tyre_force_n(y[None, :], np.array([0.15]), d)
    return out
case(P + "models:DriveLineModel", "speed-loop", _dlm)

for _k in DYNS:
    case(P + "tables:sym_tables", _k, lambda f, k=_k: f(DYNS[k](), 50))
    case(P + "tables:gen_tables", _k, lambda f, k=_k: f(DYNS[k](), 20))
    call(P + "tables:sym_excitation_at", _k, DYNS[_k], np.linspace(-0.5, 1.5, 9))
    call(P + "tables:gen_excitation_at", _k, DYNS[_k], np.linspace(0, 1, 5))
call(P + "tables:table_phases", "n8", 8)

_tab = lazy(lambda: A(P + "tables:sym_tables")(dyn(), 100))
for _w in (0.16, 0.371):
    def _symrun(f: Any, w: float = _w, dec: int = 7) -> Any:
        p = A(P + "scaling:symmetric_parameters")(dyn(), op(w))
        y = A(P + "equilibrium:static_equilibrium")(dyn(), op(w)).copy()
        out = np.zeros((60, 8))
        return f(y, _tab(), p, 100, 0, 400, dec, 1e4, out), y, out
    case(P + "kernels:sym_run", f"{_w}", _symrun)
    case(P + "integrate:sym_run", f"{_w}", _symrun)

    def _symrunp(f: Any, w: float = _w) -> Any:
        p = A(P + "scaling:symmetric_parameters")(dyn(), op(w))
        y = A(P + "equilibrium:static_equilibrium")(dyn(), op(w)).copy()
        out = np.zeros((300, 8))
        om = np.array([w, w * 1.01, w * 1.02])
        return f(y, _tab(), p, 100, om, np.array([1.0, 1.05, 1.1]), np.array([1.0, 1.0, 1.1]), 1e4, out), y, out
    case(P + "kernels:sym_run_periods", f"{_w}", _symrunp)

    def _mono(f: Any, w: float = _w) -> Any:
        p = A(P + "scaling:symmetric_parameters")(dyn(), op(w))
        return f(A(P + "equilibrium:static_equilibrium")(dyn(), op(w)), _tab(), p, 100, 3)
    case(P + "kernels:sym_monodromy", f"{_w}", _mono)
    case(P + "integrate:sym_monodromy", f"{_w}", _mono)

    def _tang(f: Any, w: float = _w) -> Any:
        p = A(P + "scaling:symmetric_parameters")(dyn(), op(w))
        y = A(P + "equilibrium:static_equilibrium")(dyn(), op(w))
        return [f(y + 0.01 * i, np.eye(8), 2 * np.pi / (w * 100), _tab(), i * 10, p) for i in range(3)]
    case(P + "kernels:sym_step_tangent", f"{_w}", _tang)

def _sweepk(f: Any) -> Any:
    om = np.array([0.16, 0.3, 0.371, 0.56])
    p = np.stack([A(P + "scaling:symmetric_parameters")(dyn(), op(w)) for w in om])
    Y = np.stack([A(P + "equilibrium:static_equilibrium")(dyn(), op(w)) for w in om])
    out = np.zeros((4, 5, 8))
    status = np.zeros(4, dtype=np.int64)
    Yt = np.ascontiguousarray(Y.T)
    f(Yt, np.ascontiguousarray(p.T), _tab(), 100, 20, 5, 1e4, out, status)
    return out, status, Yt
case(P + "kernels:sym_sweep_kernel", "4-lanes", _sweepk)
case(P + "integrate:sym_sweep_kernel", "4-lanes", _sweepk)

def _forces_series(f: Any) -> Any:
    return f(_Y(), np.array([0, 50, 199]), A(P + "tables:sym_tables")(dyn(), 200), _psym["default"]())
case(P + "kernels:sym_forces_series", "3", _forces_series)
case(P + "integrate:sym_forces_series", "3", _forces_series)

def _genrun(f: Any, periods: bool = False) -> Any:
    d, o = dyn_flanks(), op(0.3)
    p, q = A(P + "scaling:general_parameters")(d, o)
    tab = A(P + "tables:gen_tables")(d, 50)
    y = A(P + "equilibrium:static_equilibrium")(d, o, "general").copy()
    out = np.zeros((100 if periods else 40, y.size))
    if periods:
        return f(y, tab, p, q, 50, np.array([0.3, 0.31]), np.array([1.0, 1.1]), np.array([1.0, 1.0]), 1e4, out), y, out
    return f(y, tab, p, q, 50, 0, 120, 3, 1e4, out), y, out
case(P + "kernels:gen_run", "flanks", _genrun)
case(P + "integrate:gen_run", "flanks", _genrun)
case(P + "kernels_general:gen_run_periods", "flanks", lambda f: _genrun(f, True))
for _c in ("BLOCK", "PS_ROWS", "SHARED_PARAMS"):
    case(P + "kernels:" + _c, run=lambda v: v)

# ---------------------------------------------------------------------------------------------
# equilibrium, divergence, simulate, stepper, stream, sweep, stroboscopic
# ---------------------------------------------------------------------------------------------

for _k in DYNS:
    for _w in (0.16, 0.371):
        for _m in ("symmetric", "general", "driveline"):
            case(P + "equilibrium:static_equilibrium", f"{_k}-{_w}-{_m}", lambda f, k=_k, w=_w, m=_m: f(DYNS[k](), op(w), m))
    case(P + "integrate:static_equilibrium", _k, lambda f, k=_k: f(DYNS[k](), op(0.3)))
case(P + "divergence:divergence_params", "0.3", lambda f: f(dyn(), op(0.3), 200))
case(P + "divergence:DivergenceError", "str", lambda f: (str(f("diverged", {"omega_m": 0.3})), f("x", {"a": 1}).params))
case(P + "divergence:DivergenceParams", "fields", lambda f: getattr(f, "_fields", None) or getattr(f, "__annotations__", None))
case(P + "simulate:simulate", "bad-bound", lambda f: err(lambda: f(dyn(), op(0.3), A(P + "dynamics_params:IntegrationSettings")(
    steps_per_period=50, transient_periods=0, record_periods=400, divergence_bound=1e-3))))

def _sim(f: Any, k: str, w: float, model: str = "symmetric", dec: int = 1, **kw: Any) -> Any:
    r = f(DYNS[k](), op(w), settings(30, 30, 200, dec), model=model, **kw)
    return r
for _k in DYNS:
    for _w in OMEGAS:
        case(P + "simulate:simulate", f"{_k}-{_w}", lambda f, k=_k, w=_w: _sim(f, k, w, dec=4))
    case(P + "simulate:simulate", f"{_k}-general", lambda f, k=_k: _sim(f, k, 0.371, "general", 5))
    case(P + "simulate:simulate", f"{_k}-driveline", lambda f, k=_k: _sim(f, k, 0.2, "driveline", 5))
case(P + "simulate:simulate", "overrides", lambda f: f(dyn(), op(0.3), periods=7, transient_periods=3, steps_per_period=100,
                                                       decimation=4, y0=np.full(8, 0.5)))
case(P + "integrate:simulate", "0.3", lambda f: _sim(f, "default", 0.3, dec=10))
call(P + "simulate:widen", "2->3", np.arange(6.0).reshape(3, 2), 3)
call(P + "simulate:widen", "1->3", np.arange(3.0).reshape(3, 1), 3)

def _stepper(f: Any, k: str = "default", model: str = "symmetric", w: float = 0.371) -> Any:
    st = f(DYNS[k](), op(w), settings(), model=model)
    out = [st.advance_periods(6, 4), st.advance_periods(5, 1), st.advance(37), st.advance(13, record=True),
           st.mesh_forces_n(), st.time_s, st.tau, st.h, st.periods_total, st.steps_total, st.k]
    st.set_operating_point(op(w * 1.02, motor_torque_nm=250.0))
    out += [st.advance_periods(4, 2), st.model_snapshot]
    st.set_backlash(1.3, 1.1)
    out.append(st.advance_periods(3, 3))
    st.set_stiffness(A(P + "dynamics_params:StiffnessSeries").constant(4e8))
    out.append(st.advance_periods(3, 1))
    st.set_dynamics(dyn_worn() if k == "default" else dyn())
    out += [st.advance_periods(3, 2), public_attributes(st)]
    return out
for _k in DYNS:
    for _m in ("symmetric", "general"):
        case(P + "stepper:Stepper", f"{_k}-{_m}", lambda f, k=_k, m=_m: _stepper(f, k, m))
case(P + "stepper:Stepper", "driveline", lambda f: _stepper(f, "default", "driveline", 0.2))
case(P + "stepper:Stepper", "period-1", lambda f: _stepper(f, "default", "symmetric", 0.16))
case(P + "integrate:Stepper", "chaos", lambda f: f(dyn(), op(0.371)).advance_periods(20, 10))
case(P + "stepper:Stepper", "advance-stream-128",
     lambda f: [f(dyn_worn(), op(0.21)).advance_periods(128, 2) for _ in range(1)])

def _standstill(f: Any, model: str) -> Any:
    st = f(dyn(), op(0.01, motor_torque_nm=0.0, wheel_torque_nm=0.0), model=model)
    return (st.advance_standstill(0.02, 20.0, decimation=10), st.advance_standstill(0.01, lambda t: 5.0 * np.sin(100 * t),
                                                                                   wheel_torque_nm=10.0, decimation=5),
            public_attributes(st))
for _m in ("symmetric", "general", "driveline"):
    case(P + "stepper:Stepper", f"standstill-{_m}", lambda f, m=_m: _standstill(f, m))

def _snapshots(f: Any) -> Any:
    a = A(P + "stepper:Stepper")(dyn(), op(0.3))
    b = A(P + "stepper:Stepper")(dyn_worn(), op(0.3))
    c = A(P + "stepper:Stepper")(dyn(), op(0.3), model="general")
    return f(a.model_snapshot, a.model_snapshot), f(a.model_snapshot, b.model_snapshot), \
        f(a.model_snapshot, c.model_snapshot)
case(P + "stepper:model_change", "pairs", _snapshots)
case(P + "stepper:MeshForcesN", "keys", lambda f: sorted(getattr(f, "__annotations__", {})))

case(P + "stream:SHAFT_NAMES", run=lambda v: v)
for _args in ((200, 2e5, 1e4, 8.0), (200, 5e4, 2e4, 20.0), (100, 1e6, 1e3, 4.0)):
    call(P + "stream:publish_decimation", "-".join(map(str, _args)), *_args)

def _ssi(f: Any) -> Any:
    r = np.linspace(0, 1, 5)
    pl = np.vstack([r, r * 2, r * 3]).T
    return f(r, pl, pl * 0.1, pl * 0.5, pl * 0.2, r, r * 3, r * 0.1, r * 0.01, A(P + "scaling:scales")(dyn()))
case(P + "stream:state_samples_si", "5", _ssi)
case(P + "stream:Chunk", "fields", lambda f: [x.name for x in dataclasses.fields(f)])
case(P + "stream:StateSamples", "len", lambda f: len(A(P + "stepper:Stepper")(dyn(), op(0.3)).advance_periods(2, 10).samples))
case(P + "stream:DriveSignals", "chunk",
     lambda f: surface(A(P + "stepper:Stepper")(dyn(), op(0.3)).advance_periods(4, 5).signals))

_grid = np.array([0.16, 0.3, 0.371, 0.56, 0.9])
for _k in DYNS:
    case(P + "sweep:sweep", _k, lambda f, k=_k: f(DYNS[k](), _grid, settings(30, 8)))
case(P + "sweep:sweep", "torques-backlash", lambda f: f(dyn(), _grid, settings(20, 6), motor_torque_nm=np.linspace(100, 400, 5),
                                                        wheel_torque_nm=900.0, backlash_sun=np.linspace(0.5, 2, 5),
                                                        backlash_ring=1.2))
case(P + "sweep:sweep", "diverge-nan", lambda f: f(dyn(), _grid, A(P + "dynamics_params:IntegrationSettings")(
    steps_per_period=50, transient_periods=5, record_periods=5, divergence_bound=1.5), on_divergence="nan"))
case(P + "sweep:sweep", "diverge-raise", lambda f: err(lambda: f(dyn(), _grid, A(P + "dynamics_params:IntegrationSettings")(
    steps_per_period=50, transient_periods=5, record_periods=5, divergence_bound=0.5))))
case(P + "integrate:sweep", "default", lambda f: f(dyn(), _grid[:3], settings(10, 4)))
case(P + "distributed:distributed_sweep", "local", lambda f: f(dyn(), _grid, settings(20, 6), chunk_size=2))
case(P + "distributed:distributed_sweep", "local-grid",
     lambda f: f(dyn(), _grid, settings(20, 6), motor_torque_nm=np.linspace(100, 400, 5)))
case(P + "distributed:distributed_sweep", "bad-key", lambda f: err(lambda: f(dyn(), _grid, settings(), nope=1)))
case(P + "distributed:GRID_KEYS", run=lambda v: v)
for _n in ("DivergenceError", "SimulationResult", "SweepResult", "Stepper", "simulate", "sweep", "static_equilibrium",
           "sym_tables", "gen_tables", "sym_excitation_at", "gen_excitation_at", "sym_run", "gen_run", "sym_sweep_kernel",
           "sym_step_tangent", "sym_monodromy", "sym_forces_series"):
    case(P + "integrate:" + _n, "resolves", lambda v: v.__qualname__)

for _w in (0.16, 0.371):
    def _smap(f: Any, w: float = _w) -> Any:
        m = f(dyn(), op(w), settings())
        y = A(P + "equilibrium:static_equilibrium")(dyn(), op(w))
        return m.period, m.orbit(y, 5), m(y) if callable(m) else None, public_attributes(m)
    case(P + "stroboscopic:StroboscopicMap", f"{_w}", _smap)
    case(P + "analysis.floquet:StroboscopicMap", f"{_w}", _smap)
