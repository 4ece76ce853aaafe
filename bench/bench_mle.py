"""CPU time per call of rosenstein, kantz and estimate_mle on a 16,000-sample series.

Run:  PYTHONPATH=. .venv/bin/python bench/bench_mle.py [--samples 16000] [--repeat 5]
The series is the 1-DOF gear pair with backlash of the reference tests, 32 samples per
excitation period (the live node's window: ~500 periods).  Process CPU time (the budget
is a share of one core), best of ``repeat`` after a warm-up call that compiles numba.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "unit"))

from reference_systems import GEAR, _flow  # noqa: E402

from sim_core.analysis.kantz import kantz  # noqa: E402
from sim_core.analysis.lyapunov import rosenstein  # noqa: E402
from sim_core.analysis.lyapunov_estimate import estimate_mle  # noqa: E402


def cpu(fn: Callable[[], Any], repeat: int) -> float:
    fn()
    best = math.inf
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=16000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    om = GEAR[3]
    h = 2 * math.pi / om / 256
    x, lam = _flow(3, np.zeros(3), np.array(GEAR, float), h, 256 * 200, a.samples, 8, 10)
    dt = 8 * h
    x = x + 0.01 * np.std(x) * np.random.default_rng(0).standard_normal(x.size)
    print(f"gear pair, {x.size} samples, dt = {dt:.4f}, tangent-space lambda = {lam:.4f} per unit time")
    rows = [("rosenstein", lambda: rosenstein(x, dt)),
            ("rosenstein(blocks=8)", lambda: rosenstein(x, dt, blocks=8)),
            ("kantz", lambda: kantz(x, dt)),
            ("kantz(blocks=8)", lambda: kantz(x, dt, blocks=8)),
            ("estimate_mle", lambda: estimate_mle(x, dt))]
    e = estimate_mle(x, dt)
    print(f"rosenstein {e.rosenstein:.4f}  kantz {e.kantz:.4f}  ci {e.ci[0]:.4f}..{e.ci[1]:.4f}  chaotic {e.chaotic}")
    # Budget: one call per 1000 periods at 14,000 periods per second = 14 calls/s in half a core.
    budget = 0.5 / 14.0
    for name, fn in rows:
        t = cpu(fn, a.repeat)
        print(f"{name:22s} {1e3 * t:8.1f} ms CPU   ({t / budget:5.2f} x the 36 ms budget)")


if __name__ == "__main__":
    main()
