"""The numba kernels of the RK4 integration of the symmetric model (8 states as a tuple).

* scalar runs: :func:`sym_run` (state in registers as a tuple), advancing one trajectory
  k steps on the per-period table of sim_core.dynamics.tables, and :func:`sym_run_periods`
  (an operating point per period);
* the batched sweep: :func:`sym_sweep_kernel`, blocks of :data:`BLOCK` lanes in a
  structure-of-arrays layout (:func:`block_steps`, :func:`block_steps_shared`), in
  parallel over blocks (prange);
* the tangent map: :func:`sym_step_tangent` and :func:`sym_monodromy` (the exact
  derivative of the RK4 step, dead-zone slope 0 or 1);
* forces at a series of states: :func:`sym_forces_series`;
* the building blocks the other models' kernels share: :func:`lin8`, :func:`comb8`,
  :func:`table_row`, :func:`sym_step`, :func:`tab_step`, :func:`sane8` (the drive line,
  sim_core.dynamics.driveline_equations, steps the reducer with them).

The general model's kernels (arrays of any number of planets) are sim_core.dynamics.kernels_general.

The model objects (sim_core.dynamics.models) pick the kernels of their model; the kernels know
the parameter layout of sim_core.dynamics.scaling.PARAM_NAMES by index (p[16] = Omega_m, ...).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from sim_core.dynamics.equations import (
    sym_forces,
    sym_jacobian,
    sym_ptuple,
    sym_rhs,
)
from sim_core.dynamics.scaling import PARAM_INDEX

__all__ = [
    "BLOCK",
    "PS_ROWS",
    "SHARED_PARAMS",
    "sym_run",
    "sym_run_periods",
    "sym_sweep_kernel",
    "sym_step_tangent",
    "sym_monodromy",
    "sym_forces_series",
]


@njit(cache=True, inline="always")
def lin8(y: tuple[float, ...], a: float, k: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    return (y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3],
            y[4] + a * k[4], y[5] + a * k[5], y[6] + a * k[6], y[7] + a * k[7])


@njit(cache=True, inline="always")
def comb8(y: tuple[float, ...], h6: float, two: float, k1: tuple[float, ...], k2: tuple[float, ...],
           k3: tuple[float, ...], k4: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    return (y[0] + h6 * (k1[0] + two * (k2[0] + k3[0]) + k4[0]),
            y[1] + h6 * (k1[1] + two * (k2[1] + k3[1]) + k4[1]),
            y[2] + h6 * (k1[2] + two * (k2[2] + k3[2]) + k4[2]),
            y[3] + h6 * (k1[3] + two * (k2[3] + k3[3]) + k4[3]),
            y[4] + h6 * (k1[4] + two * (k2[4] + k3[4]) + k4[4]),
            y[5] + h6 * (k1[5] + two * (k2[5] + k3[5]) + k4[5]),
            y[6] + h6 * (k1[6] + two * (k2[6] + k3[6]) + k4[6]),
            y[7] + h6 * (k1[7] + two * (k2[7] + k3[7]) + k4[7]))


@njit(cache=True, inline="always")
def table_row(tab: np.ndarray, i: int) -> tuple[float, float, float, float, float, float, float, float, float, float]:
    """Row i of the symmetric table as a SYM_ROW tuple (kept in registers)."""
    return (tab[i, 0], tab[i, 1], tab[i, 2], tab[i, 3], tab[i, 4], tab[i, 5], tab[i, 6], tab[i, 7], tab[i, 8],
            tab[i, 9])


@njit(cache=True, inline="always")
def sym_step(y: tuple[float, ...], hh: float, h: float, h6: float, two: float, r0: tuple[float, ...],
              r1: tuple[float, ...], r2: tuple[float, ...],
              pt: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    """One RK4 step; r0, r1, r2 the excitation rows (SYM_ROW) at t, t+h/2, t+h.

    hh = 0.5 h, h6 = h / 6 and two = 2.0 come in precomputed (the same values the
    textbook formula computes, so every caller gets the same bits): the batched
    kernel reads them from its lane arrays, which keeps the division out of the
    lane loop and keeps 2 (k2 + k3) a multiplication (LLVM rewrites a literal
    2.0 * x as x + x, and additions are what the batched loop is bound by)."""
    k1 = sym_rhs(y, r0, pt)
    k2 = sym_rhs(lin8(y, hh, k1), r1, pt)
    k3 = sym_rhs(lin8(y, hh, k2), r1, pt)
    k4 = sym_rhs(lin8(y, h, k3), r2, pt)
    return comb8(y, h6, two, k1, k2, k3, k4)


@njit(cache=True, inline="always")
def tab_step(y: tuple[float, ...], h: float, tab: np.ndarray, k: int,
              pt: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    i = 2 * k
    return sym_step(y, 0.5 * h, h, h / 6.0, 2.0, table_row(tab, i), table_row(tab, i + 1), table_row(tab, i + 2), pt)


@njit(cache=True)
def sane8(y: tuple[float, ...], bound: float) -> bool:
    ok = True
    for i in range(8):
        v = y[i]
        if not (abs(v) < bound * (1.0 if i % 2 == 0 else 1e3)):
            ok = False
    return ok


@njit(cache=True)
def sym_run(y0: np.ndarray, tab: np.ndarray, p: np.ndarray, n_per: int, k0: int, nsteps: int, dec: int,
            bound: float, out: np.ndarray) -> tuple[int, int, int]:
    """Advance the symmetric model nsteps RK4 steps from phase index k0.

    y0 (8,) is overwritten with the final state; every dec-th state goes to
    out[r] (out may have 0 rows).  The state is checked once per period and
    at the end.  Returns (status, steps_done, k_final): status 0 ok, 1
    diverged (y0 then holds the offending state).

    Its twins, the same loop over another state: :func:`sim_core.dynamics.kernels_general.gen_run`
    (arrays, N planets) and :func:`sim_core.dynamics.driveline_equations.dl_run` (15-tuple).  One
    generic loop was measured (bench/bench_stepping_loops.py): bit-equal, but 5-20 % slower with
    the step as a function argument, or not cacheable by numba as a closure; so the copies stay."""
    pt = sym_ptuple(p)
    h = 2.0 * math.pi / (p[16] * n_per)
    y = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7])
    k = k0
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for i in range(nsteps):
        y = tab_step(y, h, tab, k, pt)
        k += 1
        done += 1
        if k == n_per:
            k = 0
            if not sane8(y, bound):
                status = 1
                break
        if (i + 1) % dec == 0 and r < rec:
            for c in range(8):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not sane8(y, bound):
        status = 1
    for c in range(8):
        y0[c] = y[c]
    return status, done, k


@njit(cache=True)
def sym_run_periods(y0: np.ndarray, tab: np.ndarray, p: np.ndarray, n_per: int, omegas: np.ndarray,
                    tm_bar: np.ndarray, tw_bar: np.ndarray, bound: float, out: np.ndarray) -> tuple[int, int]:
    """:func:`sym_run` over len(omegas) whole excitation periods from phase 0, period j at
    its own speed Omega_m = omegas[j] and torques tm_bar[j], tw_bar[j] (dimensionless), in
    n_per steps of h_j = 2 pi / (omegas[j] n_per): the phase advances one cycle per period
    whatever the speed (sim_core.dynamics.schedule).  Every step's state goes to out[r] (out may have
    0 rows).  Returns (status, periods_done); y0 holds the final state.  Twins (see :func:`sym_run`):
    :func:`sim_core.dynamics.kernels_general.gen_run_periods`,
    :func:`sim_core.dynamics.driveline_equations.dl_run_periods`."""
    q = p.copy()
    y = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7])
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for j in range(omegas.shape[0]):
        q[13] = tm_bar[j]
        q[14] = tw_bar[j]
        q[16] = omegas[j]
        pt = sym_ptuple(q)
        h = 2.0 * math.pi / (omegas[j] * n_per)
        for k in range(n_per):
            y = tab_step(y, h, tab, k, pt)
            if r < rec:
                for c in range(8):
                    out[r, c] = y[c]
                r += 1
        if not sane8(y, bound):
            status = 1
            break
        done += 1
    for c in range(8):
        y0[c] = y[c]
    return status, done


BLOCK = 64  #: lanes per block of the sweep kernel (a compile-time constant, so the lane loop vectorises)
PS_ROWS = 21  #: rows of a block's lane-parameter array: 17 parameters, h, h/2, h/6, 2.0


@njit(cache=True, inline="always")
def lane_steps(ps: np.ndarray, L: int, b: int, h: float) -> None:
    """Rows 17-20 of lane b of a block's parameter array: h, h/2, h/6 and 2.0."""
    ps[17 * L + b] = h
    ps[18 * L + b] = 0.5 * h
    ps[19 * L + b] = h / 6.0
    ps[20 * L + b] = 2.0


