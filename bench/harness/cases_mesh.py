"""Cases: params, paper, geometry, stiffness, fourier, wear, backlash, excitation, transmission
error, phase loads, coupling.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

from typing import Any

import numpy as np

from harness.core import A, call, case, err, lazy, surface
from harness.fixtures import GEOMS, STATES, P, dyn, g_sp, pset, s_healthy, s_mid, s_worn, wear_params

# ---------------------------------------------------------------------------------------------
# params, paper, geometry
# ---------------------------------------------------------------------------------------------

for _name in ("K_SUN_PLANET_N_PER_M", "K_PLANET_RING_N_PER_M", "TABLE4_MEAN_STIFFNESS_N_PER_M", "TABLE5_BACKLASH",
              "WEAR_CHECKPOINTS"):
    case(P + "paper:" + _name, run=lambda v: v)
case(P + "params:PlanetarySet", "surface", lambda f: surface(f()))
case(P + "params:STEEL", run=lambda v: surface(v))
case(P + "params:Material", "surface", lambda f: surface(f(youngs_modulus_pa=2.1e11, poisson_ratio=0.29)))
for _g in ("sun", "planet", "ring"):
    case(P + "params:Gear", _g, lambda f, g=_g: surface(getattr(pset(), g)))
case(P + "params:Gear", "20t-m3", lambda f: surface(f(20, module_m=0.003)))
case(P + "params:Gear", "internal-80t", lambda f: surface(f(80, internal=True)))
for _m in ("sun_planet", "planet_ring"):
    case(P + "params:MeshPair", _m, lambda f, m=_m: surface(getattr(pset(), m)))
case(P + "params:PlanetarySet", "4-planets", lambda f: surface(f(n_planets=4)))
case(P + "params:WearParams", "surface", lambda f: surface(f()))
for _bad in ({"teeth": 3}, {"teeth": 20, "module_m": -1.0}, {"teeth": 20, "pressure_angle_deg": 60.0}):
    case(P + "params:Gear", "invalid-" + "-".join(f"{k}={v}" for k, v in _bad.items()),
         lambda f, b=_bad: err(lambda: f(**b)))
case(P + "params:PlanetarySet", "invalid-ring", lambda f: err(lambda: f(ring=A(P + "params:Gear")(97, internal=True))))
case(P + "params:WearParams", "invalid", lambda f: err(lambda: f(n_blocks=0)))
case(P + "params:ParameterError", run=lambda f: str(f("x", 1.0, "a value in (0, 1)")))

call(P + "geometry:involute", "grid", np.linspace(0.0, 0.6, 13))
for _m, _g in GEOMS.items():
    case(P + "geometry:mesh_geometry", _m, lambda f, m=_m: f(getattr(pset(), m)))
    case(P + "geometry:MeshGeometry", _m, lambda f, g=_g: surface(g()))

    def _geom_s(f: Any, g: Any = _g) -> Any:
        geo = g()
        s = np.linspace(geo.s_start, geo.s_end, 9)
        return {n: getattr(geo, n)(s) for n in ("rho_driver", "rho_driven", "radius_driver", "radius_driven",
                                                "pressure_angle_driver", "pressure_angle_driven", "pairs_in_contact")}
    case(P + "geometry:MeshGeometry", _m + "-on-path", _geom_s)
    for _which in ("driver", "driven"):
        case(P + "geometry:profile_radius_range", f"{_m}-{_which}", lambda f, g=_g, w=_which: f(g(), w))
for _gear in ("sun", "planet", "ring"):
    case(P + "geometry:tooth_half_angle", _gear,
         lambda f, g=_gear: f(getattr(pset(), g), np.linspace(getattr(pset(), g).base_radius * 1.001,
                                                               getattr(pset(), g).tip_radius, 7)))
    case(P + "geometry:force_angle", _gear,
         lambda f, g=_gear: f(getattr(pset(), g), np.linspace(getattr(pset(), g).base_radius * 1.001,
                                                               getattr(pset(), g).tip_radius, 7)))
case(P + "geometry:planet_mesh_phases", "paper", lambda f: f(pset()))
case(P + "geometry:planet_mesh_phases", "4-planets", lambda f: f(A(P + "params:PlanetarySet")(n_planets=4)))

# ---------------------------------------------------------------------------------------------
# stiffness, fourier
# ---------------------------------------------------------------------------------------------

case(P + "stiffness:SAINSOT_COEFFS", run=lambda v: v)
for _a, _b in (("sun", "planet"), ("planet", "ring")):
    case(P + "stiffness:hertz_compliance", f"{_a}-{_b}", lambda f, a=_a, b=_b: f(getattr(pset(), a), getattr(pset(), b)))
    case(P + "stiffness:contact_compliance_per_pa", f"{_a}-{_b}",
         lambda f, a=_a, b=_b: f(getattr(pset(), a), getattr(pset(), b)))
for _gear in ("sun", "planet", "ring"):
    case(P + "stiffness:fillet_coefficients", _gear, lambda f, g=_gear: f(getattr(pset(), g), warn=False))

    def _tc(f: Any, g: str = _gear, worn: bool = False) -> Any:
        gear = getattr(pset(), g)
        r = np.linspace(gear.base_radius * 1.01, gear.tip_radius * 0.999, 11)
        lw = ow = None
        if worn:
            fl = s_worn().gear_flanks(pset())
            lw = {"sun": fl["sun_drive"], "planet": fl["planet_sun_side"], "ring": fl["ring_drive"]}[g]
            ow = {"sun": fl["sun_coast"], "planet": fl["planet_ring_side"], "ring": fl["ring_coast"]}[g]
        return f(gear, r, lw, ow), f(gear, r, lw, ow, n_gauss=16)
    case(P + "stiffness:tooth_compliance", _gear, _tc)
    case(P + "stiffness:tooth_compliance", _gear + "-worn", lambda f, g=_gear: _tc(f, g, True))
for _m, _g in GEOMS.items():
    def _ps(f: Any, g: Any = _g, m: str = _m, state: str = "healthy", detail: bool = False) -> Any:
        geo = g()
        s = np.linspace(geo.s_start, geo.s_end, 15)
        sw = STATES[state]().stiffness_wear(pset())[m]
        return f(geo, s, *sw, detail=detail)
    for _st in STATES:
        case(P + "stiffness:pair_stiffness", f"{_m}-{_st}", lambda f, g=_g, m=_m, st=_st: _ps(f, g, m, st))
    case(P + "stiffness:pair_stiffness", f"{_m}-detail", lambda f, g=_g, m=_m: _ps(f, g, m, "2e12", True))
    for _st in STATES:
        def _ms(f: Any, m: str = _m, st: str = _st) -> Any:
            return f(getattr(pset(), m), 200, *STATES[st]().stiffness_wear(pset())[m])
        case(P + "stiffness:mesh_stiffness", f"{_m}-{_st}", _ms)
        case(P + "stiffness:MeshStiffness", f"{_m}-{_st}",
             lambda f, ms=_ms: surface(ms(A(P + "stiffness:mesh_stiffness")), skip=("geometry",)))
    case(P + "stiffness:MeshStiffness", f"{_m}-harmonics-mesh-reference",
         lambda f, m=_m: A(P + "stiffness:mesh_stiffness")(getattr(pset(), m), 200).harmonics(6, reference="mesh"))
    case(P + "stiffness:mesh_stiffness", f"{_m}-n_gauss16", lambda f, m=_m: f(getattr(pset(), m), 100, n_gauss=16))
case(P + "stiffness:mesh_stiffness", "pair-20-40", lambda f: f(A(P + "params:MeshPair")(
    A(P + "params:Gear")(20, module_m=0.003), A(P + "params:Gear")(40, module_m=0.003)), 150))

def _flankwear(f: Any) -> Any:
    r = np.linspace(0.05, 0.07, 9)
    a = f(r, 1e-6 * np.sin(np.linspace(0, 3, 9)) ** 2)
    b = f.from_path(r[::-1], np.linspace(0, 2e-6, 9))
    return surface(a), a.at(np.linspace(0.049, 0.071, 5)), surface(a.plus(b)), surface(a.plus(None))
case(P + "stiffness:FlankWear", "ops", _flankwear)
case(P + "stiffness:ToothCompliance", "surface",
     lambda f: surface(f(np.arange(3.0), np.ones(3), np.full(3, 0.5), np.linspace(0, 1, 3))))
_samples = lazy(lambda: 4e8 + 3e7 * np.cos(2 * np.pi * np.arange(64) / 64 + 0.3) + 1e7 * np.sin(6 * np.pi * np.arange(64) / 64))
for _mod in ("stiffness", "fourier"):
    call(P + _mod + ":fourier_coefficients", "n5", _samples, 5)
    call(P + _mod + ":fourier_coefficients", "n3-shift", _samples, 3, 0.25)
call(P + "fourier:cosine_series", "3h", 4e8, [1e7, 2e6, 5e5], [0.1, -0.4, 2.0], np.linspace(0, 4 * np.pi, 33))
call(P + "fourier:cosine_series", "empty", 4e8, [], [], np.linspace(0, 1, 5))

# ---------------------------------------------------------------------------------------------
# wear, backlash
# ---------------------------------------------------------------------------------------------

case(P + "wear:TABLE4_COEFFICIENT_M2_PER_N", run=lambda v: v)
case(P + "wear:initial_wear_state", "201", lambda f: f(pset()))
case(P + "wear:initial_wear_state", "51", lambda f: f(pset(), 51))
for _st in STATES:
    case(P + "wear:WearState", _st, lambda f, st=_st: surface(STATES[st]()) | {
        "gear_flanks": STATES[st]().gear_flanks(pset()), "contacts": STATES[st]().contacts(pset()),
        "stiffness_wear": STATES[st]().stiffness_wear(pset())})
case(P + "wear:advance_wear", "2e11", lambda f: f(pset(), s_healthy(), 2e11, wear_params()))
case(P + "wear:advance_wear", "2e12-1-block", lambda f: f(pset(), s_healthy(), 2e12, A(P + "params:WearParams")(n_blocks=1)))
case(P + "wear:advance_wear", "from-2e11-blocks3", lambda f: f(pset(), s_mid(), 1e11, wear_params(), n_blocks=3))
case(P + "wear:advance_wear", "load-1500", lambda f: f(pset(), s_healthy(), 5e10, wear_params(), load_n=1500.0))
case(P + "wear:advance_wear", "frozen-sharing",
     lambda f: f(pset(), s_healthy(), 2e11, wear_params(), n_blocks=4, freeze_load_sharing=True))
case(P + "wear:advance_wear", "51-points",
     lambda f: f(pset(), A(P + "wear:initial_wear_state")(pset(), 51), 2e11, A(P + "params:WearParams")(n_profile_points=51)))
case(P + "wear:advance_wear", "negative", lambda f: err(lambda: f(pset(), s_healthy(), -1.0)))
case(P + "wear:simulate_wear", "checkpoints", lambda f: f(pset(), [2e10, 2e11], A(P + "params:WearParams")(n_blocks=4)))
for _st in ("healthy", "2e12"):
    case(P + "wear:wear_rates", _st, lambda f, st=_st: f(pset(), STATES[st](), wear_params()))
    case(P + "wear:worn_mesh_stiffness", _st, lambda f, st=_st: f(pset(), STATES[st](), 150))
case(P + "wear:wear_rates", "load-1000", lambda f: f(pset(), s_mid(), wear_params(), load_n=1000.0))
case(P + "wear:nominal_mesh_load", "333", lambda f: f(pset(), 333.3333333333333))
case(P + "wear:nominal_mesh_load", "100", lambda f: f(pset(), 100.0))

def _contact(f: Any, m: str, st: str, load: Any) -> Any:
    geo = GEOMS[m]()
    mw = getattr(STATES[st](), m)
    return f(geo, mw, load, 1.3e-21, STATES[st]().stiffness_wear(pset())[m])
for _m in GEOMS:
    for _st in ("healthy", "2e12"):
        case(P + "wear:contact_state", f"{_m}-{_st}", lambda f, m=_m, st=_st: _contact(f, m, st, 1970.0))
    case(P + "wear:contact_state", f"{_m}-load-array", lambda f, m=_m: _contact(f, m, "2e11", np.full(201, 900.0)))

    def _ls(f: Any, m: str = _m) -> Any:
        geo = GEOMS[m]()
        s = np.linspace(geo.s_start, geo.s_end, 21)
        k = A(P + "stiffness:pair_stiffness")(geo, s)
        return f(geo, s, k, np.linspace(0, 2e-6, 21), 1970.0), f(geo, s, k, np.zeros(21), np.linspace(500, 2500, 21))
    case(P + "wear:load_sharing", _m, _ls)

    def _mw(f: Any, m: str = _m) -> Any:
        w = getattr(s_worn(), m)
        geo = GEOMS[m]()
        return surface(w), surface(w.flank(geo, "driver")), surface(w.flank(geo, "driven"))
    case(P + "wear:MeshWear", _m, _mw)
case(P + "wear:calibrate_wear_coefficient", "gap",
     lambda f: f(pset(), "gap", 5e-6, 2e12, A(P + "params:WearParams")(n_blocks=1)))
case(P + "wear:ContactState", "fields", lambda f: surface(_contact(A(P + "wear:contact_state"), "sun_planet", "2e11", 1970.0)))

for _x in (-3.0, -1.0, -0.5, 0.0, 0.7, 1.0, 2.5):
    case(P + "backlash:dead_zone", f"x={_x}", lambda f, x=_x: (f(x, 1.0), f(x, 0.0), f(x, 2.0)))
    case(P + "backlash:dead_zone_slope", f"x={_x}", lambda f, x=_x: (f(x, 1.0), f(x, 0.0), f(x, 2.0)))
    case(P + "backlash:flank_force", f"x={_x}", lambda f, x=_x: (f(x, 1.0, 0.8, 1.0, 1.2), f(x, 1.3, 1.3, 0.0, 0.0)))
    case(P + "backlash:flank_force_slope", f"x={_x}", lambda f, x=_x: (f(x, 1.0, 0.8, 1.0, 1.2), f(x, 1.3, 1.3, 0.0, 0.0)))
call(P + "backlash:dead_zone_array", "grid", np.linspace(-3, 3, 25), np.array(1.1))
call(P + "backlash:dead_zone_array", "broadcast", np.linspace(-3, 3, 6)[:, None], np.array([0.0, 0.5, 2.0]))
for _st in STATES:
    for _stat in ("mean", "max"):
        case(P + "backlash:worn_backlash", f"{_st}-{_stat}", lambda f, st=_st, s=_stat: f(5e-6, STATES[st](), s))

# ---------------------------------------------------------------------------------------------
# excitation, transmission error, phase loads, coupling
# ---------------------------------------------------------------------------------------------

for _st in STATES:
    case(P + "excitation:planetary_excitation", _st,
         lambda f, st=_st: f(pset(), None if st == "healthy" else STATES[st](), 10, 200))
case(P + "excitation:planetary_excitation", "h5-p100", lambda f: f(pset(), s_worn(), 5, 100))

def _mesh_exc(f: Any) -> Any:
    e = A(P + "excitation:planetary_excitation")(pset(), s_mid(), 8, 200)
    tau = np.linspace(0, 2 * np.pi, 17)
    return {m: (e[m].evaluate(tau), type(e[m]).__name__) for m in ("sun_planet", "planet_ring")}
case(P + "excitation:MeshExcitation", "evaluate", _mesh_exc)
case(P + "excitation:PlanetaryExcitation", "keys", lambda f: sorted(getattr(f, "__annotations__", {})))

for _mesh in ("sun_planet", "planet_ring"):
    for _fl in ("drive", "coast"):
        for _st in ("healthy", "2e12"):
            case(P + "transmission_error:mesh_flank_wear", f"{_mesh}-{_fl}-{_st}",
                 lambda f, m=_mesh, fl=_fl, st=_st: surface(f(pset(), None if st == "healthy" else STATES[st](), m, fl)))

            def _te(f: Any, m: str = _mesh, fl: str = _fl, st: str = _st) -> Any:
                w = A(P + "transmission_error:mesh_flank_wear")(pset(), None if st == "healthy" else STATES[st](), m, fl)
                te = f(GEOMS[m](), w, fl, 200, 16)
                lo = te.loaded(1970.0)
                return (surface(te, skip=("geometry", "loaded")), surface(lo, skip=("source",)), te.harmonics(4),
                        te.stiffness_harmonics(4), lo.harmonics(4), lo.equivalent_harmonics(4))
            case(P + "transmission_error:transmission_error", f"{_mesh}-{_fl}-{_st}", _te)
for _st in ("healthy", "2e12"):
    case(P + "transmission_error:planetary_transmission_errors", _st,
         lambda f, st=_st: {m: {fl: surface(v, skip=("geometry", "loaded")) for fl, v in d.items()}
                            for m, d in f(pset(), None if st == "healthy" else STATES[st](), 150, 16).items()})
    case(P + "transmission_error:transmission_error_report", _st,
         lambda f, st=_st: f(pset(), None if st == "healthy" else STATES[st](), 333.3333333333333, 4, 150))
case(P + "transmission_error:solve_approach", "3-pairs",
     lambda f: f(np.array([[2e8, 1e8, 0.0], [3e8, 2.5e8, 1e8]]), np.array([[0.0, 1e-6, 0.0], [2e-6, 0.0, 1e-6]]), 1970.0))
case(P + "transmission_error:Harmonics", "of", lambda f: f.of(np.cos(np.linspace(0, 6, 40)) * 1e-6, 3, 0.1).as_dict("m"))
case(P + "transmission_error:FLANKS", run=lambda v: v)
case(P + "transmission_error:MESHES", run=lambda v: v)

def _mfw(f: Any) -> Any:
    w = A(P + "transmission_error:mesh_flank_wear")(pset(), s_worn(), "sun_planet", "drive")
    geo = g_sp()
    s = np.linspace(geo.s_start, geo.s_end, 11)
    return w.stiffness_wear, surface(w.swapped()), w.pair_error(geo, s)
case(P + "transmission_error:MeshFlankWear", "ops", _mfw)

_force = lazy(lambda: 2000.0 + 300.0 * np.sin(np.arange(800) * 0.37)[:, None] * np.ones((1, 3)))
_phase_idx = lazy(lambda: np.arange(800) % 200)
call(P + "phase_load:flank_load_sums", "3-planets", _force, _phase_idx, 20, (0.0, 1 / 3, 2 / 3), 200)
call(P + "phase_load:flank_load_sums", "1-planet", lazy(lambda: _force()[:, :1]), _phase_idx, 10, (0.0,), 200)
call(P + "phase_load:flank_load_sums", "negative-force", lazy(lambda: -_force()), _phase_idx, 8, (0.0, 0.5, 0.25), 200)
for _m in GEOMS:
    for _flk in ("drive", "coast"):
        case(P + "phase_load:phase_of_path", f"{_m}-{_flk}", lambda f, m=_m, fl=_flk: f(
            GEOMS[m](), np.linspace(GEOMS[m]().s_start, GEOMS[m]().s_end, 13), 0.1, fl))
        case(P + "phase_load:load_on_path", f"{_m}-{_flk}", lambda f, m=_m, fl=_flk: f(
            GEOMS[m](), np.linspace(GEOMS[m]().s_start, GEOMS[m]().s_end, 13),
            np.linspace(1500, 2500, 20), 0.0, fl))

def _flb(f: Any) -> Any:
    b = f()
    out = [b.mesh_cycles, err(b.means)]
    sums = A(P + "phase_load:flank_load_sums")(_force(), _phase_idx(), 20, (0.0, 1 / 3, 2 / 3), 200)
    b.add(sums[0], sums[0] * 0.5, sums[1])
    b.add(sums[0], sums[0] * 0.25, sums[1])
    out += [b.mesh_cycles, b.means(), err(lambda: b.add(np.zeros(3), np.zeros(3), np.zeros(3)))]
    return out
case(P + "phase_load:FlankLoadBlock", "accumulate", _flb)

for _c in ("MESHES", "COUPLINGS", "COAST_PITCH_OFFSET_CYCLES"):
    case(P + "coupling:" + _c, run=lambda v: v)
for _st in STATES:
    case(P + "coupling:flank_series", _st, lambda f, st=_st: f(pset(), None if st == "healthy" else STATES[st](), 6, 150))
    for _cp in ("symmetric", "flanks"):
        case(P + "coupling:dynamics_at_wear", f"{_st}-{_cp}", lambda f, st=_st, cp=_cp: f(dyn(), STATES[st](), coupling=cp))
case(P + "coupling:dynamics_at_wear", "2e12-max-h5", lambda f: f(dyn(), s_worn(), 5, "max"))
case(P + "coupling:dynamics_at_wear", "bad-coupling", lambda f: err(lambda: f(dyn(), s_worn(), coupling="x")))
case(P + "coupling:dynamics_with_means", "paper-2e12", lambda f: f(dyn(), 3.612e8, 7.691e8, 2.0))
case(P + "coupling:dynamics_with_means", "backlash-only", lambda f: f(dyn(), backlash=1.5))
case(P + "coupling:dynamics_with_means", "none", lambda f: f(dyn()))

def _amw(f: Any) -> Any:
    h = A(P + "excitation:planetary_excitation")(pset(), None, 10)
    w = A(P + "excitation:planetary_excitation")(pset(), s_mid(), 10)
    gap = A(P + "backlash:worn_backlash")(0.0, s_mid())
    hm = {"sun_planet": h["sun_planet"].mean_n_per_m, "planet_ring": h["planet_ring"].mean_n_per_m}
    return f(dyn(), w, gap, hm), f(dyn(), w, gap, hm, A(P + "coupling:flank_series")(pset(), s_mid(), 10))
case(P + "coupling:apply_mesh_wear", "2e11", _amw)
case(P + "coupling:FlankSeries", "fields", lambda f: f._fields)
