"""Largest Lyapunov exponent of the model by the tangent-space (Benettin) method.

Benettin, Galgani, Giorgilli & Strelcyn (1980): a tangent vector v is carried along
the trajectory by the derivative of the RK4 map (the variational equations with the
dead-zone slope 0 or 1, :func:`sim_core.dynamics.kernels.sym_step_tangent`) and renormalised
once per excitation period; lambda = (1 / (n T_ex)) sum_k ln ||v_k||.

Units: ``per_time`` is per unit of dimensionless time tau = w_d t, ``per_period`` per
excitation period (lambda T_ex), ``per_second`` per second (lambda w_d).  The
model-free counterpart is :func:`sim_core.analysis.lyapunov.rosenstein`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from sim_core.dynamics.kernels import sym_step_tangent
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import PARAM_INDEX, scales
from sim_core.dynamics.stroboscopic import StroboscopicMap
from sim_core.dynamics.sweep import sweep

__all__ = ["TangentLyapunov", "benettin", "benettin_sweep"]


@njit(cache=True)
def _benettin_kernel(y: np.ndarray, v: np.ndarray, tab: np.ndarray, p: np.ndarray, n_per: int,
                     periods: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - numba
    h = 2.0 * math.pi / (p[16] * n_per)
    V = np.empty((8, 1))
    for c in range(8):
        V[c, 0] = v[c]
    logs = np.empty(periods)
    for per in range(periods):
        for k in range(n_per):
            y, V = sym_step_tangent(y, V, h, tab, k, p)
        nrm = 0.0
        for c in range(8):
            nrm += V[c, 0] * V[c, 0]
        nrm = math.sqrt(nrm)
        logs[per] = math.log(nrm) if nrm > 0 else -np.inf
        for c in range(8):
            V[c, 0] /= nrm
    return y, logs


@dataclass(frozen=True)
class TangentLyapunov:
    """per_period: lambda T_ex; per_time: per dimensionless time; per_second: per s;
    running: the running estimate per period after each renormalisation."""

    per_period: float
    per_time: float
    per_second: float
    periods: int
    running: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        return {"lyapunov_per_period": self.per_period, "lyapunov_per_time": self.per_time,
                "lyapunov_per_second": self.per_second, "periods": self.periods, "method": "benettin"}


def benettin(dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
             settings: IntegrationSettings | None = None, periods: int = 500,
             transient_periods: int | None = None, y0: npt.ArrayLike | None = None, seed: int = 0) -> TangentLyapunov:
    """Largest Lyapunov exponent of the symmetric model at one operating point."""
    smap = StroboscopicMap(dyn, op, settings)
    if int(periods) != periods or periods < 1:
        raise ValueError(f"periods = {periods!r} is invalid: allowed an integer >= 1")
    trans = smap.settings.transient_periods if transient_periods is None else int(transient_periods)
    y = static_equilibrium(smap.dyn, smap.op) if y0 is None else np.asarray(y0, float)
    if trans:
        y = smap.orbit(y, trans)[-1]
    v = np.random.default_rng(seed).standard_normal(8)
    v /= np.linalg.norm(v)
    _, logs = _benettin_kernel(np.array(y, float), v, smap.tab, smap.p, smap.n, int(periods))
    running = np.cumsum(logs) / np.arange(1, logs.size + 1)
    lam_per = float(running[-1])
    lam_t = lam_per / smap.period
    return TangentLyapunov(lam_per, lam_t, lam_t * scales(smap.dyn).omega_d, int(periods), running)


@njit(cache=True, parallel=True)
def _benettin_lanes(Y: np.ndarray, P: np.ndarray, v0: np.ndarray, tab: np.ndarray, n_per: int,
                    periods: int) -> np.ndarray:  # pragma: no cover - numba
    B = Y.shape[1]
    out = np.empty(B)
    for b in prange(B):
        y = Y[:, b].copy()
        ok = True
        for c in range(8):
            if not np.isfinite(y[c]):
                ok = False
        if not ok:
            out[b] = np.nan
            continue
        _, logs = _benettin_kernel(y, v0.copy(), tab, P[:, b].copy(), n_per, periods)
        out[b] = np.mean(logs)
    return out


def benettin_sweep(dyn: ReducerDynamics | None = None, omega_m: npt.ArrayLike | None = None,
                   settings: IntegrationSettings | None = None,
                   periods: int = 300, op: OperatingPoint | None = None, seed: int = 0) -> np.ndarray:
    """Largest exponent per excitation period at each Omega_m of a grid, in parallel.

    Each lane runs ``settings.transient_periods`` periods from its static equilibrium
    (through :func:`sim_core.dynamics.sweep.sweep`), then ``periods`` tangent periods.
    Divergent lanes give NaN.
    """

    dyn = dyn or ReducerDynamics()
    st = settings or IntegrationSettings()
    op = op or OperatingPoint()
    om = np.atleast_1d(np.asarray(omega_m, dtype=float))
    pre = sweep(dyn, om, replace(st, record_periods=1), motor_torque_nm=op.motor_torque_nm,
                wheel_torque_nm=op.wheel_torque_nm, on_divergence="nan")
    Y = pre.final_state.copy()
    Y[:, pre.status != 0] = np.nan
    base = symmetric_parameters(dyn, op)
    P = np.repeat(base[:, None], om.size, axis=1)
    P[PARAM_INDEX["omega_m"]] = om
    smap = StroboscopicMap(dyn, op, st)
    v = np.random.default_rng(seed).standard_normal(8)
    return _benettin_lanes(np.ascontiguousarray(Y), np.ascontiguousarray(P), v / np.linalg.norm(v),
                           smap.tab, st.steps_per_period, int(periods))
