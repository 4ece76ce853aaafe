"""A model-free load-sharing check for the wear observer (sim_core.monitoring.observer; docs/observer.md,
"Unequal wear over the planets").

With equal planets the wind-up D(T) is linear on each flank. With unequal clearances a planet
takes load only beyond its engagement torque T_j; inside the fitted torque range that shows as a
knee, the compliance dropping with |T| on both flanks (D is odd in T: the curvature term is
sgn(T) T^2, negative for a stiffening on either flank). The check refits the observer's samples
with each flank's own line and a shared curvature,

    D = a + c T + c' dT/dt + (L / 2) s + d s T + g s x^2,   s = sgn T, x = (|T| - u_mid) / u_half,

(a, L, d: the two flanks' own intercepts and slopes; x^2 spans s T^2 with them), and tests g < 0
one-sided with the observer's half-cycle-clustered standard error (CR2, Student's t of m - 6
degrees of freedom for m half-cycles). The stiffening is the relative drop of the slope over the
fitted range, -2 g' (u_hi - u_lo) / (slope at u_mid), g' = g / u_half^2.

What it cannot see: a planet that engages beyond the test's amplitude carries nothing and adds no
knee; the only trace is a larger compliance c, which needs a nominal value (the car's own healthy
reading): ``reference_compliance_rad_per_nm`` of ObserverSettings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["KneeTest", "knee_test", "load_sharing", "cr2_covariance"]


@dataclass(frozen=True)
class KneeTest:
    """g (the curvature coefficient of s x^2), its clustered standard error, t = g / se, the
    degrees of freedom, the one-sided p of a stiffening (P(t_df <= t)), the relative slope drop
    over the fitted range (stiffening > 0), the range [u_lo, u_hi] of |T| and the knee's torque
    from a hinge fit (nan when none)."""

    g: float
    se: float
    t: float
    df: int
    p: float
    stiffening: float
    u_lo: float
    u_hi: float
    knee_nm: float


def cr2_covariance(Xs: list[np.ndarray], ys: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Least squares over clusters (X_q, y_q) and its cluster-robust covariance, each cluster's
    score corrected for its leverage (Bell and McCaffrey's CR2, as sim_core.monitoring.observer._interval):
    (coefficients, covariance)."""
    k = Xs[0].shape[1]
    G = np.array([X.T @ X for X in Xs])
    h = np.array([X.T @ y for X, y in zip(Xs, ys)])
    Gi = np.linalg.pinv(G.sum(axis=0))
    coef = Gi @ h.sum(axis=0)
    U = np.empty((len(Xs), k))
    for q in range(len(Xs)):
        g = h[q] - G[q] @ coef
        lam, V = np.linalg.eigh(G[q])
        keep = lam > 1e-10 * lam.max()
        R = np.sqrt(lam[keep])[:, None] * V[:, keep].T
        w, E = np.linalg.eigh(np.eye(int(keep.sum())) - R @ Gi @ R.T)
        Qr = (V[:, keep].T @ g) / np.sqrt(lam[keep])
        U[q] = R.T @ (E @ ((E.T @ Qr) / np.sqrt(np.clip(w, 1e-9, None))))
    return coef, Gi @ (U.T @ U) @ Gi


def _design(T: np.ndarray, dT: np.ndarray, s: np.ndarray, extra: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones_like(T), T, dT, 0.5 * s, s * T, extra])


def knee_test(D: np.ndarray, T: np.ndarray, dT: np.ndarray, used: list[np.ndarray], signs: list[int]) -> KneeTest:
    """The check (module docstring) on the observer's filtered D, T, dT/dt and its half-cycles."""
    from scipy.special import stdtr

    u_all = np.concatenate([np.abs(T[u]) for u in used])
    u_lo, u_hi = float(np.min(u_all)), float(np.max(u_all))
    u_mid, u_half = 0.5 * (u_lo + u_hi), max(0.5 * (u_hi - u_lo), 1e-12)
    Xs, ys = [], []
    for u, sg in zip(used, signs):
        s = np.full(u.size, float(sg))
        x = (np.abs(T[u]) - u_mid) / u_half
        Xs.append(_design(T[u], dT[u], s, s * x * x))
        ys.append(D[u])
    m = len(used)
    df = m - 6
    nan = math.nan
    if df < 1:
        return KneeTest(nan, nan, nan, df, nan, nan, u_lo, u_hi, nan)
    coef, V = cr2_covariance(Xs, ys)
    g, se = float(coef[5]), math.sqrt(max(float(V[5, 5]), 0.0))
    t = g / se if se > 0 else nan
    p = float(stdtr(df, t)) if math.isfinite(t) else nan
    gp = g / u_half ** 2  # the coefficient of s T^2 (its linear parts are in the span of the lines)
    slope_mid = float(coef[1])  # the flanks' mean slope at u_mid (the s x^2 term is flat at x = 0)
    stiff = -2 * gp * (u_hi - u_lo) / slope_mid if slope_mid != 0 else nan
    return KneeTest(g, se, t, df, p, stiff, u_lo, u_hi, _knee(Xs, ys, used, T, u_lo, u_hi))


