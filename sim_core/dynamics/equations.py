"""Right-hand sides of the dimensionless torsional reducer model (docs/model.md).

Written once here and used by every caller (simulate, stepper, sweep, the
Jacobian-based analyses and the tests).  Everything is dimensionless
(sim_core.dynamics.scaling): displacements in b_d, time tau = w_d t, forces in k_es b_d.
Parameters come as the vector p of :data:`sim_core.dynamics.scaling.PARAM_NAMES`
(a float64 array, or the tuple :func:`sym_ptuple` makes of it).

Line accelerations a_i = R_i theta_i'' of the bodies, forces along the lines
of action (F_ms, F_cw shafts; F_sj, F_rj meshes, F = kappa f(X, b) + c X'):

    a_m = mu_m (T_m - F_ms)             a_s = mu_s (F_ms - sum_j F_sj)
    a_pj = mu_p (F_sj - F_rj)           a_c = mu_c (sum_j (F_sj + F_rj) - F_cw)
    a_w = mu_w (F_cw - T_w)

Symmetric model (identical in-phase planets), state
y = (X_ms, X_ms', X_sp, X_sp', X_rp, X_rp', X_cw, X_cw')  (the paper's, Sec. 4.3):

    X_ms'' = a_m - a_s        X_sp'' = a_s - a_p - a_c - e_sp''
    X_rp'' = a_p - a_c - e_rp''      X_cw'' = a_c - a_w

General model, N independent planets, state
y = (X_ms, X_ms', S, S', X_cw, X_cw', X_sp1, X_sp1', ..., X_spN, X_spN')
with S = (R_s theta_s - 2 R_c theta_c) / b_d, so X_rpj = S - X_spj - e_spj - e_rpj:

    S'' = a_s - 2 a_c,  X_spj'' = a_s - a_pj - a_c - e_spj''.

Mesh forces (docs/model.md, "Flanks"): F = flank_force(X, kappa_d, kappa_c, b + e_d, b + e_c)
+ c X' (sim_core.mesh.backlash.flank_force): the drive flank's stiffness kappa_d beyond the drive
clearance b + e_d(tau), the coast flank's kappa_c beyond the coast clearance b + e_c(tau);
e_d, e_c are the worn profiles' unloaded errors (0 and kappa_c = kappa_d in the paper's
model, where this is kappa f(X, b) of Eq. 40 to the last bit).

Excitations at one instant come in as one row: for the symmetric model the 10-tuple
:data:`SYM_ROW` (kappa_sp, kappa_rp, s_sp, s_rp, kappa_sp_coast, kappa_rp_coast, e_sp_drive,
e_sp_coast, e_rp_drive, e_rp_coast), stiffness / k_es, errors / b_d, s = E sin(Omega t + phi)
the paper's imposed transmission error (so e'' = -Omega^2 s); for the general model a
(12, N) array ex of rows :data:`GEN_ROWS` per planet (e = E sin, e' = Omega E cos,
e'' = -Omega^2 E sin).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from sim_core.mesh.backlash import flank_force, flank_force_slope

__all__ = [
    "SYM_STATE", "SYM_ROW", "GEN_ROWS", "GEN_STATE_NAMES", "gen_state_size", "sym_row",
    "sym_ptuple", "sym_forces", "sym_rhs", "sym_rhs_loaded", "sym_rhs_array", "sym_jacobian",
    "gen_mesh", "gen_rhs", "gen_jacobian", "gen_forces",
    "sym_to_general", "general_relative",
]

SYM_STATE = ("X_ms", "V_ms", "X_sp", "V_sp", "X_rp", "V_rp", "X_cw", "V_cw")
#: The symmetric model's excitation row (a row of sim_core.dynamics.tables.sym_tables).
SYM_ROW = ("kappa_sp", "kappa_rp", "E_sin_sp", "E_sin_rp", "kappa_sp_coast", "kappa_rp_coast",
           "e_sp_drive", "e_sp_coast", "e_rp_drive", "e_rp_coast")
#: Rows of the general model's (12, N) excitation block (sim_core.dynamics.tables.gen_tables).
GEN_ROWS = ("kappa_sp", "kappa_rp", "E_sin_sp", "E_cos_sp", "E_sin_rp", "E_cos_rp", "kappa_sp_coast",
            "kappa_rp_coast", "e_sp_drive", "e_sp_coast", "e_rp_drive", "e_rp_coast")


def sym_row(ks: float, kr: float, ss: float = 0.0, sr: float = 0.0) -> tuple[float, ...]:
    """A :data:`SYM_ROW` of the paper's model: one stiffness per mesh for both flanks, no
    profile errors (an equilibrium, a linearisation, a test)."""
    return (ks, kr, ss, sr, ks, kr, 0.0, 0.0, 0.0, 0.0)


def GEN_STATE_NAMES(n: int) -> tuple[str, ...]:
    """State names of the general model with n planets."""
    names = ["X_ms", "V_ms", "S", "V_S", "X_cw", "V_cw"]
    for j in range(n):
        names += [f"X_sp{j + 1}", f"V_sp{j + 1}"]
    return tuple(names)


def gen_state_size(n: int) -> int:
    return 2 * (3 + n)


@njit(cache=True)
def sym_ptuple(p: np.ndarray) -> tuple[float, ...]:
    """The parameter vector as a 17-tuple (kept in registers by the kernels)."""
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11],
            p[12], p[13], p[14], p[15], p[16])


# ---------------------------------------------------------------------------
# symmetric 8-state model
# ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def sym_forces(y: tuple[float, ...] | np.ndarray, r: tuple[float, ...] | np.ndarray,
               p: tuple[float, ...] | np.ndarray) -> tuple[float, float, float, float]:
    """Dimensionless (F_ms, F_sp, F_rp, F_cw) of one planet's meshes; r a :data:`SYM_ROW`."""
    fms = p[5] * y[0] + p[6] * y[1]
    fs = flank_force(y[2], r[0], r[4], p[11] + r[6], p[11] + r[7]) + p[9] * y[3]
    fr = flank_force(y[4], r[1], r[5], p[12] + r[8], p[12] + r[9]) + p[10] * y[5]
    fcw = p[7] * y[6] + p[8] * y[7]
    return fms, fs, fr, fcw


