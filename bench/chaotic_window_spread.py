"""The live verdict's windows-alone agreement at the chaotic reference points, over many
trajectories (issue #20, item 1).

A chaotic trajectory differs from CPU to CPU (numba compiles for the host; numpy's SIMD
dispatch differs), so a test of chaotic windows must hold for any of them.  Here the spread is
measured over trajectories started from the static equilibrium moved by 1e-9 (relative,
seeded): after the transient they are as unrelated as two machines' trajectories.  Each run:
20 windows of 500 periods, as tests/unit/test_live_verdict.py cuts them.  Prints, per point, the
windows-alone and the published agreement of every trajectory, and their distribution; and the
coverage of the published exponent (issue #20, item 7): of the windows published chaotic, how
many have an interval (sim_core.analysis.live.published_exponent) that holds the point's
tangent-space exponent (tests/fixtures/operating_points.json).

    .venv/bin/python bench/chaotic_window_spread.py --trajectories 24 --json logs/chaotic_spread.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "unit"))
from live_windows import WINDOWS, live_windows, start_state  # noqa: E402
from operating_points import POINTS  # noqa: E402

from sim_core.analysis.live import published_exponent  # noqa: E402


def windows(point: dict, y0: np.ndarray) -> list[tuple[tuple[str, int], tuple[str, int], bool | None]]:
    """(windows-alone class, published class, whether the published interval holds the truth:
    None unless published chaotic) of the test's live windows after its transient."""
    out = []
    for r, pub in live_windows(point, y0=y0):
        covered = None
        if pub[0] == "chaotic" and r.mle is not None:
            e = published_exponent(r, r.mle.period, pub[0])
            covered = bool(e.low * r.mle.period <= point["lyapunov_per_period"] <= e.high * r.mle.period)
        out.append(((r.verdict.motion, r.verdict.period if r.verdict.motion == "periodic" else 0), pub, covered))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trajectories", type=int, default=24)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--points", nargs="+", default=["chaotic", "worn-archard-chaotic"])
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    result = {}
    for name in a.points:
        p = POINTS[name]
        truth = (p["motion"], p["period"] if p["motion"] == "periodic" else 0)
        alone, published, covered, chaotic = [], [], [], []
        for seed in range(a.first_seed, a.first_seed + a.trajectories):
            res = windows(p, start_state(p, seed))
            alone.append(sum(w == truth for w, _, _ in res))
            published.append(sum(tuple(pub) == truth for _, pub, _ in res))
            chaotic.append(sum(c is not None for _, _, c in res))
            covered.append(sum(bool(c) for _, _, c in res))
            print(f"{name} seed {seed:2d}: alone {alone[-1]}/{WINDOWS}  published {published[-1]}/{WINDOWS}  "
                  f"interval holds the truth {covered[-1]}/{chaotic[-1]}", flush=True)
        al = np.array(alone)
        cov = np.array(covered) / np.maximum(1, np.array(chaotic))
        result[name] = {"alone": alone, "published": published, "windows": WINDOWS,
                        "alone_rate": float(al.sum() / (WINDOWS * al.size)), "alone_min": int(al.min()),
                        "published_min": int(min(published)), "covered": covered, "published_chaotic": chaotic,
                        "coverage_rate": float(sum(covered) / max(1, sum(chaotic))), "coverage_min": float(cov.min())}
        print(f"{name}: windows alone {al.mean():.2f} of {WINDOWS} on average (rate "
              f"{result[name]['alone_rate']:.3f}), min {al.min()}, max {al.max()}; published min "
              f"{min(published)}; interval holds the truth in {sum(covered)} of {sum(chaotic)} chaotic windows "
              f"(rate {result[name]['coverage_rate']:.3f}; per trajectory min {cov.min():.2f})")
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
