"""The drive line of a vehicle around the reducer (issue #14 item 4; docs/model.md, "The drive line").

The paper's model ends in two constant torques: T_m on the motor, T_w on the wheel, the
whole wheel with its tyre one rigid inertia. A car's reducer sees instead

* **the wheel as rim and hub plus a tyre belt** (a rigid-ring tyre: Zegelaar 1998; Pacejka,
  *Tire and Vehicle Dynamics*, 3rd ed. 2012, Ch. 9): the carrier drives the hub (rim, hub,
  brake disc; inertia I_h), the belt with its tread (I_b) hangs on the sidewall's torsional
  stiffness k_sw and damping c_sw. The belt's rotational mode on the sidewall lies near
  sqrt(k_sw / I_b) / 2 pi = 35 Hz, so at the 1.3 kHz of the lowest reducer mode the belt is
  decoupled from the rim and the reducer sees the hub, not the whole wheel;
* **tyre-road slip with a relaxation length** sigma: the contact deflection u [m] obeys
  du/dt = (r_t w_b - v) - |v| u / sigma and carries F_x = (C_x / sigma) u (C_x the
  longitudinal slip stiffness, N per unit slip) plus the tread's damping c_x du/dt: at constant
  speed F_x = C_x kappa with the slip kappa = (r_t w_b - v) / |v|, and at standstill a spring
  of C_x / sigma with the damper c_x instead of the quasi-static slip damping C_x r_t^2 / v,
  which is singular at v = 0;
* **the motor's torque from the inverter**: "ideal" (T_m = the reference, the
  torque-following mode of item 1), "torque" (the current loop as a first-order lag of
  bandwidth f_T: dT_m/dt = 2 pi f_T (T_ref - T_m)) or "speed" (a PI speed loop of bandwidth
  f_w on the motor speed, with the reference torque fed forward, inside the same current
  loop).

The vehicle is the moving boundary: its speed v(t) = r_t w_w,nom(t) is the schedule's (the
drive cycle's), its inertia is on the road side of the tyre force. Coordinates (docs/model.md):
the reducer's eight relative states, then along the line of action at R_c

    X_wb = R_c (theta_w - theta_b) / b_d       (sidewall twist, hub against belt)
    W    = R_c (w_b - w_nom) / (b_d w_d)       (belt speed above the no-slip speed)
    U    = R_c u / (r_t b_d)                   (contact deflection)
    T    = T_m,bar                             (motor torque, the current loop's state)
    Z    = integral of the speed loop's error  (speed mode)
    Th   = R_c (theta_b - theta_nom) / b_d     (the belt's angle ahead of the no-slip rotation:
                                                the slip's integral, for the wheel's angle)

and with F_sw = K_sw X_wb + C_sw X_wb' (line force of the sidewall), F_t = K_x U + C_x U' (the
tyre force as a line force at R_c), a_h = mu_h (F_cw - F_sw), a_b = mu_b (F_sw - F_t):

    X_wb'' = a_h - a_b,    W' = a_b - a_nom,    U' = W - g U,
    Th' = W,  T' = w_c (T_cmd - T),  Z' = e,   T_cmd = T_ref + k_p e + k_i Z (speed mode; T_ref otherwise)

with K_sw = k_sw / (R_c^2 k_es), C_sw = c_sw w_d / (R_c^2 k_es), K_x = (C_x / sigma)
(r_t / R_c)^2 / k_es, C_x' = c_x (r_t / R_c)^2 w_d / k_es,
mu_b = M_d R_c^2 / I_b, g = |v| / (sigma w_d), a_nom = R_c alpha_w / (b_d
w_d^2) the schedule's wheel acceleration, and the speed error e = 2 W_ref - D_m, D_m = X_ms'
+ X_sp' + X_rp' + 2 (X_cw' + X_wb' + W) the motor's line speed above the no-slip speed (the
meshes' transmission-error rates left out: a speed loop of tens of Hz does not see the
mesh-frequency ripple), W_ref = g F_ref / K_x the steady slip of the reference traction
F_ref = T_w,bar (T_w = i T_m - J_eq alpha_w, sim_core.dynamics.schedule). The reducer's equations are
:func:`sim_core.dynamics.equations.sym_rhs_loaded` with T and F_sw in place of the two constant torques:
there is no second copy of them. PI gains: k_p = J_m,eq 2 pi f_w, k_i = k_p 2 pi f_w / 4 (J_m,eq
the whole drive line referred to the motor), a common choice that puts the controller's zero
a factor 4 below its crossover.

The excitation phase follows the schedule's (no-slip) speed; with the drive line the
motor's mean speed is higher by the slip kappa = F_x / C_x (0.4 % at 250 N m motor torque and
the defaults), a shift of the mesh frequency the phase does not carry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sim_core.dynamics.equations import sym_ptuple, sym_rhs_loaded
from sim_core.dynamics.kernels import table_row
from sim_core.validate import ParameterError, check_range

__all__ = ["DriveLine", "DL_STATE", "DL_PARAMS", "MOTOR_CONTROLS", "driveline_vector", "dl_rhs", "dl_run",
           "dl_run_periods", "dl_jacobian", "dl_step", "dl_sane", "dl_dtuple"]

#: The drive line's states after the reducer's eight (module docstring).
DL_STATE = ("X_wb", "V_wb", "W_b", "U_t", "T_m", "Z_w", "Th_b")
#: Layout of the drive line's dimensionless parameter vector d.
DL_PARAMS = ("mu_b", "k_sw", "c_sw", "k_x", "g_per_omega", "a_nom", "mode", "w_c", "k_p", "k_i", "f_ref", "c_x")
MOTOR_CONTROLS = ("ideal", "torque", "speed")


def _range(name: str, v: float, lo: float, hi: float, lo_open: bool = True) -> None:
    check_range(name, v, lo, hi, lo_open=lo_open, hi_open=False)


@dataclass(frozen=True)
class DriveLine:
    """Parameters of the drive line (module docstring). Defaults: a compact car's wheel
    (the Renault Zoe's rolling radius from FASTSim) with representative passenger-car tyre
    values; they are not a particular tyre's measurement and are meant to be replaced by
    one's own.

    hub_inertia_kg_m2: rim, hub, brake disc, in (0, 100]. Default 0.45.
    belt_inertia_kg_m2: tyre belt and tread, in (0, 100]. Default 0.75. With the hub the
        paper model's whole wheel, 1.2 kg m^2, so the rigid-body balance is unchanged.
    sidewall_stiffness_nm_per_rad: the sidewall's torsional stiffness (rigid ring, belt
        against rim), in (0, 1e10]. Default 3.5e4 (belt mode on the sidewall 35 Hz: the
        in-plane rotational tyre mode of passenger-car tyres lies at 30-45 Hz).
    sidewall_damping_nms_per_rad: in [0, 1e6]. Default 20 (7.8 % of critical for the belt mode).
    rolling_radius_m: effective rolling radius r_t, in (0.05, 2]. Default 0.31045 (Zoe).
    slip_stiffness_n: C_x = dF_x / d kappa, in (0, 1e8]. Default 6.5e4 (about 18 times the
        wheel load of a 1500 kg car; 15-20 F_z is typical of passenger-car tyres).
    relaxation_length_m: sigma of the contact patch, in (0.001, 10]. Default 0.1 (of the order
        of the contact length: the sidewall's compliance is in the ring's stiffness).
    contact_damping_ns_per_m: c_x, the tread's longitudinal damping, in [0, 1e6]. Default 500
        (10 % of critical for the belt on the contact's spring at standstill; without it the
        modes of the wheel held by the road would ring undamped at rest).
    motor_control: "ideal", "torque" or "speed" (module docstring). Default "torque".
    torque_bandwidth_hz: current (torque) loop bandwidth f_T, in (0, 1e5]. Default 1000.
    speed_bandwidth_hz: speed loop bandwidth f_w, in (0, 1e4]. Default 30.
    """

    hub_inertia_kg_m2: float = 0.45
    belt_inertia_kg_m2: float = 0.75
    sidewall_stiffness_nm_per_rad: float = 3.5e4
    sidewall_damping_nms_per_rad: float = 20.0
    rolling_radius_m: float = 0.31045
    slip_stiffness_n: float = 6.5e4
    relaxation_length_m: float = 0.1
    contact_damping_ns_per_m: float = 500.0
    motor_control: str = "torque"
    torque_bandwidth_hz: float = 1000.0
    speed_bandwidth_hz: float = 30.0

    def __post_init__(self) -> None:
        _range("hub_inertia_kg_m2", self.hub_inertia_kg_m2, 0.0, 100.0)
        _range("belt_inertia_kg_m2", self.belt_inertia_kg_m2, 0.0, 100.0)
        _range("sidewall_stiffness_nm_per_rad", self.sidewall_stiffness_nm_per_rad, 0.0, 1e10)
        _range("sidewall_damping_nms_per_rad", self.sidewall_damping_nms_per_rad, 0.0, 1e6, lo_open=False)
        _range("rolling_radius_m", self.rolling_radius_m, 0.05, 2.0)
        _range("slip_stiffness_n", self.slip_stiffness_n, 0.0, 1e8)
        _range("relaxation_length_m", self.relaxation_length_m, 0.001, 10.0)
        _range("contact_damping_ns_per_m", self.contact_damping_ns_per_m, 0.0, 1e6, lo_open=False)
        if self.motor_control not in MOTOR_CONTROLS:
            raise ParameterError("motor_control", self.motor_control, " or ".join(repr(m) for m in MOTOR_CONTROLS))
        _range("torque_bandwidth_hz", self.torque_bandwidth_hz, 0.0, 1e5)
        _range("speed_bandwidth_hz", self.speed_bandwidth_hz, 0.0, 1e4)

    @property
    def wheel_inertia_kg_m2(self) -> float:
        """Hub plus belt: the whole wheel of the rigid-body balance."""
        return self.hub_inertia_kg_m2 + self.belt_inertia_kg_m2

    @property
    def slip_spring_n_per_m(self) -> float:
        """C_x / sigma: the contact patch's longitudinal stiffness (the standstill spring)."""
        return self.slip_stiffness_n / self.relaxation_length_m


