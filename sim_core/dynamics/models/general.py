"""The general model: N independent planets, each with its own stiffness series,
backlash and mesh phase (sim_core.dynamics.params.PlanetMesh); state
(X_ms, X_ms', S, S', X_cw, X_cw', X_sp1, X_sp1', ..., X_spN, X_spN') (docs/model.md).

Its parameters are ``(p, q)``: p as :data:`sim_core.dynamics.scaling.PARAM_NAMES` (the mesh rows
c_sp .. b_rp unused) and q (4, N), the per-planet rows :data:`GEN_PLANET_PARAMS`; its
table the (2n + 1, 12, N) blocks of :func:`sim_core.dynamics.tables.gen_tables`, rows
:data:`GEN_TABLE_ROWS` (with the per-flank stiffness and profile errors of
``ReducerDynamics.flanks``); its kernels :func:`sim_core.dynamics.kernels_general.gen_run` and, for a
schedule and at standstill, :func:`sim_core.dynamics.kernels_general.gen_run_periods` (the same RK4
step).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.equations import GEN_ROWS, GEN_STATE_NAMES, gen_jacobian, gen_rhs, gen_state_size
from sim_core.dynamics.kernels_general import gen_forces_kernel, gen_run, gen_run_periods
from sim_core.dynamics.models.base import (
    EquilibriumProblem,
    ModelParams,
    ModelSeries,
    ReducerModel,
    linear_system,
    register_model,
)
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import (
    common_parameters,
    mesh_damping,
    motor_torque_bar,
    scales,
    wheel_torque_bar,
)
from sim_core.dynamics.tables import gen_excitation_at, gen_tables

if TYPE_CHECKING:
    from sim_core.dynamics.schedule import PeriodPlan

__all__ = ["GeneralModel", "GENERAL", "general_parameters", "GEN_PLANET_PARAMS", "GEN_TABLE_ROWS"]

#: Rows of the per-planet parameter array q (4, N) (dimensionless, as p).
GEN_PLANET_PARAMS = ("c_sp", "c_rp", "b_sp", "b_rp")
_Q = {name: i for i, name in enumerate(GEN_PLANET_PARAMS)}
#: Rows of a (12, N) block of the general table (sim_core.dynamics.tables.gen_tables).
GEN_TABLE_ROWS = GEN_ROWS
_T = {name: i for i, name in enumerate(GEN_TABLE_ROWS)}
_S = {name: i for i, name in enumerate(GEN_STATE_NAMES(0))}  # the entries before the planets
_PLANETS = len(_S)  # index of X_sp1; planet j's (X_spj, V_spj) at _PLANETS + 2 j, + 1


def general_parameters(dyn: ReducerDynamics, op: OperatingPoint) -> tuple[np.ndarray, np.ndarray]:
    """(p, q) of the general model: p as PARAM_NAMES (c_sp..b_rp unused),
    q[4, N] = per-planet (c_sp, c_rp, b_sp, b_rp), dimensionless."""
    s = scales(dyn)
    p = common_parameters(dyn, op, s)
    pm = dyn.planet_meshes()
    q = np.zeros((len(GEN_PLANET_PARAMS), len(pm)))
    for j, m in enumerate(pm):
        c_sp, c_rp = mesh_damping(dyn, s, m["sun_planet"].mean_n_per_m, m["planet_ring"].mean_n_per_m)
        q[_Q["c_sp"], j] = c_sp * s.omega_d / s.k_ref
        q[_Q["c_rp"], j] = c_rp * s.omega_d / s.k_ref
        q[_Q["b_sp"], j] = m["backlash_sun"]
        q[_Q["b_rp"], j] = m["backlash_ring"]
    return p, q


def _mean_table(planet_meshes: list, k_ref: float) -> np.ndarray:
    """The general table's row of a time-invariant mesh: every planet's mean stiffness on
    both flanks (dimensionless by k_ref), no transmission error."""
    ex = np.zeros((len(GEN_TABLE_ROWS), len(planet_meshes)))
    ex[_T["kappa_sp"]] = [x["sun_planet"].mean_n_per_m / k_ref for x in planet_meshes]
    ex[_T["kappa_rp"]] = [x["planet_ring"].mean_n_per_m / k_ref for x in planet_meshes]
    ex[_T["kappa_sp_coast"]] = ex[_T["kappa_sp"]]
    ex[_T["kappa_rp_coast"]] = ex[_T["kappa_rp"]]
    return ex


class GeneralModel(ReducerModel):
    """N independent planets, 2 (3 + N) states; parameters ``(p, q)``."""

    name = "general"

    def parameters(self, dyn: ReducerDynamics, op: OperatingPoint) -> ModelParams:
        return general_parameters(dyn, op)

    def excitation_at(self, dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
        return gen_excitation_at(dyn, phase)

    def tables(self, dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
        return gen_tables(dyn, n_steps)

    def state_size(self, dyn: ReducerDynamics) -> int:
        return gen_state_size(dyn.pset.n_planets)

    def state_names(self, dyn: ReducerDynamics) -> tuple[str, ...]:
        return GEN_STATE_NAMES(dyn.pset.n_planets)

    def run(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, k0: int, nsteps: int, dec: int,
            bound: float, out: np.ndarray) -> tuple[int, int, int]:
        p, q = prm
        status, done, k = gen_run(y, tab, p, q, n_per, k0, nsteps, dec, bound, out)
        return status, done, k

    def series(self, Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, prm: ModelParams) -> ModelSeries:
        p, q = prm
        N = q.shape[1]
        F, XR, VR = gen_forces_kernel(Y, kidx, tab, p, q)
        return ModelSeries(
            x_ms=Y[:, _S["X_ms"]], v_ms=Y[:, _S["V_ms"]], x_cw=Y[:, _S["X_cw"]], v_cw=Y[:, _S["V_cw"]],
            x_sp=Y[:, _PLANETS::2][:, :N], v_sp=Y[:, _PLANETS + 1::2][:, :N], x_rp=XR, v_rp=VR,
            # forces: F_ms, F_cw, F_sp1..N, F_rp1..N (sim_core.dynamics.equations.gen_forces)
            f_ms=F[:, 0], f_cw=F[:, 1], f_sp=F[:, 2:2 + N], f_rp=F[:, 2 + N:])

    def stiffness(self, kidx: np.ndarray, tab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i = 2 * kidx
        return tab[i, _T["kappa_sp"], :], tab[i, _T["kappa_rp"], :]

    def windup(self, A: np.ndarray, kidx: np.ndarray, tab: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(D, D') with the sun-carrier wind-up S of the state (every planet's X_sp + X_rp + e)."""
        return A[:, 0] + A[:, 2] + 2.0 * A[:, 4], A[:, 1] + A[:, 3] + 2.0 * A[:, 5]

    def equilibrium_problem(self, dyn: ReducerDynamics, op: OperatingPoint) -> EquilibriumProblem:
        s = scales(dyn)
        p, q = general_parameters(dyn, op)
        pm = dyn.planet_meshes()
        ex = _mean_table(pm, s.k_ref)
        if dyn.flanks is not None:  # the time-invariant mesh: the means of every series
            b_d = dyn.displacement_scale_m
            for mesh, sfx in (("sun_planet", "sp"), ("planet_ring", "rp")):
                f = getattr(dyn.flanks, mesh)
                if f.coast_stiffness is not None:
                    ex[_T[f"kappa_{sfx}_coast"]] = f.coast_stiffness.mean_n_per_m / s.k_ref
                ex[_T[f"e_{sfx}_drive"]] = f.drive_error.mean_m / b_d
                ex[_T[f"e_{sfx}_coast"]] = f.coast_error.mean_m / b_d
        m = gen_state_size(len(pm))
        y = np.zeros(m)
        side, sfx = (1.0, "drive") if op.motor_torque_nm >= 0 else (-1.0, "coast")  # Newton's start: the loaded flank
        y[_PLANETS::2] = side * (q[_Q["b_sp"]] + ex[_T[f"e_sp_{sfx}"]] + 1.0)
        y[_S["S"]] = side * (np.mean(q[_Q["b_sp"]] + q[_Q["b_rp"]] + ex[_T[f"e_sp_{sfx}"]] + ex[_T[f"e_rp_{sfx}"]]) + 2.0)
        J = np.empty((m, m))
        dy = np.empty(m)

        def F(y: np.ndarray) -> np.ndarray:
            gen_rhs(y, ex, p, q, dy)
            return dy.copy()

        def jac(y: np.ndarray) -> np.ndarray:
            gen_jacobian(y, ex, p, q, J)
            return J

        return EquilibriumProblem(y, F, jac)

    def natural_frequencies(self, dyn: ReducerDynamics) -> np.ndarray:
        """w_i / w_d (ascending) of the linear system with every planet's mean stiffness, every
        mesh in contact (no backlash, no transmission error; damping kept, as
        sim_core.dynamics.models.symmetric.mean_frequencies for the symmetric model): the in-phase
        modes and the N - 1 planet modes the symmetric model has not."""
        lin = linear_system(dyn)
        p, q = general_parameters(lin, OperatingPoint())
        q[_Q["b_sp"]] = 0.0
        q[_Q["b_rp"]] = 0.0  # the planets' own clearances (PlanetMesh overrides) too
        s = scales(lin)
        pm = lin.planet_meshes()
        ex = _mean_table(pm, s.k_ref)
        m = gen_state_size(len(pm))
        y = np.zeros(m)
        y[_S["S"]], y[_PLANETS::2] = 2.0, 1.0  # every mesh in contact (b = 0: slope 1 for x != 0)
        J = np.empty((m, m))
        gen_jacobian(y, ex, p, q, J)
        ev = np.linalg.eigvals(J)
        return np.sort(ev.imag[ev.imag > 0])

    def standstill_rows(self, tab: np.ndarray, k: int) -> np.ndarray:
        """Row 2k of the general table (12, N) three times, the imposed transmission error's
        rows (E sin, E cos of both meshes) zeroed: at rest it neither moves nor accelerates
        (the symmetric model's rule, so the two agree on identical in-phase planets)."""
        row = np.array(tab[2 * k])
        row[_T["E_sin_sp"]:_T["E_cos_rp"] + 1] = 0.0
        return np.ascontiguousarray(np.repeat(row[None], 3, axis=0))

    def run_schedule(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, plan: "PeriodPlan",
                     dyn: ReducerDynamics, bound: float, out: np.ndarray) -> tuple[int, int]:
        p, q = prm
        sc = scales(dyn)
        tm = motor_torque_bar(np.asarray(plan.motor_torque_nm, dtype=float), sc)
        tw = wheel_torque_bar(np.asarray(plan.wheel_torque_nm, dtype=float), sc)
        status, done = gen_run_periods(y, tab, p, q, n_per, np.asarray(plan.omega_m, dtype=float), tm, tw, bound, out)
        return int(status), int(done)

    def run_standstill(self, y: np.ndarray, row: np.ndarray, prm: ModelParams, h: float,
                       motor_torque_nm: np.ndarray, wheel_torque_nm: np.ndarray, dyn: ReducerDynamics, bound: float,
                       out: np.ndarray) -> tuple[int, int]:
        p, q = prm
        sc = scales(dyn)
        tm = motor_torque_bar(np.asarray(motor_torque_nm, dtype=float), sc)
        tw = wheel_torque_bar(np.asarray(wheel_torque_nm, dtype=float), sc)
        # one "period" of one step per entry (the symmetric model's rule): Omega = 2 pi / h sets the
        # step only, the frozen row (standstill_rows) has no transmission error for it to drive
        om = np.full(tm.size, 2.0 * np.pi / h)
        status, done = gen_run_periods(y, row, p, q, 1, om, tm, tw, bound, out)
        return int(status), int(done)


GENERAL = register_model(GeneralModel())
