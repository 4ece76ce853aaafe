"""Periodic orbits of the stroboscopic map, monodromy matrices and Floquet multipliers.

The stroboscopic (Poincare) map P advances the symmetric model by one excitation
period T_ex = 2 pi / Omega_m from phase 0.  A period-m orbit is a fixed point of
P^m: G(y) = P^m(y) - y = 0.

* **Starting points** by the paper's pseudo-fixed-point tracing (Sec. 4.3.1): from the
  static equilibrium (the zero of F(0, X)), follow the trajectory and record where the
  distance d_m(k) = ||y_{k+m} - y_k|| between stroboscopic samples m periods apart has
  local minima; those samples are pseudo-fixed points of P^m.
* **Newton shooting** on G with the exact derivative of the RK4 map,
  dG/dy = M_m - I, M_m the monodromy matrix from the variational equations
  (:func:`sim_core.dynamics.kernels.sym_monodromy`, dead-zone slope 0 or 1), through
  :class:`sim_core.dynamics.stroboscopic.StroboscopicMap` (re-exported here).
* **Floquet multipliers**: the eigenvalues of M_m; the orbit is stable when all lie
  inside the unit circle.

For a smooth flow, Liouville's formula gives det M = exp(int_0^{mT} tr J dt); in this
model tr J is the constant sum of the damping terms, so det M = exp(tr J m T_ex) up
to the RK4 error (checked in the tests, together with finite differences).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, cast

import numpy as np
import numpy.typing as npt

from sim_core.analysis.classify import detect_period
from sim_core.dynamics.equations import sym_jacobian, sym_row
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.stroboscopic import StroboscopicMap  # beside the integrator; re-exported here

__all__ = [
    "PeriodicOrbit",
    "StroboscopicMap",
    "pseudo_fixed_points",
    "find_periodic_orbit",
    "find_periodic_orbits",
    "liouville_determinant",
]


@dataclass(frozen=True)
class PeriodicOrbit:
    """A period-m fixed point of the stroboscopic map.

    state: the fixed point (dimensionless, phase 0); period: m (excitation periods);
    multipliers: Floquet multipliers (eigenvalues of M_m), sorted by modulus, largest first;
    residual: ||P^m(y) - y||; iterations: Newton steps; converged.
    """

    state: np.ndarray
    period: int
    multipliers: np.ndarray
    monodromy: np.ndarray
    residual: float
    iterations: int
    converged: bool

    @property
    def max_multiplier(self) -> float:
        return float(np.abs(self.multipliers[0]))

    @property
    def stable(self) -> bool:
        return self.max_multiplier < 1.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "period": self.period, "state": self.state.tolist(), "stable": self.stable,
            "max_multiplier": self.max_multiplier,
            "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
            "residual": self.residual, "iterations": self.iterations, "converged": self.converged,
        }


def pseudo_fixed_points(smap: StroboscopicMap, y0: npt.ArrayLike | None = None, period: int = 1, periods: int = 400,
                        transient: int = 0, count: int = 5) -> np.ndarray:
    """Pseudo-fixed points of P^period along the trajectory from ``y0`` (default: the
    static equilibrium): the ``count`` samples with the smallest local minima of
    d(k) = ||y_{k+period} - y_k||, after ``transient`` periods."""
    y = static_equilibrium(smap.dyn, smap.op) if y0 is None else np.asarray(y0, float)
    if transient:
        y = smap.orbit(y, transient)[-1]
    traj = smap.orbit(y, periods + period)
    d = np.linalg.norm(traj[period:] - traj[:-period], axis=1)
    k = np.arange(1, d.size - 1)
    minima = k[(d[k] <= d[k - 1]) & (d[k] <= d[k + 1])]
    if minima.size == 0:
        minima = np.array([int(np.argmin(d))])
    best = minima[np.argsort(d[minima])][:count]
    return traj[best]


def find_periodic_orbit(smap: StroboscopicMap, y_start: npt.ArrayLike, period: int = 1, tol: float = 1e-10,
                        max_iter: int = 40) -> PeriodicOrbit:
    """Newton shooting on P^m(y) - y = 0 from ``y_start``, with backtracking."""
    y = np.asarray(y_start, dtype=float).copy()
    eye = np.eye(y.size)
    yp, M = smap(y, period)
    G = yp - y
    res = float(np.linalg.norm(G))
    it = 0
    while res > tol * max(1.0, float(np.linalg.norm(y))) and it < max_iter:
        it += 1
        try:
            dy = np.linalg.solve(M - eye, -G)
        except np.linalg.LinAlgError:
            break
        lam = 1.0
        while lam > 1e-4:
            yt = y + lam * dy
            ypt, Mt = smap(yt, period)
            if np.all(np.isfinite(ypt)) and np.linalg.norm(ypt - yt) < (1 - 1e-4 * lam) * res:
                break
            lam *= 0.5
        else:
            break
        y, yp, M = yt, ypt, Mt
        G = yp - y
        res = float(np.linalg.norm(G))
    mult = np.linalg.eigvals(M)
    mult = mult[np.argsort(-np.abs(mult))]
    conv = res <= tol * max(1.0, float(np.linalg.norm(y)))
    return PeriodicOrbit(y, int(period), mult, M, res, it, bool(conv))


def find_periodic_orbits(smap: StroboscopicMap, periods: Iterable[int] = (1, 2),
                         seeds: Iterable[npt.ArrayLike] | None = None, tol: float = 1e-10,
                         trace_periods: int = 400, transient: int = 200) -> list[PeriodicOrbit]:
    """Coexisting periodic orbits: Newton from pseudo-fixed points of each period m
    (traced from the static equilibrium and from the given ``seeds``), deduplicated
    (an orbit of period m is reported once, at its lowest period).  The period of the
    attractor reached from the equilibrium after ``transient`` + ``trace_periods``
    periods (detect_period, up to 16) is searched too, seeded from that attractor."""

    y_eq = static_equilibrium(smap.dyn, smap.op)
    starts = [y_eq] + ([] if seeds is None else [np.asarray(s, float) for s in seeds])
    periods = list(periods)
    settled = smap.orbit(y_eq, transient + trace_periods)[-min(trace_periods, 200):]
    if settled.shape[0] >= 34:
        m_att, _ = detect_period(settled, n_max=16, rtol=1e-6)
        if m_att and m_att not in periods:
            periods.append(m_att)
            starts.append(settled[-1])
    found: list[PeriodicOrbit] = []
    for m in periods:
        for y0 in starts:
            for cand in pseudo_fixed_points(smap, y0, m, trace_periods, transient):
                orb = find_periodic_orbit(smap, cand, m, tol)
                if not orb.converged:
                    continue
                pts = smap.orbit(orb.state, m)[:-1]
                if any(_same_orbit(pts, f, smap) for f in found):
                    continue
                # A period-m solution that is really period-d (d | m, d < m) is dropped.
                if any(m % d == 0 and d < m
                       and np.linalg.norm(pts[d] - pts[0]) < 1e-6 * max(1, cast(float, np.linalg.norm(pts[0])))
                       for d in range(1, m)):
                    continue
                found.append(orb)
    return found


def _same_orbit(pts: np.ndarray, orb: PeriodicOrbit, smap: StroboscopicMap) -> bool:
    other = smap.orbit(orb.state, orb.period)[:-1]
    if other.shape[0] != pts.shape[0]:
        return False
    scale = max(1.0, float(np.linalg.norm(pts[0])))
    return bool(np.min(np.linalg.norm(other - pts[0], axis=1)) < 1e-6 * scale)


def liouville_determinant(smap: StroboscopicMap, y: npt.ArrayLike, periods: int = 1) -> float:
    """exp(int tr J dt) over ``periods`` periods (tr J is constant in this model)."""
    J = np.empty((8, 8))
    sym_jacobian(np.asarray(y, float), np.array(sym_row(1.0, 1.0)), smap.p, J)
    return math.exp(float(np.trace(J)) * smap.period * periods)