@njit(cache=True)
def block_steps(ys: np.ndarray, ps: np.ndarray, tab: np.ndarray, n_per: int, k0: int, nsteps: int) -> int:
    """Advance BLOCK lanes nsteps from phase index k0.  ys (8 BLOCK,) and ps
    (PS_ROWS BLOCK,) hold row c of lane b at c BLOCK + b (rows 0-16 of ps: the
    parameters, 17: the step h, 18: h/2, 19: h/6, 20: 2.0; see :func:`lane_steps`).
    The lane loop is straight-line code (branch-free dead zone, everything
    inlined), which LLVM vectorises across lanes (4 per AVX2 register).  The
    lane body is written out here and in :func:`block_steps_shared`: moved into
    an inline='always' helper it no longer vectorised (numba 0.68.1, checked with
    inspect_asm; bench/bench_dynamics.py prints the instruction mix)."""
    k = k0
    L = BLOCK
    for _it in range(nsteps):
        i = 2 * k
        r0, r1, r2 = table_row(tab, i), table_row(tab, i + 1), table_row(tab, i + 2)
        for b in range(L):
            pt = (ps[b], ps[L + b], ps[2 * L + b], ps[3 * L + b], ps[4 * L + b], ps[5 * L + b], ps[6 * L + b],
                  ps[7 * L + b], ps[8 * L + b], ps[9 * L + b], ps[10 * L + b], ps[11 * L + b], ps[12 * L + b],
                  ps[13 * L + b], ps[14 * L + b], ps[15 * L + b], ps[16 * L + b])
            y = (ys[b], ys[L + b], ys[2 * L + b], ys[3 * L + b], ys[4 * L + b], ys[5 * L + b], ys[6 * L + b],
                 ys[7 * L + b])
            y = sym_step(y, ps[18 * L + b], ps[17 * L + b], ps[19 * L + b], ps[20 * L + b],
                          r0, r1, r2, pt)
            ys[b] = y[0]
            ys[L + b] = y[1]
            ys[2 * L + b] = y[2]
            ys[3 * L + b] = y[3]
            ys[4 * L + b] = y[4]
            ys[5 * L + b] = y[5]
            ys[6 * L + b] = y[6]
            ys[7 * L + b] = y[7]
        k += 1
        if k == n_per:
            k = 0
    return k


