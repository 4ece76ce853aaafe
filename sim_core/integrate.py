"""Fixed-step RK4 integration of the reducer model: simulate, stream, sweep.

The step divides the excitation period exactly (h = T_ex / n, T_ex = 2 pi /
Omega_m in tau), so every excitation (TVMS, transmission error) is read from
a per-period table at the 2n half-step phases k / (2n) of the period instead
of being recomputed by trigonometry.  One table row is (kappa_sp, kappa_rp,
E sin_sp, E sin_rp) for the symmetric model, a (6, N) block of
(kappa_sp, kappa_rp, E sin_sp, E cos_sp, E sin_rp, E cos_rp) per planet for
the general model (sim_core.model).

* :func:`simulate` one operating point, time series + Poincare samples + forces in N;
* :class:`Stepper` holds a state and advances k steps at a time; operating
  point, stiffness and backlash may change between calls;
* :func:`sweep` a batch of operating points (Omega_m, torques, backlash) in
  parallel (numba prange over blocks, structure-of-arrays state,
  branch-free dead zone), returning Poincare samples per point;
* :func:`static_equilibrium` Newton on the model's right-hand side.

Divergence (NaN, Inf or a displacement beyond IntegrationSettings.divergence_bound,
checked once per excitation period) raises :class:`DivergenceError`,
which names the parameters of the trajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Callable, cast

import numpy as np
import numpy.typing as npt
from numba import njit, prange

from .dynamics_params import IntegrationSettings, OperatingPoint, ReducerDynamics
from .model import (
    GEN_STATE_NAMES,
    SYM_STATE,
    gen_forces,
    gen_jacobian,
    gen_mesh,
    gen_rhs,
    gen_state_size,
    sym_forces,
    sym_jacobian,
    sym_ptuple,
    sym_rhs,
)
from .params import ParameterError
from .scaling import Scales, general_parameters, scales, stiffness_ratio, symmetric_parameters

if TYPE_CHECKING:
    from .dynamics_params import StiffnessSeries
    from .stream import Chunk

__all__ = [
    "DivergenceError",
    "SimulationResult",
    "SweepResult",
    "Stepper",
    "simulate",
    "sweep",
    "static_equilibrium",
    "sym_tables",
    "gen_tables",
    "sym_excitation_at",
    "gen_excitation_at",
    "sym_run",
    "gen_run",
    "sym_sweep_kernel",
    "sym_step_tangent",
    "sym_monodromy",
    "sym_forces_series",
]

_MODELS = ("symmetric", "general")


class DivergenceError(ValueError):
    """The trajectory left the sane region; ``params`` names what it ran with."""

    def __init__(self, message: str, params: dict[str, Any]) -> None:
        self.params = params
        detail = ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in params.items())
        super().__init__(f"{message}; parameters: {detail}. Omega_m may lie in a parametric "
                         "instability window of the mesh stiffness (docs/model.md, 'Parametric instability'), "
                         "or the step may be too coarse (raise steps_per_period)")


def _check_model(model: str) -> None:
    if model not in _MODELS:
        raise ParameterError("model", model, "'symmetric' or 'general'")


# ---------------------------------------------------------------------------
# excitation tables
# ---------------------------------------------------------------------------
def _kappa(series: StiffnessSeries, s: Scales, phase: npt.ArrayLike) -> np.ndarray:
    m, a, ph = stiffness_ratio(series, s)
    phase = np.asarray(phase, dtype=float)
    if a.size == 0:
        return np.full(phase.shape, m)
    u = np.arange(1, a.size + 1)
    return m + np.sum(a * np.cos(2 * np.pi * u * phase[..., None] + ph), axis=-1)


def sym_excitation_at(dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
    """Rows (..., 4) = (kappa_sp, kappa_rp, E sin_sp, E sin_rp) at mesh-cycle phases."""
    s = scales(dyn)
    phase = np.asarray(phase, dtype=float)
    te = dyn.transmission_error
    out = np.empty(phase.shape + (4,))
    out[..., 0] = _kappa(dyn.sun_planet, s, phase)
    out[..., 1] = _kappa(dyn.planet_ring, s, phase)
    out[..., 2] = te.amplitude * np.sin(2 * np.pi * phase + te.phase_sun_rad)
    out[..., 3] = te.amplitude * np.sin(2 * np.pi * phase + te.phase_ring_rad)
    return out


def gen_excitation_at(dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
    """Blocks (..., 6, N) of the general model at mesh-cycle phases of planet 0."""
    s = scales(dyn)
    phase = np.asarray(phase, dtype=float)
    te = dyn.transmission_error
    pm = dyn.planet_meshes()
    out = np.empty(phase.shape + (6, len(pm)))
    for j, m in enumerate(pm):
        ph = phase - m["phase_cycles"]
        out[..., 0, j] = _kappa(m["sun_planet"], s, ph)
        out[..., 1, j] = _kappa(m["planet_ring"], s, ph)
        out[..., 2, j] = te.amplitude * np.sin(2 * np.pi * ph + te.phase_sun_rad)
        out[..., 3, j] = te.amplitude * np.cos(2 * np.pi * ph + te.phase_sun_rad)
        out[..., 4, j] = te.amplitude * np.sin(2 * np.pi * ph + te.phase_ring_rad)
        out[..., 5, j] = te.amplitude * np.cos(2 * np.pi * ph + te.phase_ring_rad)
    return out


def _phases(n_steps: int) -> np.ndarray:
    return np.arange(2 * n_steps + 1) / (2.0 * n_steps)


def sym_tables(dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
    """(2n+1, 4) table at phases k/(2n), k = 0..2n (the last row repeats the first)."""
    return np.ascontiguousarray(sym_excitation_at(dyn, _phases(n_steps)))


def gen_tables(dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
    """(2n+1, 6, N) table of the general model."""
    return np.ascontiguousarray(gen_excitation_at(dyn, _phases(n_steps)))


# ---------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _lin8(y: tuple[float, ...], a: float, k: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    return (y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3],
            y[4] + a * k[4], y[5] + a * k[5], y[6] + a * k[6], y[7] + a * k[7])


@njit(cache=True, inline="always")
def _comb8(y: tuple[float, ...], h6: float, two: float, k1: tuple[float, ...], k2: tuple[float, ...],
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
def _sym_step(y: tuple[float, ...], hh: float, h: float, h6: float, two: float,
              a0: float, b0: float, c0: float, d0: float, a1: float, b1: float, c1: float, d1: float,
              a2: float, b2: float, c2: float, d2: float,
              pt: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    """One RK4 step; (a, b, c, d) = (kappa_sp, kappa_rp, s_sp, s_rp) at t, t+h/2, t+h.

    hh = 0.5 h, h6 = h / 6 and two = 2.0 come in precomputed (the same values the
    textbook formula computes, so every caller gets the same bits): the batched
    kernel reads them from its lane arrays, which keeps the division out of the
    lane loop and keeps 2 (k2 + k3) a multiplication (LLVM rewrites a literal
    2.0 * x as x + x, and additions are what the batched loop is bound by)."""
    k1 = sym_rhs(y, a0, b0, c0, d0, pt)
    k2 = sym_rhs(_lin8(y, hh, k1), a1, b1, c1, d1, pt)
    k3 = sym_rhs(_lin8(y, hh, k2), a1, b1, c1, d1, pt)
    k4 = sym_rhs(_lin8(y, h, k3), a2, b2, c2, d2, pt)
    return _comb8(y, h6, two, k1, k2, k3, k4)


@njit(cache=True, inline="always")
def _tab_step(y: tuple[float, ...], h: float, tab: np.ndarray, k: int,
              pt: tuple[float, ...]) -> tuple[float, float, float, float, float, float, float, float]:
    i = 2 * k
    return _sym_step(y, 0.5 * h, h, h / 6.0, 2.0, tab[i, 0], tab[i, 1], tab[i, 2], tab[i, 3],
                     tab[i + 1, 0], tab[i + 1, 1], tab[i + 1, 2], tab[i + 1, 3],
                     tab[i + 2, 0], tab[i + 2, 1], tab[i + 2, 2], tab[i + 2, 3], pt)


@njit(cache=True)
def _sane8(y: tuple[float, ...], bound: float) -> bool:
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
    """
    pt = sym_ptuple(p)
    h = 2.0 * math.pi / (p[16] * n_per)
    y = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7])
    k = k0
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for i in range(nsteps):
        y = _tab_step(y, h, tab, k, pt)
        k += 1
        done += 1
        if k == n_per:
            k = 0
            if not _sane8(y, bound):
                status = 1
                break
        if (i + 1) % dec == 0 and r < rec:
            for c in range(8):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not _sane8(y, bound):
        status = 1
    for c in range(8):
        y0[c] = y[c]
    return status, done, k


