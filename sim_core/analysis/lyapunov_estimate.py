"""One verdict on the largest Lyapunov exponent from two model-free estimators.

Rosenstein's (nearest neighbour, :func:`sim_core.analysis.lyapunov.rosenstein`) and
Kantz's (neighbour balls, :func:`sim_core.analysis.kantz.kantz`) methods on the same
embedding.  They fail differently -- Rosenstein's single nearest neighbour sits at the
noise level and is biased low by noise, Kantz's balls average over many neighbours
but need enough of them -- so a positive exponent is trusted only where both find a
linear region and agree (Kantz & Schreiber 2004, sec. 5.3: the exponent has to be
robust to the choice of method parameters before it is believed).

Confidence interval: each estimator's slope is also taken, over its own fit range, on
the curves of ``blocks`` disjoint blocks of reference points (contiguous in time);
its interval is value +- t_{0.975, blocks-1} x (block standard deviation / sqrt(blocks)).
The reported interval is the hull of the two: it covers the spread of each method
and their disagreement.  It does not cover the bias both share at high noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.stats import t as student_t

from sim_core.analysis.kantz import KantzResult, kantz
from sim_core.analysis.lyapunov import (
    RosensteinResult,
    SeriesError,
    autocorrelation_delay,
    check_series,
    mean_period,
    rosenstein,
)

__all__ = ["MLEEstimate", "estimate_mle"]


@dataclass(frozen=True)
class MLEEstimate:
    """Both estimates [1/unit of dt], their combination and the verdict.

    rosenstein, kantz: per_time of each; value: their mean; ci: (low, high), the hull of
    the two block intervals; agree: within ``rel_tol`` of the larger magnitude, or within
    ``abs_tol`` when both are near zero; exponential: both found a region of sustained
    divergence; r2: (Rosenstein's, Kantz's) of the fits; period: the period [unit of dt]
    the per-period values refer to; threshold: the chaos threshold [1/unit of dt];
    chaotic: agree and exponential and ci[0] > threshold; details: the two results.
    """

    rosenstein: float
    kantz: float
    value: float
    ci: tuple[float, float]
    agree: bool
    exponential: bool
    r2: tuple[float, float]
    period: float
    threshold: float
    chaotic: bool
    rosenstein_result: RosensteinResult
    kantz_result: KantzResult

    @property
    def per_period(self) -> float:
        return self.value * self.period

    def as_dict(self) -> dict[str, Any]:
        return {"rosenstein_per_time": self.rosenstein, "kantz_per_time": self.kantz, "lyapunov_per_time": self.value,
                "lyapunov_per_period": self.per_period, "ci_per_time": list(self.ci), "agree": self.agree,
                "exponential": self.exponential, "r2": list(self.r2), "period": self.period,
                "threshold_per_time": self.threshold, "chaotic": self.chaotic,
                "rosenstein_fit": list(self.rosenstein_result.fit), "kantz_fit": list(self.kantz_result.fit)}


def _interval(value: float, slopes: np.ndarray, dt: float) -> tuple[float, float]:
    if slopes.size < 2 or not np.all(np.isfinite(slopes)):
        return value, value
    half = float(student_t.ppf(0.975, slopes.size - 1)) * float(np.std(slopes, ddof=1)) / math.sqrt(slopes.size) / dt
    return value - half, value + half


def estimate_mle(
    x: npt.ArrayLike,
    dt: float = 1.0,
    dimension: int = 5,
    delay: int | None = None,
    theiler: int | None = None,
    horizon: int | None = None,
    period: float | None = None,
    threshold_per_period: float = 0.01,
    rel_tol: float = 0.25,
    abs_tol_per_period: float = 0.005,
    blocks: int = 8,
    references: int = 2000,
    slope_window: int | None = None,
) -> MLEEstimate:
    """Rosenstein's and Kantz's exponent of ``x`` (sampled every ``dt``), combined.

    dimension, delay, theiler, horizon: the embedding and horizon both estimators share
    (defaults as :func:`sim_core.analysis.lyapunov.rosenstein`); period: the dominant
    period in units of dt's time (default: the series' mean period), the unit of
    ``threshold_per_period`` (the chaos threshold, 0.01 per period) and of
    ``abs_tol_per_period`` (agreement tolerance for exponents near zero); rel_tol: the
    agreement tolerance relative to the larger magnitude (0.25); blocks: blocks of
    reference points for the intervals (>= 2); references: Kantz's reference points.
    """
    x = check_series(x)
    for name, v, lo in (("threshold_per_period", threshold_per_period, None), ("rel_tol", rel_tol, 0.0),
                        ("abs_tol_per_period", abs_tol_per_period, 0.0)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)) or (lo is not None and v < lo):
            raise SeriesError(f"{name} = {v!r} is invalid: allowed a finite value" + (" >= 0" if lo is not None else ""))
    if isinstance(blocks, bool) or int(blocks) != blocks or blocks < 2:
        raise SeriesError(f"blocks = {blocks!r} is invalid: allowed an integer >= 2")
    if delay is None:
        delay = autocorrelation_delay(x)
    if period is None:
        period = mean_period(x) * dt
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise SeriesError(f"period = {period!r} is invalid: allowed a finite value > 0")
    r = rosenstein(x, dt, dimension, delay, theiler, horizon, blocks=int(blocks), slope_window=slope_window)
    k = kantz(x, dt, dimension, r.delay, r.theiler, r.horizon, references=references, blocks=int(blocks),
              slope_window=slope_window)
    a, b = r.per_time, k.per_time
    value = 0.5 * (a + b)
    lo_a, hi_a = _interval(a, r.block_slopes, dt)
    lo_b, hi_b = _interval(b, k.block_slopes, dt)
    ci = (min(lo_a, lo_b), max(hi_a, hi_b))
    abs_tol = abs_tol_per_period / period
    agree = bool(abs(a - b) <= max(rel_tol * max(abs(a), abs(b)), abs_tol))
    exponential = bool(r.region is not None and r.region.exponential and k.region.exponential)
    threshold = threshold_per_period / period
    chaotic = bool(agree and exponential and ci[0] > threshold)
    return MLEEstimate(a, b, value, ci, agree, exponential, (r.r2, k.r2), float(period), threshold, chaotic, r, k)
