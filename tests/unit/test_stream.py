"""The streaming chunk (Stepper.advance_periods): independent of how a run is cut into
chunks, times from integer step counts, the same numbers as simulate()."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
from sim_core.dynamics.simulate import simulate
from sim_core.dynamics.stepper import Stepper
from sim_core.validate import ParameterError

FIELDS = ("t_s", "sun_planet_m", "sun_planet_m_s", "planet_ring_m", "planet_ring_m_s", "shaft_rad", "shaft_rad_s")


def _cat(chunks, part, name):
    return np.concatenate([getattr(getattr(c, part), name) if part else getattr(c, name) for c in chunks])


@pytest.mark.parametrize("model", ["symmetric", "general"])
def test_chunked_equals_whole_bit_for_bit(model):
    """Chaotic point (Omega_m 0.3731): one ulp would grow to O(1), so equality is the test."""
    d, op = ReducerDynamics(), OperatingPoint(0.3731)
    a, b = Stepper(d, op, model=model), Stepper(d, op, model=model)
    ca = [a.advance_periods(n, 7) for n in (1, 3, 5, 2, 13)]
    cb = [b.advance_periods(24, 7)]
    for f in FIELDS:
        assert np.array_equal(_cat(ca, "samples", f), _cat(cb, "samples", f)), f
        assert np.array_equal(_cat(ca, "poincare", f), _cat(cb, "poincare", f)), f
    for f in ("sun_planet_force_n", "planet_ring_force_n", "sun_planet_stiffness_n_per_m", "step_index",
              "poincare_period_index"):
        assert np.array_equal(_cat(ca, None, f), _cat(cb, None, f)), f
    assert np.array_equal(a.y, b.y) and a.periods_total == b.periods_total == 24
    assert ca[-1].end_s == cb[0].end_s == a.time_s


def test_chunk_matches_simulate_in_si_units():
    d, op = ReducerDynamics(), OperatingPoint(0.215)
    r = simulate(d, op, periods=6, transient_periods=0)
    c = Stepper(d, op).advance_periods(6, 1)
    bd = d.displacement_scale_m
    n = c.samples.t_s.size
    assert np.array_equal(c.samples.t_s, r.t_s[:n])
    assert np.array_equal(c.samples.sun_planet_m, r.X["sp"][:n] * bd)
    assert np.array_equal(c.sun_planet_force_n, r.forces_n["sp"][:n])
    # Shaft twists are the shaft coordinates over their radii: the motor shaft at R_s.
    sc = Stepper(d, op).scales
    assert np.allclose(c.samples.shaft_rad[:, 0], r.state[:n, 0] * bd / sc.R_s, rtol=1e-15, atol=0)


def test_times_and_indices_come_from_integer_counts():
    d, op = ReducerDynamics(), OperatingPoint(0.215)
    st = Stepper(d, op)
    st.advance(57)  # off phase 0: the chunk first completes the period
    c = st.advance_periods(3, 11)
    n = st.settings.steps_per_period
    h = st.h
    assert c.periods == 3 and st.periods_total == 3 and st.k == 0
    assert np.all(c.step_index % 11 == 0)
    assert np.array_equal(c.samples.t_s, c.step_index * h / st.scales.omega_d)
    assert np.array_equal(c.poincare_period_index, [1, 2, 3])
    assert np.array_equal(c.poincare.t_s, np.arange(1, 4) * n * h / st.scales.omega_d)


def test_mean_load_of_a_periodic_orbit_is_the_static_share():
    """Over whole periods of the steady period-1 orbit the dynamic part averages out: the
    mean sun-planet force is the static load share T_s / (N r_b,s) (the wear node's input)."""
    from sim_core.mesh.wear import nominal_mesh_load

    d, op = ReducerDynamics(), OperatingPoint(0.215)
    st = Stepper(d, op)
    st.advance_periods(1500, 50)  # the transient from the static equilibrium
    c = st.advance_periods(200, 50)
    share = nominal_mesh_load(d.pset, op.motor_torque_nm)
    assert abs(c.mean_sun_planet_force_n / share - 1) < 5e-3
    assert abs(c.mean_planet_ring_force_n / share - 1) < 5e-3


def test_speed_change_starts_a_new_time_segment():
    d = ReducerDynamics()
    st = Stepper(d, OperatingPoint(0.215))
    c1 = st.advance_periods(2, 5)
    st.set_operating_point(OperatingPoint(0.25))
    c2 = st.advance_periods(2, 5)
    T1, T2 = 1 / c1.mesh_frequency_hz, 1 / c2.mesh_frequency_hz
    assert c2.start_s == pytest.approx(2 * T1, rel=1e-14)
    assert c2.end_s == pytest.approx(2 * T1 + 2 * T2, rel=1e-14)
    assert np.all(np.diff(np.concatenate([c1.samples.t_s, c2.samples.t_s])) > 0)


def test_bad_arguments_name_the_parameter():
    st = Stepper()
    with pytest.raises(ParameterError, match="periods"):
        st.advance_periods(0)
    with pytest.raises(ParameterError, match="decimation"):
        st.advance_periods(1, 0)
