"""The motion verdict from all the evidence: Poincare sequence, 0-1 test, exponent.

One classifier for the analysis node, the sweep, the replay and the reproduction.  It
reads, in this order:

1. **Finiteness**: a non-finite point means "diverged".
2. **Period** of the Poincare sequence P_i (one point per excitation period), normalised
   coordinate-wise by the attractor's size s (the half range of the continuous state
   over the window where the caller has it, else the RMS of the points about zero):
   the smallest n <= n_max with max_i ||(P_{i+n} - P_i) / s||_inf <= rtol over the
   settled part of the sequence is the period ("period-n").
3. **Trend** of the return distances r_i = ||(P_{i+n} - P_i) / s||_inf: split into
   four quarters, q_k = max r over quarter k.  If they fall steadily (q_4 < q_1 / 4,
   each quarter below the one before but one) for some n, the smallest such n is a
   stable period-n orbit that the run has not reached yet: "converging", with the
   contraction per period (ln q_4 - ln q_1) / (3 quarter lengths) and an estimate of
   the periods still needed.  This is what a slowly contracting orbit (0.534: extent 3e-6 after 3000
   periods) is, not a torus.  If they grow steadily (q_4 > 4 q_1) the motion is
   "transient" (growing: a parametric instability, or a jump to another attractor).
4. **Torus or chaos** for a stationary aperiodic sequence:
   * the 0-1 test K (:func:`sim_core.analysis.zero_one.zero_one_k`) on the sequence's
     first principal component, the largest of the sequence and its every 2nd, 3rd
     and 4th point (banded chaos): K near 0 regular, near 1 chaotic;
   * the size of the cloud in the two halves of the window (a torus keeps its size);
   * the largest Lyapunov exponent per excitation period with its confidence interval,
     and whether two model-free estimators agree (:class:`ExponentEvidence`).
   "chaotic" needs K >= k_chaotic and, when an exponent is given, its interval above
   ``chaos_threshold`` with the estimators agreeing; "quasi-periodic" needs K <=
   k_regular, a stable size, and an exponent interval that reaches below
   ``chaos_threshold``.  Evidence that does not fit either gives "unknown", with the
   reason: an honest answer instead of a flip between classes.

:class:`VerdictFilter` adds hysteresis for a stream of windows: the published class
changes only when ``confirm`` consecutive windows say the new one (at once for
"diverged"), so that it does not chatter at a boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.analysis.zero_one import zero_one_k

__all__ = ["ExponentEvidence", "MotionVerdict", "assess_motion", "settled_from", "VerdictFilter", "MOTIONS"]

# The coarse classes a verdict is published as (LyapunovEstimate.MOTION_*).
MOTIONS = ("unknown", "periodic", "quasi_periodic", "chaotic", "diverged", "transient")


@dataclass(frozen=True)
class ExponentEvidence:
    """The largest Lyapunov exponent of a window, per excitation period.

    value: the estimate; low, high: its confidence interval; agree: whether two
    independent estimators agree (None: only one was run); exact: computed on the
    generating equations (tangent space), so it decides chaos without the 0-1 test."""

    value: float
    low: float
    high: float
    agree: bool | None = None
    exact: bool = False

    def __post_init__(self) -> None:
        if not (self.low <= self.value <= self.high) and all(map(math.isfinite, (self.low, self.value, self.high))):
            raise ValueError(f"exponent interval [{self.low}, {self.high}] does not hold the value {self.value}")

    @classmethod
    def point(cls, value: float, exact: bool = False) -> "ExponentEvidence":
        """An exponent without an interval; ``exact`` for a tangent-space value."""
        return cls(float(value), float(value), float(value), None, exact)


@dataclass(frozen=True)
class MotionVerdict:
    """label: "period-n", "converging", "quasi-periodic", "chaotic", "transient", "unknown"
    or "diverged"; motion: its coarse class (MOTIONS); period: n (0 if none);
    spread: max return distance of the period n (or of the best n) relative to the
    attractor's size; contraction_per_period: d ln r / d period of the best n's return
    distances (negative: converging); periods_to_settle: estimated periods until the
    spread falls below rtol (0 if settled, nan if not converging); zero_one_k: K of the
    0-1 test (nan if not computed); size_ratio: the cloud's size in the second half of the
    window over the first; exponent: the evidence used (None if none); points: the
    Poincare points used; reason: why this label."""

    label: str
    motion: str
    period: int
    spread: float
    contraction_per_period: float
    periods_to_settle: float
    zero_one_k: float
    size_ratio: float
    exponent: ExponentEvidence | None
    points: int
    reason: str


def _normalised(P: np.ndarray, scale: npt.ArrayLike | None) -> np.ndarray:
    if scale is None:
        # one scale for all coordinates (the sweep's dimensionless units): the cloud's own size,
        # but at least 1e-3 of its distance from the origin, so that a settled orbit's round-off
        # is not measured against itself
        size = float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=1)) / P.shape[1]))
        s = max(size, 1e-3 * float(np.sqrt(np.mean(P**2))))
        s_arr = np.full(P.shape[1], s if s > 0 else 1.0)
    else:
        s_arr = np.broadcast_to(np.asarray(scale, dtype=float), (P.shape[1],)).copy()
        if not np.all(np.isfinite(s_arr)) or np.any(s_arr < 0):
            raise ValueError(f"scale = {scale!r} is invalid: allowed finite values >= 0 (one per coordinate)")
        top = float(np.max(s_arr)) if s_arr.size else 0.0
        # a coordinate that hardly moves is compared on the largest scale, not amplified
        s_arr = np.where(s_arr > 1e-9 * top, s_arr, top if top > 0 else 1.0)
    return P / s_arr


def _returns(Q: np.ndarray, n: int) -> np.ndarray:
    return np.max(np.abs(Q[n:] - Q[:-n]), axis=1)


def settled_from(points: npt.ArrayLike, scale: npt.ArrayLike | None = None, n_max: int = 16,
                 rtol: float = 1e-3) -> int:
    """Index of the first Poincare point after which the sequence repeats with some period
    n <= n_max to ``rtol`` (the end of a transient, e.g. after a wear update), or -1."""
    P = np.asarray(points, dtype=float)
    P = P[:, None] if P.ndim == 1 else P
    if P.shape[0] < 2 or not np.all(np.isfinite(P)):
        return -1
    Q = _normalised(P, scale)
    best = -1
    for n in range(1, min(n_max, P.shape[0] - 1) + 1):
        r = _returns(Q, n)
        bad = np.nonzero(r > rtol)[0]
        start = 0 if bad.size == 0 else int(bad[-1]) + 1
        if start + 2 * n <= r.size and (best < 0 or start < best):
            best = start
    return best


def assess_motion(points: npt.ArrayLike, exponent: ExponentEvidence | float | None = None, *,
                  scale: npt.ArrayLike | None = None, n_max: int = 16, rtol: float = 1e-3,
                  chaos_threshold: float = 0.01, k_chaotic: float = 0.5, k_regular: float = 0.2,
                  size_tolerance: float = 0.35, min_points: int = 40,
                  zero_one: float | None = None) -> MotionVerdict:
    """The verdict on the Poincare points (rows, one per excitation period, oldest first)
    and an exponent per excitation period (ExponentEvidence, a plain value, or None).
    ``zero_one``: the 0-1 test's K where the caller took it on sequences of its own (a
    bare series, :mod:`sim_core.analysis.series_verdict`); None: computed on the points."""
    P = np.asarray(points, dtype=float)
    P = P[:, None] if P.ndim == 1 else P
    if P.ndim != 2:
        raise ValueError(f"points must be a (periods, coordinates) array: got shape {P.shape}")
    for name, v, lo in (("rtol", rtol, 0.0), ("chaos_threshold", chaos_threshold, 0.0)):
        if not (math.isfinite(v) and v > lo):
            raise ValueError(f"{name} = {v!r} is invalid: allowed a finite value > 0")
    if int(n_max) != n_max or n_max < 1:
        raise ValueError(f"n_max = {n_max!r} is invalid: allowed an integer >= 1")
    if not (0.0 <= k_regular < k_chaotic <= 1.0):
        raise ValueError(f"k_regular = {k_regular!r}, k_chaotic = {k_chaotic!r} are invalid: "
                         "allowed 0 <= k_regular < k_chaotic <= 1")
    if zero_one is not None and not (math.isfinite(zero_one) and -1.0 <= zero_one <= 1.0):
        raise ValueError(f"zero_one = {zero_one!r} is invalid: allowed a finite K in [-1, 1], or None")
    ev = ExponentEvidence.point(exponent) if isinstance(exponent, (int, float)) else exponent
    if ev is not None and not math.isfinite(ev.value):
        ev = None
    nan = float("nan")
    N = P.shape[0]

    def verdict(label: str, motion: str, reason: str, period: int = 0, spread: float = nan,
                slope: float = nan, to_settle: float = nan, k: float = nan, size: float = nan) -> MotionVerdict:
        return MotionVerdict(label, motion, period, spread, slope, to_settle, k, size, ev, N, reason)

    if not np.all(np.isfinite(P)):
        return verdict("diverged", "diverged", "non-finite Poincare points")
    if N < max(min_points, 2 * n_max + 2):
        return verdict("unknown", "unknown", f"{N} Poincare points: too few (need {max(min_points, 2 * n_max + 2)})")
    Q = _normalised(P, scale)

    def trend(n: int) -> tuple[np.ndarray, float]:
        """Maxima of the period-n return distances over the window's four quarters, and the
        log-slope per period between the first and the last."""
        r = _returns(Q, n)
        quarter = r.size // 4
        q = np.maximum(np.array([np.max(r[i * quarter:(i + 1) * quarter]) for i in range(4)]), 1e-300)
        return q, float((math.log(q[3]) - math.log(q[0])) / (3 * quarter)) if quarter > 0 else 0.0

    def converging(n_top: int) -> MotionVerdict | None:
        """The smallest period m <= n_top whose return distances fall steadily: the stable orbit
        being approached (every multiple of m falls too)."""
        for m in range(1, n_top + 1):
            q, slope = trend(m)
            if q[3] < q[0] / 4 and int(np.sum(np.diff(q) < 0)) >= 2 and q[3] > rtol * 1e-6:
                to_settle = max(0.0, math.log(rtol / q[3]) / slope) if slope < 0 else nan
                return verdict("converging", "periodic",
                               f"return distances of period {m} fall by {q[0] / q[3]:.3g}x over the window "
                               f"({slope:+.3g} per period): a stable orbit not reached yet", m, float(q[3]), slope,
                               to_settle)
        return None

    # 2. period over the settled part (the last half must repeat; the settled point may lie
    #    earlier), unless a shorter period is still being approached (a slow spiral into a
    #    period-1 orbit repeats to the tolerance every few periods before it repeats every one)
    half = N // 2
    spreads = []
    for n in range(1, n_max + 1):
        r = _returns(Q, n)
        tail = float(np.max(r[half - n:])) if r.size > half - n else float(np.max(r))
        spreads.append(tail)
        if tail <= rtol:
            shorter = converging(n - 1) if n > 1 else None
            if shorter is not None:
                return shorter
            # a genuine period-n orbit has n points far apart compared with its repetition
            # error; points within 10x of it are a spiral into a shorter orbit
            close = [m for m in range(1, n) if spreads[m - 1] < 10 * tail]
            if close:
                m = close[0]
                q, slope = trend(m)
                return verdict("converging", "periodic",
                               f"period {n} repeats to {tail:.2g} but its points lie within {spreads[m - 1]:.2g} "
                               f"of each other: a slow spiral into a period-{m} orbit not reached yet", m,
                               spreads[m - 1], slope, nan)
            return verdict(f"period-{n}", "periodic", f"the last {N - half} points repeat every {n} period(s) "
                           f"to {tail:.2g} of the attractor's size (rtol {rtol:g})", n, tail, to_settle=0.0)
    n_best = int(np.argmin(spreads)) + 1

    # 3. trend of the return distances: converging to a period-n orbit, or growing
    v_conv = converging(n_max)
    if v_conv is not None:
        return v_conv
    q, slope = trend(n_best)
    if q[3] > 4 * q[0] and int(np.sum(np.diff(q) > 0)) >= 2:
        return verdict("transient", "transient", f"return distances grow {q[3] / q[0]:.3g}x over the window "
                       f"({slope:+.3g} per period)", 0, float(q[3]), slope)

    # 4. stationary and aperiodic: torus or chaos
    c = Q - Q.mean(axis=0)
    u = np.linalg.svd(c, full_matrices=False)[2][0] if c.shape[1] > 1 else np.ones(1)
    phi = c @ u
    # a chaotic attractor of m bands visits them in turn: that periodic part hides the
    # diffusion from the test unless the sequence is taken every m-th period
    # (Gottwald & Melbourne 2009, Sec. 5); the subsequences keep >= 100 points
    k = max(zero_one_k(phi[::m], n_c=50) for m in range(1, 5) if m == 1 or N // m >= 100) if zero_one is None \
        else float(zero_one)
    size = [float(np.sqrt(np.mean(np.sum((h - h.mean(axis=0)) ** 2, axis=1)))) for h in (Q[:half], Q[half:])]
    size_ratio = size[1] / size[0] if size[0] > 0 else nan
    stable_size = abs(math.log(size_ratio)) <= math.log1p(size_tolerance) if size_ratio > 0 else False
    kw: dict[str, Any] = dict(spread=float(spreads[n_best - 1]), slope=slope, k=k, size=size_ratio)
    ev_txt = "no exponent" if ev is None else (f"exponent {ev.value:+.3g} [{ev.low:+.3g}, {ev.high:+.3g}] per period"
                                               + ("" if ev.agree is None else
                                                  (", estimators agree" if ev.agree else ", estimators disagree")))
    if size_ratio > 0 and not stable_size and size_ratio < 1 and (ev is None or ev.high <= chaos_threshold) \
            and (k <= k_chaotic or (ev is not None and ev.exact)):
        # a regular cloud that shrinks: contracting onto an orbit the window cannot resolve yet
        return verdict("converging", "periodic", f"the aperiodic cloud shrinks {1 / size_ratio:.3g}x between the "
                       f"window's halves (0-1 test K = {k:.2f}, {ev_txt}): contracting, not a torus", **kw)
    if ev is not None and ev.exact:
        # the tangent-space exponent of the generating equations: the 0-1 test only informs
        if ev.value > chaos_threshold:
            return verdict("chaotic", "chaotic", f"tangent-space exponent {ev.value:+.3g} per period > "
                           f"{chaos_threshold:g} (0-1 test K = {k:.2f})", **kw)
        if ev.value < -chaos_threshold:
            return verdict("converging", "periodic", f"tangent-space exponent {ev.value:+.3g} per period: a "
                           f"stable orbit of period > {n_max}, or not reached yet", **kw)
        if stable_size:
            return verdict("quasi-periodic", "quasi_periodic", f"aperiodic, tangent-space exponent "
                           f"{ev.value:+.3g} per period, stable size ({size_ratio:.3g}), K = {k:.2f}", **kw)
        return verdict("transient", "transient", f"tangent-space exponent {ev.value:+.3g} per period but the "
                       f"cloud's size changes {size_ratio:.3g}x between the window's halves", **kw)
    if k >= k_chaotic:
        if ev is None:
            return verdict("chaotic", "chaotic", f"0-1 test K = {k:.2f} >= {k_chaotic:g}; {ev_txt}", **kw)
        if ev.low > chaos_threshold and ev.agree is not False:
            return verdict("chaotic", "chaotic", f"0-1 test K = {k:.2f}; {ev_txt} above {chaos_threshold:g}", **kw)
        return verdict("unknown", "unknown", f"0-1 test K = {k:.2f} says chaos but {ev_txt} does not "
                       f"(threshold {chaos_threshold:g})", **kw)
    if k <= k_regular:
        if not stable_size:
            return verdict("transient", "transient", f"0-1 test K = {k:.2f} (regular) but the cloud's size changes "
                           f"{size_ratio:.3g}x between the window's halves", **kw)
        if ev is not None and ev.low > chaos_threshold:
            return verdict("unknown", "unknown", f"0-1 test K = {k:.2f} (regular) but {ev_txt} above "
                           f"{chaos_threshold:g}", **kw)
        return verdict("quasi-periodic", "quasi_periodic", f"aperiodic, 0-1 test K = {k:.2f} <= {k_regular:g}, "
                       f"stable size ({size_ratio:.3g}), {ev_txt}", **kw)
    return verdict("unknown", "unknown", f"0-1 test K = {k:.2f} between {k_regular:g} and {k_chaotic:g}; {ev_txt}",
                   **kw)


class VerdictFilter:
    """Hysteresis on a stream of verdicts: the published (motion, period) changes when
    ``confirm`` consecutive windows agree on the new one (at once for "diverged", and for
    the first window of a run).  ``latency`` of a change: windows from the first window
    that said it until it was published (confirm - 1 when steady)."""

    def __init__(self, confirm: int = 2) -> None:
        if int(confirm) != confirm or confirm < 1:
            raise ValueError(f"confirm = {confirm!r} is invalid: allowed an integer >= 1")
        self.confirm = int(confirm)
        self.published: tuple[str, int] | None = None
        self._candidate: tuple[str, int] | None = None
        self._count = 0

    def reset(self) -> None:
        """Forget the history (a new run)."""
        self.published, self._candidate, self._count = None, None, 0

    def update(self, v: MotionVerdict) -> tuple[str, int]:
        """The (motion, period) to publish after verdict ``v``."""
        new = (v.motion, v.period if v.motion == "periodic" else 0)
        if self.published is None or new == self.published or v.motion == "diverged":
            self.published, self._candidate, self._count = new, None, 0
            return new
        if new == self._candidate:
            self._count += 1
        else:
            self._candidate, self._count = new, 1
        if self._count >= self.confirm:
            self.published, self._candidate, self._count = new, None, 0
        return self.published