def _knee(Xs: list[np.ndarray], ys: list[np.ndarray], used: list[np.ndarray], T: np.ndarray,
          u_lo: float, u_hi: float) -> float:
    """The torque of a single knee: the hinge s (|T| - T_k)+ in place of the curvature, T_k on a
    grid over the inner 90 % of the fitted range, the least sum of squares with a stiffening
    (normal equations: the lines' part once, the hinge's column per T_k from sums over the samples
    beyond T_k, sorted by |T|)."""
    D = np.concatenate(ys)
    base = np.vstack([X[:, :5] for X in Xs])
    s = base[:, 3] * 2
    u = np.concatenate([np.abs(T[q]) for q in used])
    G0, h0, DD = base.T @ base, base.T @ D, float(D @ D)
    o = np.argsort(u)
    u, bs, sD = u[o], base[o] * s[o, None], s[o] * D[o]

    def tail(a: np.ndarray) -> np.ndarray:  # sums over the samples from index i on
        c = np.cumsum(a[::-1], axis=0)[::-1]
        return np.concatenate([c, np.zeros((1,) + c.shape[1:])])

    Bu, B1 = tail(bs * u[:, None]), tail(bs)
    U2, U1, N1 = tail(u * u), tail(u), tail(np.ones_like(u))
    Du, D1 = tail(sD * u), tail(sD)
    best, arg = math.inf, math.nan
    for tk in np.linspace(u_lo + 0.05 * (u_hi - u_lo), u_hi - 0.05 * (u_hi - u_lo), 37):
        i = int(np.searchsorted(u, tk, side="right"))
        bz = Bu[i] - tk * B1[i]
        zz = U2[i] - 2 * tk * U1[i] + tk * tk * N1[i]
        G = np.block([[G0, bz[:, None]], [bz[None, :], np.array([[zz]])]])
        h = np.append(h0, Du[i] - tk * D1[i])
        try:
            coef = np.linalg.solve(G, h)
        except np.linalg.LinAlgError:
            continue
        sse = DD - float(coef @ h)
        if sse < best and coef[5] < 0:
            best, arg = sse, float(tk)
    return arg


def load_sharing(k: KneeTest, alpha: float, min_stiffening: float) -> dict[str, Any]:
    """The verdict on a knee test (WearEstimate's fields load_sharing ... advice): "unequal" when
    the stiffening is significant at one-sided ``alpha`` and at least ``min_stiffening``;
    "linear" when the test would flag a drop of ``min_stiffening`` at least half the time (its
    detectable drop t_(1-alpha) se is no larger) and found none; "unknown" otherwise."""
    from scipy.special import stdtrit

    if not math.isfinite(k.t) or k.df < 1:
        return {"load_sharing": "unknown", "advice": "too few half-cycles for the load-sharing check"}
    det = float(stdtrit(k.df, 1 - alpha)) * abs(k.stiffening / k.t) if k.t != 0 else math.inf
    out: dict[str, Any] = {"stiffening": k.stiffening, "stiffening_t": k.t, "stiffening_p": k.p,
                           "detectable_stiffening": det}
    if k.p < alpha and k.stiffening >= min_stiffening:
        knee = k.knee_nm if math.isfinite(k.knee_nm) else k.u_hi
        amp = max(2.0 * knee, 1.5 * k.u_hi)
        step = 10.0 ** (math.floor(math.log10(amp)) - 1)  # up to two significant figures
        amp = step * math.ceil(amp / step - 1e-9)
        out.update(load_sharing="unequal", knee_torque_nm=knee,
                   advice=f"D(T) stiffens by {100 * k.stiffening:.0f} % over {k.u_lo:.3g}-{k.u_hi:.3g} N m (knee near "
                   f"{knee:.3g} N m): a planet takes load inside the fitted range, so the estimate is the clearance "
                   f"of the planets loaded there, not the mean over the planets; repeat the test with an amplitude of "
                   f"at least {amp:.0f} N m (twice the knee) and check again")
    elif det <= min_stiffening:
        out.update(load_sharing="linear",
                   advice=f"no stiffening over {k.u_lo:.3g}-{k.u_hi:.3g} N m (a drop of {100 * det:.1f} % would show): "
                   "no planet joins inside the fitted range, as far as the meshes' share of the compliance shows it "
                   "(the tyre's dominates it at standstill in a car); a planet that engages only beyond the amplitude "
                   "is not seen (only as a larger compliance than the car's healthy reading)")
    else:
        out.update(load_sharing="unknown",
                   advice=f"the load-sharing check resolves only a slope drop of {100 * det:.0f} % over "
                   f"{k.u_lo:.3g}-{k.u_hi:.3g} N m (needs {100 * min_stiffening:.0f} %): a larger amplitude, more "
                   "cycles or a finer resolver would")
    return out
