"""What a twin run computed, from its recording, and the first place two runs differ.

:func:`physics` takes a decoded recording (:class:`~wear_reducer.recording.read.TwinData`,
from :func:`~wear_reducer.recording.read.decode_twin`) to the fields that are the run's
physics: the state and mesh-force series, the Poincare points, the wear states and wear
loads, the published Lyapunov estimates; not the /clock cadence, /diagnostics or log times,
which depend on the machine's speed.  :func:`first_difference` compares two of them bit for
bit.  Chaotic motion makes bit-equality the only meaningful comparison: one ulp grows to
O(1) within about a hundred periods.

Used by tests/ros/test_twin_time.py (the same recording at two speeds and in both layouts)
and by ``bench/behaviour_harness.py --recording A B`` (the same scenario before and after a
restructure).
"""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np

from wear_reducer.messages.topics import TOPIC_LYAPUNOV

__all__ = ["physics", "first_difference"]


def _flat(v: Any) -> Any:
    """A wear field as comparable numbers: arrays summed, the per-flank series recursively."""
    if v is None:
        return None
    if isinstance(v, dict):
        return tuple(sorted((k, _flat(x)) for k, x in v.items()))
    if isinstance(v, tuple):
        return tuple(_flat(x) for x in v)
    return float(np.sum(v))


def physics(d: Any) -> dict[str, Any]:
    """What a run computed (no /clock cadence, /diagnostics or log times): {field: array or list}."""
    out: dict[str, Any] = {f"state.{k}": v for k, v in (d.state or {}).items()}
    out.update({f"forces.{k}": v for k, v in (d.forces or {}).items()})
    P = d.poincare
    out["poincare.t"] = np.array([p["stamp"] for p in P])
    out["poincare.index"] = np.array([p["period_index"] for p in P])
    out["poincare.x"] = np.array([p["sun_planet_displacement"][0, 0] for p in P])
    out["poincare.v"] = np.array([p["sun_planet_velocity"][0, 0] for p in P])
    out["wear"] = [(w["stamp"], w["mesh_cycles"], sorted((k, tuple(sorted((kk, _flat(vv)) for kk, vv in
                                                                              v.items()))) for k, v in w["meshes"].items()))
                   for w in d.wear]
    out["wear_load"] = [tuple(sorted((k, v if k != "flank_loads" or v is None else
                                      tuple(tuple(np.ravel(a)) for a in v.values())) for k, v in w.items()))
                        for w in d.wear_load]
    # a periodic window publishes NaN (no exponent): compared as the string, NaN != NaN
    out["lyapunov"] = [(x["stamp"], "nan" if math.isnan(x["value"]) else x["value"], x["motion_class"], x["period"],
                        x["window_duration"]) for x in d.lyapunov.get(TOPIC_LYAPUNOV, [])]
    return out


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit: dtype, shape and bytes (NaN equals the same NaN; -0.0 is not 0.0)."""
    return a.dtype == b.dtype and a.shape == b.shape and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def _same(x: Any, y: Any) -> bool:
    """Bit-equality of nested tuples, lists, dicts, arrays and numbers (a float by its IEEE
    bytes: the same NaN is equal, -0.0 is not 0.0)."""
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return isinstance(x, np.ndarray) and isinstance(y, np.ndarray) and _same_array(x, y)
    if isinstance(x, (float, np.floating)) and isinstance(y, (float, np.floating)):
        return type(x) is type(y) and struct.pack("<d", float(x)) == struct.pack("<d", float(y))
    if isinstance(x, (tuple, list)) and isinstance(y, (tuple, list)):
        return type(x) is type(y) and len(x) == len(y) and all(_same(u, v) for u, v in zip(x, y))
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    return type(x) is type(y) and bool(x == y)


def first_difference(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """None when the two :func:`physics` dicts are bit-identical, else the first differing
    field (topic.field) and where it differs, as text."""
    if a.keys() != b.keys():
        return f"fields differ: only in the first {sorted(a.keys() - b.keys())}, only in the second {sorted(b.keys() - a.keys())}"
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            x, y = np.asarray(x), np.asarray(y)
            if _same_array(x, y):
                continue
            if x.shape != y.shape or x.dtype != y.dtype:
                msg = f"{k}: shape/dtype {x.shape} {x.dtype} vs {y.shape} {y.dtype}"
                if x.dtype == y.dtype and x.ndim and y.ndim and x.shape[1:] == y.shape[1:]:  # where the common samples part
                    n = min(x.shape[0], y.shape[0])
                    inner = first_difference({k: x[:n]}, {k: y[:n]})
                    msg += f"; the first {n} samples " + ("are bit-identical" if inner is None else f"differ: {inner}")
                return msg
            neq = ~((x == y) & (np.signbit(x) == np.signbit(y)) if x.dtype.kind in "fc" else (x == y))
            if x.dtype.kind in "fc":
                neq &= ~(np.isnan(x) & np.isnan(y))
            idx = np.argwhere(neq)
            if idx.size == 0:  # equal values, different NaN payloads
                return f"{k}: NaN payloads differ"
            at = tuple(int(j) for j in idx[0])
            return f"{k}[{', '.join(map(str, at))}]: {x[at]!r} vs {y[at]!r} ({idx.shape[0]} of {x.size} values differ)"
        if _same(x, y):
            continue
        if isinstance(x, list) and isinstance(y, list):
            for i, (u, v) in enumerate(zip(x, y)):
                if not _same(u, v):
                    return f"{k}[{i}]: {u!r} vs {v!r}"
            return f"{k}: {len(x)} vs {len(y)} entries"
        return f"{k}: {x!r} vs {y!r}"
    return None
