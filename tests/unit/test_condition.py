"""Condition indicators (sim_core.monitoring.condition) against closed forms: the TSA's suppression of
what is not synchronous with the carrier, RMS / crest / kurtosis of a sinusoid and of
Gaussian noise, FM0 of a known TSA, FM4 of a localized impulse, NA4 of a Gaussian residual,
the energy and sideband ratios, the DTE, and a short run of the general model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.dynamics.stream import DriveSignals
from sim_core.monitoring.condition import (
    ConditionSettings,
    condition_windows,
    dynamic_transmission_error,
    indicators,
    kurtosis,
    signal_parts,
    synchronous_average,
)
from sim_core.validate import ParameterError

M = 1024
S = ConditionSettings(samples_per_revolution=M, revolutions_per_window=4, mesh_order=96, mesh_harmonics=3,
                      sideband_orders=1, shaft_orders=1)
PHI = 2 * np.pi * np.arange(M) / M


def _revs(R: int, per_rev: int = M) -> np.ndarray:
    return 2 * np.pi * np.arange(R * per_rev + 1) / per_rev


def test_tsa_of_a_synchronous_signal_is_itself_and_cancels_half_orders() -> None:
    th = _revs(6, 12000) + 0.25  # not on the grid: linear interpolation, a revolution boundary inside
    sync = 2.0 * np.cos(5 * th) + np.sin(96 * th)
    half = 3.0 * np.cos(10.5 * th)  # R even: the average of (-1)^r is 0
    tsa = synchronous_average(sync + half, th, M, revolutions=4)
    assert tsa.revolutions == 4
    want = 2.0 * np.cos(5 * PHI) + np.sin(96 * PHI)
    np.testing.assert_allclose(tsa.average, want, atol=2e-3)  # the interpolation error of 96 orders


@pytest.mark.parametrize("R", [1, 4, 16, 64])
def test_tsa_suppresses_noise_by_one_over_sqrt_r(R: int) -> None:
    rng = np.random.default_rng(11 + R)
    th = _revs(R)  # samples on the grid: no interpolation smoothing
    sigma = 1.5
    x = np.cos(96 * th) + rng.normal(0.0, sigma, th.size)
    err = synchronous_average(x, th, M, revolutions=R).average - np.cos(96 * PHI)
    # the std of M samples of N(0, s^2/R) is within ~3/sqrt(2M) = 7 % of s/sqrt(R)
    assert np.std(err) == pytest.approx(sigma / math.sqrt(R), rel=0.07)


def test_sinusoid_rms_crest_kurtosis() -> None:
    y = 3.0 * np.cos(96 * PHI + 0.2) + 10.0
    ind = indicators(y, S)
    assert ind.rms == pytest.approx(3.0 / math.sqrt(2))
    assert ind.crest_factor == pytest.approx(math.sqrt(2), rel=1e-4)
    assert ind.kurtosis == pytest.approx(1.5)
    assert ind.mesh_amplitudes[0] == pytest.approx(3.0)
    assert ind.fm0 == pytest.approx(6.0 / 3.0, rel=1e-4)  # peak-to-peak 2A over A


def test_gaussian_kurtosis_and_na4_normalized_by_itself() -> None:
    rng = np.random.default_rng(3)
    assert kurtosis(rng.normal(size=200000)) == pytest.approx(3.0, abs=0.05)
    g = rng.normal(size=M * 64)
    vals = []
    for w in range(64):  # NA4 of a Gaussian residual normalized by its own variance: 3
        y = np.cos(96 * PHI) + g[w * M:(w + 1) * M]
        vals.append(indicators(y, S).na4)
    assert np.mean(vals) == pytest.approx(3.0, abs=0.1)


def test_fm0_of_a_known_tsa() -> None:
    """y = A1 cos(96 phi) + A2 cos(192 phi): peak-to-peak over A1 + A2 in closed form."""
    a1, a2 = 2.0, 0.5
    y = a1 * np.cos(96 * PHI) + a2 * np.cos(192 * PHI)
    # extrema of a1 cos u + a2 cos 2u: max a1 + a2 (u = 0); min at cos u = -a1/(4 a2) if |.| <= 1, else u = pi
    c = -a1 / (4 * a2)
    lo = a1 * c + a2 * (2 * c * c - 1) if abs(c) <= 1 else -a1 + a2
    ind = indicators(y, S)
    assert ind.fm0 == pytest.approx((a1 + a2 - lo) / (a1 + a2), rel=1e-4)
    assert ind.mesh_amplitudes[:2] == pytest.approx((a1, a2))


def test_fm4_grows_with_a_localized_impulse_and_is_blind_to_the_regular_parts() -> None:
    """A mesh signal with first-order sidebands: the difference signal is empty but for noise
    (FM4 = 3); one tooth's impulse per revolution makes it impulsive (FM4 >> 3), and more so
    the shorter the impulse; the regular components alone leave it at 3."""
    rng = np.random.default_rng(5)
    base = (np.cos(96 * PHI) + 0.3 * np.cos(97 * PHI) + 0.2 * np.cos(95 * PHI + 1.0) + 0.5 * np.cos(192 * PHI)
            + 0.01 * rng.normal(size=M))
    f0 = indicators(base, S).fm4
    assert f0 == pytest.approx(3.0, abs=0.4)
    fm4 = []
    for width in (40, 10, 3):
        pulse = 0.2 * np.exp(-0.5 * ((np.arange(M) - 300) / width) ** 2)
        fm4.append(indicators(base + pulse, S).fm4)
    assert fm4[0] > 1.5 * f0 and fm4[0] < fm4[1] < fm4[2]
    # NA4 trended on the healthy baseline: it grows with the impulse's amplitude (its own
    # kurtosis times (variance / baseline variance)^2, so also with the residual's energy)
    h = indicators(base, S)
    na4 = [h.na4]
    for a in (0.2, 0.5, 1.0):
        w = indicators(base + a * np.exp(-0.5 * ((np.arange(M) - 300) / 10) ** 2), S, h.residual_variance)
        na4.append(w.na4)
        assert w.na4 == pytest.approx(kurtosis(signal_parts(base + a * np.exp(
            -0.5 * ((np.arange(M) - 300) / 10) ** 2), S)["residual"]) * (w.residual_variance / h.residual_variance) ** 2)
    assert np.all(np.diff(na4) > 0) and na4[-1] > 2 * na4[0]


def test_signal_parts_split_the_orders() -> None:
    y = (np.cos(PHI) + np.cos(96 * PHI) + 0.4 * np.cos(97 * PHI) + 0.7 * np.cos(99 * PHI))
    p = signal_parts(y, S)
    np.testing.assert_allclose(p["mesh"], np.cos(96 * PHI), atol=1e-12)
    np.testing.assert_allclose(p["regular"], np.cos(PHI) + np.cos(96 * PHI) + 0.4 * np.cos(97 * PHI), atol=1e-12)
    np.testing.assert_allclose(p["difference"], 0.7 * np.cos(99 * PHI), atol=1e-12)
    np.testing.assert_allclose(p["residual"], 0.4 * np.cos(97 * PHI) + 0.7 * np.cos(99 * PHI), atol=1e-12)
    ind = indicators(y, S)
    assert ind.sideband_ratio == pytest.approx(0.4)  # (0.4 at 97 + 0 at 95) / 1
    reg_rms = math.sqrt((1 + 1 + 0.16) / 2)
    assert ind.energy_ratio == pytest.approx((0.7 / math.sqrt(2)) / reg_rms)


def test_windows_tile_whole_revolutions_with_the_first_as_baseline() -> None:
    per = 800
    th = np.arange(0.1, 2 * np.pi * 13.3, 2 * np.pi / per)  # starts off a boundary
    t = th / (2 * np.pi * 5.0)  # 5 rev/s
    rng = np.random.default_rng(2)
    x = np.cos(96 * th) + 0.1 * rng.normal(size=th.size)
    ws = condition_windows(t, x, th, S)
    assert len(ws) == 3  # 12 whole revolutions after the boundary at 2 pi, 4 per window
    assert ws[0].start_s == pytest.approx(1 / 5.0) and ws[0].end_s == pytest.approx(5 / 5.0)
    assert ws[1].start_s == pytest.approx(ws[0].end_s)
    vb = ws[0].indicators.residual_variance
    assert ws[0].indicators.na4 == pytest.approx(kurtosis(signal_parts(ws[0].tsa.average, S)["residual"]))
    assert ws[2].indicators.na4 == pytest.approx(indicators(ws[2].tsa.average, S, vb).na4)
    ws2 = condition_windows(t, 2 * x, th, S, baseline_residual_variance=vb)  # twice the residual: 16x NA4
    assert ws2[1].indicators.na4 == pytest.approx(16 * ws[1].indicators.na4, rel=1e-9)


def test_dte_is_motor_minus_ratio_times_wheel() -> None:
    t = np.linspace(0, 1, 11)
    sig = DriveSignals(t, 3.0 * t + 1e-4 * np.sin(t), np.zeros(11), t, np.ones(11), np.zeros(11))
    np.testing.assert_allclose(dynamic_transmission_error(sig, 3.0), 1e-4 * np.sin(t), atol=1e-15)
    with pytest.raises(ParameterError, match="ratio"):
        dynamic_transmission_error(sig, 0.0)


def test_settings_are_validated_with_their_names() -> None:
    with pytest.raises(ParameterError, match="samples_per_revolution"):
        ConditionSettings(samples_per_revolution=256, mesh_harmonics=3)  # 3 x 96 + 1 > 128
    with pytest.raises(ParameterError, match="revolutions_per_window"):
        ConditionSettings(revolutions_per_window=0)
    with pytest.raises(ParameterError, match="carrier_angle_rad"):
        synchronous_average(np.zeros(5), np.array([0.0, 1.0, 1.0, 2.0, 3.0]))
    with pytest.raises(ParameterError, match="carrier_angle_rad"):
        synchronous_average(np.zeros(5), np.linspace(0.1, 3.0, 5))  # not one whole revolution


@pytest.mark.parametrize("sequential", [False, True])
def test_twin_housing_tsa_has_the_mcfadden_smith_orders(sequential: bool) -> None:
    """The general model (N = 3, Z_r = 96, period-1 at Omega_m = 0.16): identical planets in
    phase give housing orders m Z_r + k only with k = 0 mod 3; lagging j/3 mesh cycles, only
    k = m mod 3 (Eq. H3), and the DTE loses its first two mesh harmonics (the planets'
    torque fluctuations cancel but for every third harmonic)."""
    from dataclasses import replace

    from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, PlanetMesh, ReducerDynamics
    from sim_core.dynamics.stepper import Stepper
    from sim_core.monitoring.condition import order_amplitudes
    from sim_core.monitoring.housing import HousingSensor, housing_signal

    planets = tuple(PlanetMesh(phase_cycles=j / 3) for j in range(3)) if sequential else ()
    st = Stepper(replace(ReducerDynamics(), planets=planets), OperatingPoint(omega_m=0.16), IntegrationSettings(),
                 model="general")
    st.advance_periods(400, decimation=4)
    c = st.advance_periods(2 * 96 + 1, decimation=4)
    assert c.signals is not None
    th = c.signals.wheel_angle_rad
    a = housing_signal(c.planet_ring_force_n, th, HousingSensor(window_half_width_rad=np.pi / 2))
    amp = order_amplitudes(synchronous_average(a, th, 2048).average)
    s = 1 if sequential else 0
    for m in (1, 2):
        near = {k: amp[m * 96 + k] for k in range(-6, 7)}
        allowed = [v for k, v in near.items() if (k - m * s) % 3 == 0]
        banned = [v for k, v in near.items() if (k - m * s) % 3]
        assert max(banned) < 1e-3 * max(allowed)
        assert max(near, key=lambda k: near[k]) == (0 if not sequential else (1 if m == 1 else -1))
    d = order_amplitudes(synchronous_average(dynamic_transmission_error(c.signals, 3.0), th, 2048).average)
    if sequential:  # the sum of three torques lagging 1/3 cycle: the 3rd mesh harmonic leads
        assert int(np.argmax(d)) == 288 and d[288] > 10 * max(d[96], d[192])
    else:
        assert int(np.argmax(d)) == 96


def test_twin_sideband_level_moves_with_one_worn_planet_only() -> None:
    """The finding of docs/condition.md on the general model at Omega_m 0.16 (period-1): the
    housing's sideband level stays the window's 2 |c_3| / c_0 when every planet wears alike
    (Archard 2e12, symmetric coupling) and rises when only planet 0 is worn (1.70x in the
    bench); the DTE shows no sideband either way (a torsional coordinate)."""
    from dataclasses import replace

    from sim_core.dynamics.coupling import dynamics_at_wear
    from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, PlanetMesh, ReducerDynamics
    from sim_core.dynamics.stepper import Stepper
    from sim_core.mesh.params import WearParams
    from sim_core.mesh.wear import simulate_wear
    from sim_core.monitoring.housing import HousingSensor, housing_signal, window_coefficient

    base = ReducerDynamics()
    state = simulate_wear(base.pset, [2e12], WearParams(coefficient_m2_per_n=1.3e-21, sun_torque_nm=1000.0 / 3.0,
                                                        n_blocks=1))[-1]
    worn = dynamics_at_wear(base, state)
    one = replace(base, planets=(PlanetMesh(sun_planet=worn.sun_planet, planet_ring=worn.planet_ring,
                                            backlash_sun=worn.backlash.sun_planet,
                                            backlash_ring=worn.backlash.planet_ring), PlanetMesh(), PlanetMesh()),
                  reference_stiffness_n_per_m=base.k_ref)
    cs = ConditionSettings(samples_per_revolution=2048, revolutions_per_window=2, sideband_orders=3)
    beta = np.pi / 2
    sb = {}
    for name, dyn in (("healthy", base), ("uniform", worn), ("one", one)):
        st = Stepper(dyn, OperatingPoint(omega_m=0.16), IntegrationSettings(), model="general")
        st.advance_periods(8 * 96 - 1, decimation=4)  # a period before a revolution boundary
        c = st.advance_periods(2 * 96 + 1, decimation=4)
        assert c.signals is not None
        th = c.signals.wheel_angle_rad
        a = housing_signal(c.planet_ring_force_n, th, HousingSensor(window_half_width_rad=beta))
        sb[name] = condition_windows(c.signals.t_s, a, th, cs)[0].indicators.sideband_ratio
        dte = condition_windows(c.signals.t_s, dynamic_transmission_error(c.signals, 3.0), th, cs)[0]
        assert dte.indicators.sideband_ratio < 1e-8
    window = 2 * abs(window_coefficient(3, beta)) / window_coefficient(0, beta)
    assert sb["healthy"] == pytest.approx(window, rel=1e-4)
    assert sb["uniform"] == pytest.approx(window, rel=1e-4)
    assert sb["one"] > 1.5 * window