#: parameter rows a sweep shares between its lanes (mu_*, shaft and damping
#: coefficients, N); the others (backlash, torques, Omega_m) vary per lane.
#: (0, 1, ..., 10, 15), a compile-time constant of :func:`rows_shared`.
SHARED_PARAMS = ("mu_m", "mu_s", "mu_p", "mu_c", "mu_w", "k_ms", "c_ms", "k_cw", "c_cw", "c_sp", "c_rp", "n_planets")
SHARED_ROWS = tuple(PARAM_INDEX[name] for name in SHARED_PARAMS)


@njit(cache=True)
def block_steps_shared(ys: np.ndarray, ps: np.ndarray, tab: np.ndarray, n_per: int, k0: int, nsteps: int) -> int:
    """:func:`block_steps` for a block whose lanes share the rows SHARED_ROWS of
    ps (what :func:`sweep` builds): those enter as loop-invariant scalars, which
    frees vector registers (fewer spills in the lane loop).  Same arithmetic, so
    the same bits as :func:`block_steps`."""
    k = k0
    L = BLOCK
    u0, u1, u2, u3, u4, u5, u6, u7 = ps[0], ps[L], ps[2 * L], ps[3 * L], ps[4 * L], ps[5 * L], ps[6 * L], ps[7 * L]
    u8, u9, u10, u15 = ps[8 * L], ps[9 * L], ps[10 * L], ps[15 * L]
    for _it in range(nsteps):
        i = 2 * k
        r0, r1, r2 = table_row(tab, i), table_row(tab, i + 1), table_row(tab, i + 2)
        for b in range(L):
            pt = (u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, u10, ps[11 * L + b], ps[12 * L + b],
                  ps[13 * L + b], ps[14 * L + b], u15, ps[16 * L + b])
            y = (ys[b], ys[L + b], ys[2 * L + b], ys[3 * L + b], ys[4 * L + b], ys[5 * L + b], ys[6 * L + b],
                 ys[7 * L + b])
            y = sym_step(y, ps[18 * L + b], ps[17 * L + b], ps[19 * L + b], ps[20 * L + b],
                          r0, r1, r2, pt)
            ys[b] = y[0]
            ys[L + b] = y[1]
            ys[2 * L + b] = y[2]
            ys[3 * L + b] = y[3]
            ys[4 * L + b] = y[4]
            ys[5 * L + b] = y[5]
            ys[6 * L + b] = y[6]
            ys[7 * L + b] = y[7]
        k += 1
        if k == n_per:
            k = 0
    return k


