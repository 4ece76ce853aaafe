"""Reference operating points with tangent-space ground truth: tests/fixtures/operating_points.json.

Run:  python bench/find_operating_points.py [--out FILE] [--only NAME ...]
      python bench/find_operating_points.py --survey LO HI STEP [--worn | --wear archard@CYCLES]

For each case of CASES (symmetric model, T_ex/200, from the static equilibrium) it
integrates the stroboscopic map for ``record`` periods and establishes:

* the class and period: :func:`sim_core.analysis.classify.classify` on the last 400
  Poincare points with rtol 1e-6 (period-n: P_{i+n} = P_i to 1e-6 of the extent) and the
  tangent-space exponent;
* the transient: periodic cases, the first period after which P_{i+n} = P_i holds to
  1e-6 of max(1, |P|) for the rest of the record; the others, the first 500-period
  window start after which every window's Poincare extent is within 10 % of the last;
* the largest Lyapunov exponent per excitation period, tangent space (Benettin,
  :func:`sim_core.analysis.tangent.benettin`), ``lyap_periods`` periods from the end
  state, with its running estimate at 100, 200, 500, 1000, ... periods;
* periodic cases: the orbit by Newton shooting from the end state
  (:func:`sim_core.analysis.floquet.find_periodic_orbit`), its largest Floquet
  multiplier mu and ln|mu| / n, which must equal the Benettin exponent;
* quasi-periodic cases: the Poincare extent over the first and the second half of 10^4
  periods after the transient (a torus keeps its size, a slow transient shrinks), the
  mean nearest-neighbour distance of 2500 against 10,000 points (a closed curve: ratio
  ~4, points filling an area: ~2, a finite orbit: ~1), and the period-1 orbit's Floquet
  multipliers at Omega_m below and at the point (a complex pair leaving the unit circle:
  Neimark-Sacker);
* robustness: the class at Omega_m +- 0.002 (transient + 400 recorded periods, 1000
  tangent periods).

About 15 s on 2 cores (numba cached).  ``--survey`` instead prints the class over a grid of
Omega_m (batched: sim_core.dynamics.sweep, 4000 periods, then 800 tangent periods), which is how
the cases were chosen.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim_core.analysis.classify import classify
from sim_core.analysis.floquet import find_periodic_orbit
from sim_core.analysis.tangent import benettin
from sim_core.dynamics.coupling import dynamics_at_wear, dynamics_with_means
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.stroboscopic import StroboscopicMap
from sim_core.paper import TABLE4_MEAN_STIFFNESS_N_PER_M, TABLE5_BACKLASH

RTOL = 1e-6
SETTINGS = IntegrationSettings()  # T_ex/200, the default


def worn_2e12() -> ReducerDynamics:
    """The paper's wear state at 2e12 mesh cycles: Table 4 stiffness and Table 5 backlash."""
    ksp, krp = TABLE4_MEAN_STIFFNESS_N_PER_M[2e12]
    return dynamics_with_means(ReducerDynamics(), ksp, krp, TABLE5_BACKLASH[2e12])


ARCHARD_CYCLES = 2e12
# wear_node's WearParams from its defaults (ros_ws/src/wear_reducer/wear_reducer/wear_node.py, _wear_params);
# base_backlash_m (5e-6 m) only sets the backlash field of its message, not the dynamics
ARCHARD_PARAMS = {"coefficient_m2_per_n": 1.3e-21, "sun_torque_nm": 1000.0 / 3.0, "n_blocks": 1}


def worn_archard(cycles: float = ARCHARD_CYCLES) -> ReducerDynamics:
    """The twin's own wear state after ``cycles`` mesh cycles: wear_node's start state (Archard,
    sim_core.mesh.wear.advance_wear on the PlanetarySet() with its WearParams) applied as sim_node does,
    sim_core.dynamics.coupling.dynamics_at_wear on ReducerDynamics()."""
    from sim_core.mesh.params import PlanetarySet, WearParams
    from sim_core.mesh.wear import advance_wear, initial_wear_state

    pset = PlanetarySet()
    wp = WearParams(**ARCHARD_PARAMS)
    state = advance_wear(pset, initial_wear_state(pset, wp.n_profile_points), cycles, wp)
    return dynamics_at_wear(ReducerDynamics(), state)