@njit(cache=True, inline="always")
def sym_rhs_loaded(y: tuple[float, ...] | np.ndarray, r: tuple[float, ...] | np.ndarray,
                   p: tuple[float, ...] | np.ndarray, tm: float,
                   tw: float) -> tuple[float, float, float, float, float, float, float, float, float]:
    """dy/dtau of the symmetric model's 8 states under the motor torque tm (T_m,bar) and
    the load tw on the wheel (T_w,bar, a line force at R_c), and the wheel's line
    acceleration a_w as a 9th entry: :func:`sym_rhs` with the paper's constant torques,
    the drive line (sim_core.dynamics.driveline_equations) with its motor torque and the sidewall's force."""
    fms, fs, fr, fcw = sym_forces(y, r, p)
    n = p[15]
    om2 = p[16] * p[16]
    am = p[0] * (tm - fms)
    a_s = p[1] * (fms - n * fs)
    ap = p[2] * (fs - fr)
    ac = p[3] * (n * (fs + fr) - fcw)
    aw = p[4] * (fcw - tw)
    return (y[1], am - a_s, y[3], a_s - ap - ac + om2 * r[2], y[5], ap - ac + om2 * r[3], y[7], ac - aw, aw)


@njit(cache=True, inline="always")
def sym_rhs(y: tuple[float, ...] | np.ndarray, r: tuple[float, ...] | np.ndarray,
            p: tuple[float, ...] | np.ndarray) -> tuple[float, float, float, float, float, float, float, float]:
    """dy/dtau of the symmetric model; y, r (:data:`SYM_ROW`) and p tuples (or arrays),
    returns an 8-tuple (the paper's constant torques T_m = p[13], T_w = p[14])."""
    d = sym_rhs_loaded(y, r, p, p[13], p[14])
    return (d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7])


@njit(cache=True)
def sym_rhs_array(y: np.ndarray, r: np.ndarray, p: np.ndarray, dy: np.ndarray) -> None:
    """Array form of :func:`sym_rhs`: writes dy (8,)."""
    d = sym_rhs(y, r, p)
    for i in range(8):
        dy[i] = d[i]


