"""The 0-1 test for chaos (Gottwald & Melbourne), correlation method.

Gottwald & Melbourne, "On the implementation of the 0-1 test for chaos", SIAM J. Appl.
Dyn. Syst. 8 (2009) 129-145, Sec. 3 (their Eqs. 2.1-2.5 and 3.1-3.3).  For an
observable phi(j), j = 1..N, and a frequency c in (0, pi):

    p_c(n) = sum_{j<=n} phi(j) cos(j c),   q_c(n) = sum_{j<=n} phi(j) sin(j c),
    M_c(n) = (1/(N - n_cut)) sum_{j<=N-n_cut} [p_c(j+n) - p_c(j)]^2 + [q_c(j+n) - q_c(j)]^2,
    D_c(n) = M_c(n) - (E phi)^2 (1 - cos(n c)) / (1 - cos c),      n = 1..n_cut = N/10,
    K_c    = corr(n, D_c(n)),      K = median over c.

The translation (p, q) is bounded for regular (periodic or quasi-periodic) dynamics,
so K is near 0, and behaves like a Brownian motion for chaotic dynamics, so K is near 1.
The test needs a sequence that is not oversampled: the Poincare sequence (one point per
excitation period) is what it is given here.  c is drawn from (pi/5, 4 pi/5), away from
the resonances at 0 and pi, with a fixed seed so that the result is reproducible.
With a few hundred points K separates strong chaos (K > 0.8) from regular motion
(K < 0.2) well; weak chaos gives intermediate values, which is why the verdict
(:mod:`sim_core.analysis.verdict`) asks the exponent too.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

__all__ = ["zero_one_k"]


@njit(cache=True)
def _k_values(phi: np.ndarray, cs: np.ndarray, n_cut: int) -> np.ndarray:  # pragma: no cover - numba
    N = phi.size
    mean = 0.0
    for j in range(N):
        mean += phi[j]
    mean /= N
    E2 = mean * mean
    out = np.empty(cs.size)
    p = np.empty(N)
    q = np.empty(N)
    D = np.empty(n_cut)
    span = N - n_cut
    for ic in range(cs.size):
        c = cs[ic]
        sp = 0.0
        sq = 0.0
        for j in range(N):
            sp += phi[j] * math.cos((j + 1) * c)
            sq += phi[j] * math.sin((j + 1) * c)
            p[j] = sp
            q[j] = sq
        for n in range(1, n_cut + 1):
            acc = 0.0
            for j in range(span):
                dp = p[j + n] - p[j]
                dq = q[j + n] - q[j]
                acc += dp * dp + dq * dq
            D[n - 1] = acc / span - E2 * (1.0 - math.cos(n * c)) / (1.0 - math.cos(c))
        # correlation of D with n = 1..n_cut
        mx = (n_cut + 1) / 2.0
        md = 0.0
        for n in range(n_cut):
            md += D[n]
        md /= n_cut
        sxy = 0.0
        sxx = 0.0
        syy = 0.0
        for n in range(n_cut):
            dx = (n + 1) - mx
            dy = D[n] - md
            sxy += dx * dy
            sxx += dx * dx
            syy += dy * dy
        out[ic] = sxy / math.sqrt(sxx * syy) if syy > 0 else 0.0
    return out


def zero_one_k(phi: npt.ArrayLike, n_c: int = 100, seed: int = 1) -> float:
    """K of the 0-1 test (median over ``n_c`` frequencies c) of the scalar sequence ``phi``
    (at least 40 finite values; a constant sequence is regular: K = 0)."""
    x = np.asarray(phi, dtype=float).ravel()
    if x.size < 40:
        raise ValueError(f"the 0-1 test needs at least 40 values: got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ValueError("the 0-1 test got NaN or infinite values")
    if int(n_c) != n_c or n_c < 1:
        raise ValueError(f"n_c = {n_c!r} is invalid: allowed an integer >= 1")
    if np.ptp(x) <= 1e-12 * max(1.0, float(np.max(np.abs(x)))):
        return 0.0
    x = (x - x.mean()) / x.std()
    cs = np.random.default_rng(seed).uniform(math.pi / 5, 4 * math.pi / 5, int(n_c))
    return float(np.median(_k_values(x, cs, max(4, x.size // 10))))
