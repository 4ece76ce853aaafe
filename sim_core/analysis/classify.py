"""Classification of an operating point (sweeps, figures, the reproduction).

:func:`classify` is the sweep's entry to the one classifier,
:func:`sim_core.analysis.verdict.assess_motion` (which the live analysis node uses too),
with the sweep's exponent as evidence: labels "period-n", "converging" (a stable orbit
not reached within the record, or of period > n_max: the former "periodic-unresolved";
also a slowly contracting orbit that an exponent rule alone would call quasi-periodic),
"quasi-periodic", "chaotic", "transient", "unknown" and "diverged".  With a
tangent-space exponent (``exact``, the sweep's) chaos is lambda > tol; with a model-free
one the 0-1 test must agree.  :func:`detect_period` is the plain period test the Floquet
search seeds from; :func:`motion_of` maps a label to the twin's published classes.

``tol`` should shrink with the length of the exponent's run (its error is of order a
few / number of periods); the default 0.01 per period suits a few hundred periods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sim_core.analysis.verdict import ExponentEvidence, assess_motion

__all__ = ["Classification", "detect_period", "classify", "motion_of"]


@dataclass(frozen=True)
class Classification:
    """label: a :class:`sim_core.analysis.verdict.MotionVerdict` label; period: n or 0;
    lyapunov_per_period: the exponent used (nan when not given); spread: the largest
    ||P_{i+n} - P_i|| relative to the extent for the detected n."""

    label: str
    period: int
    lyapunov_per_period: float
    spread: float


def detect_period(points: npt.ArrayLike, n_max: int = 16, rtol: float = 1e-3, atol: float = 1e-9) -> tuple[int, float]:
    """(n, relative spread) of the smallest period n <= n_max of the points, or (0, best)."""
    P = np.asarray(points, dtype=float)
    if P.ndim == 1:
        P = P[:, None]
    if not np.all(np.isfinite(P)):
        raise ValueError("points hold NaN or infinite values")
    if P.shape[0] < 2 * n_max + 2:
        raise ValueError(f"{P.shape[0]} Poincare points are too few for n_max = {n_max}: allowed >= {2 * n_max + 2}")
    extent = float(np.max(np.ptp(P, axis=0)))
    scale = max(extent, atol / max(rtol, 1e-300))
    best = np.inf
    for n in range(1, n_max + 1):
        d = np.max(np.linalg.norm(P[n:] - P[:-n], axis=1))
        rel = d / scale if scale > 0 else 0.0
        best = min(best, rel)
        if d <= rtol * extent + atol:
            return n, rel
    return 0, best


def classify(points: npt.ArrayLike, lyapunov_per_period: float | None = None, n_max: int = 16,
             rtol: float = 1e-3, tol: float = 0.01, exact: bool = True,
             scale: npt.ArrayLike | None = None) -> Classification:
    """Classify the motion from its Poincare points and largest Lyapunov exponent (per
    excitation period): :func:`sim_core.analysis.verdict.assess_motion`, the one
    classifier, with the exponent as evidence (``exact``: a tangent-space value, which
    decides chaos by itself; else a model-free one, which must agree with the 0-1 test)."""

    lam = float("nan") if lyapunov_per_period is None else float(lyapunov_per_period)
    ev = ExponentEvidence.point(lam, exact) if np.isfinite(lam) else None
    v = assess_motion(points, ev, scale=scale, n_max=n_max, rtol=rtol, chaos_threshold=tol, min_points=2 * n_max + 2)
    return Classification(v.label, v.period, lam, v.spread)


def motion_of(cls: Classification | None, lyapunov_per_period: float = float("nan"),
              tol: float = 0.01) -> tuple[str, int]:
    """(motion, period) in the twin's coarse classes ("periodic", "quasi_periodic",
    "chaotic", "diverged", "unknown"; LyapunovEstimate.MOTION_*) of a Classification, or,
    without one (too few Poincare points), of the exponent alone with the same ``tol``.
    The one place where a label becomes a published motion class."""
    if cls is None:
        lam = float(lyapunov_per_period)
        if not np.isfinite(lam):
            return "unknown", 0
        return ("chaotic", 0) if lam > tol else (("periodic", 0) if lam < -tol else ("quasi_periodic", 0))
    if cls.label.startswith("period-"):
        return "periodic", int(cls.period)
    if cls.label in ("periodic-unresolved", "converging"):
        return "periodic", int(cls.period)
    return {"chaotic": ("chaotic", 0), "quasi-periodic": ("quasi_periodic", 0), "transient": ("transient", 0),
            "diverged": ("diverged", 0)}.get(cls.label, ("unknown", 0))
