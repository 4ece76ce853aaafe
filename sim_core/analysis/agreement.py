"""How well a stream of live motion classes follows the ground truth.

The live verdicts (the analysis node's, at the ends of its windows) are paired each with
the latest ground-truth verdict at or before it (sim_node's ground truth at time tau
tells the attractor the state of time tau runs into, from a separate integration).
:func:`class_agreement` gives the confusion matrix (rows: truth, columns: live), the
fraction that agree, and the verdict's latency after each regime change of the truth:
the excitation periods from the change until the live class first equals the new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["Agreement", "class_agreement"]


@dataclass(frozen=True)
class Agreement:
    """classes: the class names, the order of ``matrix``'s rows (truth) and columns (live);
    matrix: counts; pairs: paired estimates; agreement: fraction on the diagonal (nan with
    no pair); changes: (time [s], old, new) of each change of the truth's class;
    latency_periods: per change, excitation periods until the live class followed (nan:
    it never did within the record)."""

    classes: tuple[str, ...]
    matrix: np.ndarray
    pairs: int
    agreement: float
    changes: tuple[tuple[float, str, str], ...]
    latency_periods: tuple[float, ...]

    def as_dict(self) -> dict[str, object]:
        return {"classes": list(self.classes), "matrix": self.matrix.tolist(), "pairs": self.pairs,
                "agreement": self.agreement, "changes": [list(c) for c in self.changes],
                "latency_periods": list(self.latency_periods)}


def class_agreement(live_t_s: npt.ArrayLike, live: Sequence[str], truth_t_s: npt.ArrayLike, truth: Sequence[str],
                    excitation_period_s: float, after_s: float = 0.0) -> Agreement:
    """Agreement of the ``live`` classes at times ``live_t_s`` [s] with the ``truth`` classes
    at ``truth_t_s`` [s] (both ascending), counting live estimates at t >= ``after_s``."""
    lt, tt = np.asarray(live_t_s, dtype=float), np.asarray(truth_t_s, dtype=float)
    if lt.size != len(live) or tt.size != len(truth):
        raise ValueError(f"times and classes differ in length: live {lt.size} / {len(live)}, "
                         f"truth {tt.size} / {len(truth)}")
    if not (excitation_period_s > 0 and math.isfinite(excitation_period_s)):
        raise ValueError(f"excitation_period_s = {excitation_period_s!r} is invalid: allowed a finite value > 0")
    classes = tuple(sorted(set(live) | set(truth)))
    ix = {c: i for i, c in enumerate(classes)}
    M = np.zeros((len(classes), len(classes)), dtype=np.int64)
    for t, c in zip(lt, live):
        k = int(np.searchsorted(tt, t, side="right")) - 1
        if k < 0 or t < after_s:
            continue
        M[ix[truth[k]], ix[c]] += 1
    pairs = int(M.sum())
    changes, lat = [], []
    for k in range(1, tt.size):
        if truth[k] != truth[k - 1]:
            changes.append((float(tt[k]), truth[k - 1], truth[k]))
            j = np.nonzero((lt >= tt[k]) & (np.asarray(live, dtype=object) == truth[k]))[0]
            lat.append(float((lt[j[0]] - tt[k]) / excitation_period_s) if j.size else float("nan"))
    return Agreement(classes, M, pairs, float(np.trace(M) / pairs) if pairs else float("nan"), tuple(changes),
                     tuple(lat))
