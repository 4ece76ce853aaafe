"""The numba kernels of the general model: N planets, the state an array (not a tuple).

* :func:`gen_step` one RK4 step over :func:`sim_core.dynamics.equations.gen_rhs` (no second
  copy of the equations), :func:`sane` the divergence check;
* :func:`gen_run` one trajectory k steps on the per-period table (the twin of
  :func:`sim_core.dynamics.kernels.sym_run`);
* :func:`gen_run_periods` an operating point per period (the twin of
  :func:`sim_core.dynamics.kernels.sym_run_periods`): per period it sets the
entries of the parameter vector that the general right-hand side reads for the operating
point, p[13] = T_m,bar, p[14] = T_w,bar (the boundary torques) and p[16] = Omega_m (the
imposed transmission error's e' = Omega E cos and e'' = -Omega^2 E sin, and the step).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sim_core.dynamics.equations import gen_forces, gen_mesh, gen_rhs

__all__ = ["gen_step", "sane", "gen_run", "gen_run_periods", "gen_forces_kernel"]


@njit(cache=True, inline="always")
def gen_step(y: np.ndarray, h: float, tab: np.ndarray, k: int, p: np.ndarray, q: np.ndarray, k1: np.ndarray,
              k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, yt: np.ndarray) -> None:
    i = 2 * k
    m = y.shape[0]
    gen_rhs(y, tab[i], p, q, k1)
    for c in range(m):
        yt[c] = y[c] + 0.5 * h * k1[c]
    gen_rhs(yt, tab[i + 1], p, q, k2)
    for c in range(m):
        yt[c] = y[c] + 0.5 * h * k2[c]
    gen_rhs(yt, tab[i + 1], p, q, k3)
    for c in range(m):
        yt[c] = y[c] + h * k3[c]
    gen_rhs(yt, tab[i + 2], p, q, k4)
    h6 = h / 6.0
    for c in range(m):
        y[c] += h6 * (k1[c] + 2.0 * (k2[c] + k3[c]) + k4[c])


@njit(cache=True)
def sane(y: np.ndarray, bound: float) -> bool:
    for i in range(y.shape[0]):
        if not (abs(y[i]) < bound * (1.0 if i % 2 == 0 else 1e3)):
            return False
    return True


@njit(cache=True)
def gen_run(y: np.ndarray, tab: np.ndarray, p: np.ndarray, q: np.ndarray, n_per: int, k0: int, nsteps: int,
            dec: int, bound: float, out: np.ndarray) -> tuple[int, int, int]:
    """General-model analogue of :func:`sym_run` (y advanced in place)."""
    m = y.shape[0]
    h = 2.0 * math.pi / (p[16] * n_per)
    # one scratch buffer for the stages, so their relative layout is fixed: with
    # five separate small allocations (call-dependent addresses, probably 4 KiB
    # aliasing) the step time varied by up to 1.5x from call to call (measured)
    w = np.empty(5 * m)
    k1 = w[0:m]
    k2 = w[m:2 * m]
    k3 = w[2 * m:3 * m]
    k4 = w[3 * m:4 * m]
    yt = w[4 * m:5 * m]
    k = k0
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for i in range(nsteps):
        gen_step(y, h, tab, k, p, q, k1, k2, k3, k4, yt)
        k += 1
        done += 1
        if k == n_per:
            k = 0
            if not sane(y, bound):
                status = 1
                break
        if (i + 1) % dec == 0 and r < rec:
            for c in range(m):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not sane(y, bound):
        status = 1
    return status, done, k


@njit(cache=True)
def gen_run_periods(y: np.ndarray, tab: np.ndarray, p: np.ndarray, q: np.ndarray, n_per: int, omegas: np.ndarray,
                    tm_bar: np.ndarray, tw_bar: np.ndarray, bound: float, out: np.ndarray) -> tuple[int, int]:
    """:func:`sim_core.dynamics.kernels_general.gen_run` over len(omegas) whole excitation periods from phase 0,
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
            gen_step(y, h, tab, k, pp, q, k1, k2, k3, k4, yt)
            if r < rec:
                for c in range(m):
                    out[r, c] = y[c]
                r += 1
        if not sane(y, bound):
            status = 1
            break
        done += 1
    return status, done


@njit(cache=True)
def gen_forces_kernel(Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, p: np.ndarray,
                       q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = Y.shape[0]
    N = q.shape[1]
    F = np.empty((n, 2 + 2 * N))
    XR = np.empty((n, N))
    VR = np.empty((n, N))
    for r in range(n):
        i = 2 * kidx[r]
        gen_forces(Y[r], tab[i], p, q, F[r])
        for j in range(N):
            fs, fr, xr, vr = gen_mesh(Y[r], tab[i], p, q, j)
            XR[r, j] = xr
            VR[r, j] = vr
    return F, XR, VR
