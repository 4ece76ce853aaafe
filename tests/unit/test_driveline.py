"""The reducer in a vehicle's drive line (sim_core.dynamics.driveline_equations and
sim_core.dynamics.models.driveline; issue #14 item 4).

Physics checks: the steady state is a fixed point of the equations; the limit of a rigid
sidewall and a free contact gives back the paper model's modes and tongue (an independent
formulation: the paper model's analytic Jacobian against central differences of the drive
line's right-hand side); the tyre carries the traction of the rigid-body balance through an
acceleration; the loops hold their references; standstill is a spring, not a singularity.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sim_core.analysis.parametric import floquet_scan
from sim_core.dynamics.driveline_equations import DL_STATE, DriveLine, dl_rhs
from sim_core.dynamics.models import DRIVELINE, DriveLineModel
from sim_core.dynamics.models.symmetric import mean_frequencies
from sim_core.dynamics.params import OperatingPoint, ReducerDynamics, TransmissionError
from sim_core.dynamics.scaling import motor_speed_from_omega_m, scales
from sim_core.dynamics.schedule import OperatingSchedule, rigid_body_balance
from sim_core.dynamics.stepper import Stepper
from sim_core.validate import ParameterError
from sim_core.vehicle.schedule_run import run_schedule

DYN = ReducerDynamics(transmission_error=TransmissionError(amplitude=0.0))
#: the paper's whole wheel on the hub, the belt a negligible ring on a rigid sidewall, no tyre
FREE = DriveLine(hub_inertia_kg_m2=1.2 - 1e-6, belt_inertia_kg_m2=1e-6, sidewall_stiffness_nm_per_rad=1e-9,
                 sidewall_damping_nms_per_rad=0.0, contact_damping_ns_per_m=0.0,
                 slip_stiffness_n=1e-9, motor_control="ideal")


def mean_row(dyn: ReducerDynamics) -> tuple[float, ...]:
    s = dyn.k_ref
    ks, kr = dyn.sun_planet.mean_n_per_m / s, dyn.planet_ring.mean_n_per_m / s
    return (ks, kr, 0.0, 0.0, ks, kr, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("mode", ["ideal", "torque", "speed"])
@pytest.mark.parametrize("omega", [0.0, 0.12, 0.25])
def test_static_state_is_a_fixed_point(mode: str, omega: float) -> None:
    m = DriveLineModel(DriveLine(motor_control=mode))
    op = OperatingPoint(max(omega, 1e-3), 150.0, 450.0)
    y = m.static_state(DYN, op)
    p, d = m.parameters(DYN, op)
    dy = np.array(dl_rhs(tuple(y), mean_row(DYN), tuple(p), tuple(d), op.omega_m))
    # every state at rest but the belt's angle, which runs ahead of the no-slip rotation at the slip speed
    assert np.max(np.abs(dy[:14])) < 1e-9 * max(1.0, np.max(np.abs(y)))
    assert dy[14] == y[10] and (y[10] > 0) == (op.omega_m > 0)
    assert m.state_names(DYN)[8:] == DL_STATE


def test_free_tyre_and_hub_as_whole_wheel_give_the_paper_modes() -> None:
    """Hub = the paper's whole wheel, belt massless and unattached, contact free: the reducer's
    four modes are the paper model's (analytic Jacobian vs central differences of dl_rhs)."""
    w_paper = mean_frequencies(DYN)
    w = DriveLineModel(FREE).natural_frequencies(DYN, 0.2)
    big = w[w > 0.05]
    assert big.size >= 4
    for f in w_paper:
        assert np.min(np.abs(big - f)) < 1e-6 * f


