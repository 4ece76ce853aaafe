"""The general model's schedule kernel: :func:`gen_run_periods`, the N-planet analogue of
:func:`sim_core.kernels.sym_run_periods` (a module of its own: sim_core.kernels is near its
length limit).

It steps with the same RK4 step as :func:`sim_core.kernels.gen_run` (``_gen_step`` over
:func:`sim_core.model.gen_rhs`: no second copy of the equations); per period it sets the
entries of the parameter vector that the general right-hand side reads for the operating
point, p[13] = T_m,bar, p[14] = T_w,bar (the boundary torques) and p[16] = Omega_m (the
imposed transmission error's e' = Omega E cos and e'' = -Omega^2 E sin, and the step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernels import _gen_step, _sane

__all__ = ["gen_run_periods"]


@njit(cache=True)
def gen_run_periods(y: np.ndarray, tab: np.ndarray, p: np.ndarray, q: np.ndarray, n_per: int, omegas: np.ndarray,
                    tm_bar: np.ndarray, tw_bar: np.ndarray, bound: float, out: np.ndarray) -> tuple[int, int]:
    """:func:`sim_core.kernels.gen_run` over len(omegas) whole excitation periods from phase 0,
    period j at its own speed Omega_m = omegas[j] and torques tm_bar[j], tw_bar[j]
    (dimensionless), in n_per steps of h_j = 2 pi / (omegas[j] n_per) on the general table
    ``tab`` (2 n_per + 1, 12, N) (a standstill passes one frozen row three times, n_per = 1).
    Every step's state goes to out[r] (out may have 0 rows).  The state is checked at the end
    of every period.  Returns (status, periods_done); y (advanced in place) holds the final
    state (the offending one on divergence)."""
    m = y.shape[0]
    pp = p.copy()
    w = np.empty(5 * m)  # one scratch buffer for the stages, as gen_run
    k1 = w[0:m]
    k2 = w[m:2 * m]
    k3 = w[2 * m:3 * m]
    k4 = w[3 * m:4 * m]
    yt = w[4 * m:5 * m]
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for j in range(omegas.shape[0]):
        pp[13] = tm_bar[j]
        pp[14] = tw_bar[j]
        pp[16] = omegas[j]
        h = 2.0 * math.pi / (omegas[j] * n_per)
        for k in range(n_per):
            _gen_step(y, h, tab, k, pp, q, k1, k2, k3, k4, yt)
            if r < rec:
                for c in range(m):
                    out[r, c] = y[c]
                r += 1
        if not _sane(y, bound):
            status = 1
            break
        done += 1
    return status, done
