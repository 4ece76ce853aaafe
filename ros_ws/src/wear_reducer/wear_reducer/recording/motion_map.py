"""Where along a run the live motion verdict says what (issue #14, item 5): the share of the
run's simulated time in each motion class, and the map of the class over motor speed and
torque with the cycle's path on it.

From the recorded ``/reducer/lyapunov`` (each window's own verdict, its end stamp and its
span ``window_duration``) and the recorded ``reducer/operating_point``:

* **Shares** (:func:`motion_shares`): the run's span (the state's first to last sample) is
  split exactly, by interval arithmetic on the stamps, into standstill (the steps between
  operating-point samples whose mean vehicle speed is at most 0.1 m/s, as
  :func:`wear_reducer.recording.drive_cycle.drive_cycle_summary` counts it; without a
  vehicle speed, a mean motor speed of at most 1 rad/s), the time inside a window, by that
  window's verdict ("period-n", "converging", "chaotic", ..., "unknown", and
  "operating-point-changing" where the window's operating point changed,
  :mod:`sim_core.analysis.steady`), and the moving time no window covers ("not analysed":
  the analysis node takes one window of W periods every E periods).  Standstill takes
  precedence over a window that spans a stop; where windows overlap (E < W) the later one
  counts.  The shares sum to 1.
* **Map** (:func:`motion_map_points`): each window at its mean motor speed and mean motor
  torque over its span, on the schedule through the samples (the PCHIP that sim_node
  follows, :func:`sim_core.analysis.steady.operating_window`), with its class.

The window's own verdict is used, not the published class after the hysteresis: the
shares say what each stretch of the cycle looked like, not how the display lagged.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from wear_reducer.messages.fields import class_name
from wear_reducer.messages.topics import TOPIC_LYAPUNOV
from wear_reducer.recording.read import TwinData

__all__ = ["CATEGORIES", "window_label", "window_category", "windows_of", "motion_shares", "motion_map_points",
           "fig_motion_map"]

CHANGING = "operating-point-changing"  # sim_core.analysis.steady.CHANGING (not imported: that pulls scipy)
#: the coarse classes of a window, in the order of the tables and the live Rerun shares
CATEGORIES = ("periodic", "converging", "quasi_periodic", "chaotic", "transient", "unknown", CHANGING, "diverged")
STANDSTILL, NOT_ANALYSED = "standstill", "not analysed (between windows)"
_COLOURS = {"periodic": "C0", "converging": "C9", "quasi_periodic": "C2", "chaotic": "C3", "transient": "C1",
            "unknown": "C7", CHANGING: "0.75", "diverged": "k"}


def window_label(e: Mapping[str, Any]) -> str:
    """A window's own verdict ("period-2", "converging", "operating-point-changing", ...);
    for an older recording without one, its class."""
    return str(e.get("verdict") or "") or class_name(e)


def window_category(e: Mapping[str, Any]) -> str:
    """A window's coarse class, one of :data:`CATEGORIES`."""
    label = window_label(e)
    if label == CHANGING or label == "converging":
        return label
    if label.startswith("period-"):
        return "periodic"
    m = str(e.get("window_motion_class") or e.get("motion_class") or "unknown")
    return m if m in CATEGORIES else "unknown"


def windows_of(data: TwinData) -> list[dict[str, Any]]:
    """The live windows: start, end [s], label and category, in stamp order."""
    live = data.lyapunov.get(TOPIC_LYAPUNOV) or []
    out = [{"start": float(e["stamp"]) - float(e["window_duration"]), "end": float(e["stamp"]),
            "label": window_label(e), "category": window_category(e)} for e in live]
    return sorted(out, key=lambda w: w["end"])


def _op(data: TwinData) -> dict[str, np.ndarray] | None:
    ops = sorted(data.operating_point, key=lambda d: d["stamp"])
    if not ops:
        return None
    return {k: np.array([d[k] for d in ops], dtype=float) for k in ("stamp", "motor_speed", "motor_torque",
                                                                     "speed_demand")}


def _standstill(op: dict[str, np.ndarray] | None) -> list[tuple[float, float]]:
    """Standstill intervals: the sample steps whose mean vehicle speed is <= 0.1 m/s (without a
    vehicle speed: mean motor speed <= 1 rad/s), merged."""
    if op is None or op["stamp"].size < 2:
        return []
    t = op["stamp"]
    v = op["speed_demand"]
    still = (0.5 * (v[1:] + v[:-1]) <= 0.1) if np.all(np.isfinite(v)) else \
        (0.5 * (op["motor_speed"][1:] + op["motor_speed"][:-1]) <= 1.0)
    out: list[tuple[float, float]] = []
    for a, b, s in zip(t[:-1], t[1:], still):
        if not s:
            continue
        if out and out[-1][1] == a:
            out[-1] = (out[-1][0], float(b))
        else:
            out.append((float(a), float(b)))
    return out


