"""Largest Lyapunov exponent of a scalar time series by Rosenstein's method.

Rosenstein, Collins & De Luca (1993), "A practical method for calculating largest
Lyapunov exponents from small data sets", Physica D 65, 117-134:

1. delay embedding Y_i = (x_i, x_{i+tau}, ..., x_{i+(m-1)tau}), i = 0..M-1,
   M = N - (m - 1) tau;
2. for every Y_i its nearest neighbour Y_j with |i - j| > w (Theiler window),
   found with a KD-tree (scipy.spatial.cKDTree), not an O(M^2) scan;
3. the mean log divergence y(k) = < ln ||Y_{i+k} - Y_{j+k}|| > over all pairs, for
   k = 0..K (the divergence horizon);
4. lambda = slope of a least-squares line through y(k) over the fit range
   [k_1, k_2], divided by the sampling interval.

The fit range, unless given, is the linear region of y(k) found by
:func:`linear_region`: a fixed fraction of the horizon mixes in the initial
alignment and the bend into saturation and biases the exponent low (18 % on
Roessler).  Rosenstein et al. (1993, sec. 3) and Kantz & Schreiber, "Nonlinear
Time Series Analysis", 2nd ed. (2004), sec. 5.3, both ask for the slope of the
region of linear growth between the two, to be read off the curve; the rule
here makes that reading automatic (see :func:`linear_region`).

Embedding choices (Kantz & Schreiber ch. 3, Rosenstein sec. 3): dimension m a
little above the attractor's (5 by default: enough for the flows here, the
reducer's attractor included); delay tau = first lag where the autocorrelation
falls below 1/e; Theiler window w = one mean period (1 / power-weighted mean
frequency), so that neighbours are not successive points of one orbit strand.

Units: the exponent is returned per unit of the time in which ``dt`` is given
(``per_time``) and per sample (``per_sample``); for a stroboscopic or mesh-period
sampling use :func:`to_per_period` to convert.  Model-free: it works on any
series, so it validates its input and raises ``SeriesError`` (a ValueError)
with the reason rather than returning a number for a series it cannot handle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.spatial import cKDTree

__all__ = [
    "SeriesError",
    "check_series",
    "slope_window_samples",
    "RosensteinResult",
    "rosenstein",
    "embed",
    "nearest_neighbours",
    "nearest_neighbours_bruteforce",
    "divergence_curve",
    "autocorrelation_delay",
    "mean_period",
    "to_per_period",
    "LinearRegion",
    "linear_region",
]


class SeriesError(ValueError):
    """A time series that Rosenstein's method cannot be applied to, with the reason."""


@dataclass(frozen=True)
class RosensteinResult:
    """Largest Lyapunov exponent and the divergence curve it was fitted on.

    per_sample: slope of y(k) [1/sample]; per_time: per_sample / dt [1/unit of dt];
    k, divergence: the curve y(k) = <ln d(k)>; fit: (k_1, k_2) used; r2: coefficient of
    determination of the fit; pairs: number of neighbour pairs averaged; region: the
    linear region the fit range came from (None when ``fit`` was given); block_slopes:
    the slope [1/sample] over the same fit range of the curves of ``blocks`` disjoint
    blocks of reference points (empty unless asked for), whose spread gives the
    exponent's uncertainty (:attr:`stderr`).
    """

    per_sample: float
    per_time: float
    dt: float
    dimension: int
    delay: int
    theiler: int
    horizon: int
    fit: tuple[int, int]
    k: np.ndarray
    divergence: np.ndarray
    r2: float
    pairs: int
    region: LinearRegion | None = None
    block_slopes: np.ndarray = field(default_factory=lambda: np.empty(0))

    @property
    def stderr(self) -> float:
        """Standard error of ``per_time`` from the block slopes (nan with fewer than 2 blocks)."""
        return block_stderr(self.block_slopes) / self.dt

    def as_dict(self) -> dict[str, Any]:
        d = {
            "lyapunov_per_time": self.per_time, "lyapunov_per_sample": self.per_sample, "dt": self.dt,
            "dimension": self.dimension, "delay": self.delay, "theiler": self.theiler,
            "horizon": self.horizon, "fit": list(self.fit), "r2": self.r2, "pairs": self.pairs,
        }
        if self.region is not None:
            d["fit_from"] = "linear_region" if self.region.exponential else "no_linear_region"
        return d


