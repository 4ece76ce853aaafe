"""Instability tongues of the linear time-varying system (b = 0, E = 0) over Omega_m.

Run:  python bench/parametric_tongues.py [--lo 0.05 --hi 2.5 --coarse 0.01 --refine 1e-4]
                                          [--steps 400] [--exhaustive] [--json logs/parametric_tongues.json]

Prints every tongue of :func:`sim_core.analysis.parametric.instability_tongues` (coarse
scan, refined around unstable points, local maxima and resonance conditions) and, with
--exhaustive, checks it against a plain scan of the whole range at the fine step
(about 10 s for 0.05-2.5 at 1e-4 on 2 cores).  docs/model.md, "Parametric instability",
quotes the output.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sim_core.analysis.parametric import floquet_scan, instability_tongues
from sim_core.dynamics.models.symmetric import mean_frequencies


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lo", type=float, default=0.05)
    ap.add_argument("--hi", type=float, default=2.5)
    ap.add_argument("--coarse", type=float, default=0.01)
    ap.add_argument("--refine", type=float, default=1e-4)
    ap.add_argument("--steps", type=int, default=400, help="RK4 steps per excitation period (default 400)")
    ap.add_argument("--exhaustive", action="store_true", help="also scan the whole range at the fine step")
    ap.add_argument("--json", default=None, help="write the result to this JSON file")
    a = ap.parse_args()
    grid = np.round(np.arange(a.lo, a.hi + 0.5 * a.coarse, a.coarse), 10)
    t0 = time.perf_counter()
    res = instability_tongues(grid, steps_per_period=a.steps, refine_step=a.refine)
    dt = time.perf_counter() - t0
    out = res.as_dict()
    out["mean_frequencies"] = mean_frequencies().tolist()
    out["seconds"] = dt
    print(f"mean-system frequencies w_i / w_d: {np.round(mean_frequencies(), 5).tolist()}")
    print(f"{len(res.tongues)} tongue(s) over [{a.lo}, {a.hi}] (coarse {a.coarse}, refined {a.refine}, "
          f"T_ex/{a.steps}; {res.evaluations} monodromies, {dt:.1f} s):")
    print(f"{'lower':>10} {'upper':>10} {'width':>9} {'peak at':>9} {'max|lam|':>9}  kind")
    for t in res.tongues:
        print(f"{t.lower:10.6f} {t.upper:10.6f} {t.width:9.6f} {t.peak_omega_m:9.4f} {t.peak_modulus:9.5f}  {t.kind}")
    if a.exhaustive:
        fine = np.round(np.arange(a.lo, a.hi + 0.5 * a.refine, a.refine), 10)
        t0 = time.perf_counter()
        sc = floquet_scan(fine, steps_per_period=a.steps)
        uns = sc.unstable
        idx = np.flatnonzero(np.diff(np.concatenate([[0], uns.astype(np.int8), [0]])))
        runs = [(float(fine[s]), float(fine[e - 1]), float(sc.max_modulus[s:e].max())) for s, e in zip(idx[::2], idx[1::2])]
        missed = [r for r in runs if not any(t.lower - a.refine <= r[0] and r[1] <= t.upper + a.refine for t in res.tongues)]
        print(f"exhaustive scan, {fine.size} points ({time.perf_counter() - t0:.1f} s): {len(runs)} unstable run(s) "
              f"{[(round(r[0], 4), round(r[1], 4), round(r[2], 4)) for r in runs]}; missed by the refinement: {missed}")
        out["exhaustive"] = {"points": int(fine.size), "runs": [{"first": r[0], "last": r[1], "peak": r[2]} for r in runs],
                             "missed": [list(r) for r in missed]}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
        print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
