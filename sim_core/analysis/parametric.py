"""Parametric instability of the linear time-varying system: Floquet scans and tongues.

Without backlash (b = 0, so f(x, b) = x, Eq. 49) and without transmission error
(E = 0, Eq. 48) the symmetric model (docs/model.md, "Relative coordinates") is the
linear periodic system

    y' = J(tau) y + g,      J(tau + T_ex) = J(tau),   T_ex = 2 pi / Omega_m,

with J the Jacobian of sim_core.dynamics.equations.sym_jacobian (dead-zone slope 1) and kappa(tau)
the TVMS of Eq. 47; the constant load g does not affect stability.  Its stability is
set by the monodromy matrix M = Phi(T_ex) (Floquet): the trivial-solution
perturbations grow when a multiplier, an eigenvalue of M, lies outside the unit circle.
Here M is the exact derivative of the RK4 map over one period (the same map the
integrator iterates; default T_ex / 400), built from J at the table's half-step phases:

    K1 = J_k V,  K2 = J_{k+1/2} (V + h/2 K1),  K3 = J_{k+1/2} (V + h/2 K2),
    K4 = J_{k+1} (V + h K3),  V <- V + h/6 (K1 + 2 K2 + 2 K3 + K4),

which equals :func:`sim_core.dynamics.kernels.sym_monodromy` with b = 0 (checked in
tests/unit/test_parametric.py).  J does not depend on Omega_m (only h = T_ex / n does),
so a scan shares one table of J.  Liouville: det M = exp(tr J T_ex) with tr J the
constant sum of the damping terms, up to RK4's error.

:func:`floquet_scan` gives max |lambda| per Omega_m; :func:`instability_tongues` finds
the Omega_m intervals with max |lambda| > 1 (the instability tongues) from a coarse
scan and refines them on a fine grid plus bisection of the edges.  A tongue can be much
narrower than the coarse step (the second-order tongue of the lowest mode at
Omega_m = 0.1956-0.1986 is 0.003 wide and lies between the points of a 0.01 grid), and
outside a tongue max |lambda| is smooth, so the coarse values alone need not show it.
The refinement therefore also visits (i) every local maximum of the coarse max |lambda|
above ``near``, and (ii) every parametric-resonance condition of the mean system,
u Omega_m = w_i + w_j or |w_i - w_j| (w_i the natural frequencies of the mean-stiffness
Jacobian; u = 1..``orders``, by default the number of TVMS harmonics, since the u-th
harmonic of kappa(tau) at u Omega_m drives the principal resonance u Omega_m = 2 w_i
directly), within ``window`` (relative) of it.  With the default TVMS the 0.0783-0.0794
tongue is u = 5 (2 w_1 / 5 = 0.0798), 0.1956-0.1987 is u = 2 and 0.3816-0.4079 is u = 1,
each shifted below 2 w_1 / u by the time variation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from sim_core.dynamics.models.symmetric import jacobian_table, mean_frequencies
from sim_core.dynamics.params import STEPS_PER_PERIOD, ReducerDynamics
from sim_core.validate import ParameterError, check_int

__all__ = [
    "FloquetScan",
    "Tongue",
    "TongueScan",
    "floquet_scan",
    "instability_tongues",
]


def _check_steps(steps_per_period: int) -> int:
    check_int("steps_per_period", steps_per_period, *STEPS_PER_PERIOD)
    return int(steps_per_period)


def _check_omegas(omega_m: npt.ArrayLike) -> np.ndarray:
    om = np.atleast_1d(np.asarray(omega_m, dtype=float))
    if om.ndim != 1 or om.size == 0 or not np.all(np.isfinite(om)) or np.any(om <= 0) or np.any(om > 20):
        raise ParameterError("omega_m", om.tolist() if om.size < 8 else f"{om.size} values",
                             "a non-empty 1-D sequence of values in (0, 20]")
    return om


@njit(cache=True)
def _linear_monodromy(Jt: np.ndarray, h: float, n_per: int) -> np.ndarray:  # pragma: no cover - numba
    """Monodromy of the RK4 map of V' = J(tau) V over one period (see module docstring)."""
    V = np.eye(Jt.shape[1])
    for k in range(n_per):
        i = 2 * k
        K1 = Jt[i] @ V
        K2 = Jt[i + 1] @ (V + 0.5 * h * K1)
        K3 = Jt[i + 1] @ (V + 0.5 * h * K2)
        K4 = Jt[i + 2] @ (V + h * K3)
        V = V + (h / 6.0) * (K1 + 2.0 * (K2 + K3) + K4)
    return V


