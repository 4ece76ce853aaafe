"""Every dimensional <-> dimensionless conversion of the torsional model (Eqs. 41-44).

Radii along the lines of action (docs/model.md, "Kinematics"):
R_s = r_b,sun, R_p = r_b,planet, R_c = r_b,sun + r_b,planet = r_c cos(alpha)
(the carrier's lever arm projected on the line of action; it equals
r_b,ring - r_b,planet, so both meshes see the same R_c).  The motor uses R_s,
the wheel R_c (X_ms = R_s (theta_m - theta_s), X_cw = R_c (theta_c - theta_w)).

Equivalent masses M_i = I_i / R_i^2, M_c = (I_c + N m_p r_c^2) / R_c^2;
M_d = (1/M_s + 1/M_p + 1/M_c)^-1 (Eq. 44); w_d = sqrt(k_es / M_d) (Eq. 43);
x_bar = x / b_d, time tau = w_d t, Omega_m = w_m / w_d (Eq. 44);
dimensionless force F_bar = F / (k_es b_d), so that x_bar'' = (M_d / M_i) F_bar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import OperatingPoint, ReducerDynamics, StiffnessSeries
from sim_core.validate import ParameterError

_FloatOrArray = TypeVar("_FloatOrArray", float, np.ndarray)  # a torque or an array of them

__all__ = [
    "Scales",
    "scales",
    "mesh_damping",
    "stiffness_ratio",
    "omega_m_from_motor_speed",
    "motor_speed_from_omega_m",
    "N_PARAMS",
    "PARAM_NAMES",
    "PARAM_INDEX",
    "common_parameters",
]

#: Layout of the dimensionless parameter vector p of sim_core.dynamics.equations (float64).
PARAM_NAMES = (
    "mu_m", "mu_s", "mu_p", "mu_c", "mu_w",  # M_d / M_i
    "k_ms", "c_ms", "k_cw", "c_cw",  # shafts: K / k_es, C w_d / k_es
    "c_sp", "c_rp",  # mesh damping C w_d / k_es (symmetric model)
    "b_sp", "b_rp",  # backlash b / b_d (symmetric model)
    "T_m", "T_w",  # T_m / (R_s k_es b_d), T_w / (R_c k_es b_d)
    "n_planets", "omega_m",
)
N_PARAMS = len(PARAM_NAMES)
#: Index of each parameter in p, derived from :data:`PARAM_NAMES` (Python-level code
#: indexes p by name, ``p[PARAM_INDEX["omega_m"]]``; the numba kernels keep literal indices).
PARAM_INDEX: dict[str, int] = {name: i for i, name in enumerate(PARAM_NAMES)}
_I = PARAM_INDEX


@dataclass(frozen=True)
class Scales:
    """Scales of one configuration (SI).

    R_s, R_p, R_c [m]; masses M_* [kg]; M_d [kg]; k_ref [N/m]; omega_d [rad/s];
    b_d [m].  Methods convert between SI and dimensionless quantities.
    """

    R_s: float
    R_p: float
    R_c: float
    r_c: float
    M_m: float
    M_s: float
    M_p: float
    M_c: float
    M_w: float
    M_d: float
    k_ref: float
    omega_d: float
    b_d: float
    z_ring: int
    ratio: float

    # -- time and frequency ---------------------------------------------
    def time_s(self, tau: npt.ArrayLike) -> np.ndarray:
        """Dimensionless time tau -> seconds."""
        return np.asarray(tau) / self.omega_d

    def tau(self, t_s: npt.ArrayLike) -> np.ndarray:
        return np.asarray(t_s) * self.omega_d

    def mesh_frequency_rad_s(self, omega_m: float) -> float:
        """w_m = Omega_m w_d [rad/s]."""
        return omega_m * self.omega_d

    def carrier_speed_rad_s(self, omega_m: float) -> float:
        """w_c = w_m / Z_r (ring fixed, Eq. 41) [rad/s]."""
        return omega_m * self.omega_d / self.z_ring

    def sun_speed_rad_s(self, omega_m: float) -> float:
        """w_s = (1 + Z_r/Z_s) w_c [rad/s] (motor speed)."""
        return self.ratio * self.carrier_speed_rad_s(omega_m)

    def period_s(self, omega_m: float) -> float:
        """T_ex = 2 pi / w_m [s]."""
        return 2.0 * math.pi / (omega_m * self.omega_d)

    # -- displacement, velocity, force -----------------------------------
    def displacement_m(self, x_bar: npt.ArrayLike) -> np.ndarray:
        return np.asarray(x_bar) * self.b_d

    def velocity_m_s(self, v_bar: npt.ArrayLike) -> np.ndarray:
        return np.asarray(v_bar) * self.b_d * self.omega_d

    def displacement_bar(self, x_m: npt.ArrayLike) -> np.ndarray:
        return np.asarray(x_m) / self.b_d

    def velocity_bar(self, v_m_s: npt.ArrayLike) -> np.ndarray:
        return np.asarray(v_m_s) / (self.b_d * self.omega_d)

    def force_n(self, f_bar: npt.ArrayLike) -> np.ndarray:
        """F = k_es b_d F_bar [N]."""
        return np.asarray(f_bar) * self.k_ref * self.b_d

    def state_si(self, y: npt.ArrayLike) -> np.ndarray:
        """State with even entries displacements, odd velocities -> (m, m/s)."""
        y = np.array(y, dtype=float)
        y[..., 0::2] *= self.b_d
        y[..., 1::2] *= self.b_d * self.omega_d
        return y

    def state_bar(self, y_si: npt.ArrayLike) -> np.ndarray:
        y = np.array(y_si, dtype=float)
        y[..., 0::2] /= self.b_d
        y[..., 1::2] /= self.b_d * self.omega_d
        return y


def scales(dyn: ReducerDynamics) -> Scales:
    """Radii, equivalent masses and the time scale of `dyn` (Eqs. 42-44)."""
    ps = dyn.pset
    inn = dyn.inertias.resolved(ps)
    R_s, R_p = ps.sun.base_radius, ps.planet.base_radius
    R_c = R_s + R_p
    r_c = ps.carrier_radius
    n = ps.n_planets
    M_m = inn["motor_kg_m2"] / R_s**2
    M_s = inn["sun_kg_m2"] / R_s**2
    M_p = inn["planet_kg_m2"] / R_p**2
    M_c = (inn["carrier_kg_m2"] + n * inn["planet_mass_kg"] * r_c**2) / R_c**2
    M_w = inn["wheel_kg_m2"] / R_c**2
    M_d = 1.0 / (1.0 / M_s + 1.0 / M_p + 1.0 / M_c)
    k = dyn.k_ref
    return Scales(R_s, R_p, R_c, r_c, M_m, M_s, M_p, M_c, M_w, M_d, k, math.sqrt(k / M_d),
                  dyn.displacement_scale_m, ps.ring.teeth, ps.ratio)


def mesh_damping(dyn: ReducerDynamics, s: Scales, k_sp_mean: float, k_rp_mean: float) -> tuple[float, float]:
    """Mesh damping [N s/m] (Sec. 2): c = 2 xi sqrt(k_mean / (1/M_1 + 1/M_2)), ring fixed (1/M_r = 0)."""
    xi = dyn.damping_ratio
    c_sp = 2.0 * xi * math.sqrt(k_sp_mean / (1.0 / s.M_s + 1.0 / s.M_p))
    c_rp = 2.0 * xi * math.sqrt(k_rp_mean / (1.0 / s.M_p))
    return c_sp, c_rp


def stiffness_ratio(series: StiffnessSeries, s: Scales) -> tuple[float, np.ndarray, np.ndarray]:
    """(mean, amplitudes, phases) of kappa(tau) = k(tau) / k_es."""
    return (series.mean_n_per_m / s.k_ref, np.asarray(series.amplitudes_n_per_m) / s.k_ref,
            np.asarray(series.phases_rad))


#: Rows of p that :func:`common_parameters` fills, by name.
_MU_NAMES = ("mu_m", "mu_s", "mu_p", "mu_c", "mu_w")
_MU_ROWS = slice(_I[_MU_NAMES[0]], _I[_MU_NAMES[-1]] + 1)
assert PARAM_NAMES[_MU_ROWS] == _MU_NAMES  # contiguous, so one slice
_K_MS, _C_MS, _K_CW, _C_CW = (_I[n] for n in ("k_ms", "c_ms", "k_cw", "c_cw"))
_T_M, _T_W, _N_PLANETS, _OMEGA_M = (_I[n] for n in ("T_m", "T_w", "n_planets", "omega_m"))


def common_parameters(dyn: ReducerDynamics, op: OperatingPoint, s: Scales) -> np.ndarray:
    """The parameter vector (layout PARAM_NAMES) with the entries every model shares:
    mu_*, shaft coefficients, torques, N and Omega_m; the mesh rows (c_sp .. b_rp) are
    left 0 for the model's own builder (sim_core.dynamics.models) to fill."""
    if not isinstance(op, OperatingPoint):
        raise ParameterError("op", op, "an OperatingPoint")
    k, wd = s.k_ref, s.omega_d
    sh = dyn.shafts
    p = np.zeros(N_PARAMS)
    p[_MU_ROWS] = [s.M_d / s.M_m, s.M_d / s.M_s, s.M_d / s.M_p, s.M_d / s.M_c, s.M_d / s.M_w]
    p[_K_MS] = sh.k_ms_nm_per_rad / s.R_s**2 / k
    p[_C_MS] = sh.c_ms_nms_per_rad / s.R_s**2 * wd / k
    p[_K_CW] = sh.k_cw_nm_per_rad / s.R_c**2 / k
    p[_C_CW] = sh.c_cw_nms_per_rad / s.R_c**2 * wd / k
    p[_T_M] = motor_torque_bar(op.motor_torque_nm, s)
    p[_T_W] = wheel_torque_bar(op.wheel_torque_nm, s)
    p[_N_PLANETS] = dyn.pset.n_planets
    p[_OMEGA_M] = op.omega_m
    return p


def motor_torque_bar(t_nm: _FloatOrArray, s: Scales) -> _FloatOrArray:
    """T_m,bar = T_m / (R_s k_es b_d) (element-wise on an array of torques)."""
    return t_nm / (s.R_s * s.k_ref * s.b_d)


def wheel_torque_bar(t_nm: _FloatOrArray, s: Scales) -> _FloatOrArray:
    """T_w,bar = T_w / (R_c k_es b_d) (element-wise on an array of torques)."""
    return t_nm / (s.R_c * s.k_ref * s.b_d)


def omega_m_from_motor_speed(dyn: ReducerDynamics, motor_rad_s: float) -> float:
    """Omega_m of a motor (sun) speed [rad/s]: w_m = Z_r w_s / (1 + Z_r/Z_s), Omega_m = w_m / w_d."""
    s = scales(dyn)
    return motor_rad_s / s.ratio * s.z_ring / s.omega_d


def motor_speed_from_omega_m(dyn: ReducerDynamics, omega_m: float) -> float:
    """Motor (sun) speed [rad/s] at Omega_m."""
    return scales(dyn).sun_speed_rad_s(omega_m)
