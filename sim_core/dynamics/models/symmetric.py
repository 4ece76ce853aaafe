"""The symmetric model: N identical planets meshing in phase, the paper's 8-state vector
(X_ms, X_ms', X_sp, X_sp', X_rp, X_rp', X_cw, X_cw') (docs/model.md, sim_core.dynamics.equations).

Its parameters are the vector p of :data:`sim_core.dynamics.scaling.PARAM_NAMES` alone (one
mesh damping and backlash for all planets), its table the (2n + 1, 10) rows of
:func:`sim_core.dynamics.tables.sym_tables`, its kernels :func:`sim_core.dynamics.kernels.sym_run` (and
the batched :func:`sim_core.dynamics.kernels.sym_sweep_kernel` of :func:`sim_core.dynamics.sweep.sweep`)
and the tangent map :func:`sim_core.dynamics.kernels.sym_monodromy`.  Per-planet quantities
(clearances, stiffness, transmission error) are by definition not in this model; they
belong to the general model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.equations import SYM_ROW, SYM_STATE, sym_jacobian, sym_rhs, sym_row
from sim_core.dynamics.kernels import sym_forces_kernel, sym_monodromy, sym_run, sym_run_periods
from sim_core.dynamics.models.base import (
    EquilibriumProblem,
    ModelParams,
    ModelSeries,
    ReducerModel,
    linear_system,
    register_model,
)
from sim_core.dynamics.params import STEPS_PER_PERIOD, OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import (
    PARAM_INDEX,
    common_parameters,
    mesh_damping,
    motor_torque_bar,
    scales,
    wheel_torque_bar,
)
from sim_core.dynamics.tables import sym_excitation_at, sym_tables
from sim_core.validate import ParameterError, check_int

if TYPE_CHECKING:
    from sim_core.dynamics.schedule import PeriodPlan

__all__ = ["SymmetricModel", "SYMMETRIC", "symmetric_parameters", "SYM_FORCES", "jacobian_table", "mean_frequencies"]

_I = PARAM_INDEX
_C_SP, _C_RP, _B_SP, _B_RP = (_I[n] for n in ("c_sp", "c_rp", "b_sp", "b_rp"))
_S = {name: i for i, name in enumerate(SYM_STATE)}
#: Columns of the symmetric forces series (sim_core.dynamics.kernels.sym_forces_series).
SYM_FORCES = ("F_ms", "F_sp", "F_rp", "F_cw")
_F = {name: i for i, name in enumerate(SYM_FORCES)}
#: Columns of a row of the symmetric table (sim_core.dynamics.tables.sym_tables).
SYM_TABLE = SYM_ROW
_T = {name: i for i, name in enumerate(SYM_TABLE)}


def symmetric_parameters(dyn: ReducerDynamics, op: OperatingPoint) -> np.ndarray:
    """Dimensionless parameter vector (layout PARAM_NAMES) of the 8-state model.

    Raises ParameterError when the planets are not identical and in phase."""
    if not dyn.is_symmetric():
        raise ParameterError("dyn.planets", "non-identical or out-of-phase planets",
                             "identical in-phase planets for the symmetric model (use model='general')")
    s = scales(dyn)
    p = common_parameters(dyn, op, s)
    c_sp, c_rp = mesh_damping(dyn, s, dyn.sun_planet.mean_n_per_m, dyn.planet_ring.mean_n_per_m)
    p[_C_SP] = c_sp * s.omega_d / s.k_ref
    p[_C_RP] = c_rp * s.omega_d / s.k_ref
    p[_B_SP] = dyn.backlash.sun_planet
    p[_B_RP] = dyn.backlash.planet_ring
    return p


def _mean_row(dyn: ReducerDynamics, k_ref: float) -> tuple[float, ...]:
    """The SYM_ROW of the time-invariant mesh (means of every series): the static
    equilibrium's excitation."""
    fl = dyn.flanks
    ks, kr = dyn.sun_planet.mean_n_per_m / k_ref, dyn.planet_ring.mean_n_per_m / k_ref
    if fl is None:
        return sym_row(ks, kr)
    b_d = dyn.displacement_scale_m
    kc = [f.coast_stiffness.mean_n_per_m / k_ref if f.coast_stiffness is not None else k
          for f, k in ((fl.sun_planet, ks), (fl.planet_ring, kr))]
    return (ks, kr, 0.0, 0.0, kc[0], kc[1], fl.sun_planet.drive_error.mean_m / b_d,
            fl.sun_planet.coast_error.mean_m / b_d, fl.planet_ring.drive_error.mean_m / b_d,
            fl.planet_ring.coast_error.mean_m / b_d)


def _col(A: np.ndarray, c: int) -> np.ndarray:
    """Column c of A (n, k) as an (n, 1) planet axis (the planets move alike)."""
    return A[:, c:c + 1]


def jacobian_table(dyn: ReducerDynamics | None = None, steps_per_period: int = 400) -> np.ndarray:
    """J (8x8) of the linear system at the 2n + 1 half-step phases k / (2n) of a period,
    shape (2n + 1, 8, 8): sym_jacobian with the TVMS of the table and slope 1."""
    check_int("steps_per_period", steps_per_period, *STEPS_PER_PERIOD)
    n = int(steps_per_period)
    lin = linear_system(dyn)
    p = symmetric_parameters(lin, OperatingPoint())
    tab = sym_tables(lin, n)
    y = np.zeros(8)
    y[2] = y[4] = 1.0  # |x| > b = 0: dead-zone slope 1
    out = np.empty((tab.shape[0], 8, 8))
    for r in range(tab.shape[0]):
        sym_jacobian(y, tab[r], p, out[r])
    return out