@njit(cache=True, parallel=True)
def _monodromy_lanes(Jt: np.ndarray, om: np.ndarray, n_per: int) -> np.ndarray:  # pragma: no cover - numba
    B = om.size
    out = np.empty((B, Jt.shape[1], Jt.shape[1]))
    for b in prange(B):
        out[b] = _linear_monodromy(Jt, 2.0 * math.pi / (om[b] * n_per), n_per)
    return out


@njit(cache=True, parallel=True)
def _monodromy_lanes_affine(J0: np.ndarray, Jg: np.ndarray, om: np.ndarray,
                            n_per: int) -> np.ndarray:  # pragma: no cover - numba
    """:func:`_monodromy_lanes` where the Jacobian depends on the speed: J0 + Omega_m Jg."""
    B = om.size
    m = J0.shape[1]
    out = np.empty((B, m, m))
    for b in prange(B):
        out[b] = _linear_monodromy(J0 + om[b] * Jg, 2.0 * math.pi / (om[b] * n_per), n_per)
    return out


class _Linear:
    """The linear system's Jacobian tables of a model: (J0, Jg) with J = J0 + Omega_m Jg
    (Jg None: J does not depend on the speed, the symmetric model's), and its natural
    frequencies."""

    def __init__(self, dyn: ReducerDynamics | None, n: int, model: Any = None) -> None:
        if model is None or getattr(model, "name", None) == "symmetric":
            self.J0, self.Jg = jacobian_table(dyn, n), None
            self.w = mean_frequencies(dyn)
        elif hasattr(model, "jacobian_tables"):
            self.J0, self.Jg = model.jacobian_tables(dyn or ReducerDynamics(), n)
            self.w = model.natural_frequencies(dyn or ReducerDynamics())
        else:
            raise ParameterError("model", getattr(model, "name", model), "None, 'symmetric' or a model with "
                                 "jacobian_tables (the drive line)")
        self.n = n

    def monodromies(self, om: np.ndarray) -> np.ndarray:
        om = np.ascontiguousarray(om, dtype=float)
        if self.Jg is None:
            return _monodromy_lanes(self.J0, om, self.n)
        return _monodromy_lanes_affine(self.J0, self.Jg, om, self.n)

    def trace(self, om: np.ndarray) -> np.ndarray:
        tr = float(np.trace(self.J0[0]))  # constant in tau: the damping terms
        return np.asarray(tr + (0.0 if self.Jg is None else om * float(np.trace(self.Jg[0]))), dtype=float)


@dataclass(frozen=True)
class FloquetScan:
    """Floquet multipliers of the linear time-varying system over an Omega_m grid.

    omega_m (P,); multipliers (P, 8) complex, each row sorted by modulus, largest first;
    max_modulus (P,) = |multipliers[:, 0]|; det (P,) = det M; liouville (P,) =
    exp(tr J T_ex); steps_per_period: RK4 steps per T_ex of the monodromy."""

    omega_m: np.ndarray
    multipliers: np.ndarray
    max_modulus: np.ndarray
    det: np.ndarray
    liouville: np.ndarray
    steps_per_period: int

    @property
    def unstable(self) -> np.ndarray:
        """max |lambda| > 1 per point."""
        return self.max_modulus > 1.0


def floquet_scan(omega_m: npt.ArrayLike, dyn: ReducerDynamics | None = None,
                 steps_per_period: int = 400, model: Any = None) -> FloquetScan:
    """Floquet multipliers of the linear system (b = 0, E = 0; module docstring) at each
    Omega_m of a grid, in parallel (numba prange): monodromy of the RK4 map at
    T_ex / ``steps_per_period``. ``model``: None (the symmetric model) or a model with
    ``jacobian_tables`` (sim_core.dynamics.models.DriveLineModel: the reducer in its drive line)."""
    om = _check_omegas(omega_m)
    n = _check_steps(steps_per_period)
    lin = _Linear(dyn, n, model)
    M = lin.monodromies(om)
    ev = np.linalg.eigvals(M)
    order = np.argsort(-np.abs(ev), axis=1)
    ev = np.take_along_axis(ev, order, axis=1)
    return FloquetScan(om, ev, np.abs(ev[:, 0]), np.linalg.det(M), np.exp(lin.trace(om) * 2.0 * np.pi / om), n)