def driveline_vector(dl: DriveLine, R_s: float, R_c: float, M_d: float, k_ref: float, omega_d: float,
                     carrier_per_omega: float, motor_side_inertia_kg_m2: float) -> np.ndarray:
    """The dimensionless vector d (layout :data:`DL_PARAMS`; module docstring) from the
    scales of the reducer: R_s, R_c [m], M_d [kg], k_es [N/m], w_d [rad/s], the carrier
    speed per unit Omega_m [rad/s] and the drive line's inertia referred to the motor
    [kg m^2] (for the speed loop's gains). a_nom and f_ref (a schedule's) start at 0."""
    d = np.zeros(len(DL_PARAMS))
    d[0] = M_d * R_c ** 2 / dl.belt_inertia_kg_m2
    d[1] = dl.sidewall_stiffness_nm_per_rad / (R_c ** 2 * k_ref)
    d[2] = dl.sidewall_damping_nms_per_rad * omega_d / (R_c ** 2 * k_ref)
    d[3] = dl.slip_spring_n_per_m * (dl.rolling_radius_m / R_c) ** 2 / k_ref
    d[4] = dl.rolling_radius_m * carrier_per_omega / (dl.relaxation_length_m * omega_d)
    d[6] = float(MOTOR_CONTROLS.index(dl.motor_control))
    d[7] = 2 * math.pi * dl.torque_bandwidth_hz / omega_d
    w_s = 2 * math.pi * dl.speed_bandwidth_hz
    kp = motor_side_inertia_kg_m2 * w_s  # N m per rad/s at the motor
    d[8] = kp * omega_d / (R_s ** 2 * k_ref)
    d[9] = kp * w_s / 4.0 / (R_s ** 2 * k_ref)
    d[11] = dl.contact_damping_ns_per_m * (dl.rolling_radius_m / R_c) ** 2 * omega_d / k_ref
    return d


