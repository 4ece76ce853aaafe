"""What the wear observer reads when the planets are worn unequally (issue #15: plants that differ
from the observer's model; docs/observer.md, "Unequal wear over the planets").

Run:  python bench/observer_unequal_wear.py [--seeds 3] [--quick] [--json logs/observer_unequal_wear.json]

The active reversal test (sim_core.monitoring.active_reversal: 20 N m at 0.5 Hz, 8 cycles, at standstill) on
the general model (N independent planets, sim_core.dynamics.models.general) with per-planet wear states
(sim_core.dynamics.params.PlanetMesh: each planet's own worn stiffness series and half
clearances), from the paper's Archard calibration held at c mesh cycles (sim_core.mesh.wear,
sim_core.dynamics.coupling.dynamics_at_wear, as bench/observer_accuracy.py):

* ``uniform``: every planet at c (the reference: one clearance, the observer's model);
* ``one worn``: planet 1 at c, the others healthy;
* ``one healthy``: planet 1 healthy, the others at c;
* ``spread``: planet j at c j / (N - 1) (a linear spread, healthy to c).

Per run: the estimate of b_sp + b_rp against the min, mean and max over the planets of their
B_j = b_sp,j + b_rp,j, whether the 90 % interval holds the mean (and the min), and the
quasi-static prediction: the observer's fit (D = a + c T + L/2 sgn T on |T| >= half the peak)
applied to the static load sharing of planets in parallel, planet j carrying (S - B_j)+ / c_j
(c_j its mesh compliance at the frozen phase) -- the estimate is the intercept of S(T) over the
fit's torques, i.e. the compliance-weighted mean clearance of the planets that carry load
there.  Also the torque at which each planet starts to carry load, and (section 2) larger test
amplitudes, the fit's lower torque (half the amplitude) beyond every planet's engagement torque.

The load-sharing check (sim_core.monitoring.observer_checks: a knee in D(T), the compliance dropping inside
the fitted torque range): its verdict per run; (section 3) amplitudes chosen so that a planet
engages inside the fitted range [A/2, A], with the default sensors and a 16-bit resolver, its
detection rate; (section 4, ``--fa-seeds``) its false-alarm rate on equal planets: the cases of
bench/observer_accuracy.py (healthy and uniformly worn, paper model and drive line, plants with
+-10 % parameter errors), every run its own noise seed, at the default test with the default
sensors and at 240 N m with a 16-bit resolver (where the check has power), with binomial bounds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sim_core.dynamics.coupling import dynamics_at_wear
from sim_core.dynamics.models import DRIVELINE, GENERAL
from sim_core.dynamics.params import PlanetMesh, ReducerDynamics
from sim_core.dynamics.scaling import scales
from sim_core.mesh.wear import advance_wear, initial_wear_state
from sim_core.monitoring.active_reversal import ReversalTest, run_reversal_test
from sim_core.monitoring.observer import ObserverSettings, estimate_wear
from sim_core.monitoring.sensors import ResolverSpec, SensorBank, SensorSamples, SensorSpec

sys.path.insert(0, str(Path(__file__).resolve().parent))
import observer_accuracy as acc  # noqa: E402  (its cases and its once-per-plant truth signals)

CYCLES = (2e10, 6e10, 2e11, 2e12)
CASES = ("uniform", "one worn", "one healthy", "spread")


def planet_at(base: ReducerDynamics, cycles: float) -> PlanetMesh:
    """A planet whose meshes are worn for ``cycles`` mesh cycles (healthy at 0)."""
    if cycles == 0:
        return PlanetMesh()
    w = dynamics_at_wear(base, advance_wear(base.pset, initial_wear_state(base.pset), cycles))
    return PlanetMesh(sun_planet=w.sun_planet, planet_ring=w.planet_ring, backlash_sun=w.backlash.sun_planet,
                      backlash_ring=w.backlash.planet_ring)


def case_cycles(case: str, c: float, n: int) -> list[float]:
    if case == "uniform":
        return [c] * n
    if case == "one worn":
        return [c] + [0.0] * (n - 1)
    if case == "one healthy":
        return [0.0] + [c] * (n - 1)
    if case == "spread":
        return [c * j / (n - 1) for j in range(n)]
    raise ValueError(case)


def load_sharing(dyn: ReducerDynamics) -> tuple[np.ndarray, np.ndarray]:
    """(B_j, c_j) dimensionless: each planet's b_sp + b_rp and mesh compliance k_ref (1/k_sp + 1/k_rp)
    at the frozen phase of the test (the table's row 0: the Stepper stands at phase 0)."""
    pm = dyn.planet_meshes()
    B = np.array([m["backlash_sun"] + m["backlash_ring"] for m in pm])
    row = GENERAL.tables(dyn, 8)[0]
    return B, 1.0 / row[0] + 1.0 / row[1]


def static_s(B: np.ndarray, c: np.ndarray, F: float) -> float:
    """S with sum_j (S - B_j)+ / c_j = F (F >= 0 the sun's line force / (k_ref b_d)): piecewise linear."""
    o = np.argsort(B)
    Bs, cs = B[o], c[o]
    for m in range(1, B.size + 1):  # the m planets of smallest clearance carry the load
        w = 1.0 / cs[:m]
        s = (F + np.sum(w * Bs[:m])) / np.sum(w)
        if m == B.size or s <= Bs[m]:
            return float(s)
    raise AssertionError


def engage_torque_nm(dyn: ReducerDynamics, B: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The motor torque at which each planet starts to carry load (the others' line force at S = B_j)."""
    sc = scales(dyn)
    F = np.array([np.sum(np.clip(b - B, 0, None) / c) for b in B])
    return F * sc.R_s * sc.k_ref * sc.b_d


def predicted_sum(dyn: ReducerDynamics, B: np.ndarray, c: np.ndarray, test: ReversalTest,
                  fraction: float = 0.5) -> float:
    """b_sp + b_rp [m] the observer's fit gives on the quasi-static curve: S(T) = c T + beta fitted by
    least squares over T = A sin(theta), |sin| >= fraction, theta uniform (the samples of a sine;
    a, c' and the shafts' compliance drop out by symmetry / are linear); beta b_d."""
    sc = scales(dyn)
    th = np.linspace(np.arcsin(fraction), np.pi - np.arcsin(fraction), 2001)
    T = test.amplitude_nm * np.sin(th)
    S = np.array([static_s(B, c, t / (sc.R_s * sc.k_ref * sc.b_d)) for t in T])
    beta = np.polyfit(T, S, 1)[1]
    return float(beta * sc.b_d)


def one(base: ReducerDynamics, case: str, c: float, seed: int, test: ReversalTest) -> dict:
    """One reversal test on the planets of ``case`` at ``c`` cycles and its estimate."""
    n = base.pset.n_planets
    cyc = case_cycles(case, c, n)
    cache: dict[float, PlanetMesh] = {}
    dyn = replace(base, planets=tuple(cache.setdefault(x, planet_at(base, x)) for x in cyc))
    b_d = base.displacement_scale_m
    B, cj = load_sharing(dyn)
    t0 = time.perf_counter()
    S = run_reversal_test(dyn, GENERAL, test, SensorSpec(seed=seed))
    t1 = time.perf_counter()
    est = estimate_wear(S, ObserverSettings(healthy_backlash_sum_m=2 * b_d))
    t2 = time.perf_counter()
    lo, hi = est.interval_m
    Bm = B * b_d
    mn, mean, mx = float(Bm.min()), float(Bm.mean()), float(Bm.max())
    e = est.backlash_sum_m
    return {"case": case, "cycles": c, "seed": seed, "planet_cycles": cyc, "B_m": Bm.tolist(),
            "min_m": mn, "mean_m": mean, "max_m": mx, "estimate_m": e, "interval_m": [lo, hi],
            "predicted_m": predicted_sum(dyn, B, cj, test), "engage_torque_nm": engage_torque_nm(dyn, B, cj).tolist(),
            "covers_mean": bool(lo <= mean <= hi), "covers_min": bool(lo <= mn <= hi),
            "position": (e - mn) / (mx - mn) if mx > mn else float("nan"),  # 0: the min, 1: the max
            "compliance_rad_per_nm": est.compliance_rad_per_nm, "residual_rad": est.residual_rad,
            "observable": est.observable, "simulate_s": t1 - t0, "estimate_s": t2 - t1,
            "sensor_s": float(S.time_s[-1] - S.time_s[0]) if len(S) else 0.0, **check(est)}


def one_knee(base: ReducerDynamics, case: str, c: float, amp: float, spec: SensorSpec) -> dict:
    """Section 3: one test at ``amp`` with the sensors ``spec``."""
    n = base.pset.n_planets
    cyc = case_cycles(case, c, n)
    cache: dict[float, PlanetMesh] = {}
    dyn = replace(base, planets=tuple(cache.setdefault(x, planet_at(base, x)) for x in cyc))
    B, cj = load_sharing(dyn)
    S = run_reversal_test(dyn, GENERAL, ReversalTest(amplitude_nm=amp), spec)
    est = estimate_wear(S, ObserverSettings(healthy_backlash_sum_m=2 * base.displacement_scale_m))
    return {"case": case, "cycles": c, "amplitude_nm": amp, "seed": spec.seed, "B_m": (B * base.displacement_scale_m).tolist(),
            "mean_m": float(B.mean() * base.displacement_scale_m), "estimate_m": est.backlash_sum_m,
            "engage_torque_nm": engage_torque_nm(dyn, B, cj).tolist(), **check(est)}


def check(est) -> dict:
    """The load-sharing check's fields of an estimate."""
    return {k: getattr(est, k) for k in ("load_sharing", "stiffening", "stiffening_t", "stiffening_p",
                                         "detectable_stiffening", "knee_torque_nm", "advice")}


def verdict(r: dict) -> str:
    return (f"{r['load_sharing']:7s} stiff {100 * r['stiffening']:+7.1f} % t {r['stiffening_t']:+6.2f} "
            f"det {100 * r['detectable_stiffening']:6.1f} % knee {r['knee_torque_nm']:5.1f}")


def binomial(k: int, n: int) -> str:
    """k of n, the rate with its standard error and the 95 % Clopper-Pearson interval."""
    from scipy.stats import beta

    p = k / n
    lo = float(beta.ppf(0.025, k, n - k + 1)) if k > 0 else 0.0
    hi = float(beta.ppf(0.975, k + 1, n - k)) if k < n else 1.0
    return f"{k}/{n} = {100 * p:.1f} % +- {100 * (p * (1 - p) / n) ** 0.5:.1f} % (95 %: {100 * lo:.1f}-{100 * hi:.1f} %)"


def one_plant(dyn: ReducerDynamics, model, spec: SensorSpec, test: ReversalTest) -> dict:
    """An equal-planet plant of bench/observer_accuracy.py, its simulation shared by the seeds."""
    chunks, _ = acc.truth_signals(dyn, model, test)
    bank = SensorBank(spec)
    out = [bank.measure(c) for c in chunks]
    S = SensorSamples(*(np.concatenate([getattr(o, k) for o in out]) for k in acc._KEYS))
    est = estimate_wear(S, ObserverSettings(healthy_backlash_sum_m=2 * dyn.displacement_scale_m))
    return {"observable": est.observable, **check(est)}


def false_alarms(n_seeds: int, quick: bool) -> dict:
    """Section 4: the check on equal planets (the accuracy study's plants), every run its own seed."""
    base = ReducerDynamics()
    states = {c: acc.worn(base, c) for c in ((0.0, 2e12) if quick else acc.STATES)}
    plants: list[tuple[str, ReducerDynamics, object]] = []
    for c, dyn in states.items():
        for mname, model in (("paper", "symmetric"), ("drive line", DRIVELINE)):
            plants.append((f"{mname}, {c:.0e}", dyn, model))
    for which in ("inertias", "shafts", "mesh stiffness", "damping"):
        for f in (0.9, 1.1):
            plants.append((f"drive line, {which} x {f}", acc.mismatched(states[max(states)], which, f), DRIVELINE))
    if quick:
        plants = plants[:5]
    seed = iter(range(10 ** 6))
    out: dict = {}
    for label, test, spec0 in (("default test and sensors", ReversalTest(), SensorSpec()),
                               ("240 N m, 16-bit resolver", ReversalTest(amplitude_nm=240.0),
                                SensorSpec(resolver=ResolverSpec(bits=16)))):
        runs = []
        for name, dyn, model in plants:
            for _ in range(n_seeds):
                s = 100000 + next(seed)
                r = one_plant(dyn, model, replace(spec0, seed=s), test)
                r.update(plant=name, seed=s)
                runs.append(r)
            rs = [r for r in runs if r["plant"] == name]
            st = np.array([r["stiffening_t"] for r in rs])
            print(f"  {label:26s} {name:30s} " + " ".join(f"{v} {sum(r['load_sharing'] == v for r in rs):2d}"
                                                        for v in ("unequal", "linear", "unknown")) +
                  f"   t mean {st.mean():+5.2f} sd {st.std(ddof=1) if st.size > 1 else 0.0:4.2f}  det median "
                  f"{100 * np.median([r['detectable_stiffening'] for r in rs]):6.2f} %", flush=True)
        n = len(runs)
        k = sum(r["load_sharing"] == "unequal" for r in runs)
        k1 = sum(r["stiffening_p"] < 0.01 for r in runs)
        k5 = sum(r["stiffening_p"] < 0.05 for r in runs)
        dl = [r for r in runs if r["plant"].startswith("drive line")]
        print(f"{label}: false alarms ('unequal') {binomial(k, n)}; the test alone (p < 0.01, any size) "
              f"{binomial(k1, n)}; p < 0.05 {binomial(k5, n)}; drive line "
              f"{binomial(sum(r['load_sharing'] == 'unequal' for r in dl), len(dl))}; "
              f"verdicts linear {sum(r['load_sharing'] == 'linear' for r in runs)}, unknown "
              f"{sum(r['load_sharing'] == 'unknown' for r in runs)}", flush=True)
        out[label] = {"runs": runs, "false_alarms": k, "n": n, "p_below_0.01": k1, "p_below_0.05": k5}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="fewer runs (a smoke test)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--knee-seeds", type=int, default=5, help="seeds per case of section 3")
    ap.add_argument("--fa-seeds", type=int, default=30, help="seeds per plant of section 4 (0: skip)")
    a = ap.parse_args()
    base = ReducerDynamics()
    test = ReversalTest()
    seeds = range(1 if a.quick else a.seeds)
    cycles = CYCLES[-2:] if a.quick else CYCLES
    runs: list[dict] = []
    t_all = time.perf_counter()
    print(f"{'case':12s} {'cycles':>7s}  B_j [um]              min    mean   max  | est [um] (90 %)           pred   "
          f"pos  mean? engage T_j [N m]")
    for c in cycles:
        for case in CASES:
            for s in seeds:
                r = one(base, case, c, s, test)
                runs.append(r)
                u = 1e6
                print(f"{case:12s} {c:7.0e}  {' '.join(f'{x * u:5.2f}' for x in r['B_m']):18s}  {r['min_m'] * u:5.2f} "
                      f"{r['mean_m'] * u:5.2f} {r['max_m'] * u:5.2f} | {r['estimate_m'] * u:6.3f} "
                      f"[{r['interval_m'][0] * u:6.3f}, {r['interval_m'][1] * u:6.3f}] {r['predicted_m'] * u:6.3f} "
                      f"{r['position']:5.2f}  {'in ' if r['covers_mean'] else 'OUT'}  "
                      f"{' '.join(f'{x:5.1f}' for x in r['engage_torque_nm'])}  {verdict(r)}  ({r['simulate_s']:.2f} s)",
                      flush=True)
    print("\nlarger test amplitudes (0.5 Hz, 8 cycles): the fit's torques beyond every planet's engagement")
    big: list[dict] = []
    for c, amp in ((2e11, 60.0), (2e12, 400.0)):
        for case in ("one worn", "spread"):
            for s in list(seeds)[:2]:
                r = one(base, case, c, s, replace(test, amplitude_nm=amp))
                r["amplitude_nm"] = amp
                big.append(r)
                u = 1e6
                print(f"{case:12s} {c:7.0e} {amp:5.0f} N m  min {r['min_m'] * u:5.2f} mean {r['mean_m'] * u:5.2f} "
                      f"max {r['max_m'] * u:5.2f} | est {r['estimate_m'] * u:6.3f} [{r['interval_m'][0] * u:6.3f}, "
                      f"{r['interval_m'][1] * u:6.3f}] pred {r['predicted_m'] * u:6.3f}  pos {r['position']:5.2f}  "
                      f"{'in ' if r['covers_mean'] else 'OUT'}  {verdict(r)}", flush=True)
    print("\nthe load-sharing check with a planet engaging inside the fitted range [A/2, A] (0.5 Hz, 8 cycles)")
    knee: list[dict] = []
    knee_cases = ((2e12, "one worn", 240.0), (2e12, "spread", 160.0), (2e12, "one healthy", 120.0),
                  (2e11, "one worn", 30.0), (2e12, "uniform", 240.0), (2e12, "uniform", 120.0))
    for c, case, amp in knee_cases[::3] if a.quick else knee_cases:
        for res in ("default", "16 bit"):
            for s in range(1 if a.quick else a.knee_seeds):
                spec = SensorSpec(seed=500 + s) if res == "default" else SensorSpec(seed=500 + s, resolver=ResolverSpec(bits=16))
                r = one_knee(base, case, c, amp, spec)
                r.update(resolver=res)
                knee.append(r)
                print(f"{case:12s} {c:7.0e} {amp:5.0f} N m {res:8s} T_j {' '.join(f'{x:5.1f}' for x in r['engage_torque_nm'])}"
                      f"  est {r['estimate_m'] * 1e6:6.3f} (mean {r['mean_m'] * 1e6:5.2f})  {verdict(r)}", flush=True)
    for res in ("default", "16 bit"):
        un = [r for r in knee if r["resolver"] == res and r["case"] != "uniform"]
        eq = [r for r in knee if r["resolver"] == res and r["case"] == "uniform"]
        if un:
            print(f"  {res} resolver: flagged 'unequal' in {binomial(sum(r['load_sharing'] == 'unequal' for r in un), len(un))} "
                  f"of the unequal runs, {sum(r['load_sharing'] == 'unequal' for r in eq)}/{len(eq)} of the uniform ones")
    fa = false_alarms(a.fa_seeds, a.quick) if a.fa_seeds > 0 else {}
    wall = time.perf_counter() - t_all
    # the fit's compliance c: the loaded planets show in it (mesh part 1 / (R_s^2 sum_loaded k_j));
    # against every uniform run's (the seeds scatter it by about 10 %)
    ref = float(np.mean([r["compliance_rad_per_nm"] for r in runs if r["case"] == "uniform"]))
    print(f"\nthe fit's compliance c / {ref:.3e} rad/N m (the mean of the uniform runs), mean and spread over seeds:")
    for c in cycles:
        cols = []
        for case in CASES:
            v = np.array([r["compliance_rad_per_nm"] for r in runs if r["cycles"] == c and r["case"] == case]) / ref
            cols.append(f"{case} {v.mean():5.2f} +- {v.std():4.2f}")
        print(f"{c:7.0e}  " + "  ".join(cols))
    uneq = [r for r in runs if r["case"] != "uniform"]
    summary = {
        "runs": len(runs) + len(big), "wall_s": wall,
        "simulate_s_median": float(np.median([r["simulate_s"] for r in runs])),
        "estimate_s_median": float(np.median([r["estimate_s"] for r in runs])),
        "sensor_seconds_per_run": float(np.median([r["sensor_s"] for r in runs])),
        "uniform_max_abs_error": float(max(abs(r["estimate_m"] / r["mean_m"] - 1) for r in runs
                                           if r["case"] == "uniform")),
        "unequal_coverage_of_mean": float(np.mean([r["covers_mean"] for r in uneq])),
        "unequal_coverage_of_min": float(np.mean([r["covers_min"] for r in uneq])),
        "max_abs_error_vs_prediction_m": float(max(abs(r["estimate_m"] - r["predicted_m"]) for r in runs)),
        "default_test_flagged_unequal": int(sum(r["load_sharing"] == "unequal" for r in uneq)),
        "default_test_unequal_runs": len(uneq),
        "default_test_verdicts": {v: int(sum(r["load_sharing"] == v for r in runs)) for v in ("unequal", "linear", "unknown")},
    }
    print(f"\nthe check at the default test: 'unequal' in {summary['default_test_flagged_unequal']} of "
          f"{len(uneq)} unequal runs; verdicts over all {len(runs)}: {summary['default_test_verdicts']}; median "
          f"detectable slope drop {100 * np.median([r['detectable_stiffening'] for r in runs]):.0f} %")
    n_fa = sum(len(v["runs"]) for v in fa.values())
    print(f"\n{len(runs) + len(big)} runs (and {len(knee)} + {n_fa} of the check's sections) in {wall:.0f} s "
          f"(simulation {summary['simulate_s_median']:.2f} s, estimate "
          f"{summary['estimate_s_median'] * 1e3:.0f} ms per run of {summary['sensor_seconds_per_run']:.1f} s of signals); "
          f"uniform wear: |error| <= {100 * summary['uniform_max_abs_error']:.1f} %; unequal wear: the 90 % interval "
          f"holds the mean clearance in {100 * summary['unequal_coverage_of_mean']:.0f} % of runs, the min in "
          f"{100 * summary['unequal_coverage_of_min']:.0f} %; |estimate - quasi-static prediction| <= "
          f"{summary['max_abs_error_vs_prediction_m'] * 1e9:.0f} nm")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"summary": summary, "runs": runs, "larger_amplitudes": big, "knee_inside": knee,
                       "false_alarms": fa}, fh, indent=1)


if __name__ == "__main__":
    main()