@dataclass(frozen=True)
class Tongue:
    """One instability interval of Omega_m (max |lambda| > 1 between lower and upper).

    lower, upper: the edges (|lambda| = 1), bisected to ``edge_tol``; peak_omega_m and
    peak_modulus: the largest max |lambda| on the fine grid and where; peak_multiplier:
    that multiplier (real negative: a period-2 tongue, real positive: period-1, complex:
    a combination resonance); points: fine-grid points inside."""

    lower: float
    upper: float
    peak_omega_m: float
    peak_modulus: float
    peak_multiplier: complex
    points: int
    edge_tol: float

    @property
    def width(self) -> float:
        return self.upper - self.lower

    @property
    def kind(self) -> str:
        z = self.peak_multiplier
        if abs(z.imag) > 1e-9 * abs(z):
            return "complex"
        return "period-2 (lambda < -1)" if z.real < 0 else "period-1 (lambda > 1)"

    def as_dict(self) -> dict[str, Any]:
        return {"lower": self.lower, "upper": self.upper, "width": self.width,
                "peak_omega_m": self.peak_omega_m, "peak_modulus": self.peak_modulus,
                "peak_multiplier": [self.peak_multiplier.real, self.peak_multiplier.imag],
                "kind": self.kind, "fine_points": self.points, "edge_tol": self.edge_tol}


@dataclass(frozen=True)
class TongueScan:
    """Result of :func:`instability_tongues`: the tongues (ascending), the coarse scan,
    the refined windows (lo, hi) and why each was visited ("unstable", "local-max",
    "resonance"), the fine step and the number of monodromies computed."""

    tongues: tuple[Tongue, ...]
    coarse: FloquetScan
    windows: tuple[tuple[float, float], ...]
    reasons: tuple[str, ...]
    refine_step: float
    evaluations: int

    def as_dict(self) -> dict[str, Any]:
        om = self.coarse.omega_m
        return {"steps_per_period": self.coarse.steps_per_period, "coarse_range": [float(om[0]), float(om[-1])],
                "coarse_points": int(om.size), "refine_step": self.refine_step, "evaluations": self.evaluations,
                "tongues": [t.as_dict() for t in self.tongues],
                "windows": [{"lo": lo, "hi": hi, "reason": r} for (lo, hi), r in zip(self.windows, self.reasons)]}


def _merge(win: list[tuple[float, float, str]]) -> list[tuple[float, float, str]]:
    win = sorted(win)
    out: list[tuple[float, float, str]] = []
    for lo, hi, r in win:
        if out and lo <= out[-1][1]:
            plo, phi, pr = out[-1]
            reasons = sorted(set(pr.split("+")) | {r})
            out[-1] = (plo, max(phi, hi), "+".join(reasons))
        else:
            out.append((lo, hi, r))
    return out