@njit(cache=True, inline="always")
def _gen_step(y: np.ndarray, h: float, tab: np.ndarray, k: int, p: np.ndarray, q: np.ndarray, k1: np.ndarray,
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
def _sane(y: np.ndarray, bound: float) -> bool:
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
        _gen_step(y, h, tab, k, p, q, k1, k2, k3, k4, yt)
        k += 1
        done += 1
        if k == n_per:
            k = 0
            if not _sane(y, bound):
                status = 1
                break
        if (i + 1) % dec == 0 and r < rec:
            for c in range(m):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not _sane(y, bound):
        status = 1
    return status, done, k


BLOCK = 64  #: lanes per block of the sweep kernel (a compile-time constant, so the lane loop vectorises)
PS_ROWS = 21  #: rows of a block's lane-parameter array: 17 parameters, h, h/2, h/6, 2.0


@njit(cache=True, inline="always")
def _lane_steps(ps: np.ndarray, L: int, b: int, h: float) -> None:
    """Rows 17-20 of lane b of a block's parameter array: h, h/2, h/6 and 2.0."""
    ps[17 * L + b] = h
    ps[18 * L + b] = 0.5 * h
    ps[19 * L + b] = h / 6.0
    ps[20 * L + b] = 2.0


@njit(cache=True)
def _block_steps(ys: np.ndarray, ps: np.ndarray, tab: np.ndarray, n_per: int, k0: int, nsteps: int) -> int:
    """Advance BLOCK lanes nsteps from phase index k0.  ys (8 BLOCK,) and ps
    (PS_ROWS BLOCK,) hold row c of lane b at c BLOCK + b (rows 0-16 of ps: the
    parameters, 17: the step h, 18: h/2, 19: h/6, 20: 2.0; see :func:`_lane_steps`).
    The lane loop is straight-line code (branch-free dead zone, everything
    inlined), which LLVM vectorises across lanes (4 per AVX2 register).  The
    lane body is written out here and in :func:`_block_steps_shared`: moved into
    an inline='always' helper it no longer vectorised (numba 0.68.1, checked with
    inspect_asm; bench/bench_dynamics.py prints the instruction mix)."""
    k = k0
    L = BLOCK
    for _it in range(nsteps):
        i = 2 * k
        a0, b0, c0, d0 = tab[i, 0], tab[i, 1], tab[i, 2], tab[i, 3]
        a1, b1, c1, d1 = tab[i + 1, 0], tab[i + 1, 1], tab[i + 1, 2], tab[i + 1, 3]
        a2, b2, c2, d2 = tab[i + 2, 0], tab[i + 2, 1], tab[i + 2, 2], tab[i + 2, 3]
        for b in range(L):
            pt = (ps[b], ps[L + b], ps[2 * L + b], ps[3 * L + b], ps[4 * L + b], ps[5 * L + b], ps[6 * L + b],
                  ps[7 * L + b], ps[8 * L + b], ps[9 * L + b], ps[10 * L + b], ps[11 * L + b], ps[12 * L + b],
                  ps[13 * L + b], ps[14 * L + b], ps[15 * L + b], ps[16 * L + b])
            y = (ys[b], ys[L + b], ys[2 * L + b], ys[3 * L + b], ys[4 * L + b], ys[5 * L + b], ys[6 * L + b],
                 ys[7 * L + b])
            y = _sym_step(y, ps[18 * L + b], ps[17 * L + b], ps[19 * L + b], ps[20 * L + b],
                          a0, b0, c0, d0, a1, b1, c1, d1, a2, b2, c2, d2, pt)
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
_SHARED_ROWS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 15)


