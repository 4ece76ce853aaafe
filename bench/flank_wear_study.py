"""What the per-flank coupling changes (issue #13, item 4): the wear cases of
docs/reproduction.md (our own Archard states at the cycle counts of Tables 4 and 5: 0,
2e10, 2e11, 2e12) in the paper's symmetric coupling and in the per-flank one, each with
the paper's imposed transmission error (E = 1.5 b_d) and with E = 0.

    python bench/flank_wear_study.py [--points 120] [--out logs/flank_study]

Per case: the chaotic points of an Omega_m sweep (tangent-space MLE > 0.01 per period,
as docs/reproduction.md counts them), the first chaotic Omega_m and the largest MLE; and
the mesh-harmonic amplitudes (u = 1, 2, 3) of the sun-planet deflection X_sp at three
operating points.  Writes study.json, bifurcation_2e12.png (Poincare X_sp over Omega_m at
2e12 cycles, both couplings, both E) and prints a markdown table (docs/wear-flanks.md).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sim_core.analysis.bifurcation import bifurcation
from sim_core.analysis.tangent import benettin_sweep
from sim_core.dynamics.coupling import dynamics_at_wear
from sim_core.dynamics.divergence import DivergenceError
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics, TransmissionError
from sim_core.dynamics.simulate import simulate
from sim_core.mesh.wear import simulate_wear

CYCLES = (0.0, 2e10, 2e11, 2e12)
HARMONIC_POINTS = (0.15, 0.30, 0.50)


def harmonics(dyn: ReducerDynamics, om: float, n: int = 3) -> list[float] | None:
    """|X_sp| amplitude [b_d] of mesh harmonics 1..n over 64 periods after 400 of transient."""
    try:
        r = simulate(dyn, OperatingPoint(om), periods=64, transient_periods=400)
    except DivergenceError:
        return None
    x = r.X["sp"][:, 0]
    spec = np.fft.rfft(x - x.mean()) / x.size * 2
    return [float(abs(spec[64 * u])) for u in range(1, n + 1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=120)
    ap.add_argument("--out", default="logs/flank_study")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    base = ReducerDynamics()
    states = simulate_wear(base.pset, [c for c in CYCLES if c > 0])
    om = np.linspace(0.1, 0.8, a.points)
    st = IntegrationSettings(transient_periods=400, record_periods=1)
    rows = []
    worn = {}
    t0 = time.perf_counter()
    for i, cyc in enumerate(CYCLES):
        for coupling in ("symmetric", "flanks"):
            for E in (1.5, 0.0):
                d0 = replace(base, transmission_error=TransmissionError(E))
                d = d0 if cyc == 0 and coupling == "symmetric" else \
                    dynamics_at_wear(d0, states[i - 1], coupling=coupling) if cyc > 0 else \
                    dynamics_at_wear(d0, simulate_wear(base.pset, [1.0])[0], coupling=coupling)
                if cyc == CYCLES[-1]:
                    worn[(coupling, E)] = d
                mle = benettin_sweep(d, om, st, periods=150)
                chaotic = om[np.nan_to_num(mle, nan=-1) > 0.01]
                h = {f"{w:g}": harmonics(d, w) for w in HARMONIC_POINTS}
                fl = d.flanks.sun_planet.drive_error if d.flanks is not None else None
                rows.append({"cycles": cyc, "coupling": coupling, "E_over_bd": E,
                             "chaotic_points": int(chaotic.size), "first_chaotic": float(chaotic[0]) if chaotic.size else None,
                             "max_mle_per_period": float(np.nanmax(mle)), "diverged": int(np.sum(~np.isfinite(mle))),
                             "drive_error_ptp_um": None if fl is None else
                             float(np.ptp(fl.evaluate(np.linspace(0, 1, 400))) * 1e6),
                             "x_sp_harmonics_bd": h})
                r = rows[-1]
                print(f"{cyc:8.0e} {coupling:9s} E={E:3.1f}  chaotic {r['chaotic_points']:3d}  first "
                      f"{r['first_chaotic'] if r['first_chaotic'] is not None else '-'}  max MLE "
                      f"{r['max_mle_per_period']:.3f}  harmonics {h}", flush=True)
    (out / "study.json").write_text(json.dumps({"omega_m": [float(om[0]), float(om[-1]), int(om.size)],
                                                "mle_periods": 150, "transient_periods": 400, "rows": rows,
                                                "wall_s": time.perf_counter() - t0}, indent=1))
    print("\n| cycles | coupling | E/b_d | chaotic points | first chaotic Omega_m | max MLE /period | "
          "X_sp u=1,2,3 at 0.15 | at 0.30 | at 0.50 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        hs = [", ".join(f"{v:.3f}" for v in r["x_sp_harmonics_bd"][f"{w:g}"]) if r["x_sp_harmonics_bd"][f"{w:g}"]
              else "diverged" for w in HARMONIC_POINTS]
        first = f"{r['first_chaotic']:.3f}" if r["first_chaotic"] is not None else "-"
        print(f"| {r['cycles']:.0e} | {r['coupling']} | {r['E_over_bd']:g} | {r['chaotic_points']} | {first} | "
              f"{r['max_mle_per_period']:.3f} | {hs[0]} | {hs[1]} | {hs[2]} |")
    from sim_core.figures import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    grid = np.linspace(0.1, 0.8, 4 * a.points)
    for ax, ((coupling, E), d) in zip(axes.ravel(), sorted(worn.items(), key=lambda kv: (-kv[0][1], kv[0][0]))):
        bif = bifurcation("omega_m", grid, dyn=d, settings=IntegrationSettings(transient_periods=400,
                                                                              record_periods=60))
        y = bif.coordinate("X_sp")
        ax.plot(np.repeat(grid[:, None], y.shape[1], axis=1).ravel(), y.ravel(), ",", alpha=0.6)
        fin = y[np.isfinite(y)]
        lo, hi = np.percentile(fin, [0.5, 99.5])  # the parametric tongue's growth would flatten the rest
        ax.set_ylim(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
        off = grid[np.any((y < lo - 0.1 * (hi - lo)) | (y > hi + 0.1 * (hi - lo)), axis=1)]
        if off.size:
            ax.text(0.99, 0.02, f"{off.size} points off scale (Omega_m {off.min():.3f}-{off.max():.3f})",
                    transform=ax.transAxes, ha="right", fontsize=7, color="grey")
        ax.set_title(f"2e12 cycles, {coupling} coupling, E = {E:g} b_d", fontsize=9)
        ax.set_ylabel("X_sp at the Poincare section [b_d]")
    for ax in axes[1]:
        ax.set_xlabel("Omega_m")
    fig.tight_layout()
    fig.savefig(out / "bifurcation_2e12.png", dpi=120)
    print(f"\nwall {time.perf_counter() - t0:.0f} s; {out / 'bifurcation_2e12.png'}")


if __name__ == "__main__":
    main()