@njit(cache=True, inline="always")
def dl_rhs(y: tuple[float, ...], r: tuple[float, ...], p: tuple[float, ...], d: tuple[float, ...],
           om: float) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float,
                               float, float, float]:
    """dy/dtau of the reducer with its drive line (module docstring), y a 15-tuple, r a
    SYM_ROW, p the reducer's vector (p[4] = mu of the hub, p[13] the reference torque), d
    :data:`DL_PARAMS`, om the schedule's Omega_m (the vehicle speed's)."""
    mode = d[6]
    tm = p[13] if mode == 0.0 else y[12]
    fsw = d[1] * y[8] + d[2] * y[9]
    g = d[4] * abs(om)
    du = y[10] - g * y[11]
    ft = d[3] * y[11] + d[11] * du
    red = sym_rhs_loaded(y, r, p, tm, fsw)
    ab = d[0] * (fsw - ft)
    if mode == 2.0:
        e = 2.0 * g * d[10] / d[3] - (y[1] + y[3] + y[5] + 2.0 * (y[7] + y[9] + y[10]))
        cmd = p[13] + d[8] * e + d[9] * y[13]
    else:
        e = 0.0
        cmd = p[13]
    dt = 0.0 if mode == 0.0 else d[7] * (cmd - y[12])
    return (red[0], red[1], red[2], red[3], red[4], red[5], red[6], red[7],
            y[9], red[8] - ab, ab - d[5], du, dt, e, y[10])


