"""Largest Lyapunov exponent of a scalar time series by Kantz's method.

Kantz (1994), "A robust method to estimate the maximal Lyapunov exponent of a time
series", Phys. Lett. A 185, 77-87; Kantz & Schreiber, "Nonlinear Time Series
Analysis", 2nd ed. (2004), sec. 5.3, eq. (5.3):

    S(k) = < ln( (1 / |U_i|) sum_{j in U_i} |x_{i+k} - x_{j+k}| ) >_i ,

with Y_i the delay vectors (as in :mod:`sim_core.analysis.lyapunov`), U_i the
neighbours of Y_i within a ball of radius eps (maximum norm, |i - j| > Theiler
window), and x_{i+k} the newest component of Y_{i+k} (the book's scalar distance).
Averaging the distances of a whole ball before the logarithm makes S(k) far less
sensitive to one unlucky pair than Rosenstein's nearest neighbour; with eps above the
noise level the noise adds a floor to the distances instead of choosing them.
S(k) is computed for several eps; where the dynamics is chaotic every curve has a
linear region of the same slope, lambda (Kantz & Schreiber: "a robust linear
increase ... for all eps").  The slope is read off each curve's linear region
(:func:`sim_core.analysis.lyapunov.linear_region`) and the exponent is the median
over the radii whose curves have enough neighbours.

Noise floor: the radii are set from the distribution of neighbour distances, and
radii below ``noise_floor`` x the attractor's RMS radius are dropped; the linear
region is searched only from k = (m - 1) tau + 1, when the samples whose noise chose
the neighbours have left the delay vectors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.spatial import cKDTree

from sim_core.analysis.lyapunov import (
    LinearRegion,
    SeriesError,
    autocorrelation_delay,
    block_slopes,
    block_stderr,
    check_series,
    embed,
    linear_region,
    mean_period,
    slope_window_samples,
)

__all__ = ["KantzResult", "kantz"]


@dataclass(frozen=True)
class KantzResult:
    """Largest Lyapunov exponent by Kantz's method and the curves S(k) it was read off.

    per_sample [1/sample], per_time = per_sample / dt: the median of the slopes of the
    usable curves; eps: the radii (absolute, in the units of x); k, S: the curves,
    shape (len(eps), K + 1); neighbours: mean ball size per radius; references: reference
    points per radius with >= min_neighbours; slopes: per radius [1/sample] (nan where
    unusable); regions: the linear region of each radius (None where unusable); fit, r2, region:
    those of the radius whose slope is the median (the curve to plot); block_slopes:
    that radius' slope over its fit range on disjoint blocks of reference points.
    """

    per_sample: float
    per_time: float
    dt: float
    dimension: int
    delay: int
    theiler: int
    horizon: int
    eps: np.ndarray
    k: np.ndarray
    S: np.ndarray
    neighbours: np.ndarray
    references: np.ndarray
    slopes: np.ndarray
    regions: tuple[LinearRegion | None, ...]
    fit: tuple[int, int]
    r2: float
    region: LinearRegion
    block_slopes: np.ndarray = field(default_factory=lambda: np.empty(0))

    @property
    def stderr(self) -> float:
        """Standard error of ``per_time`` from the block slopes (nan with fewer than 2 blocks)."""
        return block_stderr(self.block_slopes) / self.dt

    def as_dict(self) -> dict[str, Any]:
        return {"lyapunov_per_time": self.per_time, "lyapunov_per_sample": self.per_sample, "dt": self.dt,
                "dimension": self.dimension, "delay": self.delay, "theiler": self.theiler, "horizon": self.horizon,
                "eps": self.eps.tolist(), "slopes_per_sample": self.slopes.tolist(), "fit": list(self.fit),
                "r2": self.r2, "method": "kantz"}


@njit(cache=True)
def _kantz_curves(x: np.ndarray, refs: np.ndarray, nbr: np.ndarray, dist: np.ndarray, eps: np.ndarray,
                  theiler: int, horizon: int, last: int, min_nb: int, floor: float,
                  blocks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - numba
    """S(k) per radius, and per radius and block; mean ball sizes and counts of references.

    nbr, dist: KD-tree candidates of each reference (row), ascending distance, index
    n_points where absent; ``last`` = (m - 1) tau: offset of the newest component."""
    n_e = eps.size
    n_r = refs.size
    S = np.zeros((n_e, horizon + 1))
    cnt = np.zeros(n_e)
    nb_sum = np.zeros(n_e)
    Sb = np.zeros((n_e, blocks, horizon + 1))
    cb = np.zeros((n_e, blocks))
    acc = np.zeros(horizon + 1)
    n_pts = x.size - last - horizon
    for r in range(n_r):
        i = refs[r]
        b = min(blocks - 1, r * blocks // n_r)
        for e in range(n_e):
            acc[:] = 0.0
            nb = 0
            for q in range(nbr.shape[1]):
                j = nbr[r, q]
                if j >= n_pts or dist[r, q] > eps[e]:
                    break
                if abs(i - j) <= theiler or dist[r, q] <= floor:
                    continue
                nb += 1
                for k in range(horizon + 1):
                    acc[k] += abs(x[i + last + k] - x[j + last + k])
            if nb < min_nb:
                continue
            ok = True
            for k in range(horizon + 1):
                if acc[k] <= 0.0:
                    ok = False
                    break
            if not ok:
                continue
            cnt[e] += 1.0
            nb_sum[e] += nb
            cb[e, b] += 1.0
            for k in range(horizon + 1):
                v = math.log(acc[k] / nb)
                S[e, k] += v
                Sb[e, b, k] += v
    for e in range(n_e):
        if cnt[e] > 0:
            S[e] /= cnt[e]
            nb_sum[e] /= cnt[e]
        else:
            S[e] = np.nan
        for b in range(blocks):
            if cb[e, b] > 0:
                Sb[e, b] /= cb[e, b]
            else:
                Sb[e, b] = np.nan
    return S, Sb, nb_sum, cnt


def _positive_int(name: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or int(v) != v or v < lo:
        raise SeriesError(f"{name} = {v!r} is invalid: allowed an integer >= {lo}")
    return int(v)


def kantz(
    x: npt.ArrayLike,
    dt: float = 1.0,
    dimension: int = 5,
    delay: int | None = None,
    theiler: int | None = None,
    horizon: int | None = None,
    eps: npt.ArrayLike | None = None,
    references: int = 2000,
    min_neighbours: int = 5,
    max_neighbours: int = 64,
    noise_floor: float = 1e-9,
    blocks: int = 0,
    slope_window: int | None = None,
) -> KantzResult:
    """Largest Lyapunov exponent of the scalar series ``x`` sampled every ``dt`` (Kantz 1994).

    dimension, delay, theiler, horizon: as :func:`sim_core.analysis.lyapunov.rosenstein`
    (defaults m = 5, tau at the 1/e autocorrelation, w = one mean period, K = min(M / 10,
    5 mean periods)); eps: ball radii in the units of x (maximum norm; default four radii
    from 1x to 4x, a factor sqrt(2) apart, the median distance of a reference point to its
    ``min_neighbours``-th admissible neighbour); references: number of reference points,
    evenly spread over the series (the method's cost is proportional to it; all points
    when larger than the series); min_neighbours: a ball with fewer is skipped;
    max_neighbours: the ball keeps at most this many nearest members (bounds the cost
    and memory); noise_floor: radii and neighbours below noise_floor x the RMS radius of
    the embedded attractor are dropped; blocks: 0, or >= 2 disjoint blocks of reference
    points for the slope's spread.
    """
    x = check_series(x)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise SeriesError(f"dt = {dt!r} is invalid: allowed a finite value > 0")
    dimension = _positive_int("dimension", dimension, 1)
    delay = _positive_int("delay", autocorrelation_delay(x) if delay is None else delay, 1)
    Y = embed(x, dimension, delay)
    M = Y.shape[0]
    T = mean_period(x)
    if theiler is None:
        theiler = int(math.ceil(T))
    theiler = _positive_int("theiler", theiler, 0)
    if horizon is None:
        horizon = int(max(4, min(M // 10, 5 * T)))
    horizon = _positive_int("horizon", horizon, 2)
    references = _positive_int("references", references, 10)
    min_neighbours = _positive_int("min_neighbours", min_neighbours, 1)
    max_neighbours = _positive_int("max_neighbours", max_neighbours, min_neighbours)
    if int(blocks) != blocks or blocks < 0 or blocks == 1:
        raise SeriesError(f"blocks = {blocks!r} is invalid: allowed 0 (none) or an integer >= 2")
    if not (isinstance(noise_floor, (int, float)) and math.isfinite(noise_floor) and noise_floor >= 0):
        raise SeriesError(f"noise_floor = {noise_floor!r} is invalid: allowed a finite value >= 0")
    usable = M - horizon
    if usable < 2 * theiler + 10:
        raise SeriesError(
            f"series of {x.size} samples is too short: the embedding (dimension = {dimension}, delay = {delay}) "
            f"leaves {M} points, and horizon = {horizon} with theiler = {theiler} needs at least "
            f"{2 * theiler + 10 + horizon}"
        )
    pts = Y[:usable]
    radius = float(np.sqrt(np.mean(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))))
    floor = noise_floor * radius
    n_ref = min(references, usable)
    refs = np.unique(np.linspace(0, usable - 1, n_ref).round().astype(np.int64))
    tree = cKDTree(pts)
    # Candidates: the nearest points, enough to fill a ball after the Theiler window
    # removes the reference's own strand (about 2 w / (samples per strand crossing)).
    kq = min(usable, max_neighbours + 2 * theiler // max(1, delay) + 1)
    dist, nbr = tree.query(pts[refs], k=kq, p=np.inf)
    dist = np.ascontiguousarray(np.atleast_2d(dist).reshape(refs.size, -1), dtype=float)
    nbr = np.ascontiguousarray(np.atleast_2d(nbr).reshape(refs.size, -1), dtype=np.int64)
    admissible = (np.abs(nbr - refs[:, None]) > theiler) & (dist > floor) & np.isfinite(dist)
    if eps is None:
        rank = np.cumsum(admissible, axis=1)
        hit = rank >= min_neighbours
        has = hit.any(axis=1)
        if not has.any():
            raise SeriesError(f"no reference point has {min_neighbours} neighbours outside the Theiler window = "
                              f"{theiler}: series too short or max_neighbours = {max_neighbours} too small")
        d_min = dist[has, np.argmax(hit[has], axis=1)]
        base = float(np.median(d_min))
        eps_arr = base * np.sqrt(2.0) ** np.arange(4)
    else:
        eps_arr = np.atleast_1d(np.asarray(eps, dtype=float))
        if eps_arr.size == 0 or not np.all(np.isfinite(eps_arr)) or np.any(eps_arr <= 0):
            raise SeriesError(f"eps = {eps!r} is invalid: allowed one or more finite radii > 0")
        eps_arr = np.sort(eps_arr)
    eps_arr = eps_arr[eps_arr > floor]
    if eps_arr.size == 0:
        raise SeriesError(f"every eps is below the noise floor {floor:.3g} (noise_floor = {noise_floor} x RMS radius)")
    # Rows come sorted by distance: the kernel stops at the first candidate beyond eps.
    nb_blocks = max(1, int(blocks))
    S, Sb, nb_mean, cnt = _kantz_curves(x, refs, nbr, dist, eps_arr, theiler, horizon, (dimension - 1) * delay,
                                        min_neighbours, floor, nb_blocks)
    start = (dimension - 1) * delay + 1
    window = slope_window_samples(slope_window, theiler, horizon)
    slopes = np.full(eps_arr.size, np.nan)
    regions: list[LinearRegion | None] = []
    for e in range(eps_arr.size):
        if cnt[e] < max(10, 0.1 * refs.size) or not np.all(np.isfinite(S[e])):
            regions.append(None)
            continue
        reg = linear_region(S[e], start=start, window=window)
        regions.append(reg)
        slopes[e] = reg.slope
    good = np.where(np.isfinite(slopes))[0]
    if good.size == 0:
        raise SeriesError(f"no radius eps had neighbours for at least 10 % of the {refs.size} reference points "
                          f"(min_neighbours = {min_neighbours}): series too short or too noisy")
    # The median radius' curve carries fit and r2 (for an even count, the lower middle).
    order = good[np.argsort(slopes[good])]
    e_med = int(order[(order.size - 1) // 2])
    lam = float(np.median(slopes[good]))
    reg_med = regions[e_med]
    assert reg_med is not None
    bs = block_slopes(Sb[e_med], (reg_med.k1, reg_med.k2)) if blocks else np.empty(0)
    return KantzResult(lam, lam / dt, float(dt), dimension, delay, theiler, horizon, eps_arr,
                       np.arange(horizon + 1), S, nb_mean, cnt.astype(np.int64), slopes, tuple(regions),
                       (reg_med.k1, reg_med.k2), reg_med.r2, reg_med, bs)