def mean_frequencies(dyn: ReducerDynamics | None = None) -> np.ndarray:
    """Natural frequencies w_i / w_d (ascending) of the linear system with the mean
    stiffness (the damped eigenvalues' imaginary parts, one per mode)."""
    lin = linear_system(dyn)
    p = symmetric_parameters(lin, OperatingPoint())
    y = np.zeros(8)
    y[2] = y[4] = 1.0
    J = np.empty((8, 8))
    s = lin.k_ref
    sym_jacobian(y, np.array(sym_row(lin.sun_planet.mean_n_per_m / s, lin.planet_ring.mean_n_per_m / s)), p, J)
    ev = np.linalg.eigvals(J)
    return np.sort(ev.imag[ev.imag > 0])


class SymmetricModel(ReducerModel):
    """Identical in-phase planets, 8 states; parameters ``(p,)``."""

    name = "symmetric"

    def natural_frequencies(self, dyn: ReducerDynamics) -> np.ndarray:
        """w_i / w_d (ascending) of the linear system with the mean stiffness
        (:func:`mean_frequencies`): the step bound of a schedule uses the highest."""
        return mean_frequencies(dyn)

    def parameters(self, dyn: ReducerDynamics, op: OperatingPoint) -> ModelParams:
        return (symmetric_parameters(dyn, op),)

    def excitation_at(self, dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
        return sym_excitation_at(dyn, phase)

    def tables(self, dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
        return sym_tables(dyn, n_steps)

    def state_size(self, dyn: ReducerDynamics) -> int:
        return len(SYM_STATE)

    def state_names(self, dyn: ReducerDynamics) -> tuple[str, ...]:
        return SYM_STATE

    def run(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, k0: int, nsteps: int, dec: int,
            bound: float, out: np.ndarray) -> tuple[int, int, int]:
        (p,) = prm
        status, done, k = sym_run(y, tab, p, n_per, k0, nsteps, dec, bound, out)
        return status, done, k

    def series(self, Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, prm: ModelParams) -> ModelSeries:
        (p,) = prm
        F = sym_forces_kernel(Y, kidx, tab, p)
        return ModelSeries(
            x_ms=Y[:, _S["X_ms"]], v_ms=Y[:, _S["V_ms"]], x_cw=Y[:, _S["X_cw"]], v_cw=Y[:, _S["V_cw"]],
            x_sp=_col(Y, _S["X_sp"]), v_sp=_col(Y, _S["V_sp"]), x_rp=_col(Y, _S["X_rp"]), v_rp=_col(Y, _S["V_rp"]),
            f_ms=F[:, _F["F_ms"]], f_cw=F[:, _F["F_cw"]], f_sp=_col(F, _F["F_sp"]), f_rp=_col(F, _F["F_rp"]))

    def stiffness(self, kidx: np.ndarray, tab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i = 2 * kidx
        return tab[i, _T["kappa_sp"]][:, None], tab[i, _T["kappa_rp"]][:, None]

    def equilibrium_problem(self, dyn: ReducerDynamics, op: OperatingPoint) -> EquilibriumProblem:
        s = scales(dyn)
        p = symmetric_parameters(dyn, op)
        row = np.asarray(_mean_row(dyn, s.k_ref))
        m = len(SYM_STATE)
        y = np.zeros(m)
        if op.motor_torque_nm >= 0:  # Newton's start on the loaded flank (a dead zone has slope 0)
            y[_S["X_sp"]] = p[_B_SP] + row[_T["e_sp_drive"]] + 1.0
            y[_S["X_rp"]] = p[_B_RP] + row[_T["e_rp_drive"]] + 1.0
        else:
            y[_S["X_sp"]] = -(p[_B_SP] + row[_T["e_sp_coast"]] + 1.0)
            y[_S["X_rp"]] = -(p[_B_RP] + row[_T["e_rp_coast"]] + 1.0)
        J = np.empty((m, m))

        def F(y: np.ndarray) -> np.ndarray:
            return np.array(sym_rhs(y, row, p))

        def jac(y: np.ndarray) -> np.ndarray:
            sym_jacobian(y, row, p, J)
            return J

        return EquilibriumProblem(y, F, jac)

    def run_schedule(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, plan: "PeriodPlan",
                     dyn: ReducerDynamics, bound: float, out: np.ndarray) -> tuple[int, int]:
        (p,) = prm
        sc = scales(dyn)
        tm = motor_torque_bar(np.asarray(plan.motor_torque_nm, dtype=float), sc)
        tw = wheel_torque_bar(np.asarray(plan.wheel_torque_nm, dtype=float), sc)
        status, done = sym_run_periods(y, tab, p, n_per, plan.omega_m, tm, tw, bound, out)
        return int(status), int(done)

    def run_standstill(self, y: np.ndarray, row: np.ndarray, prm: ModelParams, h: float,
                       motor_torque_nm: np.ndarray, wheel_torque_nm: np.ndarray, dyn: ReducerDynamics, bound: float,
                       out: np.ndarray) -> tuple[int, int]:
        (p,) = prm
        sc = scales(dyn)
        tm = motor_torque_bar(np.asarray(motor_torque_nm, dtype=float), sc)
        tw = wheel_torque_bar(np.asarray(wheel_torque_nm, dtype=float), sc)
        # one "period" of one step per entry: h = 2 pi / (Omega n_per) with n_per = 1 sets the step only
        om = np.full(tm.size, 2.0 * np.pi / h)
        status, done = sym_run_periods(y, row, p, 1, om, tm, tw, bound, out)
        return int(status), int(done)

    def monodromy(self, y0: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int,
                  periods: int) -> tuple[np.ndarray, np.ndarray]:
        (p,) = prm
        y, M = sym_monodromy(y0, tab, p, n_per, periods)
        return y, M


SYMMETRIC = register_model(SymmetricModel())