@njit(cache=True)
def _block_steps_shared(ys: np.ndarray, ps: np.ndarray, tab: np.ndarray, n_per: int, k0: int, nsteps: int) -> int:
    """:func:`_block_steps` for a block whose lanes share the rows _SHARED_ROWS of
    ps (what :func:`sweep` builds): those enter as loop-invariant scalars, which
    frees vector registers (fewer spills in the lane loop).  Same arithmetic, so
    the same bits as :func:`_block_steps`."""
    k = k0
    L = BLOCK
    u0, u1, u2, u3, u4, u5, u6, u7 = ps[0], ps[L], ps[2 * L], ps[3 * L], ps[4 * L], ps[5 * L], ps[6 * L], ps[7 * L]
    u8, u9, u10, u15 = ps[8 * L], ps[9 * L], ps[10 * L], ps[15 * L]
    for _it in range(nsteps):
        i = 2 * k
        a0, b0, c0, d0 = tab[i, 0], tab[i, 1], tab[i, 2], tab[i, 3]
        a1, b1, c1, d1 = tab[i + 1, 0], tab[i + 1, 1], tab[i + 1, 2], tab[i + 1, 3]
        a2, b2, c2, d2 = tab[i + 2, 0], tab[i + 2, 1], tab[i + 2, 2], tab[i + 2, 3]
        for b in range(L):
            pt = (u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, u10, ps[11 * L + b], ps[12 * L + b],
                  ps[13 * L + b], ps[14 * L + b], u15, ps[16 * L + b])
            y = (ys[b], ys[L + b], ys[2 * L + b], ys[3 * L + b], ys[4 * L + b], ys[5 * L + b], ys[6 * L + b],
                 ys[7 * L + b])
            y = _sym_step(y, ps[18 * L + b], ps[17 * L + b], ps[19 * L + b], ps[20 * L + b],
                          a0, b0, c0, d0, a1, b1, c1, d1, a2, b2, c2, d2, pt)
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
def _rows_shared(ps: np.ndarray, L: int) -> bool:
    """True when every lane of the block holds lane 0's value in the rows _SHARED_ROWS."""
    for c in _SHARED_ROWS:
        for b in range(1, L):
            if ps[c * L + b] != ps[c * L]:
                return False
    return True


@njit(cache=True, parallel=True)
def sym_sweep_kernel(Y: np.ndarray, P: np.ndarray, tab: np.ndarray, n_per: int, n_trans: int, n_rec: int,
                     bound: float, out: np.ndarray, status: np.ndarray) -> None:
    """Batch of B symmetric trajectories, structure of arrays.

    Y (8, B) initial states (overwritten with the final ones), P (17, B)
    per-lane parameter vectors, tab the shared (2n+1, 4) table.  After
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
            _lane_steps(ps, L, b, 2.0 * math.pi / (P[16, src] * n_per))
        for b in range(nb):
            status[b0 + b] = 0
        shared = _rows_shared(ps, L)
        for per in range(n_trans + n_rec):
            if per >= n_trans:
                r = per - n_trans
                for b in range(nb):
                    for c in range(8):
                        out[b0 + b, r, c] = ys[c * L + b]
            if shared:
                _block_steps_shared(ys, ps, tab, n_per, 0, n_per)
            else:
                _block_steps(ys, ps, tab, n_per, 0, n_per)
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
        kk = sym_rhs(ys, tab[r, 0], tab[r, 1], tab[r, 2], tab[r, 3], pt)
        sym_jacobian(ys, tab[r, 0], tab[r, 1], p, J)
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
def _sym_forces_series(Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, p: np.ndarray) -> np.ndarray:
    n = Y.shape[0]
    F = np.empty((n, 4))
    for r in range(n):
        i = 2 * kidx[r]
        f = sym_forces(Y[r], tab[i, 0], tab[i, 1], p)
        for c in range(4):
            F[r, c] = f[c]
    return F


def sym_forces_series(Y: npt.ArrayLike, kidx: npt.ArrayLike, tab: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Dimensionless (F_ms, F_sp, F_rp, F_cw) of the symmetric model at states Y (n, 8) and
    step phase indices kidx (n,), with the excitation table and parameter vector of the
    run: the batch counterpart of :meth:`Stepper.mesh_forces_n` (multiply by
    ``Scales.force_n`` for newtons)."""
    return _sym_forces_series(np.ascontiguousarray(Y, dtype=float), np.ascontiguousarray(kidx, dtype=np.int64),
                              tab, p)