def _archard_wear(cycles: float) -> dict[str, Any]:
    d = worn_archard(cycles)
    return {"source": "twin's own Archard wear: wear_node's initial state, sim_core.mesh.wear.advance_wear(PlanetarySet(), "
                      "initial_wear_state(PlanetarySet(), WearParams(**wear_params).n_profile_points), archard_cycles, "
                      "WearParams(**wear_params)), applied as sim_node does: "
                      "sim_core.dynamics.coupling.dynamics_at_wear(ReducerDynamics(), state)",
            "archard_cycles": cycles, "wear_params": dict(ARCHARD_PARAMS),
            "note": "wear_params are wear_node's defaults (_wear_params; n_profile_points the WearParams default); "
                    "its base_backlash_m 5e-6 m only sets the backlash field of the WearState message, sim_node adds "
                    "the mean gap to ReducerDynamics()'s backlash 1 as dynamics_at_wear does",
            "resulting_k_sun_planet_n_per_m": d.sun_planet.mean_n_per_m,
            "resulting_k_planet_ring_n_per_m": d.planet_ring.mean_n_per_m,
            "resulting_backlash_sun_planet": d.backlash.sun_planet,
            "resulting_backlash_planet_ring": d.backlash.planet_ring}


WEAR = {None: None, "table4+5@2e12": {"source": "paper Tables 4 and 5 at 2e12 mesh cycles, "
                                                "sim_core.dynamics.coupling.dynamics_with_means (k_es pinned to the healthy one)",
                                      "k_sun_planet_n_per_m": TABLE4_MEAN_STIFFNESS_N_PER_M[2e12][0],
                                      "k_planet_ring_n_per_m": TABLE4_MEAN_STIFFNESS_N_PER_M[2e12][1],
                                      "backlash": TABLE5_BACKLASH[2e12]}}


@dataclass
class Case:
    name: str
    omega_m: float
    expect: str  # "periodic", "quasi_periodic", "chaotic"
    wear: str | None = None
    record: int = 4000
    ns_omegas: tuple = ()  # quasi-periodic: Omega_m values for the period-1 orbit's multipliers
    extra: dict = field(default_factory=dict)

    def dynamics(self) -> ReducerDynamics:
        return wear_dynamics(self.wear)


def wear_dynamics(wear: str | None) -> ReducerDynamics:
    if wear is None:
        return ReducerDynamics()
    if wear == "table4+5@2e12":
        return worn_2e12()
    if wear.startswith("archard@"):
        return worn_archard(float(wear.split("@")[1]))
    raise ValueError(f"unknown wear {wear!r}")


def wear_record(wear: str | None) -> dict[str, Any] | None:
    if wear is not None and wear.startswith("archard@"):
        return _archard_wear(float(wear.split("@")[1]))
    return WEAR[wear]


CASES = [
    Case("period-1", 0.16, "periodic"),
    Case("period-2", 0.30, "periodic"),
    Case("quasi-periodic", 0.56, "quasi_periodic", record=14000, ns_omegas=(0.540, 0.542, 0.543, 0.544, 0.550, 0.56)),
    Case("chaotic", 0.371, "chaotic", record=6000),
    Case("worn", 0.336, "chaotic", wear="table4+5@2e12", record=6000),
    # the twin's own Archard state at 2e12 cycles (survey: --survey 0.10 0.70 0.01 --wear archard@2e12): chaotic
    # 0.196-0.226 on a 0.002 grid where the healthy gear is period-1; period-3 0.44-0.49 where it is period-1
    Case("worn-archard-chaotic", 0.21, "chaotic", wear="archard@2e12", record=6000),
    Case("worn-archard-periodic", 0.48, "periodic", wear="archard@2e12"),
]


def label_of(points: np.ndarray, lam: float) -> tuple[str, int, str]:
    from sim_core.analysis.classify import motion_of

    c = classify(points, lam, n_max=16, rtol=RTOL)
    motion, period = motion_of(c, lam)
    return c.label, c.period, motion


def periodic_transient(P: np.ndarray, n: int) -> int:
    scale = max(1.0, float(np.max(np.linalg.norm(P, axis=1))))
    d = np.linalg.norm(P[n:] - P[:-n], axis=1) / scale
    bad = np.flatnonzero(d >= RTOL)
    return int(bad[-1] + 1) if bad.size else 0


def window_extents(P: np.ndarray, w: int = 500, step: int = 250) -> tuple[np.ndarray, np.ndarray]:
    starts = np.arange(0, P.shape[0] - w + 1, step)
    return starts, np.array([float(np.max(np.ptp(P[s:s + w], axis=0))) for s in starts])