@dataclass(frozen=True)
class LinearRegion:
    """The region of linear growth of a divergence curve and the line fitted over it.

    k1, k2: fit range (inclusive, in samples); slope [1/sample], intercept; r2: coefficient
    of determination; rise: y(k2) - y(k1) of the fitted line; exponential: whether a
    region of sustained growth was found (False: the fit spans the whole curve after the
    initial transient, and the slope measures the absence of divergence).
    """

    k1: int
    k2: int
    slope: float
    intercept: float
    r2: float
    rise: float
    exponential: bool


def block_stderr(slopes: np.ndarray) -> float:
    if slopes.size < 2:
        return float("nan")
    return float(np.std(slopes, ddof=1) / math.sqrt(slopes.size))


def _line(k: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares line through the finite points: (slope, intercept, r2)."""
    good = np.isfinite(y)
    kk, yy = k[good], y[good]
    if kk.size < 2:
        return float("nan"), float("nan"), float("nan")
    slope, icpt = np.polyfit(kk, yy, 1)
    ss = float(np.sum((yy - yy.mean()) ** 2))
    r2 = float(1 - np.sum((yy - (slope * kk + icpt)) ** 2) / ss) if ss > 0 else 1.0
    return float(slope), float(icpt), r2


def linear_region(y: npt.ArrayLike, start: int = 0, window: int = 3, plateau: float = 0.8,
                  min_rise: float = 0.5) -> LinearRegion:
    """The linear region of a divergence curve y(k), k = 0..K, and its slope.

    Rosenstein et al. (1993) and Kantz & Schreiber (2004, sec. 5.3) read the exponent off
    the region where ln(divergence) grows linearly: after the initial transient (the
    separation vector aligning with the most unstable direction, and the noise that
    chose the neighbours decorrelating) and before the separations reach the size of
    the attractor and y(k) saturates.  The rule:

    1. local slope s(k): least-squares slope of y over [k, k + window] (window: about a
       mean period for a flow, so that the modulation of the divergence along the orbit
       averages out), for k >= ``start`` (the end of the initial transient);
    2. the steepest window k* and s* = s(k*); the region is the run of windows around k*
       whose slope stays above ``plateau`` x s* (a plateau of s(k), ended on the right by
       the bend into saturation and on the left by the transient), and the exponent is
       the least-squares slope of y over the union of those windows;
    3. the region counts as exponential growth only when s* > 0 and the fitted line rises
       by at least ``min_rise`` (in ln units) across it; otherwise there is no region of
       sustained divergence (a periodic or quasi-periodic series, whose y(k) only wobbles
       about a constant) and the fit spans the whole curve from ``start``, so that the
       slope measures the absence of growth instead of the steepest wobble.
    """
    y = np.asarray(y, dtype=float)
    K = y.size - 1
    start = int(min(max(0, start), max(0, K - 2)))
    window = int(max(1, min(window, K - start)))
    k = np.arange(K + 1, dtype=float)
    n_w = K - start - window + 1
    slopes = np.full(n_w, np.nan)
    # Local slopes by cumulative sums (one pass, not a polyfit per window).
    kk, yy = k[start:], y[start:]
    ok = np.isfinite(yy)
    if n_w >= 1 and ok.all():
        c1 = np.concatenate(([0.0], np.cumsum(kk)))
        cy = np.concatenate(([0.0], np.cumsum(yy)))
        ckk = np.concatenate(([0.0], np.cumsum(kk * kk)))
        cky = np.concatenate(([0.0], np.cumsum(kk * yy)))
        n = window + 1
        a, b = np.arange(n_w), np.arange(n_w) + n
        sk, sy, skk, sky = c1[b] - c1[a], cy[b] - cy[a], ckk[b] - ckk[a], cky[b] - cky[a]
        slopes = (n * sky - sk * sy) / (n * skk - sk * sk)
    elif n_w >= 1:
        for q in range(n_w):
            slopes[q] = _line(kk[q:q + window + 1], yy[q:q + window + 1])[0]
    if n_w >= 1 and np.isfinite(slopes).any():
        q_best = int(np.nanargmax(slopes))
        s_best = float(slopes[q_best])
        q1 = q2 = q_best
        if s_best > 0:
            lim = plateau * s_best
            while q1 > 0 and slopes[q1 - 1] >= lim:
                q1 -= 1
            while q2 < n_w - 1 and slopes[q2 + 1] >= lim:
                q2 += 1
        k1, k2 = start + q1, start + q2 + window
        slope, icpt, r2 = _line(k[k1:k2 + 1], y[k1:k2 + 1])
        rise = slope * (k2 - k1)
        if s_best > 0 and rise >= min_rise:
            return LinearRegion(k1, k2, slope, icpt, r2, float(rise), True)
    k1, k2 = start, K
    slope, icpt, r2 = _line(k[k1:], y[k1:])
    return LinearRegion(k1, k2, slope, icpt, r2, float(slope * (k2 - k1)), False)


def check_series(x: npt.ArrayLike) -> np.ndarray:
    """``x`` as a 1-D float array fit for the model-free estimators: SeriesError when it is
    not 1-D, empty, holds NaN or inf (the first index named) or is constant."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise SeriesError(f"series must be one-dimensional, got shape {x.shape}")
    if x.size == 0:
        raise SeriesError("series is empty")
    bad = ~np.isfinite(x)
    if bad.any():
        raise SeriesError(f"series holds {int(bad.sum())} NaN or infinite values (first at index {int(np.argmax(bad))})")
    if np.ptp(x) == 0.0 or np.std(x) <= 1e-14 * max(1.0, float(np.max(np.abs(x)))):
        raise SeriesError("series is constant: a Lyapunov exponent is undefined")
    return x


def embed(x: npt.ArrayLike, dimension: int, delay: int) -> np.ndarray:
    """Delay embedding, shape (N - (m - 1) tau, m)."""
    x = np.asarray(x, dtype=float)
    m_pts = x.size - (dimension - 1) * delay
    if m_pts <= 0:
        raise SeriesError(
            f"series of {x.size} samples is too short for dimension = {dimension} and delay = {delay}"
        )
    idx = np.arange(m_pts)[:, None] + delay * np.arange(dimension)[None, :]
    return x[idx]


def _nearest_direct(pts: np.ndarray, theiler: int, usable: int, min_distance: float,
                    k_cap: int | None = None) -> np.ndarray | None:
    """Index of the nearest neighbour of each of the first ``usable`` points among the
    first ``usable`` points, excluding |i - j| <= theiler and neighbours closer than
    ``min_distance`` (repeats of the same state, e.g. a periodic orbit sampled in
    phase, whose separation is round-off rather than dynamics).  KD-tree queries with
    a growing number of candidates, in chunks to bound memory."""
    tree = cKDTree(pts)
    nn = np.full(usable, -1, dtype=np.int64)
    todo = np.arange(usable)
    k = 8
    while todo.size:
        kk = min(k, usable)
        chunk = max(1, 4_000_000 // kk)
        still = []
        for c0 in range(0, todo.size, chunk):
            idx = todo[c0:c0 + chunk]
            dist, j = tree.query(pts[idx], k=kk)
            dist, j = np.atleast_2d(dist), np.atleast_2d(j)
            ok = (np.abs(j - idx[:, None]) > theiler) & (dist > min_distance) & (j < usable)
            if k_cap is not None and min_distance > 0 and kk < usable and \
                    np.mean(np.all(dist <= min_distance, axis=1)) > 0.5:
                return None  # most states repeat exactly (in-phase periodic): the clustered search is faster
            found = ok.any(axis=1)
            first = np.argmax(ok, axis=1)
            nn[idx[found]] = j[found, first[found]]
            still.append(idx[~found])
        todo = np.concatenate(still) if still else todo[:0]
        if kk >= usable:
            break
        if k_cap is not None and todo.size and k * 4 > k_cap:
            return None  # many exact repeats: let the clustered search take over
        k *= 4
    if todo.size:
        raise SeriesError(f"no neighbour outside the Theiler window = {theiler} for {todo.size} points: series too short")
    return nn


@njit(cache=True)
def _pick_clustered(todo: np.ndarray, dist: np.ndarray, idx: np.ndarray, cluster: np.ndarray, order: np.ndarray,
                    starts: np.ndarray, theiler: int, min_distance: float, n_cl: int,
                    nn: np.ndarray) -> np.ndarray:  # pragma: no cover
    """For each point of ``todo``: the time-nearest member outside the Theiler window of the
    nearest admissible cluster among its candidates (dist, idx: KD-tree rows); returns the
    points left without one.  Members of cluster c are order[starts[c]:starts[c + 1]],
    sorted by time index."""
    left = np.empty(todo.size, dtype=np.int64)
    n_left = 0
    for row in range(todo.size):
        i = todo[row]
        done = False
        for q in range(idx.shape[1]):
            c = idx[row, q]
            if dist[row, q] <= min_distance or c >= n_cl or c == cluster[i]:
                continue
            m = order[starts[c]:starts[c + 1]]
            lo = np.searchsorted(m, i - theiler)
            hi = np.searchsorted(m, i + theiler, side="right")
            if lo > 0:
                nn[i] = m[lo - 1]
                done = True
                break
            if hi < m.size:
                nn[i] = m[hi]
                done = True
                break
        if not done:
            left[n_left] = i
            n_left += 1
    return left[:n_left]


def _nearest_clustered(pts: np.ndarray, theiler: int, usable: int, min_distance: float, cluster: np.ndarray) -> np.ndarray:
    """Nearest neighbours when many states repeat (a periodic orbit sampled in phase):
    search among one representative per cluster of identical states, then pick a member
    of the nearest admissible cluster outside the Theiler window (:func:`_pick_clustered`)."""
    cluster = np.ascontiguousarray(cluster, dtype=np.int64)
    n_cl = int(cluster.max()) + 1
    order = np.argsort(cluster, kind="stable").astype(np.int64)
    starts = np.searchsorted(cluster[order], np.arange(n_cl + 1)).astype(np.int64)
    reps = pts[order[starts[:-1]]]
    tree = cKDTree(reps)
    nn = np.full(usable, -1, dtype=np.int64)
    k = min(8, n_cl)
    todo = np.arange(usable, dtype=np.int64)
    while todo.size:
        dist, idx = tree.query(pts[todo], k=k)
        dist = np.ascontiguousarray(np.atleast_2d(dist).reshape(todo.size, -1), dtype=float)
        idx = np.ascontiguousarray(np.atleast_2d(idx).reshape(todo.size, -1), dtype=np.int64)
        todo = _pick_clustered(todo, dist, idx, cluster, order, starts, int(theiler), float(min_distance), n_cl, nn)
        if k >= n_cl:
            break
        k = min(4 * k, n_cl)
    if todo.size:
        raise SeriesError(f"no neighbour outside the Theiler window = {theiler} for {todo.size} points: series too short")
    return nn


def nearest_neighbours(Y: np.ndarray, theiler: int, usable: int, min_distance: float = 0.0) -> np.ndarray:
    """Index of the nearest neighbour of each of the first ``usable`` points among the
    first ``usable`` points, excluding |i - j| <= theiler and neighbours closer than
    ``min_distance`` (repeats of the same state, e.g. a periodic orbit sampled in
    phase, whose separation is round-off rather than dynamics).  KD-tree queries; when
    states repeat, the search runs over one representative per cluster of repeats, so
    an in-phase periodic series costs no more than a chaotic one."""
    pts = Y[:usable]
    if min_distance > 0:
        nn = _nearest_direct(pts, theiler, usable, min_distance, k_cap=128)
        if nn is not None:
            return nn
        cells = np.floor(pts / min_distance).astype(np.int64)
        _, cluster = np.unique(cells, axis=0, return_inverse=True)
        return _nearest_clustered(pts, theiler, usable, min_distance, cluster.ravel())
    # Without k_cap, _nearest_direct never returns None (it raises SeriesError instead).
    return cast(np.ndarray, _nearest_direct(pts, theiler, usable, min_distance))


@njit(cache=True)
def nearest_neighbours_bruteforce(Y: np.ndarray, theiler: int, usable: int,
                                  min_distance: float = 0.0) -> np.ndarray:  # pragma: no cover - numba
    """O(M^2) reference of :func:`nearest_neighbours` (for tests and the benchmark)."""
    floor = min_distance * min_distance
    m = Y.shape[1]
    nn = np.full(usable, -1, dtype=np.int64)
    for i in range(usable):
        best = np.inf
        for j in range(usable):
            if abs(i - j) <= theiler:
                continue
            d = 0.0
            for c in range(m):
                t = Y[i, c] - Y[j, c]
                d += t * t
            if d <= floor:
                continue
            if d < best:
                best = d
                nn[i] = j
    return nn


@njit(cache=True)
def _divergence(Y: np.ndarray, nn: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - numba
    n = nn.size
    m = Y.shape[1]
    out = np.empty(horizon + 1)
    count = np.zeros(horizon + 1, dtype=np.int64)
    for k in range(horizon + 1):
        s = 0.0
        c = 0
        for i in range(n):
            j = nn[i]
            d = 0.0
            for q in range(m):
                t = Y[i + k, q] - Y[j + k, q]
                d += t * t
            if d > 0.0:
                s += 0.5 * math.log(d)
                c += 1
        out[k] = s / c if c > 0 else np.nan
        count[k] = c
    return out, count


@njit(cache=True)
def _divergence_blocks(Y: np.ndarray, nn: np.ndarray, horizon: int,
                       blocks: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - numba
    """y(k) of each of ``blocks`` contiguous blocks of reference points, shape (blocks, K + 1),
    and of all of them (one pass for both)."""
    n = nn.size
    m = Y.shape[1]
    s = np.zeros((blocks, horizon + 1))
    c = np.zeros((blocks, horizon + 1))
    for i in range(n):
        b = min(blocks - 1, i * blocks // n)
        j = nn[i]
        for k in range(horizon + 1):
            d = 0.0
            for q in range(m):
                t = Y[i + k, q] - Y[j + k, q]
                d += t * t
            if d > 0.0:
                s[b, k] += 0.5 * math.log(d)
                c[b, k] += 1.0
    out = np.full((blocks, horizon + 1), np.nan)
    total = np.full(horizon + 1, np.nan)
    for k in range(horizon + 1):
        st = 0.0
        ct = 0.0
        for b in range(blocks):
            st += s[b, k]
            ct += c[b, k]
            if c[b, k] > 0:
                out[b, k] = s[b, k] / c[b, k]
        if ct > 0:
            total[k] = st / ct
    return out, total


def slope_window_samples(slope_window: int | None, theiler: int, horizon: int) -> int:
    """The local-slope window of :func:`linear_region` [samples]: ``slope_window`` where given
    (validated), else one Theiler window, at most K / 4."""
    if slope_window is None:
        return max(2, min(theiler, horizon // 4))
    if isinstance(slope_window, bool) or int(slope_window) != slope_window or not 2 <= slope_window <= horizon // 2:
        raise SeriesError(f"slope_window = {slope_window!r} is invalid: allowed an integer in [2, horizon / 2 = "
                          f"{horizon // 2}] (samples)")
    return int(slope_window)


def block_slopes(curves: np.ndarray, fit: tuple[int, int]) -> np.ndarray:
    """Least-squares slope of each row of ``curves`` over k = fit[0]..fit[1]."""
    k = np.arange(fit[0], fit[1] + 1, dtype=float)
    return np.array([_line(k, row[fit[0]:fit[1] + 1])[0] for row in curves])


def divergence_curve(Y: np.ndarray, nn: np.ndarray, horizon: int) -> np.ndarray:
    """y(k) = < ln ||Y_{i+k} - Y_{nn(i)+k}|| > for k = 0..horizon."""
    y, _ = _divergence(np.ascontiguousarray(Y), np.ascontiguousarray(nn, dtype=np.int64), int(horizon))
    return y


def autocorrelation_delay(x: npt.ArrayLike, threshold: float = 1.0 / math.e, max_lag: int | None = None) -> int:
    """First lag where the autocorrelation falls below ``threshold`` (a default delay)."""
    x = check_series(x)
    x = cast(np.ndarray, x - x.mean())
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    ac /= ac[0]
    lim = n // 4 if max_lag is None else max_lag
    below = np.where(ac[1:lim] < threshold)[0]
    return int(below[0] + 1) if below.size else max(1, lim // 10)


def mean_period(x: npt.ArrayLike) -> float:
    """Mean period in samples, 1 / (power-weighted mean frequency) (Rosenstein's Theiler choice)."""
    x = check_series(x)
    p = np.abs(np.fft.rfft(x - x.mean())) ** 2
    f = np.fft.rfftfreq(x.size)
    fm = np.sum(f[1:] * p[1:]) / np.sum(p[1:])
    return float(1.0 / fm) if fm > 0 else float(x.size)


def rosenstein(
    x: npt.ArrayLike,
    dt: float = 1.0,
    dimension: int = 5,
    delay: int | None = None,
    theiler: int | None = None,
    horizon: int | None = None,
    fit: tuple[int, int] | None = None,
    noise_floor: float = 1e-9,
    blocks: int = 0,
    slope_window: int | None = None,
) -> RosensteinResult:
    """Largest Lyapunov exponent of the scalar series ``x`` sampled every ``dt``.

    dimension: embedding dimension m >= 1; delay: tau in samples (default: first
    1/e crossing of the autocorrelation); theiler: window w in samples (default: one
    mean period, as Rosenstein et al. suggest); horizon: K, steps followed (default
    min(M/10, 5 mean periods)); fit: (k_1, k_2) range of k for the slope (default: the
    linear region of y(k), :func:`linear_region`, searched from k = (m - 1) tau + 1 --
    up to there the pair still shares the samples whose noise made them nearest
    neighbours -- with local-slope windows of one Theiler window, at most K / 4);
    noise_floor: neighbours closer than noise_floor x the attractor's RMS radius are
    treated as the same state and skipped (default 1e-9; 0 disables); blocks: when >= 2,
    the slope over the same fit range is also taken on the curves of that many disjoint
    blocks of reference points (``block_slopes``, ``stderr``).  Each is validated
    against the series length.
    """
    x = check_series(x)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise SeriesError(f"dt = {dt!r} is invalid: allowed a finite value > 0")
    if int(dimension) != dimension or dimension < 1:
        raise SeriesError(f"dimension = {dimension!r} is invalid: allowed an integer >= 1")
    dimension = int(dimension)
    if delay is None:
        delay = autocorrelation_delay(x)
    if int(delay) != delay or delay < 1:
        raise SeriesError(f"delay = {delay!r} is invalid: allowed an integer >= 1 (samples)")
    delay = int(delay)
    Y = embed(x, dimension, delay)
    M = Y.shape[0]
    T = mean_period(x)
    if theiler is None:
        theiler = int(math.ceil(T))
    if int(theiler) != theiler or theiler < 0:
        raise SeriesError(f"theiler = {theiler!r} is invalid: allowed an integer >= 0 (samples)")
    theiler = int(theiler)
    if horizon is None:
        horizon = int(max(4, min(M // 10, 5 * T)))
    if int(horizon) != horizon or horizon < 2:
        raise SeriesError(f"horizon = {horizon!r} is invalid: allowed an integer >= 2 (samples)")
    horizon = int(horizon)
    usable = M - horizon
    if usable < 2 * theiler + 10:
        raise SeriesError(
            f"series of {x.size} samples is too short: the embedding (dimension = {dimension}, delay = {delay}) "
            f"leaves {M} points, and horizon = {horizon} with theiler = {theiler} needs at least "
            f"{2 * theiler + 10 + horizon}"
        )
    if fit is not None:
        k1, k2 = int(fit[0]), int(fit[1])
        if not (0 <= k1 < k2 <= horizon):
            raise SeriesError(f"fit = {fit!r} is invalid: allowed 0 <= k_1 < k_2 <= horizon = {horizon}")
    if not (noise_floor >= 0 and math.isfinite(noise_floor)):
        raise SeriesError(f"noise_floor = {noise_floor!r} is invalid: allowed a finite value >= 0")
    if int(blocks) != blocks or blocks < 0 or blocks == 1:
        raise SeriesError(f"blocks = {blocks!r} is invalid: allowed 0 (none) or an integer >= 2")
    radius = float(np.sqrt(np.mean(np.sum((Y - Y.mean(axis=0)) ** 2, axis=1))))
    nn = nearest_neighbours(Y, theiler, usable, noise_floor * radius)
    curves = np.empty((0, horizon + 1))
    if blocks:
        # One pass for the blocks and the whole (the sums differ from _divergence's in
        # rounding only; without blocks the curve is exactly the one of before).
        curves, y = _divergence_blocks(np.ascontiguousarray(Y), np.ascontiguousarray(nn, dtype=np.int64), horizon,
                                       int(blocks))
    else:
        y = divergence_curve(Y, nn, horizon)
    region: LinearRegion | None = None
    if fit is None:
        region = linear_region(y, start=(dimension - 1) * delay + 1, window=slope_window_samples(slope_window, theiler, horizon))
        k1, k2 = region.k1, region.k2
    k = np.arange(horizon + 1)
    sel = slice(k1, k2 + 1)
    kk, yy = k[sel].astype(float), y[sel]
    good = np.isfinite(yy)
    if good.sum() < 2:
        raise SeriesError("neighbour distances vanish over the fit range (a periodic series sampled exactly in phase?)")
    slope, icpt = np.polyfit(kk[good], yy[good], 1)
    resid = yy[good] - (slope * kk[good] + icpt)
    ss = np.sum((yy[good] - yy[good].mean()) ** 2)
    r2 = float(1 - np.sum(resid**2) / ss) if ss > 0 else 1.0
    bs = block_slopes(curves, (k1, k2)) if blocks else np.empty(0)
    return RosensteinResult(float(slope), float(slope / dt), float(dt), dimension, delay, theiler,
                            horizon, (k1, k2), k, y, r2, int(nn.size), region, bs)


def to_per_period(per_time: float, period: float) -> float:
    """Convert an exponent per unit time into one per period of length ``period``."""
    return per_time * period