def motion_shares(data: TwinData, span: tuple[float, float] | None = None) -> dict[str, Any] | None:
    """Seconds and shares of the run's span by window verdict, standstill and not analysed
    (module docstring); None without live windows.  ``span``: (start, end) [s], default the
    state's first to last sample (else the windows' and samples' extent)."""
    wins = windows_of(data)
    if not wins:
        return None
    op = _op(data)
    if span is None:
        s = data.state
        if s is not None and s["time"].size:
            span = (float(s["time"][0]), float(s["time"][-1]))
        else:
            span = (min(w["start"] for w in wins), max(w["end"] for w in wins))
    a, b = span
    still = _standstill(op)
    edges = {a, b}
    for w in wins:
        edges.update((w["start"], w["end"]))
    for s0, s1 in still:
        edges.update((s0, s1))
    cuts = np.array(sorted(e for e in edges if a <= e <= b))
    secs: dict[str, float] = {}
    cats: dict[str, str] = {}
    starts = np.array([w["start"] for w in wins])
    ends = np.array([w["end"] for w in wins])
    for x0, x1 in zip(cuts[:-1], cuts[1:]):
        mid = 0.5 * (x0 + x1)
        if any(s0 <= mid <= s1 for s0, s1 in still):
            key, cat = STANDSTILL, STANDSTILL
        else:
            hit = np.nonzero((starts <= mid) & (mid <= ends))[0]
            if hit.size:
                w = wins[int(hit[-1])]
                key, cat = w["label"], w["category"]
            else:
                key, cat = NOT_ANALYSED, NOT_ANALYSED
        secs[key] = secs.get(key, 0.0) + float(x1 - x0)
        cats[key] = cat
    total = b - a
    analysed = sum(v for k, v in secs.items() if k not in (STANDSTILL, NOT_ANALYSED))
    order = {c: i for i, c in enumerate((*CATEGORIES, STANDSTILL, NOT_ANALYSED))}
    rows: list[dict[str, Any]] = [
        {"label": k, "category": cats[k], "seconds": v, "share": v / total if total > 0 else float("nan"),
         "share_of_analysed": v / analysed if analysed > 0 and cats[k] in CATEGORIES else float("nan"),
         "windows": sum(1 for w in wins if w["label"] == k)}
        for k, v in sorted(secs.items(), key=lambda kv: (order.get(cats[kv[0]], 99), kv[0]))]
    by_cat: dict[str, float] = {}
    for r in rows:
        by_cat[r["category"]] = by_cat.get(r["category"], 0.0) + r["share"]
    return {"span_s": (a, b), "total_s": total, "analysed_s": analysed, "windows": len(wins), "rows": rows,
            "share_by_category": by_cat}


def motion_map_points(data: TwinData) -> dict[str, Any] | None:
    """Each live window at its mean motor speed [rad/s] and torque [N m] over its span, with its
    label and category, and whether its operating point was steady; None without windows or
    operating-point samples."""
    from sim_core.analysis.steady import operating_window

    wins = windows_of(data)
    op = _op(data)
    if not wins or op is None:
        return None
    pts = []
    for w in wins:
        o = operating_window(op["stamp"], op["motor_speed"], op["motor_torque"], w["start"], w["end"])
        pts.append({**w, "motor_speed": o.motor_speed_mean, "motor_torque": o.motor_torque_mean,
                    "steady": o.steady})
    return {"points": pts, "path_t": op["stamp"], "path_speed": op["motor_speed"], "path_torque": op["motor_torque"]}


def fig_motion_map(data: TwinData, path: Path, span: tuple[float, float] | None = None) -> bool:
    """Left: the class of each window at its mean (motor speed, torque), the cycle's path as a
    line; right: the class along the run's time (standstill grey, windows by class)."""
    mm = motion_map_points(data)
    if mm is None:
        return False
    from sim_core.figures import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.2, 1]})
    t = mm["path_t"]
    end = span[1] if span else (float(data.state["time"][-1]) if data.state is not None else float(t[-1]))
    keep = t <= end + 1e-9
    ax[0].plot(mm["path_speed"][keep], mm["path_torque"][keep], color="0.6", lw=0.7, label="the cycle's path")
    for cat in CATEGORIES:
        p = [q for q in mm["points"] if q["category"] == cat]
        if p:
            ax[0].scatter([q["motor_speed"] for q in p], [q["motor_torque"] for q in p], s=28, c=_COLOURS[cat],
                          edgecolors="k", linewidths=0.4, zorder=3, label=f"{cat} ({len(p)})")
    ax[0].axhline(0.0, color="grey", lw=0.5)
    ax[0].set_xlabel("motor speed [rad/s] (window mean)")
    ax[0].set_ylabel("motor torque [N m] (window mean; < 0: regeneration)")
    ax[0].legend(fontsize=7)
    ax[0].set_title("motion class over the operating point")
    for s0, s1 in _standstill(_op(data)):
        if s0 < end:
            ax[1].axvspan(s0, min(s1, end), color="0.9", lw=0)
    for q in mm["points"]:
        ax[1].barh(CATEGORIES.index(q["category"]), q["end"] - q["start"], left=q["start"], height=0.7,
                   color=_COLOURS[q["category"]], edgecolor="k", linewidth=0.3)
    ax[1].set_yticks(range(len(CATEGORIES)), CATEGORIES, fontsize=7)
    a2 = ax[1].twinx()
    a2.plot(t[keep], mm["path_speed"][keep], color="C0", lw=0.6, alpha=0.5)
    a2.set_ylabel("motor speed [rad/s]")
    ax[1].set_xlabel("simulation time [s] (grey: standstill)")
    ax[1].set_title("each window's class along the run")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
