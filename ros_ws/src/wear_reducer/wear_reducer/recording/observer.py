"""The wear observer in a recording (issue #15 item 4): ``reducer/wear_estimate`` (what
wear_observer_node estimated from ``reducer/sensors`` only) against the truth the recording
also holds, ``reducer/wear_state`` (the wear node's state: the plant's clearance).

The truth is the equivalent clearance the estimate stands for, b_sp + b_rp of the symmetric
model (the WearState's ``backlash`` of the sun-planet and the planet-ring mesh; with
per-planet entries the mean over the planets), taken at each estimate's stamp from the
newest wear state stamped at or before it.  sim_node applies a state ``wear_lag_blocks``
wear blocks after its stamp (at once for the state a run starts from), so while the wear
grows the truth here leads the plant's by at most that lag; with a held state (wear_node
``initial_cycles`` = ``max_cycles``) it is exact.

:func:`observer_summary` gives the numbers of the replay report, :func:`fig_observer` its
figure (estimate, interval and truth over simulation time).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sim_core.figures import pyplot
from wear_reducer.recording.read import TwinData

__all__ = ["clearance", "clearance_truth", "held_at", "observer_summary", "fig_observer"]


def _mesh_backlash(meshes: dict, mesh: str) -> float:
    if (mesh, -1) in meshes:
        return float(meshes[(mesh, -1)]["backlash"])
    vals = [float(v["backlash"]) for (m, _j), v in meshes.items() if m == mesh]
    return float(np.mean(vals)) if vals else float("nan")


def clearance(meshes: dict) -> float:
    """b_sp + b_rp [m] of one decoded wear state's meshes (the mean over planets where they
    are per planet); NaN where a mesh is missing."""
    return _mesh_backlash(meshes, "sun_planet") + _mesh_backlash(meshes, "planet_ring")


def clearance_truth(data: TwinData) -> tuple[np.ndarray, np.ndarray] | None:
    """(stamps [s], b_sp + b_rp [m]) of the recorded wear states; None without any."""
    if not data.wear:
        return None
    return np.array([w["stamp"] for w in data.wear]), np.array([clearance(w["meshes"]) for w in data.wear])


def held_at(stamps: Any, values: Any, t: Any) -> np.ndarray:
    """The value of the newest of ``stamps`` (increasing) at or before each t; NaN before the
    first (a wear state holds from its stamp on)."""
    ts, v, t = np.asarray(stamps, float), np.asarray(values, float), np.asarray(t, float)
    if ts.size == 0:
        return np.full(t.shape, np.nan)
    i = np.searchsorted(ts, t, side="right") - 1
    return np.where(i >= 0, v[np.clip(i, 0, None)], np.nan)


def _truth_at(truth: tuple[np.ndarray, np.ndarray] | None, t: np.ndarray) -> np.ndarray:
    return np.full(t.shape, np.nan) if truth is None else held_at(truth[0], truth[1], t)


def observer_summary(data: TwinData) -> dict[str, Any] | None:
    """The estimates of the run and how they compare with the truth: counts, the last
    observable estimate with its interval, error and whether the interval holds the truth,
    over all observable estimates the share whose interval holds the truth and the largest
    error, and the reasons given for "not observable".  None without estimates."""
    est = data.wear_estimate
    if not est:
        return None
    t = np.array([e["stamp"] for e in est])
    truth = _truth_at(clearance_truth(data), t)
    obs = np.array([e["observable"] for e in est])
    out: dict[str, Any] = {"estimates": len(est), "observable": int(obs.sum()),
                           "reasons": sorted({e["reason"] for e in est if not e["observable"] and e["reason"]})}
    if obs.any():
        x = np.array([e["backlash_sum"] for e in est])
        lo = np.array([e["low"] for e in est])
        hi = np.array([e["high"] for e in est])
        k = int(np.flatnonzero(obs)[-1])
        err = (x - truth) / truth
        held = (lo <= truth) & (truth <= hi)
        have = obs & np.isfinite(truth)
        out["last"] = {"stamp": float(t[k]), "window_start": est[k]["window_start"], "backlash_sum_m": float(x[k]),
                       "interval_m": [float(lo[k]), float(hi[k])], "level": est[k]["level"],
                       "reversals": est[k]["reversals"], "mean_flank_wear_m": est[k]["mean_flank_wear"],
                       "truth_m": float(truth[k]), "error": float(err[k]),
                       "load_sharing": est[k].get("load_sharing", "unknown"), "advice": est[k].get("advice", ""),
                       "covered": bool(held[k]) if np.isfinite(truth[k]) else None}
        if have.any():
            out["with_truth"] = int(have.sum())
            out["covered_share"] = float(np.mean(held[have]))
            out["max_abs_error"] = float(np.max(np.abs(err[have])))
            out["median_width"] = float(np.median((hi - lo)[have] / truth[have]))
    return out


def fig_observer(data: TwinData, path: Path) -> bool:
    """The observer's estimate of b_sp + b_rp with its interval, and the truth, over time."""
    est = data.wear_estimate
    if not est:
        return False
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
    t = np.array([e["stamp"] for e in est])
    obs = np.array([e["observable"] for e in est])
    x = np.array([e["backlash_sum"] for e in est]) * 1e6
    lo = np.array([e["low"] for e in est]) * 1e6
    hi = np.array([e["high"] for e in est]) * 1e6
    level = next((e["level"] for e in est if e["observable"]), 0.9)
    if obs.any():
        ax.fill_between(t[obs], lo[obs], hi[obs], color="C0", alpha=0.25, step=None,
                        label=f"{100 * level:.0f} % interval")
        ax.plot(t[obs], x[obs], "o-", color="C0", ms=3, label="estimate (reducer/wear_estimate)")
    truth = clearance_truth(data)
    if truth is not None:
        ts, b = truth
        t_end = max(float(t.max()), float(ts.max()))
        ax.step(np.append(ts, t_end), np.append(b, b[-1]) * 1e6, where="post", color="k", lw=1.2,
                label="truth: b_sp + b_rp of reducer/wear_state")
    if (~obs).any():
        y0 = np.nanmin(np.concatenate([lo[obs], hi[obs]])) if obs.any() else 0.0
        ax.plot(t[~obs], np.full((~obs).sum(), y0), "x", color="C3", label="not observable")
    ax.set_xlabel("simulation time [s] (stamp: the window's last sample)")
    ax.set_ylabel("equivalent clearance b_sp + b_rp [um]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
