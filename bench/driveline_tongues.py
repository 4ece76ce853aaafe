"""Where the lowest mode and its instability tongues lie with a vehicle's drive line (issue #14
item 4): Floquet multipliers of the linear time-varying system (b = 0, E = 0) over 2-130 km/h,
for the paper's constant-torque boundaries and for the drive line (sim_core.dynamics.driveline_equations) with
each motor control mode.  A finding, not a target: nothing here is tuned.

Run:  python bench/driveline_tongues.py [--radius 0.31045] [--json logs/driveline_tongues.json]

Two bands, each with RK4 steps enough for h w_max <= 1.04 (the twin's step bound):
2-14 km/h at T_ex/3200 and 14-130 km/h at T_ex/400, a coarse grid refined by
:func:`sim_core.analysis.parametric.instability_tongues` (around unstable points, local
maxima and the mean system's resonance conditions).  docs/model.md ("The drive line")
quotes the output.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from sim_core.analysis.parametric import instability_tongues
from sim_core.dynamics.driveline_equations import DriveLine
from sim_core.dynamics.models import DriveLineModel
from sim_core.dynamics.models.symmetric import mean_frequencies
from sim_core.dynamics.params import ReducerDynamics
from sim_core.dynamics.scaling import scales

BANDS = ((2.0, 14.0, 3200, 0.0005), (14.0, 130.0, 400, 0.002))


def kmh_per_omega(radius_m: float) -> float:
    return scales(ReducerDynamics()).carrier_speed_rad_s(1.0) * radius_m * 3.6


def scan(model: DriveLineModel | None, radius_m: float) -> dict:
    k = kmh_per_omega(radius_m)
    dyn = ReducerDynamics()
    out: dict = {"tongues": [], "evaluations": 0}
    for lo, hi, steps, coarse in BANDS:
        grid = np.round(np.arange(lo / k, hi / k + 0.5 * coarse, coarse), 10)
        res = instability_tongues(grid, dyn, steps_per_period=steps, refine_step=min(1e-4, coarse / 4), model=model)
        out["evaluations"] += res.evaluations
        for t in res.tongues:
            d = t.as_dict()
            d.update(lower_kmh=t.lower * k, upper_kmh=t.upper * k, steps_per_period=steps)
            out["tongues"].append(d)
        top = res.coarse.max_modulus
        out.setdefault("coarse_max_modulus", []).append(float(top.max()))
    w = mean_frequencies(dyn) if model is None else model.natural_frequencies(dyn, 0.15)
    out["natural_frequencies_hz"] = (w * scales(dyn).omega_d / (2 * np.pi)).tolist()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--radius", type=float, default=DriveLine().rolling_radius_m, help="rolling radius [m]")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    dl = replace(DriveLine(), rolling_radius_m=a.radius)
    cases: dict[str, DriveLineModel | None] = {"paper (constant torques, one rigid wheel)": None}
    for mode in ("ideal", "torque", "speed"):
        cases[f"drive line, motor {mode}"] = DriveLineModel(replace(dl, motor_control=mode))
    cases["drive line, motor torque, rigid tyre (belt on the hub: k_sw x 1e4)"] = DriveLineModel(
        replace(dl, sidewall_stiffness_nm_per_rad=dl.sidewall_stiffness_nm_per_rad * 1e4))
    result = {}
    for name, model in cases.items():
        t0 = time.perf_counter()
        r = scan(model, a.radius)
        r["seconds"] = time.perf_counter() - t0
        result[name] = r
        f = ", ".join(f"{v:.1f}" for v in r["natural_frequencies_hz"])
        print(f"\n{name}: natural frequencies [Hz] {f}  ({r['evaluations']} monodromies, {r['seconds']:.1f} s)")
        if not r["tongues"]:
            print("  no instability tongue in 2-130 km/h")
        for t in r["tongues"]:
            print(f"  tongue {t['lower_kmh']:7.2f}-{t['upper_kmh']:7.2f} km/h (Omega_m {t['lower']:.5f}-{t['upper']:.5f}), "
                  f"max |lambda| {t['peak_modulus']:.4f}, {t['kind']}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