@njit(cache=True)
def _gen_forces_series(Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, p: np.ndarray,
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


# ---------------------------------------------------------------------------
# static equilibrium
# ---------------------------------------------------------------------------
def static_equilibrium(dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
                       model: str = "symmetric") -> np.ndarray:
    """State with zero velocities where the model's accelerations vanish under
    the mean stiffness and no transmission error (Newton on the RHS)."""
    _check_model(model)
    dyn = dyn or ReducerDynamics()
    op = op or OperatingPoint()
    s = scales(dyn)
    if model == "symmetric":
        p = symmetric_parameters(dyn, op)
        ks = dyn.sun_planet.mean_n_per_m / s.k_ref
        kr = dyn.planet_ring.mean_n_per_m / s.k_ref
        m = 8
        y = np.zeros(m)
        y[2], y[4] = p[11] + 1.0, p[12] + 1.0
        J = np.empty((m, m))

        def F(y: np.ndarray) -> np.ndarray:
            return np.array(sym_rhs(y, ks, kr, 0.0, 0.0, p))

        def jac(y: np.ndarray) -> np.ndarray:
            sym_jacobian(y, ks, kr, p, J)
            return J
    else:
        p, q = general_parameters(dyn, op)
        pm = dyn.planet_meshes()
        ex = np.zeros((6, len(pm)))
        ex[0] = [x["sun_planet"].mean_n_per_m / s.k_ref for x in pm]
        ex[1] = [x["planet_ring"].mean_n_per_m / s.k_ref for x in pm]
        m = gen_state_size(len(pm))
        y = np.zeros(m)
        y[6::2] = q[2] + 1.0
        y[2] = np.mean(q[2] + q[3]) + 2.0
        J = np.empty((m, m))
        dy = np.empty(m)

        def F(y: np.ndarray) -> np.ndarray:
            gen_rhs(y, ex, p, q, dy)
            return dy.copy()

        def jac(y: np.ndarray) -> np.ndarray:
            gen_jacobian(y, ex, p, q, J)
            return J
    pos = np.arange(0, m, 2)
    for _ in range(50):
        r = F(y)[pos + 1]
        A = jac(y)[np.ix_(pos + 1, pos)]
        dx = np.linalg.lstsq(A, -r, rcond=None)[0]
        y[pos] += dx
        if np.max(np.abs(dx)) < 1e-13 * (1.0 + np.max(np.abs(y))):
            break
    return y


# ---------------------------------------------------------------------------
# Python-level API
# ---------------------------------------------------------------------------
def _divergence_params(dyn: ReducerDynamics, op: OperatingPoint, n_per: int) -> dict[str, Any]:
    return {
        "omega_m": float(op.omega_m),
        "steps_per_period": n_per,
        "backlash_sun": float(dyn.backlash.sun_planet),
        "backlash_ring": float(dyn.backlash.planet_ring),
        "k_sun_planet_mean_n_per_m": float(dyn.sun_planet.mean_n_per_m),
        "k_planet_ring_mean_n_per_m": float(dyn.planet_ring.mean_n_per_m),
        "te_amplitude": float(dyn.transmission_error.amplitude),
        "damping_ratio": float(dyn.damping_ratio),
        "motor_torque_nm": float(op.motor_torque_nm),
        "wheel_torque_nm": float(op.wheel_torque_nm),
    }


@dataclass
class SimulationResult:
    """Output of :func:`simulate` (recorded part only).

    tau: dimensionless times; t_s: seconds.  state: (n, m) dimensionless
    states (names in ``state_names``).  X, V: dicts of dimensionless relative
    displacements/velocities 'ms', 'sp', 'rp', 'cw' ('sp'/'rp' of shape (n, N)).
    forces_n: dict of line-of-action forces [N] 'ms', 'cw' (shafts, torque
    = R F), 'sp', 'rp' (n, N) mesh forces.  poincare: (periods, m) states at
    the start of each recorded period.  scales: the :class:`Scales`.
    """

    model: str
    tau: np.ndarray
    t_s: np.ndarray
    state: np.ndarray
    state_names: tuple
    X: dict
    V: dict
    forces_n: dict
    poincare: np.ndarray
    scales: Scales
    params: dict
    final_state: np.ndarray | None = field(repr=False, default=None)

    def summary(self) -> dict[str, Any]:
        """Mean and amplitude (half peak-to-peak) of every force [N] and
        displacement [-], plus the operating point in SI."""
        out: dict[str, Any] = {"forces_n": {}, "displacements": {}}
        for name, F in self.forces_n.items():
            F2 = F.reshape(F.shape[0], -1)
            for j in range(F2.shape[1]):
                key = name if F2.shape[1] == 1 else f"{name}{j + 1}"
                col = F2[:, j]
                out["forces_n"][key] = {"mean": float(col.mean()), "amplitude": float(0.5 * (col.max() - col.min())),
                                        "min": float(col.min()), "max": float(col.max())}
        for name, X in self.X.items():
            X2 = X.reshape(X.shape[0], -1)
            for j in range(X2.shape[1]):
                key = name if X2.shape[1] == 1 else f"{name}{j + 1}"
                col = X2[:, j]
                out["displacements"][key] = {"mean": float(col.mean()), "amplitude": float(0.5 * (col.max() - col.min()))}
        out["params"] = self.params
        return out


def _settings(settings: IntegrationSettings | None, periods: int | None, transient_periods: int | None,
              steps_per_period: int | None, decimation: int | None) -> IntegrationSettings:
    st = settings or IntegrationSettings()
    kw = {}
    if periods is not None:
        kw["record_periods"] = periods
    if transient_periods is not None:
        kw["transient_periods"] = transient_periods
    if steps_per_period is not None:
        kw["steps_per_period"] = steps_per_period
    if decimation is not None:
        kw["decimation"] = decimation
    return replace(st, **kw) if kw else st


def simulate(dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
             settings: IntegrationSettings | None = None, *, model: str = "symmetric",
             y0: npt.ArrayLike | None = None, periods: int | None = None, transient_periods: int | None = None,
             steps_per_period: int | None = None, decimation: int | None = None) -> SimulationResult:
    """Integrate one operating point with fixed-step RK4 (h = T_ex / steps_per_period).

    Starts at phase 0 from y0 (dimensionless; default the static equilibrium),
    drops `transient_periods`, records `periods` periods every `decimation`
    steps.  Raises DivergenceError when the motion diverges.
    """
    _check_model(model)
    dyn = dyn or ReducerDynamics()
    op = op or OperatingPoint()
    st = _settings(settings, periods, transient_periods, steps_per_period, decimation)
    n = st.steps_per_period
    s = scales(dyn)
    N = dyn.pset.n_planets
    if model == "symmetric":
        p = symmetric_parameters(dyn, op)
        tab = sym_tables(dyn, n)
        m = 8
    else:
        p, q = general_parameters(dyn, op)
        tab = gen_tables(dyn, n)
        m = gen_state_size(N)
    y = static_equilibrium(dyn, op, model) if y0 is None else np.array(y0, dtype=float)
    if y.shape != (m,):
        raise ParameterError("y0", y.shape, f"shape ({m},) for the {model} model")
    n_rec = st.record_periods * n // st.decimation
    out = np.empty((n_rec, m))
    empty = np.empty((0, m))
    divp = _divergence_params(dyn, op, n)
    for nsteps, buf, label in ((st.transient_periods * n, empty, "transient"), (st.record_periods * n, out, "record")):
        if nsteps == 0:
            continue
        if model == "symmetric":
            status, done, k = sym_run(y, tab, p, n, 0, nsteps, st.decimation, st.divergence_bound, buf)
        else:
            status, done, k = gen_run(y, tab, p, q, n, 0, nsteps, st.decimation, st.divergence_bound, buf)
        if status:
            off = 0 if label == "transient" else st.transient_periods * n
            raise DivergenceError(f"{model} model diverged after {(off + done) / n:.0f} excitation periods "
                                  f"(|state| beyond {st.divergence_bound:g} or not finite)", divp)
    step_idx = (np.arange(n_rec) + 1) * st.decimation  # steps after the recording start
    kidx = (step_idx % n).astype(np.int64)
    h = 2 * np.pi / (op.omega_m * n)
    tau = (st.transient_periods * n + step_idx) * h
    per = n // st.decimation
    poinc = np.vstack([out[per - 1::per]])  # states at the end of each recorded period (= start of the next)
    if model == "symmetric":
        F = _sym_forces_series(out, kidx, tab, p)
        X = {"ms": out[:, 0], "sp": np.repeat(out[:, 2:3], N, 1), "rp": np.repeat(out[:, 4:5], N, 1), "cw": out[:, 6]}
        V = {"ms": out[:, 1], "sp": np.repeat(out[:, 3:4], N, 1), "rp": np.repeat(out[:, 5:6], N, 1), "cw": out[:, 7]}
        forces = {"ms": s.force_n(F[:, 0]), "sp": s.force_n(np.repeat(F[:, 1:2], N, 1)),
                  "rp": s.force_n(np.repeat(F[:, 2:3], N, 1)), "cw": s.force_n(F[:, 3])}
        names: tuple[str, ...] = SYM_STATE
    else:
        F, XR, VR = _gen_forces_series(out, kidx, tab, p, q)
        X = {"ms": out[:, 0], "sp": out[:, 6::2], "rp": XR, "cw": out[:, 4]}
        V = {"ms": out[:, 1], "sp": out[:, 7::2], "rp": VR, "cw": out[:, 5]}
        forces = {"ms": s.force_n(F[:, 0]), "sp": s.force_n(F[:, 2:2 + N]), "rp": s.force_n(F[:, 2 + N:]),
                  "cw": s.force_n(F[:, 1])}
        names = GEN_STATE_NAMES(N)
    params = dict(divp)
    params.update({"model": model, "omega_d_rad_s": s.omega_d,
                   "mesh_frequency_hz": s.mesh_frequency_rad_s(op.omega_m) / (2 * np.pi),
                   "motor_speed_rpm": s.sun_speed_rad_s(op.omega_m) * 30 / np.pi,
                   "transient_periods": st.transient_periods, "record_periods": st.record_periods})
    return SimulationResult(model, tau, s.time_s(tau), out, names, X, V, forces, poinc, s, params, y.copy())


class Stepper:
    """A streaming integrator: holds the state, advances k RK4 steps per call.

    The time scale (k_es, hence w_d) and b_d are fixed at construction so that
    changing the stiffness (wear) does not rescale the state; the operating
    point, stiffness series and backlash may change between calls
    (:meth:`set_operating_point`, :meth:`set_dynamics`, :meth:`set_backlash`,
    :meth:`set_stiffness`); the mesh phase carries over, so a speed change
    keeps the excitations continuous.  Same kernels as :func:`simulate`.
    """

    def __init__(self, dyn: ReducerDynamics | None = None, op: OperatingPoint | None = None,
                 settings: IntegrationSettings | None = None, *, model: str = "symmetric",
                 y0: npt.ArrayLike | None = None) -> None:
        _check_model(model)
        dyn = dyn or ReducerDynamics()
        self.model = model
        self.settings = settings or IntegrationSettings()
        self._kref = dyn.k_ref
        self._bd = dyn.displacement_scale_m
        self.op = op or OperatingPoint()
        self.k = 0  # phase index within the period
        # Time from integer step counts: tau = tau at the segment start + steps in it x h
        # (a segment ends where the operating point, hence h, changes).
        self._seg_tau0 = 0.0
        self._seg_steps = 0
        self.steps_total = 0  # RK4 steps since the start (decimation is counted on it)
        self.periods_total = 0  # excitation periods completed since the start
        self._set(dyn)
        self.y = static_equilibrium(self.dyn, self.op, model) if y0 is None else np.array(y0, dtype=float)
        if self.y.shape != (self._m,):
            raise ParameterError("y0", self.y.shape, f"shape ({self._m},)")

    def _set(self, dyn: ReducerDynamics) -> None:
        if dyn.reference_stiffness_n_per_m is None:
            dyn = replace(dyn, reference_stiffness_n_per_m=self._kref)
        if dyn.k_ref != self._kref or dyn.displacement_scale_m != self._bd:
            raise ParameterError("reference_stiffness_n_per_m/displacement_scale_m",
                                 (dyn.k_ref, dyn.displacement_scale_m),
                                 f"unchanged during streaming ({self._kref}, {self._bd})")
        n = self.settings.steps_per_period
        self.dyn = dyn
        self.scales = scales(dyn)
        if self.model == "symmetric":
            self._p = symmetric_parameters(dyn, self.op)
            self._q: np.ndarray | None = None
            self._tab = sym_tables(dyn, n)
            self._m = 8
        else:
            self._p, self._q = general_parameters(dyn, self.op)
            self._tab = gen_tables(dyn, n)
            self._m = gen_state_size(dyn.pset.n_planets)

    # -- parameter changes -------------------------------------------------
    def set_operating_point(self, op: OperatingPoint) -> None:
        if op.omega_m != self.op.omega_m:  # new step size: a new time segment
            self._seg_tau0 = self.tau
            self._seg_steps = 0
        self.op = op
        self._set(self.dyn)

    def set_dynamics(self, dyn: ReducerDynamics) -> None:
        self._set(dyn)

    def set_backlash(self, sun_planet: float, planet_ring: float) -> None:
        from .dynamics_params import Backlash

        self._set(replace(self.dyn, backlash=Backlash(sun_planet, planet_ring)))

    def set_stiffness(self, sun_planet: StiffnessSeries | None = None, planet_ring: StiffnessSeries | None = None) -> None:
        kw: dict[str, Any] = {}
        if sun_planet is not None:
            kw["sun_planet"] = sun_planet
        if planet_ring is not None:
            kw["planet_ring"] = planet_ring
        self._set(replace(self.dyn, **kw))

    # -- stepping ------------------------------------------------------------
    @property
    def h(self) -> float:
        """Dimensionless step."""
        return 2 * np.pi / (self.op.omega_m * self.settings.steps_per_period)

    @property
    def tau(self) -> float:
        """Dimensionless time (from integer step counts, see the class docstring)."""
        return self._seg_tau0 + self._seg_steps * self.h

    @property
    def time_s(self) -> float:
        return self.tau / self.scales.omega_d

    def advance(self, k: int, record: bool = False) -> np.ndarray:
        """Advance k steps; returns the final state, or (k, m) states if record."""
        if int(k) != k or k < 0:
            raise ParameterError("k", k, "an integer >= 0")
        k = int(k)
        n = self.settings.steps_per_period
        out = np.empty((k if record else 0, self._m))
        if self.model == "symmetric":
            status, done, kf = sym_run(self.y, self._tab, self._p, n, self.k, k, 1, self.settings.divergence_bound, out)
        else:
            status, done, kf = gen_run(self.y, self._tab, self._p, cast(np.ndarray, self._q), n, self.k, k, 1,
                                       self.settings.divergence_bound, out)
        self._count(done, kf)
        if status:
            raise DivergenceError(f"streamed {self.model} model diverged at t = {self.time_s:.6g} s",
                                  _divergence_params(self.dyn, self.op, n))
        return out if record else self.y.copy()

    def _count(self, done: int, kf: int) -> None:
        n = self.settings.steps_per_period
        self.periods_total += (self.k + done) // n
        self._seg_steps += done
        self.steps_total += done
        self.k = kf

    def advance_periods(self, periods: int, decimation: int = 1) -> "Chunk":
        """Integrate to the end of the ``periods``-th excitation period from now (from the
        current phase, so a Stepper off phase 0 first completes its period) and return the
        :class:`sim_core.stream.Chunk`: samples every ``decimation``-th RK4 step of the run
        (counted from its start), forces and stiffness at them, a Poincare point per
        period, the chunk's mean loads over every step.  Raises DivergenceError (the
        Stepper then holds the offending state) like :meth:`advance`."""
        from .stream import Chunk, state_samples_si

        if int(periods) != periods or periods < 1:
            raise ParameterError("periods", periods, "an integer >= 1")
        if int(decimation) != decimation or decimation < 1:
            raise ParameterError("decimation", decimation, "an integer >= 1")
        n = self.settings.steps_per_period
        k0, g0, s0 = self.k, self.steps_total, self._seg_steps
        tau0, h, sc = self._seg_tau0, self.h, self.scales
        p0, t_start = self.periods_total, self.time_s
        steps = int(periods) * n - k0
        A = self.advance(steps, record=True)
        i = np.arange(1, steps + 1, dtype=np.int64)
        kk = (k0 + i) % n
        N = self.dyn.pset.n_planets
        if self.model == "symmetric":
            F = _sym_forces_series(A, kk, self._tab, self._p)
            f_sp, f_rp = F[:, 1:2], F[:, 2:3]
            x_sp, v_sp, x_rp, v_rp = A[:, 2:3], A[:, 3:4], A[:, 4:5], A[:, 5:6]
            x_ms, v_ms, x_cw, v_cw = A[:, 0], A[:, 1], A[:, 6], A[:, 7]
            k_sp, k_rp = self._tab[2 * kk, 0][:, None], self._tab[2 * kk, 1][:, None]
        else:
            F, x_rp, v_rp = _gen_forces_series(A, kk, self._tab, self._p, cast(np.ndarray, self._q))
            f_sp, f_rp = F[:, 2:2 + N], F[:, 2 + N:]
            x_sp, v_sp = A[:, 6::2][:, :N], A[:, 7::2][:, :N]
            x_ms, v_ms, x_cw, v_cw = A[:, 0], A[:, 1], A[:, 4], A[:, 5]
            k_sp, k_rp = self._tab[2 * kk, 0, :], self._tab[2 * kk, 1, :]

        def pick(rows: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
            def full(a: np.ndarray) -> np.ndarray:  # the symmetric model's planets move alike
                a = a[rows]
                return np.repeat(a, N, axis=1) if a.shape[1] == 1 and N > 1 else np.ascontiguousarray(a)
            return full

        # Rows (0-based) of the decimated samples and of the period ends, from integer counts.
        sel = np.arange((-g0 - 1) % decimation, steps, decimation, dtype=np.int64)
        per = np.arange(n - k0 - 1, steps, n, dtype=np.int64)
        t_sel = (tau0 + (s0 + 1 + sel) * h) / sc.omega_d
        t_per = (tau0 + (s0 + 1 + per) * h) / sc.omega_d
        fs, fp = pick(sel), pick(per)
        samples = state_samples_si(t_sel, fs(x_sp), fs(v_sp), fs(x_rp), fs(v_rp), x_ms[sel], v_ms[sel],
                                   x_cw[sel], v_cw[sel], sc)
        poincare = state_samples_si(t_per, fp(x_sp), fp(v_sp), fp(x_rp), fp(v_rp), x_ms[per], v_ms[per],
                                    x_cw[per], v_cw[per], sc)
        kr = sc.k_ref
        return Chunk(
            samples=samples, step_index=g0 + i[sel],
            sun_planet_force_n=sc.force_n(fs(f_sp)), planet_ring_force_n=sc.force_n(fs(f_rp)),
            sun_planet_stiffness_n_per_m=fs(k_sp) * kr, planet_ring_stiffness_n_per_m=fs(k_rp) * kr,
            poincare=poincare, poincare_period_index=p0 + 1 + np.arange(per.size, dtype=np.int64),
            mean_sun_planet_force_n=float(sc.force_n(f_sp.mean())),
            mean_planet_ring_force_n=float(sc.force_n(f_rp.mean())),
            start_s=t_start, end_s=float((tau0 + (s0 + steps) * h) / sc.omega_d), periods=int(periods),
            mesh_frequency_hz=sc.mesh_frequency_rad_s(self.op.omega_m) / (2 * math.pi),
            motor_speed_rad_s=sc.sun_speed_rad_s(self.op.omega_m))

    def mesh_forces_n(self) -> dict[str, Any]:
        """Current forces [N] along the lines of action: 'ms', 'cw', 'sp' (N,), 'rp' (N,)."""
        s = self.scales
        kidx = np.array([self.k], dtype=np.int64)
        N = self.dyn.pset.n_planets
        if self.model == "symmetric":
            F = _sym_forces_series(self.y[None, :], kidx, self._tab, self._p)[0]
            return {"ms": float(s.force_n(F[0])), "sp": s.force_n(np.full(N, F[1])),
                    "rp": s.force_n(np.full(N, F[2])), "cw": float(s.force_n(F[3]))}
        F, _, _ = _gen_forces_series(self.y[None, :], kidx, self._tab, self._p, cast(np.ndarray, self._q))
        F = F[0]
        return {"ms": float(s.force_n(F[0])), "sp": s.force_n(F[2:2 + N]), "rp": s.force_n(F[2 + N:]),
                "cw": float(s.force_n(F[1]))}


@dataclass
class SweepResult:
    """Output of :func:`sweep`: poincare (B, record_periods, 8) dimensionless
    states at the start of each recorded period; status (B,) 0 ok, else
    1 + the period at which the lane diverged (its samples are then NaN);
    grid: the per-lane parameter arrays; final_state (8, B)."""

    poincare: np.ndarray
    status: np.ndarray
    grid: dict
    final_state: np.ndarray


def sweep(dyn: ReducerDynamics | None = None, omega_m: npt.ArrayLike | None = None,
          settings: IntegrationSettings | None = None, *,
          motor_torque_nm: npt.ArrayLike | None = None, wheel_torque_nm: npt.ArrayLike | None = None,
          backlash_sun: npt.ArrayLike | None = None, backlash_ring: npt.ArrayLike | None = None,
          y0: npt.ArrayLike | None = None, on_divergence: str = "raise") -> SweepResult:
    """Symmetric-model trajectories over a grid, in parallel (numba prange).

    omega_m, the torques [N m] and the backlashes (dimensionless) are
    broadcast to a common 1-D grid; the other parameters come from `dyn`.
    Every lane starts at phase 0 from y0 (default: its static equilibrium).
    on_divergence: 'raise' (DivergenceError naming the first divergent
    lane's parameters) or 'nan' (its Poincare samples become NaN).
    """
    dyn = dyn or ReducerDynamics()
    st = settings or IntegrationSettings()
    if on_divergence not in ("raise", "nan"):
        raise ParameterError("on_divergence", on_divergence, "'raise' or 'nan'")
    op0 = OperatingPoint()
    arrs = np.broadcast_arrays(
        np.atleast_1d(np.asarray(op0.omega_m if omega_m is None else omega_m, dtype=float)),
        np.atleast_1d(np.asarray(op0.motor_torque_nm if motor_torque_nm is None else motor_torque_nm, dtype=float)),
        np.atleast_1d(np.asarray(op0.wheel_torque_nm if wheel_torque_nm is None else wheel_torque_nm, dtype=float)),
        np.atleast_1d(np.asarray(dyn.backlash.sun_planet if backlash_sun is None else backlash_sun, dtype=float)),
        np.atleast_1d(np.asarray(dyn.backlash.planet_ring if backlash_ring is None else backlash_ring, dtype=float)),
    )
    om, tm, tw, bs, br = (a.ravel().copy() for a in arrs)
    B = om.size
    from .dynamics_params import Backlash

    P = np.empty((17, B))
    Y = np.empty((8, B))
    base = symmetric_parameters(dyn, op0)
    s = scales(dyn)
    # The static equilibrium does not depend on Omega_m (zero velocities, no
    # transmission error: Omega_m enters the RHS only as Omega_m^2 * 0), so it is
    # solved once per distinct (torques, backlash) and shared, bit for bit.
    equilibria = {}
    for b in range(B):  # validates every lane's values through the dataclasses
        op = OperatingPoint(om[b], tm[b], tw[b])
        Backlash(bs[b], br[b])
        P[:, b] = base
        P[16, b] = op.omega_m
        P[13, b] = op.motor_torque_nm / (s.R_s * s.k_ref * s.b_d)
        P[14, b] = op.wheel_torque_nm / (s.R_c * s.k_ref * s.b_d)
        P[11, b], P[12, b] = bs[b], br[b]
        if y0 is None:
            key = (tm[b], tw[b], bs[b], br[b])
            if key not in equilibria:
                equilibria[key] = static_equilibrium(replace(dyn, backlash=Backlash(bs[b], br[b])), op)
            Y[:, b] = equilibria[key]
        else:
            Y[:, b] = np.asarray(y0, dtype=float)
    n = st.steps_per_period
    tab = sym_tables(dyn, n)
    out = np.empty((B, st.record_periods, 8))
    status = np.zeros(B, dtype=np.int64)
    sym_sweep_kernel(Y, P, tab, n, st.transient_periods, st.record_periods, st.divergence_bound, out, status)
    bad = np.nonzero(status)[0]
    grid = {"omega_m": om, "motor_torque_nm": tm, "wheel_torque_nm": tw, "backlash_sun": bs, "backlash_ring": br}
    if bad.size:
        if on_divergence == "raise":
            b = int(bad[0])
            d = replace(dyn, backlash=Backlash(bs[b], br[b]))
            prm = _divergence_params(d, OperatingPoint(om[b], tm[b], tw[b]), n)
            prm["divergent_lanes"] = int(bad.size)
            raise DivergenceError(f"sweep lane {b} diverged in excitation period {int(status[b]) - 1}", prm)
        out[bad] = np.nan
    return SweepResult(out, status, grid, Y)