@njit(cache=True)
def sym_jacobian(y: tuple[float, ...] | np.ndarray, r: tuple[float, ...] | np.ndarray, p: np.ndarray,
                 J: np.ndarray) -> None:
    """d(dy/dtau)/dy (8x8) into J, with the flank slopes (0 inside the clearance)."""
    n = p[15]
    mu_m, mu_s, mu_p, mu_c, mu_w = p[0], p[1], p[2], p[3], p[4]
    # force gradients: dF/dy, F = (F_ms, F_sp, F_rp, F_cw)
    D = np.zeros((4, 8))
    D[0, 0] = p[5]
    D[0, 1] = p[6]
    D[1, 2] = flank_force_slope(y[2], r[0], r[4], p[11] + r[6], p[11] + r[7])
    D[1, 3] = p[9]
    D[2, 4] = flank_force_slope(y[4], r[1], r[5], p[12] + r[8], p[12] + r[9])
    D[2, 5] = p[10]
    D[3, 6] = p[7]
    D[3, 7] = p[8]
    # acceleration rows as combinations of the forces
    C = np.zeros((4, 4))
    C[0, 0] = -mu_m - mu_s
    C[0, 1] = mu_s * n
    C[1, 0] = mu_s
    C[1, 1] = -(mu_s * n + mu_p + mu_c * n)
    C[1, 2] = mu_p - mu_c * n
    C[1, 3] = mu_c
    C[2, 1] = mu_p - mu_c * n
    C[2, 2] = -mu_p - mu_c * n
    C[2, 3] = mu_c
    C[3, 1] = mu_c * n
    C[3, 2] = mu_c * n
    C[3, 3] = -mu_c - mu_w
    J[:, :] = 0.0
    for i in range(4):
        J[2 * i, 2 * i + 1] = 1.0
        for c in range(8):
            acc = 0.0
            for f in range(4):
                acc += C[i, f] * D[f, c]
            J[2 * i + 1, c] = acc


# ---------------------------------------------------------------------------
# general N-planet model
# ---------------------------------------------------------------------------
@njit(cache=True, inline="always")
def gen_mesh(y: np.ndarray, ex: np.ndarray, p: np.ndarray, q: np.ndarray, j: int) -> tuple[float, float, float, float]:
    """Planet j: (F_sp, F_rp, X_rp, X_rp') dimensionless; ex (12, N) rows :data:`GEN_ROWS`."""
    om = p[16]
    xs = y[6 + 2 * j]
    vs = y[7 + 2 * j]
    xr = y[2] - xs - ex[2, j] - ex[4, j]
    vr = y[3] - vs - om * (ex[3, j] + ex[5, j])
    fs = flank_force(xs, ex[0, j], ex[6, j], q[2, j] + ex[8, j], q[2, j] + ex[9, j]) + q[0, j] * vs
    fr = flank_force(xr, ex[1, j], ex[7, j], q[3, j] + ex[10, j], q[3, j] + ex[11, j]) + q[1, j] * vr
    return fs, fr, xr, vr


@njit(cache=True, inline="always")
def gen_rhs(y: np.ndarray, ex: np.ndarray, p: np.ndarray, q: np.ndarray, dy: np.ndarray) -> None:
    """dy/dtau of the general model into dy (2 (3 + N),)."""
    n = q.shape[1]
    om2 = p[16] * p[16]
    fms = p[5] * y[0] + p[6] * y[1]
    fcw = p[7] * y[4] + p[8] * y[5]
    sum_s = 0.0
    sum_sr = 0.0
    for j in range(n):
        fs, fr, xr, vr = gen_mesh(y, ex, p, q, j)
        sum_s += fs
        sum_sr += fs + fr
        dy[7 + 2 * j] = p[2] * (fs - fr)  # a_pj, finished below
    am = p[0] * (p[13] - fms)
    a_s = p[1] * (fms - sum_s)
    ac = p[3] * (sum_sr - fcw)
    aw = p[4] * (fcw - p[14])
    dy[0] = y[1]
    dy[1] = am - a_s
    dy[2] = y[3]
    dy[3] = a_s - 2.0 * ac
    dy[4] = y[5]
    dy[5] = ac - aw
    for j in range(n):
        dy[6 + 2 * j] = y[7 + 2 * j]
        dy[7 + 2 * j] = a_s - dy[7 + 2 * j] - ac + om2 * ex[2, j]


