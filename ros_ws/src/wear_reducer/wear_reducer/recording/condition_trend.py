"""Condition indicators against wear in a recording (issue #15 item 5): ``reducer/condition``
(condition_node's windows) trended against the mesh cycles of ``reducer/wear_state``.

Each window is placed at the wear state's mesh cycles at its end (the newest state stamped at
or before it; sim_node applies a state up to ``wear_lag_blocks`` blocks later, so a window's
cycles lead the plant's by at most that).  :func:`condition_trend` says, per signal and
indicator, how far it moved from the run's first quarter of windows to its last quarter
(the ratio of the means, against the first quarter's window-to-window spread), and its rank
correlation with the mesh cycles (Spearman's rho): an indicator "moves with the wear" where
|rho| >= 0.7 and the change exceeds both 3 spreads and 5 % (stated in the report, with the
numbers, so a reader can judge otherwise).  :func:`fig_condition` plots every indicator
against the mesh cycles.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sim_core.figures import pyplot
from wear_reducer.messages.fields import CONDITION_INDICATORS
from wear_reducer.recording.observer import held_at
from wear_reducer.recording.read import TwinData

__all__ = ["condition_trend", "fig_condition", "MOVES_RHO", "MOVES_SPREADS", "MOVES_FRACTION"]

MOVES_RHO, MOVES_SPREADS, MOVES_FRACTION = 0.7, 3.0, 0.05


def _cycles_at(data: TwinData, t: np.ndarray) -> np.ndarray:
    return held_at([w["stamp"] for w in data.wear], [w["mesh_cycles"] for w in data.wear], t)


def _signals(data: TwinData) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for r in data.condition:
        out.setdefault(r["signal"], []).append(r)
    return out


def condition_trend(data: TwinData) -> dict[str, Any] | None:
    """{signal: {"windows", "units", "mesh_cycles": [first, last], "indicators": {name: {"first",
    "last", "ratio", "spread", "rho", "moves"}}}}; None without condition windows."""
    from scipy.stats import spearmanr

    sig = _signals(data)
    if not sig:
        return None
    out: dict[str, Any] = {}
    for s, rows in sig.items():
        t = np.array([r["stamp"] for r in rows])
        cyc = _cycles_at(data, t)
        q = max(1, len(rows) // 4)
        ent: dict[str, Any] = {"windows": len(rows), "units": rows[0]["units"],
                               "mesh_cycles": [float(cyc[0]), float(cyc[-1])], "indicators": {}}
        varied = np.isfinite(cyc).all() and np.ptp(cyc) > 0
        for k in CONDITION_INDICATORS:
            v = np.array([r[k] for r in rows])
            first, last = float(np.nanmean(v[:q])), float(np.nanmean(v[-q:]))
            spread = float(np.nanstd(v[:q])) if q > 1 else float("nan")
            rho = float(spearmanr(cyc, v).statistic) if varied and np.isfinite(v).all() and np.ptp(v) > 0 \
                else float("nan")
            change = abs(last - first)
            moves = bool(np.isfinite(rho) and abs(rho) >= MOVES_RHO and change > MOVES_FRACTION * abs(first)
                         and (not np.isfinite(spread) or change > MOVES_SPREADS * spread))
            ent["indicators"][k] = {"first": first, "last": last, "ratio": last / first if first else float("nan"),
                                    "spread": spread, "rho": rho, "moves": moves}
        out[s] = ent
    return out


def fig_condition(data: TwinData, path: Path) -> bool:
    """Every indicator of every signal against the mesh cycles (time where no wear state)."""
    sig = _signals(data)
    if not sig:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5))
    for i, (s, rows) in enumerate(sorted(sig.items())):
        t = np.array([r["stamp"] for r in rows])
        cyc = _cycles_at(data, t)
        x, xl = (cyc, "worn mesh cycles (reducer/wear_state)") if np.isfinite(cyc).all() else \
            (t, "simulation time [s]")
        for ax, k in zip(axes.ravel(), CONDITION_INDICATORS):
            ax.plot(x, [r[k] for r in rows], "o-", ms=2.5, lw=0.8, color=f"C{i}", label=s)
            unit = f" [{rows[0]['units']}]" if k == "rms" else ""
            ax.set_title(f"{k}{unit}", fontsize=9)
            ax.set_xlabel(xl, fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Condition indicators per window of carrier revolutions (reducer/condition) against wear", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
