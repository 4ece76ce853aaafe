"""The symmetric reducer in a vehicle's drive line: hub, tyre belt on the sidewall, tyre-road
slip with a relaxation length, the inverter's torque (sim_core.dynamics.driveline_equations; docs/model.md,
"The drive line"). 15 states: the symmetric model's 8, then :data:`sim_core.dynamics.driveline_equations.DL_STATE`.

Its parameters are ``(p, d)``: p the symmetric vector of :data:`sim_core.dynamics.scaling.PARAM_NAMES`
with the hub in place of the whole wheel (mu_w = M_d R_c^2 / I_h) and p[13] the reference
motor torque, d the drive line's (:data:`sim_core.dynamics.driveline_equations.DL_PARAMS`). Its table and mesh
forces are the symmetric model's. An instance carries its :class:`~sim_core.dynamics.driveline_equations.DriveLine`;
the registered ``"driveline"`` has the defaults.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.driveline_equations import (
    DL_STATE,
    DriveLine,
    dl_jacobian,
    dl_run,
    dl_run_periods,
    driveline_vector,
)
from sim_core.dynamics.equations import SYM_STATE
from sim_core.dynamics.models.base import (
    EquilibriumProblem,
    ModelParams,
    ModelSeries,
    ReducerModel,
    linear_system,
    register_model,
)
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.symmetric import SYMMETRIC
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
from sim_core.dynamics.scaling import motor_torque_bar, scales, wheel_torque_bar
from sim_core.dynamics.schedule import rigid_body_balance

if TYPE_CHECKING:
    from sim_core.dynamics.schedule import PeriodPlan

__all__ = ["DriveLineModel", "DRIVELINE"]

_M = len(SYM_STATE) + len(DL_STATE)
_X_WB, _V_WB, _W, _U, _T, _Z, _TH = range(8, 15)


class DriveLineModel(ReducerModel):
    """The symmetric model with the drive line ``drive_line`` (default :class:`DriveLine`())."""

    name = "driveline"
    has_boundary_work = True

    def __init__(self, drive_line: DriveLine | None = None) -> None:
        self.drive_line = drive_line or DriveLine()

    def __repr__(self) -> str:
        return f"DriveLineModel({self.drive_line!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DriveLineModel) and other.drive_line == self.drive_line

    def __hash__(self) -> int:
        return hash(self.drive_line)

    # -- parameters ---------------------------------------------------------
    def hub_dynamics(self, dyn: ReducerDynamics) -> ReducerDynamics:
        """``dyn`` with the hub as its wheel (what the carrier-wheel shaft drives)."""
        return replace(dyn, inertias=replace(dyn.inertias, wheel_kg_m2=self.drive_line.hub_inertia_kg_m2))

    def wheel_dynamics(self, dyn: ReducerDynamics) -> ReducerDynamics:
        """``dyn`` with hub plus belt as its wheel (the rigid-body balance of the drive line)."""
        return replace(dyn, inertias=replace(dyn.inertias, wheel_kg_m2=self.drive_line.wheel_inertia_kg_m2))

    def parameters(self, dyn: ReducerDynamics, op: OperatingPoint) -> ModelParams:
        (p,) = SYMMETRIC.parameters(self.hub_dynamics(dyn), op)
        s = scales(dyn)
        rb = rigid_body_balance(self.wheel_dynamics(dyn))
        d = driveline_vector(self.drive_line, s.R_s, s.R_c, s.M_d, s.k_ref, s.omega_d, s.carrier_speed_rad_s(1.0),
                             rb.inertia_kg_m2 / rb.ratio ** 2)
        d[10] = wheel_torque_bar(rb.ratio * op.motor_torque_nm, s)  # the steady traction of the torque
        return (p, d)

    def excitation_at(self, dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
        return SYMMETRIC.excitation_at(dyn, phase)

    def tables(self, dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
        return SYMMETRIC.tables(dyn, n_steps)

    def state_size(self, dyn: ReducerDynamics) -> int:
        return _M

    def state_names(self, dyn: ReducerDynamics) -> tuple[str, ...]:
        return SYM_STATE + DL_STATE

    # -- kernels -------------------------------------------------------------
    def run(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, k0: int, nsteps: int, dec: int,
            bound: float, out: np.ndarray) -> tuple[int, int, int]:
        p, d = prm
        status, done, k = dl_run(y, tab, p, d, n_per, k0, nsteps, dec, bound, out)
        return int(status), int(done), int(k)

    def run_schedule(self, y: np.ndarray, tab: np.ndarray, prm: ModelParams, n_per: int, plan: "PeriodPlan",
                     dyn: ReducerDynamics, bound: float, out: np.ndarray) -> tuple[int, int]:
        p, d = prm
        s = scales(dyn)
        # the schedule's wheel acceleration, from the balance its wheel torques were made with
        rb0 = rigid_body_balance(dyn)
        tm_nm = np.asarray(plan.motor_torque_nm, dtype=float)
        alpha = (rb0.ratio * tm_nm - np.asarray(plan.wheel_torque_nm, dtype=float)) / rb0.inertia_kg_m2
        rb = rigid_body_balance(self.wheel_dynamics(dyn))
        tm = motor_torque_bar(tm_nm, s)
        f_ref = wheel_torque_bar(np.asarray(rb.wheel_torque_nm(tm_nm, alpha), dtype=float), s)
        a_nom = s.R_c * alpha / (s.b_d * s.omega_d ** 2)
        status, done = dl_run_periods(y, tab, p, d, n_per, plan.omega_m, tm, f_ref, a_nom, bound, out)
        return int(status), int(done)

    def run_standstill(self, y: np.ndarray, row: np.ndarray, prm: ModelParams, h: float,
                       motor_torque_nm: np.ndarray, wheel_torque_nm: np.ndarray, dyn: ReducerDynamics, bound: float,
                       out: np.ndarray) -> tuple[int, int]:
        p, d = prm
        s = scales(dyn)
        tm = motor_torque_bar(np.asarray(motor_torque_nm, dtype=float), s)
        f_ref = wheel_torque_bar(np.asarray(wheel_torque_nm, dtype=float), s)
        om = np.full(tm.size, 2.0 * np.pi / h)  # sets h only: the vehicle is at rest
        status, done = dl_run_periods(y, row, p, d, 1, om, tm, f_ref, np.zeros(tm.size), bound, out, True)
        return int(status), int(done)

    def tyre_force_n(self, A: np.ndarray, omega_m: np.ndarray, dyn: ReducerDynamics) -> np.ndarray:
        """F_x [N] at the states A (n, 15) and the vehicle speeds of omega_m (n,): (C_x / sigma) u
        + c_x du/dt, u = U r_t b_d / R_c, du/dt = (W - g U) r_t b_d w_d / R_c (sim_core.dynamics.driveline_equations)."""
        s = scales(dyn)
        dl = self.drive_line
        g = dl.rolling_radius_m * s.carrier_speed_rad_s(1.0) * np.abs(np.asarray(omega_m)) / (dl.relaxation_length_m
                                                                                               * s.omega_d)
        k = dl.rolling_radius_m * s.b_d / s.R_c
        return dl.slip_spring_n_per_m * A[:, _U] * k + dl.contact_damping_ns_per_m * (A[:, _W] - g * A[:, _U]) * k * s.omega_d

    def boundary_work(self, A: np.ndarray, dt_s: np.ndarray, omega_m: np.ndarray,
                      dyn: ReducerDynamics) -> dict[str, float] | None:
        """The tyre's work on the road, sum F_x v dt [J] (v the vehicle's speed, the schedule's),
        and its mean force [N] over the steps (the end state of each step, as the samples)."""
        if A.shape[0] == 0:
            return {"tyre_work_j": 0.0, "mean_tyre_force_n": 0.0}
        f = self.tyre_force_n(A, omega_m, dyn)
        v = scales(dyn).carrier_speed_rad_s(1.0) * np.asarray(omega_m) * self.drive_line.rolling_radius_m
        return {"tyre_work_j": float(np.sum(f * v * dt_s)), "mean_tyre_force_n": float(np.mean(f))}

    def wheel_deviation(self, A: np.ndarray, dyn: ReducerDynamics) -> tuple[np.ndarray, np.ndarray] | None:
        """The hub ahead of the no-slip rotation: the belt's angle Th plus the sidewall's twist X_wb."""
        s = scales(dyn)
        return ((A[:, _TH] + A[:, _X_WB]) * s.b_d / s.R_c, (A[:, _W] + A[:, _V_WB]) * s.b_d * s.omega_d / s.R_c)

    def motor_torque_nm(self, A: np.ndarray, reference_nm: np.ndarray, dyn: ReducerDynamics) -> np.ndarray:
        """The current loop's state (the reference itself in "ideal" mode)."""
        if self.drive_line.motor_control == "ideal":
            return reference_nm
        s = scales(dyn)
        return A[:, _T] * s.R_s * s.k_ref * s.b_d

    def series(self, Y: np.ndarray, kidx: np.ndarray, tab: np.ndarray, prm: ModelParams) -> ModelSeries:
        return SYMMETRIC.series(np.ascontiguousarray(Y[:, :8]), kidx, tab, prm[:1])

    def stiffness(self, kidx: np.ndarray, tab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return SYMMETRIC.stiffness(kidx, tab)

    # -- equilibrium and linearisation ------------------------------------------
    def equilibrium_problem(self, dyn: ReducerDynamics, op: OperatingPoint) -> EquilibriumProblem:
        """The reducer's part (the symmetric model's problem with the hub, loaded by i T_m):
        :meth:`static_state` completes it."""

        rb = rigid_body_balance(self.wheel_dynamics(dyn))
        return SYMMETRIC.equilibrium_problem(self.hub_dynamics(dyn),
                                             replace(op, wheel_torque_nm=rb.ratio * op.motor_torque_nm))

    def static_state(self, dyn: ReducerDynamics, op: OperatingPoint) -> np.ndarray:
        """Steady rolling at op's speed under op's motor torque (no acceleration): the
        reducer's static equilibrium under T_w = i T_m, the sidewall and the contact carrying
        that traction, the belt at the steady slip speed W = g U, the loop at its reference."""

        rb = rigid_body_balance(self.wheel_dynamics(dyn))
        op_r = replace(op, wheel_torque_nm=rb.ratio * op.motor_torque_nm)
        y8 = static_equilibrium(self.hub_dynamics(dyn), op_r, SYMMETRIC)
        p, d = self.parameters(dyn, op)
        f = wheel_torque_bar(op_r.wheel_torque_nm, scales(dyn))
        y = np.zeros(_M)
        y[:8] = y8
        y[_X_WB] = f / d[1]
        y[_U] = f / d[3]
        y[_W] = d[4] * abs(op.omega_m) * y[_U]
        y[_T] = p[13]
        return y

    def jacobian(self, y: np.ndarray, row: np.ndarray, prm: ModelParams, omega_m: float, eps: float = 1e-6) -> np.ndarray:
        """d(dy/dtau)/dy (15 x 15) at y, the excitation row ``row`` and the vehicle speed of
        ``omega_m`` (sim_core.dynamics.driveline_equations.dl_jacobian: central differences, exact on one flank)."""
        p, d = prm
        J = np.empty((_M, _M))
        dl_jacobian(np.asarray(y, dtype=float), np.ascontiguousarray(row, dtype=float), p, d, float(omega_m), eps, J)
        return J

    def _linear(self, dyn: ReducerDynamics) -> tuple[ReducerDynamics, ModelParams, np.ndarray]:
        lin = linear_system(dyn)
        y = np.zeros(_M)
        y[2] = y[4] = 1.0  # on the loaded flank (b = 0 in the linear system)
        return lin, self.parameters(lin, OperatingPoint()), y

    def jacobian_tables(self, dyn: ReducerDynamics, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
        """(J0, Jg), each (2n + 1, 15, 15): the linear system's Jacobian (no backlash, no
        transmission error; sim_core.analysis.parametric) at the table's half-step phases is
        J0 + Omega_m Jg (the vehicle speed enters through the slip rate g, linearly)."""
        lin, prm, y = self._linear(dyn)
        tab = self.tables(lin, n_steps)
        J0 = np.empty((tab.shape[0], _M, _M))
        J1 = np.empty_like(J0)
        for i in range(tab.shape[0]):
            J0[i] = self.jacobian(y, tab[i], prm, 0.0)
            J1[i] = self.jacobian(y, tab[i], prm, 1.0)
        return J0, J1 - J0

    def natural_frequencies(self, dyn: ReducerDynamics, omega_m: float = 0.0) -> np.ndarray:
        """Natural frequencies w_i / w_d (ascending) of the drive line linearised on the loaded
        flank with the mean stiffness: the imaginary parts of the Jacobian's eigenvalues (the
        slip's damping at the vehicle speed of ``omega_m``; 0: standstill, the contact a spring)."""
        lin, prm, y = self._linear(dyn)
        s = lin.k_ref
        ks, kr = lin.sun_planet.mean_n_per_m / s, lin.planet_ring.mean_n_per_m / s
        row = np.array((ks, kr, 0.0, 0.0, ks, kr, 0.0, 0.0, 0.0, 0.0))
        ev = np.linalg.eigvals(self.jacobian(y, row, prm, omega_m))
        return np.sort(ev.imag[ev.imag > 1e-9])


DRIVELINE = register_model(DriveLineModel())