@njit(cache=True, inline="always")
def _lin(y: tuple[float, ...], a: float, k: tuple[float, ...]) -> tuple[float, ...]:
    return (y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3], y[4] + a * k[4],
            y[5] + a * k[5], y[6] + a * k[6], y[7] + a * k[7], y[8] + a * k[8], y[9] + a * k[9],
            y[10] + a * k[10], y[11] + a * k[11], y[12] + a * k[12], y[13] + a * k[13], y[14] + a * k[14])


@njit(cache=True, inline="always")
def dl_step(y: tuple[float, ...], h: float, tab: np.ndarray, i0: int, i1: int, i2: int, p: tuple[float, ...],
          d: tuple[float, ...], om: float) -> tuple[float, ...]:
    """One RK4 step on the table rows i0, i1, i2 (t, t + h/2, t + h)."""
    r0, r1, r2 = table_row(tab, i0), table_row(tab, i1), table_row(tab, i2)
    k1 = dl_rhs(y, r0, p, d, om)
    k2 = dl_rhs(_lin(y, 0.5 * h, k1), r1, p, d, om)
    k3 = dl_rhs(_lin(y, 0.5 * h, k2), r1, p, d, om)
    k4 = dl_rhs(_lin(y, h, k3), r2, p, d, om)
    h6 = h / 6.0
    return (y[0] + h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]), y[1] + h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
            y[2] + h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]), y[3] + h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
            y[4] + h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]), y[5] + h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
            y[6] + h6 * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]), y[7] + h6 * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7]),
            y[8] + h6 * (k1[8] + 2.0 * (k2[8] + k3[8]) + k4[8]), y[9] + h6 * (k1[9] + 2.0 * (k2[9] + k3[9]) + k4[9]),
            y[10] + h6 * (k1[10] + 2.0 * (k2[10] + k3[10]) + k4[10]),
            y[11] + h6 * (k1[11] + 2.0 * (k2[11] + k3[11]) + k4[11]),
            y[12] + h6 * (k1[12] + 2.0 * (k2[12] + k3[12]) + k4[12]),
            y[13] + h6 * (k1[13] + 2.0 * (k2[13] + k3[13]) + k4[13]),
            y[14] + h6 * (k1[14] + 2.0 * (k2[14] + k3[14]) + k4[14]))


@njit(cache=True)
def dl_sane(y: tuple[float, ...], bound: float) -> bool:
    """Displacements (the reducer's, the sidewall's, the contact's) below bound, velocities
    below 1e3 bound, the controller's states and the belt's angle (it grows with the slip)
    finite."""
    ok = True
    for i in range(15):
        v = y[i]
        lim = bound if (i < 10 and i % 2 == 0) or i == 11 else 1e3 * bound
        if i >= 12:
            lim = math.inf
        if not (abs(v) < lim):
            ok = False
    return ok


@njit(cache=True)
def dl_dtuple(d: np.ndarray) -> tuple[float, ...]:
    """The drive line's parameter vector d (layout DL_PARAMS) as a tuple, for the step."""
    return (d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9], d[10], d[11])


