"""Scales of the dimensionless model (Eqs. 41-44) and parameter validation."""

import math

import numpy as np
import pytest

from sim_core.dynamics.models.symmetric import symmetric_parameters
from sim_core.dynamics.params import (
    Backlash,
    Inertias,
    IntegrationSettings,
    OperatingPoint,
    ReducerDynamics,
    Shafts,
    StiffnessSeries,
    TransmissionError,
)
from sim_core.dynamics.scaling import scales
from sim_core.mesh.params import PlanetarySet
from sim_core.validate import ParameterError


def test_radii_masses_and_time_scale_by_hand():
    d = ReducerDynamics(sun_planet=StiffnessSeries.constant(3.824e8), planet_ring=StiffnessSeries.constant(7.922e8))
    s = scales(d)
    ca = math.cos(math.radians(20))
    assert s.R_s == pytest.approx(0.060 * ca) and s.R_p == pytest.approx(0.030 * ca)
    assert s.R_c == pytest.approx(0.090 * ca)  # r_c cos(alpha) = r_b,ring - r_b,planet
    ps = PlanetarySet()
    assert s.R_c == pytest.approx(ps.ring.base_radius - ps.planet.base_radius)
    inv = 1 / s.M_s + 1 / s.M_p + 1 / s.M_c
    assert s.M_d == pytest.approx(1 / inv)
    # Eq. 44 as printed: Ms Mce Mp / (Ms Mce + Ms Mp + Mce Mp)
    assert s.M_d == pytest.approx(s.M_s * s.M_c * s.M_p / (s.M_s * s.M_c + s.M_s * s.M_p + s.M_c * s.M_p))
    assert s.omega_d == pytest.approx(math.sqrt(3.824e8 / s.M_d))
    assert s.M_m == pytest.approx(0.03 / s.R_s**2)
    # carrier carries the planets' mass at r_c
    inn = Inertias().resolved(ps)
    assert s.M_c == pytest.approx((0.03 + 3 * inn["planet_mass_kg"] * 0.09**2) / s.R_c**2)
    # mesh frequency -> carrier and motor speed (ring fixed)
    assert s.carrier_speed_rad_s(0.25) == pytest.approx(0.25 * s.omega_d / 96)
    assert s.sun_speed_rad_s(0.25) == pytest.approx(3 * 0.25 * s.omega_d / 96)


def test_state_and_force_round_trip():
    s = scales(ReducerDynamics(sun_planet=StiffnessSeries.constant(4e8)))
    y = np.arange(8.0)
    assert np.allclose(s.state_bar(s.state_si(y)), y)
    assert s.state_si(y)[2] == pytest.approx(2 * 5e-6)
    assert s.state_si(y)[3] == pytest.approx(3 * 5e-6 * s.omega_d)
    assert s.force_n(1.0) == pytest.approx(4e8 * 5e-6)


def test_dimensionless_torques():
    d = ReducerDynamics(sun_planet=StiffnessSeries.constant(3.824e8))
    s = scales(d)
    p = symmetric_parameters(d, OperatingPoint(0.3, 100.0, 300.0))
    assert p[13] == pytest.approx(100 / (s.R_s * 3.824e8 * 5e-6))
    assert p[14] == pytest.approx(300 / (s.R_c * 3.824e8 * 5e-6))
    assert p[16] == 0.3 and p[15] == 3


@pytest.mark.parametrize("make, name", [
    (lambda: OperatingPoint(omega_m=-1), "omega_m"),
    (lambda: Shafts(k_ms_nm_per_rad=0), "k_ms_nm_per_rad"),
    (lambda: Inertias(wheel_kg_m2=-2), "wheel_kg_m2"),
    (lambda: TransmissionError(amplitude=-0.1), "amplitude"),
    (lambda: Backlash(sun_planet=-1), "sun_planet"),
    (lambda: IntegrationSettings(steps_per_period=4), "steps_per_period"),
    (lambda: IntegrationSettings(decimation=3), "decimation"),
    (lambda: StiffnessSeries(1e8, (2e8,), (0.0,)), "amplitudes_n_per_m"),
    (lambda: ReducerDynamics(damping_ratio=2.0), "damping_ratio"),
])
def test_bad_parameters_are_named(make, name):
    with pytest.raises(ParameterError) as e:
        make()
    assert e.value.name == name and "allowed" in str(e.value)


def test_rectangular_wave_mean_and_levels():
    k = StiffnessSeries.rectangular(4e8, contact_ratio=1.6, double_to_single=1.5, n_harmonics=200)
    tau = np.linspace(0, 1, 4001)[:-1]
    v = k.evaluate(tau)
    assert v.mean() == pytest.approx(4e8, rel=1e-9)
    k1 = 4e8 / (1 + 0.5 * 0.6)
    assert np.median(v[(tau > 0.05) & (tau < 0.55)]) == pytest.approx(1.5 * k1, rel=2e-2)  # double zone
    assert np.median(v[(tau > 0.65) & (tau < 0.95)]) == pytest.approx(k1, rel=2e-2)


def test_given_mean_scales_the_tvms_shape():
    d = ReducerDynamics()
    assert d.sun_planet.mean_n_per_m == pytest.approx(3.824e8)
    assert d.planet_ring.mean_n_per_m == pytest.approx(7.922e8)
    assert d.sun_planet.n_harmonics == 10 and max(d.sun_planet.amplitudes_n_per_m) > 0
    k2 = d.sun_planet.scaled(3.612e8)
    assert np.allclose(k2.evaluate(np.r_[0.1, 0.4]) / d.sun_planet.evaluate(np.r_[0.1, 0.4]), 3.612 / 3.824)
