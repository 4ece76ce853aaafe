"""Classification of an operating point: period-n, quasi-periodic or chaotic.

From the stroboscopic (Poincare) points of the steady state and the largest
Lyapunov exponent (per excitation period):

* period-n: the smallest n <= n_max with ||P_{i+n} - P_i|| <= tol for every i, tol
  relative to the attractor's extent (the Poincare section holds n points);
* chaotic: not periodic and the exponent exceeds ``tol`` (> 0);
* quasi-periodic: not periodic and |exponent| <= ``tol`` (a torus: the points fill a
  closed curve, the spectrum shows incommensurate lines);
* periodic-unresolved: not periodic within n_max, but the exponent is below -tol: a
  stable orbit of longer period, or one the run has not converged to yet;
* aperiodic: not periodic and no exponent given (cannot tell chaos from a torus);
* diverged: non-finite points.

``tol`` should shrink with the length of the exponent's run (its error is of order a
few / number of periods); the default 0.01 per period suits a few hundred periods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["Classification", "detect_period", "classify", "motion_of"]


@dataclass(frozen=True)
class Classification:
    """label: "period-n", "quasi-periodic", "chaotic", "periodic-unresolved", "aperiodic" or
    "diverged"; period: n or 0;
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
             rtol: float = 1e-3, tol: float = 0.01) -> Classification:
    """Classify the motion from its Poincare points and largest Lyapunov exponent
    (per excitation period)."""
    P = np.asarray(points, dtype=float)
    lam = float("nan") if lyapunov_per_period is None else float(lyapunov_per_period)
    if not np.all(np.isfinite(P)):
        return Classification("diverged", 0, lam, float("nan"))
    n, spread = detect_period(P, n_max, rtol)
    if n:
        return Classification(f"period-{n}", n, lam, spread)
    if not np.isfinite(lam):
        return Classification("aperiodic", 0, lam, spread)
    if lam > tol:
        return Classification("chaotic", 0, lam, spread)
    if lam < -tol:
        return Classification("periodic-unresolved", 0, lam, spread)
    return Classification("quasi-periodic", 0, lam, spread)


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
    if cls.label == "periodic-unresolved":
        return "periodic", 0
    return {"chaotic": ("chaotic", 0), "quasi-periodic": ("quasi_periodic", 0),
            "diverged": ("diverged", 0)}.get(cls.label, ("unknown", 0))