@njit(cache=True)
def rows_shared(ps: np.ndarray, L: int) -> bool:
    """True when every lane of the block holds lane 0's value in the rows SHARED_ROWS."""
    for c in SHARED_ROWS:
        for b in range(1, L):
            if ps[c * L + b] != ps[c * L]:
                return False
    return True


@njit(cache=True, parallel=True)
def sym_sweep_kernel(Y: np.ndarray, P: np.ndarray, tab: np.ndarray, n_per: int, n_trans: int, n_rec: int,
                     bound: float, out: np.ndarray, status: np.ndarray) -> None:
    """Batch of B symmetric trajectories, structure of arrays.

    Y (8, B) initial states (overwritten with the final ones), P (17, B)
    per-lane parameter vectors, tab the shared (2n+1, 10) table.  After
    n_trans periods, the state at the start of each of n_rec periods goes to
    out (B, n_rec, 8).  status[b] = 0 ok, else 1 + the period of divergence
    (the lane is then frozen at zero).  Blocks of BLOCK lanes run in
    parallel (prange); the last block is padded with copies of its first lane.
    """
    B = Y.shape[1]
    L = BLOCK
    nblk = (B + L - 1) // L
    for ib in prange(nblk):
        b0 = ib * L
        nb = min(L, B - b0)
        ys = np.empty(8 * L)
        ps = np.empty(PS_ROWS * L)
        alive = np.ones(L)
        for b in range(L):
            src = b0 + (b if b < nb else 0)
            for c in range(8):
                ys[c * L + b] = Y[c, src]
            for c in range(17):
                ps[c * L + b] = P[c, src]
            lane_steps(ps, L, b, 2.0 * math.pi / (P[16, src] * n_per))
        for b in range(nb):
            status[b0 + b] = 0
        shared = rows_shared(ps, L)
        for per in range(n_trans + n_rec):
            if per >= n_trans:
                r = per - n_trans
                for b in range(nb):
                    for c in range(8):
                        out[b0 + b, r, c] = ys[c * L + b]
            if shared:
                block_steps_shared(ys, ps, tab, n_per, 0, n_per)
            else:
                block_steps(ys, ps, tab, n_per, 0, n_per)
            for b in range(L):
                ok = True
                for c in range(8):
                    if not (abs(ys[c * L + b]) < bound * (1.0 if c % 2 == 0 else 1e3)):
                        ok = False
                if not ok and alive[b] > 0:
                    alive[b] = 0.0
                    if b < nb:
                        status[b0 + b] = 1 + per
                if alive[b] == 0.0:
                    for c in range(8):
                        ys[c * L + b] = 0.0
        for b in range(nb):
            for c in range(8):
                Y[c, b0 + b] = ys[c * L + b]


