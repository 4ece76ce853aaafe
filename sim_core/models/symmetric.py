"""The symmetric model: N identical planets meshing in phase, the paper's 8-state vector
(X_ms, X_ms', X_sp, X_sp', X_rp, X_rp', X_cw, X_cw') (docs/model.md, sim_core.model).

Its parameters are the vector p of :data:`sim_core.scaling.PARAM_NAMES` alone (one
mesh damping and backlash for all planets), its table the (2n + 1, 4) rows of
:func:`sim_core.tables.sym_tables`, its kernels :func:`sim_core.kernels.sym_run` (and
the batched :func:`sim_core.kernels.sym_sweep_kernel` of :func:`sim_core.sweep.sweep`)
and the tangent map :func:`sim_core.kernels.sym_monodromy`.  Per-planet quantities
(clearances, stiffness, transmission error) are by definition not in this model; they
belong to the general model.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..dynamics_params import OperatingPoint, ReducerDynamics
from ..kernels import _sym_forces_series, sym_monodromy, sym_run
from ..model import SYM_STATE, sym_jacobian, sym_rhs
from ..params import ParameterError
from ..scaling import PARAM_INDEX, common_parameters, mesh_damping, scales
from ..tables import sym_excitation_at, sym_tables
from .base import EquilibriumProblem, ModelParams, ModelSeries, ReducerModel, register_model

__all__ = ["SymmetricModel", "SYMMETRIC", "symmetric_parameters", "SYM_FORCES"]

_I = PARAM_INDEX
_C_SP, _C_RP, _B_SP, _B_RP = (_I[n] for n in ("c_sp", "c_rp", "b_sp", "b_rp"))
_S = {name: i for i, name in enumerate(SYM_STATE)}
#: Columns of the symmetric forces series (sim_core.kernels.sym_forces_series).
SYM_FORCES = ("F_ms", "F_sp", "F_rp", "F_cw")
_F = {name: i for i, name in enumerate(SYM_FORCES)}
#: Columns of a row of the symmetric table (sim_core.tables.sym_tables).
SYM_TABLE = ("kappa_sp", "kappa_rp", "E_sin_sp", "E_sin_rp")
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


def _col(A: np.ndarray, c: int) -> np.ndarray:
    """Column c of A (n, k) as an (n, 1) planet axis (the planets move alike)."""
    return A[:, c:c + 1]


class SymmetricModel(ReducerModel):
    """Identical in-phase planets, 8 states; parameters ``(p,)``."""

    name = "symmetric"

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
        F = _sym_forces_series(Y, kidx, tab, p)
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
        ks = dyn.sun_planet.mean_n_per_m / s.k_ref
        kr = dyn.planet_ring.mean_n_per_m / s.k_ref
        m = len(SYM_STATE)
        y = np.zeros(m)
        y[_S["X_sp"]], y[_S["X_rp"]] = p[_B_SP] + 1.0, p[_B_RP] + 1.0
        J = np.empty((m, m))

        def F(y: np.ndarray) -> np.ndarray:
            return np.array(sym_rhs(y, ks, kr, 0.0, 0.0, p))

        def jac(y: np.ndarray) -> np.ndarray:
            sym_jacobian(y, ks, kr, p, J)
            return J

        return EquilibriumProblem(y, F, jac)

    def monodromy(self, y0: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int,
                  periods: int) -> tuple[np.ndarray, np.ndarray]:
        (p,) = prm
        y, M = sym_monodromy(y0, tab, p, n_per, periods)
        return y, M


SYMMETRIC = register_model(SymmetricModel())