@njit(cache=True)
def gen_forces(y: np.ndarray, ex: np.ndarray, p: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """Dimensionless forces into out (2 + 2N,): F_ms, F_cw, F_sp1..N, F_rp1..N."""
    n = q.shape[1]
    out[0] = p[5] * y[0] + p[6] * y[1]
    out[1] = p[7] * y[4] + p[8] * y[5]
    for j in range(n):
        fs, fr, xr, vr = gen_mesh(y, ex, p, q, j)
        out[2 + j] = fs
        out[2 + n + j] = fr


@njit(cache=True)
def gen_jacobian(y: np.ndarray, ex: np.ndarray, p: np.ndarray, q: np.ndarray, J: np.ndarray) -> None:
    """d(dy/dtau)/dy of the general model into J (m x m, m = 2 (3 + N))."""
    n = q.shape[1]
    m = 2 * (3 + n)
    mu_m, mu_s, mu_p, mu_c, mu_w = p[0], p[1], p[2], p[3], p[4]
    gms = np.zeros(m)
    gms[0] = p[5]
    gms[1] = p[6]
    gcw = np.zeros(m)
    gcw[4] = p[7]
    gcw[5] = p[8]
    gs = np.zeros((n, m))
    gr = np.zeros((n, m))
    for j in range(n):
        fs, fr, xr, vr = gen_mesh(y, ex, p, q, j)
        ds = flank_force_slope(y[6 + 2 * j], ex[0, j], ex[6, j], q[2, j] + ex[8, j], q[2, j] + ex[9, j])
        dr = flank_force_slope(xr, ex[1, j], ex[7, j], q[3, j] + ex[10, j], q[3, j] + ex[11, j])
        gs[j, 6 + 2 * j] = ds
        gs[j, 7 + 2 * j] = q[0, j]
        gr[j, 2] = dr
        gr[j, 3] = q[1, j]
        gr[j, 6 + 2 * j] = -dr
        gr[j, 7 + 2 * j] = -q[1, j]
    J[:, :] = 0.0
    for c in range(m):
        sgs = 0.0
        sgsr = 0.0
        for j in range(n):
            sgs += gs[j, c]
            sgsr += gs[j, c] + gr[j, c]
        am = -mu_m * gms[c]
        a_s = mu_s * (gms[c] - sgs)
        ac = mu_c * (sgsr - gcw[c])
        aw = mu_w * gcw[c]
        J[1, c] = am - a_s
        J[3, c] = a_s - 2.0 * ac
        J[5, c] = ac - aw
        for j in range(n):
            J[7 + 2 * j, c] = a_s - mu_p * (gs[j, c] - gr[j, c]) - ac
    for r in range(3 + n):
        J[2 * r, 2 * r + 1] = 1.0


# ---------------------------------------------------------------------------
# coordinate maps between the two models
# ---------------------------------------------------------------------------
def sym_to_general(y_sym: npt.ArrayLike, n: int, es: float | np.ndarray = 0.0, des: float | np.ndarray = 0.0,
                   er: float | np.ndarray = 0.0, der: float | np.ndarray = 0.0) -> np.ndarray:
    """General-model state of the symmetric state y_sym (all planets alike);
    es, er, des, der: transmission errors and their tau-derivatives now."""
    y = np.asarray(y_sym, dtype=float)
    out = np.zeros(y.shape[:-1] + (gen_state_size(n),))
    out[..., 0:2] = y[..., 0:2]
    out[..., 2] = y[..., 2] + y[..., 4] + es + er
    out[..., 3] = y[..., 3] + y[..., 5] + des + der
    out[..., 4:6] = y[..., 6:8]
    for j in range(n):
        out[..., 6 + 2 * j] = y[..., 2]
        out[..., 7 + 2 * j] = y[..., 3]
    return out


def general_relative(y_gen: npt.ArrayLike, n: int, es: float | np.ndarray, des: float | np.ndarray,
                     er: float | np.ndarray, der: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(X_sp, V_sp, X_rp, V_rp) arrays (..., n) of general states; es..der (..., n)."""
    y = np.asarray(y_gen, dtype=float)
    xs = y[..., 6::2][..., :n]
    vs = y[..., 7::2][..., :n]
    xr = y[..., 2:3] - xs - es - er
    vr = y[..., 3:4] - vs - des - der
    return xs, vs, xr, vr