# ---------------------------------------------------------------------------
# tangent (variational) RK4 map: exact derivative of the discrete step
# ---------------------------------------------------------------------------
@njit(cache=True)
def sym_step_tangent(y: np.ndarray, V: np.ndarray, h: float, tab: np.ndarray, k: int,
                     p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step of the symmetric model and of its tangent matrix V (8, m).

    Returns the new state (8,) and the new V = dPhi_h/dy V, the derivative of
    the RK4 map itself (dead-zone slope 0/1), for Floquet and Lyapunov analyses.
    """
    pt = sym_ptuple(p)
    i = 2 * k
    J = np.empty((8, 8))
    ya = np.empty(8)
    for c in range(8):
        ya[c] = y[c]
    rows = (i, i + 1, i + 1, i + 2)
    fac = (0.5 * h, 0.5 * h, h, 0.0)
    K = np.zeros((4, 8))
    KV = np.zeros((4, 8, V.shape[1]))
    ys = ya.copy()
    Vs = V.copy()
    for st in range(4):
        r = rows[st]
        row = table_row(tab, r)
        kk = sym_rhs(ys, row, pt)
        sym_jacobian(ys, row, p, J)
        for c in range(8):
            K[st, c] = kk[c]
        KV[st] = J @ Vs
        if st < 3:
            for c in range(8):
                ys[c] = ya[c] + fac[st] * K[st, c]
            Vs = V + fac[st] * KV[st]
    yn = ya + h / 6.0 * (K[0] + 2.0 * (K[1] + K[2]) + K[3])
    Vn = V + h / 6.0 * (KV[0] + 2.0 * (KV[1] + KV[2]) + KV[3])
    return yn, Vn


@njit(cache=True)
def sym_monodromy(y0: np.ndarray, tab: np.ndarray, p: np.ndarray, n_per: int,
                  periods: int) -> tuple[np.ndarray, np.ndarray]:
    """State after `periods` excitation periods from phase 0 and the monodromy
    matrix of the RK4 map over them (8x8)."""
    h = 2.0 * math.pi / (p[16] * n_per)
    y = y0.copy()
    V = np.eye(8)
    for _per in range(periods):
        for k in range(n_per):
            y, V = sym_step_tangent(y, V, h, tab, k, p)
    return y, V


@njit(cache=True)
def sym_forces_kernel(Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, p: np.ndarray) -> np.ndarray:
    n = Y.shape[0]
    F = np.empty((n, 4))
    for r in range(n):
        i = 2 * kidx[r]
        f = sym_forces(Y[r], table_row(tab, i), p)
        for c in range(4):
            F[r, c] = f[c]
    return F


def sym_forces_series(Y: npt.ArrayLike, kidx: npt.ArrayLike, tab: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Dimensionless (F_ms, F_sp, F_rp, F_cw) of the symmetric model at states Y (n, 8) and
    step phase indices kidx (n,), with the excitation table and parameter vector of the
    run: the batch counterpart of :meth:`Stepper.mesh_forces_n` (multiply by
    ``Scales.force_n`` for newtons)."""
    return sym_forces_kernel(np.ascontiguousarray(Y, dtype=float), np.ascontiguousarray(kidx, dtype=np.int64),
                              tab, p)
