"""Calibration of the published chaotic exponent against the tangent space (issue #20, item 7).

The model-free exponent of a chaotic window is still low after the Hermite resampling
(docs/analysis.md, "The bias of the model-free exponent in chaos"): its nearest neighbours
lie at a few per cent of the attractor's size, where the divergence grows more slowly than
the infinitesimal exponent (a finite-size effect).  This bench measures the ratio truth /
estimate window by window on a calibration set of chaotic operating points that excludes the
evaluation (Omega_m = 0.371 healthy, 0.21 with the twin's Archard wear at 2e12 cycles, and
the main job's wear story at 0.215 from healthy to 2e12 cycles), and prints the
:class:`sim_core.analysis.live.ExponentCalibration` it gives:

* truth per point: the tangent-space exponent (:func:`sim_core.analysis.tangent.benettin`,
  2000 periods after 1000 of transient from the static equilibrium), integrated apart from
  the windows;
* windows: streamed as tests/unit/live_windows.py streams them (the twin's ~18 samples per
  period, windows of 500 periods, the analysis node's window_verdict and hysteresis), from
  start states moved by a relative 1e-9 (seeded: trajectories as unrelated as two
  machines'), after 1000 periods of transient;
* per window published chaotic: r = ln(truth / estimate) and w, the relative half-width of the
  estimators' own interval; the calibration (:class:`sim_core.analysis.live.ExponentCalibration`)
  is the median of r (the correction factor exp(median)) and the (1 - level) / 2 and
  (1 + level) / 2 quantiles of z = (r - median) / w (level 0.99: a main job has only 6-7
  chaotic windows, and all of them are to be covered), pooled over the points with equal
  weight per window.

    .venv/bin/python bench/calibrate_mle.py --trajectories 4 --json logs/mle_calibration.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "unit"))
from live_windows import start_state_of, stream_windows  # noqa: E402
from operating_points import POINTS, _archard, dynamics_of  # noqa: E402

from sim_core.analysis.tangent import benettin  # noqa: E402
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics  # noqa: E402

_ARCHARD = POINTS["worn-archard-chaotic"]["wear"]


def _tables(_: None = None) -> ReducerDynamics:
    """The paper's Tables 4+5 wear at 2e12 cycles (the "worn" reference point's dynamics)."""
    return dynamics_of(POINTS["worn"])


def _archard_at(cycles: float) -> ReducerDynamics:
    return _archard(dict(_ARCHARD, archard_cycles=cycles))


# Chaotic points of a tangent-space sweep (Omega_m 0.15-0.61 in steps of 0.01, healthy, the
# twin's Archard wear at 1e12, 1.5e12, 2e12 cycles and Tables 4+5), minus the evaluation's
# neighbourhood: Omega_m 0.36-0.38 healthy, 0.20-0.22 with Archard wear (the main job
# passes through 1.5e12 cycles there).
CALIBRATION = (
    ("Archard 2e12, 0.34", lambda: _archard_at(2e12), 0.34),
    ("Archard 1.5e12, 0.35", lambda: _archard_at(1.5e12), 0.35),
    ("Archard 1e12, 0.36", lambda: _archard_at(1e12), 0.36),
    ("Archard 1e12, 0.37", lambda: _archard_at(1e12), 0.37),
    ("Tables 4+5, 0.19", _tables, 0.19),
    ("Tables 4+5, 0.22", _tables, 0.22),
    ("Tables 4+5, 0.336", _tables, 0.336),
    ("Tables 4+5, 0.35", _tables, 0.35),
)


def point_windows(dyn: ReducerDynamics, omega_m: float, seed: int,
                  windows: int) -> list[tuple[float, float, float]]:
    """(estimate, low, high) [per period] of the windows published chaotic of one trajectory."""
    out = []
    for r, (motion, _) in stream_windows(dyn, omega_m, windows, 1000, y0=start_state_of(dyn, omega_m, seed)):
        m = r.mle
        if motion == "chaotic" and m is not None and m.value > 0:  # m.period: the excitation period
            out.append((m.value * m.period, min(m.ci[0], m.value) * m.period, max(m.ci[1], m.value) * m.period))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trajectories", type=int, default=4)
    ap.add_argument("--windows", type=int, default=8, help="windows per trajectory")
    ap.add_argument("--level", type=float, default=0.99, help="the two-sided level of the range (0.99)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    if not 0.5 < a.level < 1.0:
        raise SystemExit(f"--level = {a.level} is invalid: allowed (0.5, 1)")
    q = (1.0 - a.level) / 2
    rows, per_point = [], {}
    for label, make, om in CALIBRATION:
        t0 = time.time()
        dyn = make()
        truth = benettin(dyn, OperatingPoint(om), periods=2000, transient_periods=1000).per_period
        if not truth > 0.05:
            raise SystemExit(f"{label}: tangent-space exponent {truth:+.3f} per period: not chaotic, drop the point")
        w = [e for seed in range(a.trajectories) for e in point_windows(dyn, om, seed, a.windows)]
        if len(w) < a.windows:  # the trajectories settled on a coexisting regular orbit
            print(f"{label:22s} truth {truth:.3f}  only {len(w)} windows published chaotic: point left out", flush=True)
            continue
        v = np.array([e[0] for e in w])
        r = np.log(truth / v)
        half = np.array([(hi - lo) / (2 * e) for e, lo, hi in w])
        raw_cov = float(np.mean([lo <= truth <= hi for _, lo, hi in w]))
        per_point[label] = {"omega_m": om, "truth_per_period": truth, "windows": len(w),
                            "median_estimate_per_period": float(np.median([e[0] for e in w])),
                            "median_log_ratio": float(np.median(r)), "raw_coverage": raw_cov}
        rows.extend(zip(r.tolist(), half.tolist()))
        print(f"{label:22s} truth {truth:.3f}  windows {len(w):3d}  median estimate "
              f"{per_point[label]['median_estimate_per_period']:.3f}  ln(truth/estimate) median {np.median(r):+.3f} "
              f"[{np.quantile(r, 0.025):+.3f}, {np.quantile(r, 0.975):+.3f}]  raw interval covers {raw_cov:.2f}  "
              f"({time.time() - t0:.0f} s)", flush=True)
    R, W = np.array(rows).T
    mu = float(np.median(R))
    Z = (R - mu) / W
    cal = {"factor": math.exp(mu), "z_low": float(np.quantile(Z, q)), "z_high": float(np.quantile(Z, 1.0 - q)),
           "level": a.level, "windows": int(R.size), "points": len(per_point), "trajectories": a.trajectories,
           "log_ratio_sd": float(R.std(ddof=1)), "median_half_width": float(np.median(W)),
           "ratio_range": [math.exp(np.quantile(R, q)), math.exp(np.quantile(R, 1.0 - q))]}
    print(f"pooled over {R.size} windows of {len(per_point)} points: truth / estimate median {cal['factor']:.3f} "
          f"(ln sd {cal['log_ratio_sd']:.3f}; {100 * a.level:g} % range x{cal['ratio_range'][0]:.3f} to "
          f"x{cal['ratio_range'][1]:.3f}); the estimators' interval: median relative half-width "
          f"{cal['median_half_width']:.3f}; z = (ln ratio - median) / half-width: {100 * a.level:g} % range "
          f"[{cal['z_low']:+.3f}, {cal['z_high']:+.3f}]")
    print(f"ExponentCalibration(factor={cal['factor']:.3f}, z_low={cal['z_low']:.3f}, z_high={cal['z_high']:.3f}, "
          f"level={a.level:g}, source=\"bench/calibrate_mle.py, {R.size} windows of {len(per_point)} chaotic points\")")
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps({"calibration": cal, "points": per_point}, indent=1))


if __name__ == "__main__":
    main()