def instability_tongues(omega_m: npt.ArrayLike, dyn: ReducerDynamics | None = None, steps_per_period: int = 400,
                        refine_step: float = 1e-4, near: float = 0.9, orders: int | None = None, window: float = 0.03,
                        edge_tol: float = 1e-7, model: Any = None) -> TongueScan:
    """Instability tongues of the linear time-varying system over a coarse grid ``omega_m``.

    The coarse :func:`floquet_scan` is refined on a grid of step ``refine_step`` over
    windows around (module docstring): every run of unstable coarse points (one coarse
    step either side), every local maximum of max |lambda| >= ``near`` (one coarse step
    either side), and every resonance condition (w_i +- w_j) / u, u <= ``orders`` (default:
    the TVMS harmonic count), of the mean system (relative half-width ``window``).  Each maximal run of unstable fine
    points is one tongue; its edges are bisected to ``edge_tol``.  Tongues narrower than
    ``refine_step`` outside those windows can still be missed (none was found by a full
    1e-4 scan of 0.05-2.5 at the defaults; bench/parametric_tongues.py --exhaustive).
    """
    om = np.sort(_check_omegas(omega_m))
    if om.size < 3:
        raise ParameterError("omega_m", om.tolist(), "at least 3 ascending grid points")
    if not 0 < refine_step < float(np.min(np.diff(om))) or not math.isfinite(refine_step):
        raise ParameterError("refine_step", refine_step, "in (0, the smallest coarse step)")
    if not 0 < near <= 1:
        raise ParameterError("near", near, "in (0, 1]")
    d = dyn or ReducerDynamics()
    if orders is None:
        orders = max(d.sun_planet.n_harmonics, d.planet_ring.n_harmonics, 1)
    if int(orders) != orders or orders < 0:
        raise ParameterError("orders", orders, "an integer >= 0 or None")
    if not 0 <= window < 1:
        raise ParameterError("window", window, "in [0, 1)")
    if not 0 < edge_tol <= refine_step:
        raise ParameterError("edge_tol", edge_tol, "in (0, refine_step]")
    n = _check_steps(steps_per_period)
    lin = _Linear(dyn, n, model)
    coarse = floquet_scan(om, dyn, n, model)
    evals = om.size
    lo_all, hi_all = float(om[0]), float(om[-1])
    mm = coarse.max_modulus
    win: list[tuple[float, float, str]] = []
    for i in range(om.size):
        a, b = float(om[max(i - 1, 0)]), float(om[min(i + 1, om.size - 1)])
        if mm[i] > 1.0:
            win.append((a, b, "unstable"))
        elif 0 < i < om.size - 1 and mm[i] >= near and mm[i] >= mm[i - 1] and mm[i] >= mm[i + 1]:
            win.append((a, b, "local-max"))
    w = lin.w
    for i in range(w.size):
        for j in range(i, w.size):
            for comb in {w[i] + w[j], abs(w[i] - w[j])}:
                for k in range(1, int(orders) + 1):
                    c = comb / k
                    if c > 0 and lo_all <= c <= hi_all:
                        win.append((max(lo_all, c * (1 - window)), min(hi_all, c * (1 + window)), "resonance"))
    merged = _merge(win)

    def maxmod(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        M = lin.monodromies(x)
        ev = np.linalg.eigvals(M)
        k = np.argmax(np.abs(ev), axis=1)
        z = ev[np.arange(ev.shape[0]), k]
        return np.abs(z), z

    tongues: list[Tongue] = []
    for lo, hi, _ in merged:
        x = np.arange(lo, hi + 0.5 * refine_step, refine_step)
        m, z = maxmod(x)
        evals += x.size
        uns = m > 1.0
        idx = np.flatnonzero(np.diff(np.concatenate([[0], uns.astype(np.int8), [0]])))
        for s, e in zip(idx[::2], idx[1::2]):  # run of unstable fine points x[s:e]
            edges = []
            for a, b in ((s - 1, s), (e - 1, e)):  # (stable?, unstable?) pairs around each edge
                if a < 0 or b >= x.size:  # the run reaches the window's end: edge not bracketed
                    edges.append(float(x[max(a, 0)] if a < 0 else x[min(b, x.size - 1)]))
                    continue
                xa, xb = float(x[a]), float(x[b])
                ua = bool(uns[a])
                while xb - xa > edge_tol:
                    xm = 0.5 * (xa + xb)
                    um = bool(maxmod(np.array([xm]))[0][0] > 1.0)
                    evals += 1
                    if um == ua:
                        xa = xm
                    else:
                        xb = xm
                edges.append(0.5 * (xa + xb))
            pk = s + int(np.argmax(m[s:e]))
            tongues.append(Tongue(edges[0], edges[1], float(x[pk]), float(m[pk]), complex(z[pk]), int(e - s),
                                  float(edge_tol)))
    tongues.sort(key=lambda t: t.lower)
    return TongueScan(tuple(tongues), coarse, tuple((a, b) for a, b, _ in merged), tuple(r for _, _, r in merged),
                      float(refine_step), int(evals))
