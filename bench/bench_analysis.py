"""CPU cost of the analysis node's whole estimate of one window, at the twin's default cadence.

Run:  .venv/bin/python bench/bench_analysis.py [--repeat 5] [--rtf 10]

The window is what the node gets in the main job (scenario wear-story): 500 excitation
periods of the sun-planet displacement at 25 kHz (decimation 11 of 200 RK4 steps per period,
~18 samples per period) and their Poincare points, streamed from the model at each reference
operating point (tests/fixtures/operating_points.json: worst case included).  The estimate is
sim_core.analysis.live.window_verdict: phase-locked resampling, Rosenstein and Kantz with
their block intervals, the verdict (period, trend, 0-1 test).  Process CPU time, best of
``repeat`` after a warm-up.  The budget: at the default cadence (one window per wear block of
1 s simulated, whatever the mesh frequency) and a real-time factor ``rtf``, at most half a core:
CPU seconds per simulated second x rtf <= 0.5.

Old against new (issue #20, item 7): each window is also estimated as before the chaotic
exponent's fix (cubic spline of the displacement alone, local slopes over one Theiler window:
``WindowSettings(slope_window_periods=0)`` without ``dxdt``), and the ratio new / old of the
exponents' and the whole window's CPU time is printed per point.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "unit"))

from bench_mle import cpu  # noqa: E402  (process CPU time, best of repeat after a warm-up)
from operating_points import POINTS, dynamics_of  # noqa: E402

from sim_core.analysis.live import WindowSettings, phase_locked, window_verdict  # noqa: E402
from sim_core.analysis.lyapunov_estimate import estimate_mle  # noqa: E402
from sim_core.analysis.verdict import assess_motion  # noqa: E402
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint  # noqa: E402
from sim_core.dynamics.stepper import Stepper  # noqa: E402


def coords(s):
    return np.c_[s.sun_planet_m[:, 0], s.sun_planet_m_s[:, 0], s.planet_ring_m[:, 0], s.planet_ring_m_s[:, 0],
                 s.shaft_rad, s.shaft_rad_s]


def measure(name: str, p: dict, cfg: WindowSettings, repeat: int, window_periods: int = 500) -> dict:
    """CPU time of one window's estimate and of its parts at reference point ``p``, now and as
    before item 7 (``old_``: no velocity, one-Theiler-window local slopes)."""
    st = Stepper(dynamics_of(p), OperatingPoint(p["omega_m"]), IntegrationSettings())
    T = 2 * math.pi / st.scales.mesh_frequency_rad_s(p["omega_m"])
    st.advance_periods(max(1000, 2 * p["transient_periods"]), 11)
    c = st.advance_periods(window_periods, 11)
    s = c.samples
    t, x, P, pt = s.t_s, s.sun_planet_m[:, 0], coords(c.poincare), c.poincare.t_s
    scale = 0.5 * np.ptp(coords(s), axis=0)
    v = s.sun_planet_m_s[:, 0]
    old = WindowSettings(slope_window_periods=0)
    xs, dts = phase_locked(t, x, T, pt[0], cfg.samples_per_period, dxdt=v)
    xo, _ = phase_locked(t, x, T, pt[0], cfg.samples_per_period)
    sw = int(round(cfg.slope_window_periods * T / dts)) or None
    r = window_verdict(t, x, T, P, pt, scale, settings=cfg, dxdt=v)
    return {"point": name, "class": r.verdict.label, "samples": r.samples,
            "resample_s": cpu(lambda: phase_locked(t, x, T, pt[0], cfg.samples_per_period, dxdt=v), repeat),
            "exponents_s": cpu(lambda: estimate_mle(xs, dts, cfg.dimension, period=T,
                                                    references=cfg.kantz_references, slope_window=sw), repeat),
            "verdict_s": cpu(lambda: assess_motion(P, r.verdict.exponent, scale=scale), repeat),
            "window_s": cpu(lambda: window_verdict(t, x, T, P, pt, scale, settings=cfg, dxdt=v), repeat),
            "old_exponents_s": cpu(lambda: estimate_mle(xo, dts, old.dimension, period=T,
                                                        references=old.kantz_references), repeat),
            "old_window_s": cpu(lambda: window_verdict(t, x, T, P, pt, scale, settings=old), repeat)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rtf", type=float, default=10.0)
    ap.add_argument("--window-periods", type=int, default=500)
    ap.add_argument("--every-s", type=float, default=1.0, help="simulated seconds between windows (the wear "
                    "block of the default scenario: wear_update_s)")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    cfg = WindowSettings()
    rows = []
    print(f"window {a.window_periods} periods every {a.every_s:g} s simulated; budget: CPU-s per simulated s "
          f"x RTF {a.rtf:g} <= 0.5")
    print(f"{'point':22s} {'class':14s} {'samples':>7s} {'resample':>9s} {'exponents':>9s} {'verdict':>8s} "
          f"{'window':>8s} {'CPU/sim-s':>9s} {'x RTF':>6s}  met  {'exponents new/old':>17s} {'window new/old':>14s}")
    for name, p in POINTS.items():
        row = measure(name, p, cfg, a.repeat, a.window_periods)
        load = row["window_s"] / a.every_s
        row.update(cpu_per_sim_s=load, cores_at_rtf=load * a.rtf)
        rows.append(row)
        print(f"{name:22s} {row['class']:14s} {row['samples']:7d} {row['resample_s'] * 1e3:7.1f}ms "
              f"{row['exponents_s'] * 1e3:7.1f}ms {row['verdict_s'] * 1e3:6.1f}ms {row['window_s'] * 1e3:6.1f}ms "
              f"{load:9.4f} {load * a.rtf:6.3f}  {'yes' if load * a.rtf <= 0.5 else 'NO ':3s}  "
              f"{row['exponents_s'] / row['old_exponents_s']:17.2f} {row['window_s'] / row['old_window_s']:14.2f}")
    tot = {k: sum(r[k] for r in rows) for k in ("exponents_s", "old_exponents_s", "window_s", "old_window_s")}
    print(f"all points: exponents new / old {tot['exponents_s'] / tot['old_exponents_s']:.2f}, whole window "
          f"new / old {tot['window_s'] / tot['old_window_s']:.2f}")
    worst = max(rows, key=lambda r: r["cores_at_rtf"])
    print(f"worst case: {worst['point']} {worst['window_s'] * 1e3:.1f} ms per window = {worst['cores_at_rtf']:.3f} "
          f"cores at RTF {a.rtf:g} (budget 0.5)")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
