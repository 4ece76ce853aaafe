"""The true drive signals of a chunk (sim_core.dynamics.stream.DriveSignals; issue #15 item 1): what a
car's position sensors would see, before the sensors' own errors.

Checked: the wheel turns with the mesh phase (mesh cycles / Z_r), the motor i times as far plus
the wind-up and lost motion referred to the motor; at rest the motor's angle against the wheel's
jumps by the lost motion 2 (b_sp + b_rp) / R_s between the two torque signs (plus the elastic
wind-up, from the static equilibria); the speeds are the angles' rates; with the drive line the
hub runs ahead of the no-slip rotation by the slip.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_core.dynamics.models import DRIVELINE
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics, StiffnessSeries, TransmissionError
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.stepper import Stepper

DYN = ReducerDynamics(transmission_error=TransmissionError(amplitude=0.0))
#: constant mesh stiffness: the static equilibrium is then the exact mean (no mean of 1 / k(t))
CONST = replace(DYN, sun_planet=StiffnessSeries.constant(DYN.sun_planet.mean_n_per_m),
                planet_ring=StiffnessSeries.constant(DYN.planet_ring.mean_n_per_m))


def test_wheel_follows_the_mesh_phase_and_motor_the_ratio() -> None:
    op = OperatingPoint(0.6, 1000 / 3, 1000)
    st = Stepper(CONST, op)
    st.advance_periods(500)
    c = st.advance_periods(200, 4)
    s = c.signals
    sc = st.scales
    w_c = sc.carrier_speed_rad_s(0.6)
    np.testing.assert_allclose(s.wheel_angle_rad, w_c * s.t_s, rtol=1e-12)
    np.testing.assert_allclose(s.wheel_speed_rad_s, w_c, rtol=1e-12)
    lag = s.motor_angle_rad - sc.ratio * s.wheel_angle_rad  # wind-up and lost motion, referred to the motor
    y = static_equilibrium(CONST, op)
    static = (y[0] + y[2] + y[4] + 2 * y[6]) * sc.b_d / sc.R_s
    assert lag.mean() == pytest.approx(static, rel=1e-6)
    # the speed is the angle's rate (central differences of the samples, 50 per period)
    dt = np.diff(s.t_s)
    rate = np.diff(s.motor_angle_rad) / dt
    mid = 0.5 * (s.motor_speed_rad_s[1:] + s.motor_speed_rad_s[:-1])
    assert np.max(np.abs(rate - mid)) < 1e-3 * sc.ratio * w_c
    assert np.all(s.motor_torque_nm == 1000 / 3)


def test_lost_motion_at_rest_between_the_torque_signs() -> None:
    """At rest under +T, then -T (the paper's model, quasi-statically): the motor's angle against
    i times the wheel's moves by the lost motion 2 (b_sp + b_rp) b_d / R_s plus the elastic
    wind-up of the two static equilibria."""
    sc = scales(DYN)
    T = 30.0
    st = Stepper(CONST, OperatingPoint(0.01, T, 3 * T))
    ends = {}
    for sign in (1.0, -1.0):
        c = None
        for _ in range(20):  # 1 s at rest: the transient (1 % damping, lowest mode 1.3 kHz) dies
            c = st.advance_standstill(0.05, sign * T)
        s = c.signals
        ends[sign] = float(np.mean(s.motor_angle_rad[-200:] - sc.ratio * s.wheel_angle_rad[-200:]))
    yp = static_equilibrium(CONST, OperatingPoint(0.01, T, 3 * T))
    ym = static_equilibrium(CONST, OperatingPoint(0.01, -T, -3 * T))
    lag = lambda y: (y[0] + y[2] + y[4] + 2 * y[6]) * sc.b_d / sc.R_s  # noqa: E731
    assert ends[1.0] - ends[-1.0] == pytest.approx(lag(yp) - lag(ym), rel=1e-3)
    lost = 2 * (DYN.backlash.sun_planet + DYN.backlash.planet_ring) * sc.b_d / sc.R_s
    assert lost == pytest.approx(3.547e-4, rel=1e-3)  # the "about 3.6e-4 rad at the sun"
    assert lag(yp) - lag(ym) > lost


def test_drive_line_hub_runs_ahead_by_the_slip() -> None:
    op = OperatingPoint(0.15, 100.0, 300.0)
    st = Stepper(DYN, op, model=DRIVELINE)
    c = st.advance_periods(2000, 20)
    s = c.signals
    w_c = st.scales.carrier_speed_rad_s(0.15)
    slip = (s.wheel_speed_rad_s.mean() - w_c) / w_c
    F_x = 3 * 100.0 / DRIVELINE.drive_line.rolling_radius_m
    assert slip == pytest.approx(F_x / DRIVELINE.drive_line.slip_stiffness_n, rel=0.02)  # kappa = F_x / C_x
    assert s.motor_torque_nm == pytest.approx(100.0, rel=1e-6)
