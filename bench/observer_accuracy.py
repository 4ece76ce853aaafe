"""How well the wear observer (sim_core.monitoring.observer) tells the clearance, shown honestly (issue #15 item 4).

Run:  python bench/observer_accuracy.py [--seeds 30] [--quick] [--json logs/observer_accuracy.json]

1. **Accuracy.** Runs of the active reversal test (sim_core.monitoring.active_reversal: 20 N m at 0.5 Hz,
   8 cycles, at standstill) whose wear state is hidden from the observer: healthy and held
   Archard states at 2e10, 2e11 and 2e12 mesh cycles (the paper's calibration, sim_core.mesh.wear,
   applied by sim_core.dynamics.coupling.dynamics_at_wear: worn stiffness and clearance), on the paper's
   model and on the drive line, ``--seeds`` noise seeds each, the default sensors; and plants that
   differ from the nominal one the observer's settings assume (inertias, shaft and mesh stiffness
   and damping off by +-10 %; a quarter as many seeds).  Per run: the error of the estimate
   against the true b_sp + b_rp, whether the 90 % interval holds it, the interval's width against
   the truth.  Every run has its own noise seed (runs that share one share their noise, and
   their coverage is then not that of independent trials), so the coverage's binomial standard
   error is honest; each plant is simulated once and its true signals read by the sensors of
   every seed (sim_core.monitoring.sensors.SensorBank on the recorded chunks: what run_reversal_test does,
   to the bit).
2. **Sensitivity.** The error against the resolver's resolution (10-16 bit), its noise and the
   torque estimate's noise, on the drive line, to say where the method stops working.

The observer uses no model of the plant beyond the ratio and R_s (its fit absorbs every
compliance), so a mismatched plant tests its assumptions (quasi-statics, linear compliance),
not a tuned model.  docs/observer.md quotes the output.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from sim_core.dynamics.coupling import dynamics_at_wear
from sim_core.dynamics.models import DRIVELINE
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
from sim_core.dynamics.stepper import Stepper
from sim_core.mesh.wear import advance_wear, initial_wear_state
from sim_core.monitoring.active_reversal import ReversalTest, reversal_schedule
from sim_core.monitoring.observer import ObserverSettings, estimate_wear
from sim_core.monitoring.sensors import (
    ResolverSpec,
    SensorBank,
    SensorSamples,
    SensorSpec,
    TorqueEstimateSpec,
)
from sim_core.vehicle.schedule_run import run_schedule

STATES = (0.0, 2e10, 2e11, 2e12)


def worn(dyn: ReducerDynamics, cycles: float) -> ReducerDynamics:
    if cycles == 0:
        return dyn
    st = advance_wear(dyn.pset, initial_wear_state(dyn.pset), cycles)
    return dynamics_at_wear(dyn, st)


_KEYS = ("time_s", "motor_angle_rad", "motor_speed_rad_s", "wheel_angle_rad", "wheel_speed_rad_s", "motor_torque_nm")
# (plant id, model, test) -> (the plant, kept alive so that its id stays its own; chunks; wall time)
_truth_cache: dict[tuple[int, str, ReversalTest], tuple[ReducerDynamics, list, float]] = {}


def truth_signals(dyn: ReducerDynamics, model, test: ReversalTest) -> tuple[list, float]:
    """The run's true drive signals (the chunks run_reversal_test's sensors read) and the
    simulation's wall time, once per plant."""
    key = (id(dyn), str(model), test)
    if key not in _truth_cache:
        t0 = time.perf_counter()
        st = Stepper(dyn, OperatingPoint(0.01, 0.0, 0.0), model=model)
        chunks: list = []
        run_schedule(st, reversal_schedule(test), decimation=2, on_chunk=lambda c: chunks.append(c.signals))
        _truth_cache[key] = (dyn, chunks, time.perf_counter() - t0)
    return _truth_cache[key][1:]