def test_free_drive_line_keeps_the_paper_tongue() -> None:
    """The same limit in the Floquet scan: the lowest mode's tongue at 0.1956-0.1987 (docs/model.md)."""
    om = np.array([0.1940, 0.1970, 0.2000])
    a = floquet_scan(om, DYN, 400)
    b = floquet_scan(om, DYN, 400, model=DriveLineModel(FREE))
    assert list(a.unstable) == [False, True, False]
    for i in range(om.size):  # every multiplier of the paper's is one of the drive line's
        for z in a.multipliers[i]:
            assert np.min(np.abs(b.multipliers[i] - z)) < 1e-5  # (the 1e-6 kg m^2 belt still couples a little)
    np.testing.assert_allclose(b.max_modulus[1], a.max_modulus[1], rtol=1e-6)  # the tongue's; the others: 1
    assert np.all(b.max_modulus[[0, 2]] <= 1.0 + 1e-12)  # the free states' neutral multipliers


def test_default_drive_line_moves_the_lowest_mode_up() -> None:
    """A finding (bench/driveline_tongues.py): at 1.3 kHz the reducer sees the hub, not the
    whole wheel, so its lowest mode rises from 1293 Hz to about 1490 Hz; the belt's modes
    on the sidewall and the contact lie at tens of Hz."""
    wd = scales(DYN).omega_d / (2 * math.pi)
    w = DRIVELINE.natural_frequencies(DYN, 0.15) * wd
    assert 1400 < w[w > 200][0] < 1600
    assert 10 < w[0] < 100
    assert mean_frequencies(DYN)[0] * wd == pytest.approx(1292.6, abs=0.5)


def _tyre_force_n(m: DriveLineModel, st: Stepper) -> float:
    s = st.scales
    u_m = st.y[11] * m.drive_line.rolling_radius_m * s.b_d / s.R_c
    return m.drive_line.slip_spring_n_per_m * u_m


def test_tyre_carries_the_traction_of_the_rigid_body_balance() -> None:
    """Accelerating at constant motor torque, the contact's force settles to
    F_x = (i T_m - J_eq alpha_w) / r_t with J_eq of hub plus belt (within 1 %)."""
    m = DRIVELINE
    dyn = DYN
    w0, w1 = motor_speed_from_omega_m(dyn, 0.12), motor_speed_from_omega_m(dyn, 0.16)
    sch = OperatingSchedule((0.0, 0.5, 1.5, 2.0), (w0, w0, w1, w1), (120.0, 120.0, 120.0, 120.0))
    st = Stepper(dyn, OperatingPoint(0.12, 120.0, 360.0), model=m)
    run_schedule(st, sch, until_s=1.2)
    rb = rigid_body_balance(m.wheel_dynamics(dyn))
    alpha_w = float(sch.motor_acceleration(st.time_s)) / rb.ratio
    want = (rb.ratio * 120.0 - rb.inertia_kg_m2 * alpha_w) / m.drive_line.rolling_radius_m
    assert alpha_w > 1.0  # the check is made while accelerating
    assert _tyre_force_n(m, st) == pytest.approx(want, rel=0.01)


@pytest.mark.parametrize("mode", ["torque", "speed"])
def test_loops_hold_their_reference_at_steady_speed(mode: str) -> None:
    m = DriveLineModel(DriveLine(motor_control=mode))
    op = OperatingPoint(0.15, 100.0, 300.0)
    st = Stepper(DYN, op, model=m)
    st.advance_periods(3000)
    p, _ = st._prm
    one = st.advance(st.settings.steps_per_period, record=True)  # one excitation period, every step
    # the mean over a period: the speed loop also feeds the mesh-frequency ripple of the motor
    # speed back (its P part), so the instantaneous torque carries a ripple
    assert one[:, 12].mean() == pytest.approx(p[13], rel=2e-3)
    y_ss = m.static_state(DYN, op)
    assert one[:, 11].mean() == pytest.approx(y_ss[11], rel=1e-3)  # the tyre carries i T_m