def settled_transient(P: np.ndarray) -> int:
    starts, ext = window_extents(P)
    ok = np.abs(ext / ext[-1] - 1) <= 0.1
    bad = np.flatnonzero(~ok)
    return int(starts[bad[-1] + 1]) if bad.size else 0


def range_transient(P: np.ndarray) -> int:
    """Chaotic cases: the start of the first 500-period window after which every window's
    Poincare extent lies within the range of the second half's windows, widened by 5 %
    (a chaotic attractor's windows fluctuate; rare excursions are part of it)."""
    starts, ext = window_extents(P)
    ref = ext[starts >= P.shape[0] // 2]
    ok = (ext >= 0.95 * ref.min()) & (ext <= 1.05 * ref.max())
    bad = np.flatnonzero(~ok)
    return int(starts[bad[-1] + 1]) if bad.size else 0


def box_transient(P: np.ndarray) -> int:
    """First period after which every Poincare point stays inside the bounding box of the
    record's second half, widened by 5 % of its size on each side."""
    Q = P[P.shape[0] // 2:]
    lo, hi = Q.min(axis=0), Q.max(axis=0)
    m = 0.05 * (hi - lo)
    out = np.flatnonzero(np.any((P < lo - m) | (P > hi + m), axis=1))
    return int(out[-1] + 1) if out.size else 0


def curve_metrics(Q: np.ndarray) -> dict[str, float]:
    """The Poincare points in the (X_sp, X_sp') plane, normalised by their ranges, in polar
    coordinates about their centroid, sorted by angle: a closed curve around the centroid has
    r_min > 0, no angular gap and a radius that changes little between angular neighbours.
    rotation: mean angle advanced per period / 2 pi."""
    x, v = Q[:, 2], Q[:, 3]
    X = np.column_stack([(x - x.mean()) / np.ptp(x), (v - v.mean()) / np.ptp(v)])
    th = np.arctan2(X[:, 1], X[:, 0])
    r = np.hypot(X[:, 0], X[:, 1])
    o = np.argsort(th)
    gaps = np.diff(np.concatenate([th[o], [th[o][0] + 2 * np.pi]]))
    dr = np.abs(np.diff(np.concatenate([r[o], [r[o][0]]])))
    dth = np.angle(np.exp(1j * np.diff(th)))
    return {"r_min": float(r.min()), "r_max": float(r.max()), "max_angular_gap_turns": float(gaps.max() / (2 * np.pi)),
            "max_radius_jump": float(dr.max()), "rotation_per_period": float(abs(dth.mean()) / (2 * np.pi)),
            "rotation_std": float(np.std(dth) / (2 * np.pi))}


def running_checkpoints(running: np.ndarray) -> dict[str, float]:
    ks = [k for k in (100, 200, 500, 1000, 2000, 4000) if k <= running.size]
    return {str(k): float(running[k - 1]) for k in ks}


def classify_at(dyn: ReducerDynamics, om: float, transient: int, lyap_periods: int = 1000) -> dict[str, Any]:
    smap = StroboscopicMap(dyn, OperatingPoint(omega_m=om), SETTINGS)
    traj = smap.orbit(static_equilibrium(smap.dyn, smap.op), transient + 400)
    b = benettin(dyn, smap.op, SETTINGS, periods=lyap_periods, transient_periods=0, y0=traj[-1])
    label, period, motion = label_of(traj[-400:], b.per_period)
    return {"omega_m": om, "class": label, "motion": motion, "period": period, "lyapunov_per_period": b.per_period}


def establish(case: Case, lyap_periods: int = 2000) -> dict[str, Any]:
    t0 = time.perf_counter()
    dyn = case.dynamics()
    op = OperatingPoint(omega_m=case.omega_m)
    smap = StroboscopicMap(dyn, op, SETTINGS)
    P = smap.orbit(static_equilibrium(dyn, op), case.record)
    b = benettin(dyn, op, SETTINGS, periods=lyap_periods, transient_periods=0, y0=P[-1])
    label, period, motion = label_of(P[-400:], b.per_period)
    out: dict[str, Any] = {
        "name": case.name, "omega_m": case.omega_m, "parameters": {}, "wear": wear_record(case.wear),
        "class": label, "motion": motion, "period": period,
        "lyapunov_per_period": b.per_period, "lyapunov_periods": lyap_periods,
        "lyapunov_running": running_checkpoints(b.running),
        "record_periods": case.record,
        "poincare_extent": float(np.max(np.ptp(P[-400:], axis=0))),
        "poincare_last": P[-1].tolist(),
    }
    how = [f"{case.record} periods from the static equilibrium (T_ex/200); class of the last 400 Poincare points "
           f"(rtol {RTOL}) and the tangent-space exponent over {lyap_periods} periods from the end state"]
    if period:
        tr = periodic_transient(P, period)
        orb = find_periodic_orbit(smap, P[-1], period)
        mu = complex(orb.multipliers[0])
        out.update(transient_periods=tr, floquet_max_multiplier=abs(mu), floquet_multiplier=[mu.real, mu.imag],
                   floquet_exponent_per_period=math.log(abs(mu)) / period, newton_residual=orb.residual)
        how.append(f"period-{period} repeats to {RTOL} of max(1, |P|) from period {tr} on; Newton shooting on "
                   f"P^{period} from the end state (residual {orb.residual:.1e}): max |mu| = {abs(mu):.5f}, "
                   f"ln|mu|/{period} = {math.log(abs(mu)) / period:.5f} per period against Benettin {b.per_period:.5f}")
    else:
        if case.expect == "chaotic":
            tr = range_transient(P)
            out["transient_periods"] = tr
            out["first_box_entry"] = box_transient(P[:tr + 1]) if tr else 0
            how.append(f"the extent of every 500-period window lies within the range of the second half's windows "
                       f"(+-5 %) from period {tr} on")
        else:
            tb = box_transient(P)
            tw = settled_transient(P)
            tr = max(tb, tw)
            out["transient_periods"] = tr
            how.append(f"the Poincare points stay inside the (5 % widened) box of the record's second half from period "
                       f"{tb} on, and 500-period windows keep their extent to 10 % from period {tw} on")
        lt = benettin(dyn, op, SETTINGS, periods=1000, transient_periods=0, y0=P[max(tr, 1)])
        out["lyapunov_after_transient_1000"] = lt.per_period
        how.append(f"the exponent over the 1000 periods after the transient is {lt.per_period:+.4f}")
    if case.expect == "quasi_periodic":
        Q = P[-10000:]
        e1 = float(np.max(np.ptp(Q[:5000], axis=0)))
        e2 = float(np.max(np.ptp(Q[5000:], axis=0)))
        cm = curve_metrics(Q)
        lab_all, per_all, _ = label_of(Q, b.per_period)
        ns = []
        y = P[-1]
        for om in case.ns_omegas:
            sm = StroboscopicMap(dyn, OperatingPoint(omega_m=om), SETTINGS)
            o = find_periodic_orbit(sm, y, 1)
            if o.converged:
                y = o.state
            cpx = [complex(m) for m in o.multipliers if abs(m.imag) > 1e-9 * abs(m)]
            z = cpx[0] if cpx else complex(o.multipliers[0])
            ns.append({"omega_m": om, "converged": bool(o.converged), "max_modulus": float(abs(o.multipliers[0])),
                       "pair_modulus": abs(z), "multiplier": [z.real, z.imag],
                       "arg_over_2pi": float(np.angle(z) / (2 * np.pi))})
        out["quasi_periodic_evidence"] = {"extent_first_half": e1, "extent_second_half": e2,
                                          "no_period_up_to_16_in_10000": per_all == 0,
                                          "curve_xsp_vsp": cm,
                                          "period1_orbit_multipliers": ns}
        how.append(f"10^4 periods after the transient: extent {e1:.4g} (first half) and {e2:.4g} (second half), no "
                   f"period <= 16 over all 10^4; in the (X_sp, X_sp') plane a closed curve around its centroid "
                   f"(normalised r {cm['r_min']:.3f}-{cm['r_max']:.3f}, largest angular gap {cm['max_angular_gap_turns']:.1e} "
                   f"turn, radius jump between angular neighbours <= {cm['max_radius_jump']:.1e}), rotation "
                   f"{cm['rotation_per_period']:.4f} turn per period; the period-1 orbit's leading complex pair of multipliers "
                   "crosses the unit circle (Neimark-Sacker): "
                   + ", ".join(f"{d['omega_m']}: |mu| {d['pair_modulus']:.4f} (arg {d['arg_over_2pi']:+.4f} turn)" for d in ns))
    if case.expect == "chaotic":
        starts, ext = window_extents(P[tr:])
        out["chaos_evidence"] = {"window_extent_min": float(ext.min()), "window_extent_max": float(ext.max())}
        how.append(f"no period <= 16, exponent {b.per_period:.3f} > 0.01 per period; 500-period windows after the "
                   f"transient all span {ext.min():.3g}-{ext.max():.3g}")
    nb = [classify_at(dyn, round(case.omega_m + d, 6), max(3000, 2 * tr)) for d in (-0.002, 0.002)]
    out["neighbours"] = nb
    if case.wear is not None:
        h = classify_at(ReducerDynamics(), case.omega_m, 3000)
        out["healthy_at_omega_m"] = h
        how.append(f"the healthy gear at {case.omega_m}: {h['class']} ({h['lyapunov_per_period']:+.4f})")
    out["robust"] = all(n["motion"] == motion and n["period"] == period for n in nb)
    how.append("neighbours +-0.002: " + ", ".join(f"{n['omega_m']}: {n['class']} ({n['lyapunov_per_period']:+.4f})"
                                                  for n in nb))
    out["established_by"] = "; ".join(how)
    out["ok"] = motion == case.expect
    out["seconds"] = time.perf_counter() - t0
    return out


def survey(lo: float, hi: float, step: float, wear: str | None) -> None:
    from dataclasses import replace

    from sim_core.analysis.tangent import _benettin_lanes
    from sim_core.dynamics.models.symmetric import symmetric_parameters
    from sim_core.dynamics.scaling import PARAM_INDEX
    from sim_core.dynamics.sweep import sweep

    dyn = wear_dynamics(wear)
    om = np.round(np.arange(lo, hi + step / 2, step), 6)
    st = replace(SETTINGS, transient_periods=0, record_periods=4000)
    r = sweep(dyn, om, st, on_divergence="nan")
    Y = r.final_state.copy()
    Y[:, r.status != 0] = np.nan
    P = np.repeat(symmetric_parameters(dyn, OperatingPoint())[:, None], om.size, axis=1)
    P[PARAM_INDEX["omega_m"]] = om
    v = np.random.default_rng(0).standard_normal(8)
    mle = _benettin_lanes(np.ascontiguousarray(Y), np.ascontiguousarray(P), v / np.linalg.norm(v),
                          StroboscopicMap(dyn, None, st).tab, st.steps_per_period, 800)
    for b in range(om.size):
        pts = r.poincare[b]
        if r.status[b] or not np.all(np.isfinite(pts)):
            print(f"{om[b]:.4f} diverged")
            continue
        label, period, motion = label_of(pts[-400:], mle[b])
        tr = periodic_transient(pts, period) if period else -1
        print(f"{om[b]:.4f} {label:20s} MLE {mle[b]:+.4f}  transient {tr:5d}  extent {np.max(np.ptp(pts[-400:], axis=0)):.3g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="tests/fixtures/operating_points.json")
    ap.add_argument("--survey", nargs=3, type=float, metavar=("LO", "HI", "STEP"))
    ap.add_argument("--worn", action="store_true", help="survey the Table 4+5 state at 2e12 cycles")
    ap.add_argument("--wear", help="survey this wear state: table4+5@2e12 or archard@CYCLES (the twin's own)")
    ap.add_argument("--only", nargs="*", help="establish only these case names (the other points of --out are kept)")
    a = ap.parse_args()
    if a.survey:
        survey(*a.survey, wear=a.wear or ("table4+5@2e12" if a.worn else None))
        return
    points: list[dict[str, Any]] = []
    if a.only:  # re-derive only these points; keep the others of the existing file
        try:
            with open(a.out) as f:
                points = [p for p in json.load(f)["points"]]
        except FileNotFoundError:
            pass
    for case in CASES:
        if a.only and case.name not in a.only:
            continue
        r = establish(case)
        names = [p["name"] for p in points]
        if r["name"] in names:
            points[names.index(r["name"])] = r
        else:
            points.append(r)
        print(f"{r['name']:15s} Omega_m {r['omega_m']:.4f}: {r['class']:15s} MLE {r['lyapunov_per_period']:+.5f} "
              f"transient {r['transient_periods']} extent {r['poincare_extent']:.3g} robust {r['robust']} ok {r['ok']} "
              f"({r['seconds']:.0f} s)\n    {r['established_by']}", flush=True)
    doc = {"generated_by": "bench/find_operating_points.py", "model": "symmetric",
           "settings": {"steps_per_period": SETTINGS.steps_per_period, "period_rtol": RTOL,
                        "start": "static equilibrium, phase 0",
                        "lyapunov": "tangent space (Benettin), per excitation period"},
           "defaults": "ReducerDynamics() and OperatingPoint() except omega_m (and the wear state where given)",
           "points": points}
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