def one(dyn: ReducerDynamics, model, spec: SensorSpec, test: ReversalTest, label: str) -> dict:
    truth = (dyn.backlash.sun_planet + dyn.backlash.planet_ring) * dyn.displacement_scale_m
    chunks, sim_s = truth_signals(dyn, model, test)
    bank = SensorBank(spec)
    out = [bank.measure(c) for c in chunks]
    S = SensorSamples(*(np.concatenate([getattr(o, k) for o in out]) for k in _KEYS))
    t1 = time.perf_counter()
    est = estimate_wear(S, ObserverSettings(healthy_backlash_sum_m=2 * dyn.displacement_scale_m))
    t2 = time.perf_counter()
    lo, hi = est.interval_m
    return {"label": label, "truth_m": truth, "estimate_m": est.backlash_sum_m, "interval_m": [lo, hi],
            "error": (est.backlash_sum_m - truth) / truth, "covered": bool(lo <= truth <= hi),
            "width": (hi - lo) / truth, "reversals": est.reversals, "observable": est.observable,
            "reason": est.reason, "samples": len(S), "sensor_s": float(S.time_s[-1] - S.time_s[0]) if len(S) else 0.0,
            "simulate_s": sim_s, "estimate_s": t2 - t1}


def mismatched(dyn: ReducerDynamics, which: str, f: float) -> ReducerDynamics:
    if which == "inertias":
        i = dyn.inertias
        return replace(dyn, inertias=replace(i, motor_kg_m2=i.motor_kg_m2 * f, wheel_kg_m2=i.wheel_kg_m2 * f))
    if which == "shafts":
        s = dyn.shafts
        return replace(dyn, shafts=replace(s, k_ms_nm_per_rad=s.k_ms_nm_per_rad * f, k_cw_nm_per_rad=s.k_cw_nm_per_rad * f))
    if which == "mesh stiffness":
        return replace(dyn, sun_planet=dyn.sun_planet.scaled(dyn.sun_planet.mean_n_per_m * f),
                       planet_ring=dyn.planet_ring.scaled(dyn.planet_ring.mean_n_per_m * f))
    if which == "damping":
        return replace(dyn, damping_ratio=dyn.damping_ratio * f)
    raise ValueError(which)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30, help="noise seeds per nominal case (a quarter per plant)")
    ap.add_argument("--quick", action="store_true", help="fewer runs (a smoke test)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    base = ReducerDynamics()
    test = ReversalTest()
    seeds = range(2 if a.quick else a.seeds)
    counter = iter(range(10 ** 6))

    def next_seed() -> int:  # every run its own noise
        return next(counter)

    runs: list[dict] = []
    states = {c: worn(base, c) for c in (STATES[:2] if a.quick else STATES)}
    for c, dyn in states.items():
        for mname, model in (("paper", "symmetric"), ("drive line", DRIVELINE)):
            for s in seeds:
                s = next_seed()
                r = one(dyn, model, SensorSpec(seed=s), test, f"{mname}, {c:.0e} cycles, seed {s}")
                r.update(cycles=c, model=mname, seed=s, plant="nominal")
                runs.append(r)
                print(f"{r['label']:38s} truth {r['truth_m'] * 1e6:7.3f} um  est {r['estimate_m'] * 1e6:7.3f} "
                      f"[{r['interval_m'][0] * 1e6:7.3f}, {r['interval_m'][1] * 1e6:7.3f}]  err {100 * r['error']:+6.2f} %  "
                      f"{'in ' if r['covered'] else 'OUT'}  width {100 * r['width']:5.1f} %", flush=True)
    for which in ("inertias", "shafts", "mesh stiffness", "damping"):
        for f in (0.9, 1.1):
            dyn = mismatched(states[2e12 if 2e12 in states else 0.0], which, f)
            for _ in range(max(2, len(seeds) // 4)):
                s = next_seed()
                r = one(dyn, DRIVELINE, SensorSpec(seed=s), test, f"drive line, {which} x {f}, seed {s}")
                r.update(cycles=2e12, model="drive line", seed=s, plant=f"{which} x {f}")
                runs.append(r)
                print(f"{r['label']:38s} err {100 * r['error']:+6.2f} %  {'in ' if r['covered'] else 'OUT'}  "
                      f"width {100 * r['width']:5.1f} %", flush=True)
    err = np.array([r["error"] for r in runs])
    cov = np.array([r["covered"] for r in runs])
    wid = np.array([r["width"] for r in runs])
    p = float(np.mean(cov))
    summary = {"runs": len(runs), "max_abs_error": float(np.max(np.abs(err))),
               "coverage_standard_error": float(np.sqrt(p * (1 - p) / len(runs))),
               "rms_error": float(np.sqrt(np.mean(err ** 2))),
               "within_10_percent": float(np.mean(np.abs(err) <= 0.10)), "coverage": float(np.mean(cov)),
               "max_width": float(np.max(wid)), "median_width": float(np.median(wid)),
               "estimate_s_median": float(np.median([r["estimate_s"] for r in runs])),
               "sensor_seconds_per_run": float(np.median([r["sensor_s"] for r in runs]))}
    print(f"\n{summary['runs']} runs: |error| max {100 * summary['max_abs_error']:.1f} %, "
          f"rms {100 * summary['rms_error']:.1f} %, "
          f"{100 * summary['within_10_percent']:.0f} % within 10 %; 90 % interval holds the truth in "
          f"{int(cov.sum())} ({100 * summary['coverage']:.1f} +- {100 * summary['coverage_standard_error']:.1f} %); "
          f"width median {100 * summary['median_width']:.1f} %, max "
          f"{100 * summary['max_width']:.1f} %; estimate {summary['estimate_s_median'] * 1e3:.0f} ms for "
          f"{summary['sensor_seconds_per_run']:.1f} s of signals "
          f"(real time x {summary['sensor_seconds_per_run'] / summary['estimate_s_median']:.0f})")
    print("\nby case: mean error, its spread over the seeds, coverage, median width")
    cases: dict[str, list[dict]] = {}
    for r in runs:
        cases.setdefault(f"{r['model']}, {r['cycles']:.0e}" if r["plant"] == "nominal" else r["plant"], []).append(r)
    for name, rs in cases.items():
        e = np.array([r["error"] for r in rs])
        print(f"  {name:22s} {100 * e.mean():+5.1f} % +- {100 * e.std(ddof=1):3.1f} %  "
              f"{sum(r['covered'] for r in rs):2d}/{len(rs):2d}  {100 * np.median([r['width'] for r in rs]):4.1f} %")
    sens = []
    dyn = states[0.0]
    variants = [("resolver 10 bit", SensorSpec(resolver=ResolverSpec(bits=10))),
                ("resolver 12 bit (default)", SensorSpec()),
                ("resolver 14 bit", SensorSpec(resolver=ResolverSpec(bits=14))),
                ("resolver 16 bit", SensorSpec(resolver=ResolverSpec(bits=16))),
                ("resolver noise 2 LSB", SensorSpec(resolver=ResolverSpec(noise_lsb=2.0))),
                ("resolver noise 8 LSB", SensorSpec(resolver=ResolverSpec(noise_lsb=8.0))),
                ("torque noise 1 N m", SensorSpec(torque=TorqueEstimateSpec(noise_nm=1.0))),
                ("torque noise 3 N m", SensorSpec(torque=TorqueEstimateSpec(noise_nm=3.0))),
                ("torque gain error 10 %", SensorSpec(torque=TorqueEstimateSpec(gain_error=0.10)))]
    if a.quick:
        variants = variants[:2]
    print()
    for name, spec in variants:
        rs = [one(dyn, DRIVELINE, replace(spec, seed=20 + s), test, name) for s in range(2 if a.quick else 3)]
        e = np.array([r["error"] for r in rs])
        w = np.array([r["width"] for r in rs])
        sens.append({"variant": name, "errors": e.tolist(), "widths": w.tolist(), "covered": [r["covered"] for r in rs]})
        print(f"{name:28s} error {', '.join(f'{100 * x:+.1f}' for x in e)} %   width {', '.join(f'{100 * x:.0f}' for x in w)} %",
              flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"summary": summary, "runs": runs, "sensitivity": sens}, fh, indent=1)


if __name__ == "__main__":
    main()