@njit(cache=True)
def dl_run(y0: np.ndarray, tab: np.ndarray, p: np.ndarray, d: np.ndarray, n_per: int, k0: int, nsteps: int,
           dec: int, bound: float, out: np.ndarray) -> tuple[int, int, int]:
    """:func:`sim_core.dynamics.kernels.sym_run` for the drive-line model (15 states): nsteps RK4 steps
    of h = 2 pi / (p[16] n_per) from phase index k0, every dec-th state to out, checked once
    per period and at the end (standstill: :func:`dl_run_periods` with ``frozen``)."""
    pt = sym_ptuple(p)
    dt = dl_dtuple(d)
    om = p[16]
    h = 2.0 * math.pi / (p[16] * n_per)
    y: tuple[float, ...] = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7], y0[8], y0[9], y0[10], y0[11],
                            y0[12], y0[13], y0[14])
    k = k0
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for s in range(nsteps):
        y = dl_step(y, h, tab, 2 * k, 2 * k + 1, 2 * k + 2, pt, dt, om)
        done += 1
        k += 1
        if k == n_per:
            k = 0
            if not dl_sane(y, bound):
                status = 1
                break
        if (s + 1) % dec == 0 and r < rec:
            for c in range(15):
                out[r, c] = y[c]
            r += 1
    if status == 0 and not dl_sane(y, bound):
        status = 1
    for c in range(15):
        y0[c] = y[c]
    return status, done, k


@njit(cache=True)
def dl_run_periods(y0: np.ndarray, tab: np.ndarray, p: np.ndarray, d: np.ndarray, n_per: int, omegas: np.ndarray,
                   tm_bar: np.ndarray, f_ref: np.ndarray, a_nom: np.ndarray, bound: float,
                   out: np.ndarray, frozen: bool = False) -> tuple[int, int]:
    """:func:`sim_core.dynamics.kernels.sym_run_periods` for the drive-line model: period j at its
    speed omegas[j], reference torque tm_bar[j], reference traction f_ref[j] and wheel line
    acceleration a_nom[j] (dimensionless), n_per steps each; every step to out.  ``frozen``:
    standstill, the table's row 0 at every step and the vehicle at rest (omegas then set the
    step only, h = 2 pi / (omegas[j] n_per))."""
    q = p.copy()
    e = d.copy()
    y: tuple[float, ...] = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5], y0[6], y0[7], y0[8], y0[9], y0[10], y0[11],
                            y0[12], y0[13], y0[14])
    rec = out.shape[0]
    r = 0
    status = 0
    done = 0
    for j in range(omegas.shape[0]):
        q[13] = tm_bar[j]
        q[16] = omegas[j]
        e[5] = a_nom[j]
        e[10] = f_ref[j]
        pt = sym_ptuple(q)
        dt = dl_dtuple(e)
        h = 2.0 * math.pi / (omegas[j] * n_per)
        om = 0.0 if frozen else omegas[j]
        for k in range(n_per):
            i = 0 if frozen else 2 * k
            y = dl_step(y, h, tab, i, i if frozen else i + 1, i if frozen else i + 2, pt, dt, om)
            if r < rec:
                for c in range(15):
                    out[r, c] = y[c]
                r += 1
        if not dl_sane(y, bound):
            status = 1
            break
        done += 1
    for c in range(15):
        y0[c] = y[c]
    return status, done


@njit(cache=True)
def dl_jacobian(y: np.ndarray, r: np.ndarray, p: np.ndarray, d: np.ndarray, om: float, eps: float,
                J: np.ndarray) -> None:
    """d(dy/dtau)/dy (15 x 15) into J by central differences of :func:`dl_rhs` at y, the row
    r (SYM_ROW) and the vehicle speed's Omega_m om: exact up to rounding where the meshes stay
    on one flank (the model is then linear in y)."""
    pt = sym_ptuple(p)
    dt = dl_dtuple(d)
    rt = table_row(r.reshape(1, r.shape[0]), 0)
    for c in range(15):
        a = y.copy()
        b = y.copy()
        a[c] += eps
        b[c] -= eps
        ya = (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13], a[14])
        yb = (b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13], b[14])
        fa = dl_rhs(ya, rt, pt, dt, om)
        fb = dl_rhs(yb, rt, pt, dt, om)
        for i in range(15):
            J[i, c] = (fa[i] - fb[i]) / (2.0 * eps)