def test_standstill_is_a_spring_and_restarts() -> None:
    """At rest the contact is the spring C_x / sigma (no 1/v singularity): a torque step held
    at standstill settles, and driving off afterwards stays bounded."""
    m = DRIVELINE
    w1 = motor_speed_from_omega_m(DYN, 0.05)
    sch = OperatingSchedule((0.0, 0.3, 0.6, 1.2), (0.0, 0.0, w1, w1), (0.0, 80.0, 80.0, 80.0))
    st = Stepper(DYN, OperatingPoint(0.01, 0.0, 0.0), model=m)
    peaks: list[float] = []
    run_schedule(st, sch, on_chunk=lambda c: peaks.append(c.peak_mesh_deflection_m) and None)
    assert st.time_s == pytest.approx(1.2, abs=st.scales.period_s(0.05))  # the last whole period
    assert np.all(np.isfinite(st.y))
    assert max(peaks) < 20 * DYN.displacement_scale_m


def test_paper_model_is_bit_identical_through_the_loaded_rhs() -> None:
    """sym_rhs is sym_rhs_loaded with the constant torques: the paper model's bits are kept."""
    from sim_core.dynamics.equations import sym_rhs, sym_rhs_loaded
    from sim_core.dynamics.models.symmetric import symmetric_parameters

    p = tuple(symmetric_parameters(DYN, OperatingPoint()))
    y = (0.1, -0.2, 1.3, 0.05, 1.1, -0.01, 0.2, 0.003)
    r = mean_row(DYN)
    a = sym_rhs(y, r, p)
    b = sym_rhs_loaded(y, r, p, p[13], p[14])
    assert a == b[:8]


@pytest.mark.parametrize("field,value", [("hub_inertia_kg_m2", 0.0), ("relaxation_length_m", -1.0),
                                         ("motor_control", "voltage"), ("speed_bandwidth_hz", math.inf),
                                         ("rolling_radius_m", 3.0)])
def test_bad_drive_line_names_the_parameter(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        replace(DriveLine(), **{field: value})


def test_tyre_work_is_fastsims_wheel_energy_over_a_trip() -> None:
    """UDDS from rest to rest (its first stop after 60 s) with the default drive line: the tyre's
    work on the road (sum of F_x v dt over every step) is FASTSim's wheel energy for that wheel
    over the trip within 0.5 % (the rotating parts start and end at rest; the slip and the
    dampers take what is missing)."""
    pytest.importorskip("fastsim")
    from sim_core.vehicle.drive_cycle import DriveCycleSpec, run_drive_cycle

    tr = run_drive_cycle(DriveCycleSpec("zoe", "udds"))
    t = np.asarray(tr.time_s)
    w = np.asarray(tr.motor_speed_rad_s)
    stop = float(t[np.nonzero((t > 60) & (w == 0))[0][0]])
    m = DriveLineModel(replace(DriveLine(), rolling_radius_m=tr.wheel_radius_m))
    dyn = ReducerDynamics()  # the twin's: E = 1.5 b_d
    st = Stepper(dyn, OperatingPoint(0.01, 0.0, 0.0), model=m)
    work: list[tuple[float, float]] = []
    run_schedule(st, tr.schedule(), until_s=stop, on_chunk=lambda c: work.append((c.end_s, c.tyre_work_j)) and None)
    W = np.array([x[1] for x in work])
    fine = np.linspace(0.0, stop, int(stop * 200) + 1)
    s = tr.at(fine)
    p = s.motor_torque_nm * s.motor_speed_rad_s
    drive, regen = np.trapezoid(np.clip(p, 0, None), fine), np.trapezoid(np.clip(p, None, 0), fine)
    assert st.time_s == pytest.approx(stop, abs=1e-3)
    assert regen < 0 < drive
    assert W.sum() == pytest.approx(drive + regen, rel=0.005)  # measured: +0.06 %
    # each sign differs by the rotating parts' energy, stored while accelerating and returned
    # while braking (J_eq = 1.55 kg m^2 at the wheel: 1.9 kJ at 56 km/h); measured -1.2 % / -2.5 %
    stored = W[W > 0].sum() - drive
    assert -0.03 * drive < stored < 0
    assert W[W < 0].sum() - regen == pytest.approx(-stored, rel=0.1)
