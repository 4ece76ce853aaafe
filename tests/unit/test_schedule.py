"""A time-varying operating point (issue #14, item 1; sim_core.dynamics.schedule, Stepper.follow and
Stepper.advance_standstill): the rigid-body balance against the model's own equations, the
constant schedule against the constant operating point, continuous phase and time, the
mesh force carrying the torque less the inertia of motor and sun, refined steps at low
speed, and standstill."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_core.dynamics.equations import sym_forces, sym_row
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics, TransmissionError
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.schedule import OperatingSchedule, rigid_body_balance
from sim_core.dynamics.stepper import Stepper
from sim_core.validate import ParameterError

DYN = ReducerDynamics()
S = scales(DYN)
N = DYN.pset.n_planets


def schedule(t, omega_m, torque, **kw):
    w = np.asarray(omega_m, dtype=float) * S.sun_speed_rad_s(1.0)
    return OperatingSchedule(tuple(np.asarray(t, float)), tuple(w), tuple(np.asarray(torque, float)), **kw)


def test_rigid_body_balance_is_the_models_own():
    """T_w = i T_m - J_eq alpha_w: at the static solution of the model under these torques
    every body accelerates at the rigid-body rate alpha_w (from the model's force balances
    at that state), and i is the reducer ratio."""
    rb = rigid_body_balance(DYN)
    assert rb.ratio == pytest.approx(S.ratio, rel=1e-12) and rb.ratio == pytest.approx(3.0, rel=1e-12)
    alpha_w = 40.0  # rad/s^2 at the wheel
    tm = 250.0
    op = OperatingPoint(0.2, tm, float(rb.wheel_torque_nm(tm, alpha_w)), )
    d = DYN
    y = static_equilibrium(d, op)  # the relative coordinates at rest under the accelerating torques
    p = symmetric_parameters(d, op)
    fms, fs, fr, fcw = sym_forces(y, sym_row(d.sun_planet.mean_n_per_m / S.k_ref, d.planet_ring.mean_n_per_m / S.k_ref),
                                  p)
    a_w = p[4] * (fcw - p[14])  # line acceleration of the wheel, b_d w_d^2
    a_m = p[0] * (p[13] - fms)
    assert a_w * S.b_d * S.omega_d**2 / S.R_c == pytest.approx(alpha_w, rel=1e-9)
    assert a_m * S.b_d * S.omega_d**2 / S.R_s == pytest.approx(rb.ratio * alpha_w, rel=1e-9)


def test_a_constant_schedule_is_the_constant_operating_point():
    om, tm = 0.31, 300.0
    rb = rigid_body_balance(DYN)
    st_ref = Stepper(DYN, OperatingPoint(om, tm, rb.ratio * tm))
    ref = st_ref.advance_periods(40, 8)
    st = Stepper(DYN, OperatingPoint(om, tm, rb.ratio * tm))
    c = st.follow(schedule([0.0, 10.0], [om, om], [tm, tm]), 40, 8)
    assert c is not None
    assert np.allclose(c.samples.sun_planet_m, ref.samples.sun_planet_m, rtol=1e-9, atol=1e-15)
    assert np.allclose(c.samples.t_s, ref.samples.t_s, rtol=1e-12)
    assert c.end_s == pytest.approx(ref.end_s, rel=1e-12) and st.periods_total == 40
    assert np.array_equal(c.poincare_period_index, ref.poincare_period_index)


def test_speed_phase_and_time_follow_the_schedule():
    """An acceleration from Omega_m 0.1 to 0.2 in 1 s: one Poincare point per period, time
    continuous and increasing, each period as long as one mesh cycle at the schedule's speed
    at its middle, the chunk reporting the speed of its last period."""
    sch = schedule([0.0, 1.0, 2.0], [0.1, 0.2, 0.2], [333.3, 333.3, 333.3])
    st = Stepper(DYN, OperatingPoint(0.1, 333.3, 1000.0))
    t, pts, ends = [], [], []
    while st.time_s < 1.2:
        c = st.follow(sch, 25, 10)
        t.append(c.samples.t_s)
        pts.append(c.poincare.t_s)
        ends.append((c.start_s, c.end_s))
    t = np.concatenate(t)
    pts = np.concatenate(pts)
    assert np.all(np.diff(t) > 0)
    assert all(a[1] == pytest.approx(b[0], rel=1e-13) for a, b in zip(ends, ends[1:]))  # no gap between chunks
    length = np.diff(pts)
    mid = pts[:-1] + 0.5 * length
    expect = 2 * np.pi / (sch.omega_m(S, mid) * S.omega_d)
    assert np.allclose(length, expect, rtol=2e-4)  # fixed point on the period's middle
    assert c.mesh_frequency_hz == pytest.approx(1.0 / length[-1], rel=1e-3)


def test_mesh_force_carries_the_torque_less_the_inertia_of_motor_and_sun():
    """N F_sp r_b = T_m - (J_m + J_s) alpha_m, averaged over chunks: within 1 % at constant
    speed and under acceleration (the rigid-body balance seen in the mesh force).  Without
    the imposed error (the mesh stays in contact) and above the lowest mode's tongue
    (Omega_m 0.22 -> 0.4): crossing 0.196-0.199 the parametric growth moves the chunk means
    by +-40 % (docs/model.md)."""
    inert = DYN.inertias.resolved(DYN.pset)
    J = inert["motor_kg_m2"] + inert["sun_kg_m2"]
    sch = schedule([0.0, 0.5, 1.0, 1.5], [0.22, 0.22, 0.4, 0.4], [300.0, 300.0, 300.0, 300.0])
    st = Stepper(replace(DYN, transmission_error=TransmissionError(0.0)), OperatingPoint(0.22, 300.0, 900.0))
    st.follow(sch, 200)  # settle
    seen = 0
    while st.time_s < 1.4:
        c = st.follow(sch, 50)
        mid = 0.5 * (c.start_s + c.end_s)
        acc = float(sch.motor_acceleration(mid))
        expect = (float(sch.motor_torque(mid)) - J * acc) / (N * S.R_s)
        if J * acc > 0.04 * 300.0:  # the inertia takes more than 4 % of the torque here
            seen += 1
        assert c.mean_sun_planet_force_n == pytest.approx(expect, rel=0.01), mid
    assert seen >= 5


def test_low_speed_refines_the_step():
    """At Omega_m = 0.01 the default 200 steps per period would give h w_max = 6.2; the
    period is split into 200 x 2^m steps so that h w_max <= 1: bounded, and the mesh force
    is the static one."""
    sch = schedule([0.0, 5.0], [0.01, 0.01], [200.0, 200.0])
    st = Stepper(DYN, OperatingPoint(0.01, 200.0, 600.0))
    c = st.follow(sch, 3)
    n = (st.steps_total) // 3
    assert n >= 200 * 8 and n % 200 == 0
    assert 2 * np.pi / (0.01 * n) * st._highest_frequency() <= Stepper.STEP_BOUND
    assert c.mean_sun_planet_force_n == pytest.approx(200.0 / (N * S.R_s), rel=0.01)
    assert c.sun_planet_flank_load_sum_n.shape == (2, 200)  # folded into the default phase bins


def test_standstill_holds_the_phase_and_carries_the_torque():
    """Below min_omega_m the schedule is at standstill: follow integrates nothing; at rest the
    mesh settles to the static load under a held torque, time goes on, the phase does not."""
    sch = schedule([0.0, 1.0], [0.0, 0.0], [150.0, 150.0])
    st = Stepper(DYN, OperatingPoint(0.2, 150.0, 450.0))
    st.advance_periods(10)
    p0, k0 = st.periods_total, st.k
    assert st.follow(sch, 5) is None and st.periods_total == p0
    t0 = st.time_s
    c = st.advance_standstill(0.3, 150.0)
    assert st.time_s == pytest.approx(t0 + 0.3, rel=1e-12) and st.periods_total == p0 and st.k == k0
    assert c.periods == 0 and len(c.poincare.t_s) == 0 and c.mesh_frequency_hz == 0.0
    f = c.sun_planet_force_n[:, 0]
    tail = f[f.size // 2:]
    assert np.ptp(tail) < 0.01 * np.mean(tail)  # settled
    assert np.mean(tail) == pytest.approx(150.0 / (N * S.R_s), rel=0.01)
    # and the motion resumes from the same phase
    c2 = st.follow(schedule([0.0, 10.0], [0.2, 0.2], [150.0, 150.0]), 5)
    assert c2 is not None and st.periods_total == p0 + 5


def test_bad_schedules_are_refused():
    with pytest.raises(ParameterError, match="time_s"):
        schedule([0.0, 0.0], [0.1, 0.1], [1.0, 1.0])
    with pytest.raises(ParameterError, match="motor_speed_rad_s"):
        OperatingSchedule((0.0, 1.0), (-1.0, 1.0), (1.0, 1.0))
    with pytest.raises(ParameterError, match="min_omega_m"):
        schedule([0.0, 1.0], [0.1, 0.1], [1.0, 1.0], min_omega_m=0.0)
    st = Stepper(DYN, OperatingPoint(0.2))
    st.advance(3)
    with pytest.raises(ParameterError, match="phase index"):
        st.follow(schedule([0.0, 1.0], [0.2, 0.2], [1.0, 1.0]), 2)
    # (the general model follows schedules too: tests/unit/test_general_schedule.py, also for
    # the refusal of a model without run_schedule)


def test_buffered_samples_give_the_same_curve_whenever_they_arrive():
    """The curve up to final_until() is the curve of the whole trace: a run that integrates
    no further than it does not depend on how many samples have arrived."""
    from sim_core.dynamics.schedule import ScheduleBuffer

    rng = np.random.default_rng(2)
    t = np.cumsum(rng.uniform(0.5, 1.5, 40))
    w = rng.uniform(100, 600, 40)
    tq = rng.uniform(-100, 300, 40)
    whole = OperatingSchedule(tuple(t), tuple(w), tuple(tq))
    buf = ScheduleBuffer()
    for k in range(40):
        assert buf.add(t[k], w[k], tq[k])
        if len(buf) >= 3:
            upto = buf.final_until()
            x = np.linspace(t[0], upto, 200)
            part = buf.schedule()
            assert np.allclose(part.motor_speed(x), whole.motor_speed(x), rtol=1e-12)
            assert np.allclose(part.motor_torque(x), whole.motor_torque(x), rtol=1e-12)
    assert not buf.add(t[5], 1.0, 1.0) and buf.dropped == 1  # out of order: dropped, counted
    buf.discard_before(t[30])
    x = np.linspace(t[30], t[38], 100)
    assert np.allclose(buf.schedule().motor_speed(x), whole.motor_speed(x), rtol=1e-12)
    buf.ended = True
    assert buf.final_until() == t[-1]
