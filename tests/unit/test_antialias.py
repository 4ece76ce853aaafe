"""The anti-aliasing filter of the housing channel (sim_core.monitoring.antialias, Eq. AA1-AA2): the
partial fractions against scipy's Butterworth, the exact step against the steady-state
response H(i w) on a non-uniform grid, chunking, and what it does to a tone that would fold."""

import numpy as np
import pytest

from sim_core.monitoring.antialias import AntiAlias, AntiAliasState, butterworth_modes, gain
from sim_core.monitoring.housing import HousingSensor
from sim_core.monitoring.sensors import SensorSpec
from sim_core.validate import ParameterError


@pytest.mark.parametrize("order", [1, 2, 5, 8])
def test_partial_fractions_are_scipys_butterworth(order) -> None:
    from scipy.signal import butter, freqs

    fc = 3906.25
    b, a = butter(order, 2 * np.pi * fc, analog=True)
    f = np.array([0.0, 100.0, fc, 2 * fc, 6000.0, 20000.0])
    _, want = freqs(b, a, worN=2 * np.pi * f)
    np.testing.assert_allclose(gain(f, order, fc), want, rtol=1e-9, atol=1e-12)
    assert abs(gain(fc, order, fc)[0]) == pytest.approx(2 ** -0.5, rel=1e-12)  # -3 dB at the cutoff
    p, r = butterworth_modes(order, fc)
    assert np.all(p.real < 0) and np.sum(-r / p).real == pytest.approx(1.0, rel=1e-12)  # stable, unit DC gain


@pytest.mark.parametrize("order", [3, 8])
def test_steady_state_is_h_of_i_omega_on_a_non_uniform_grid(order) -> None:
    """A 1.5 kHz tone on a jittered 1 MHz grid: after the transient, the output is
    |H| cos(w t + arg H) (the input's piecewise-linear hold is exact to (w h)^2 / 8 ~ 1e-5)."""
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.5e-6, 1.5e-6, 60000))
    f, fc = 1500.0, 2000.0
    u = np.cos(2 * np.pi * f * t)
    y = AntiAliasState(AntiAlias(fc, order)).apply(t, u)
    H = gain(f, order, fc)[0]
    late = t > 0.03
    np.testing.assert_allclose(y[late], np.abs(H) * np.cos(2 * np.pi * f * t[late] + np.angle(H)), atol=3e-5)
    tu = np.arange(60000) * 1e-6  # a uniform grid: the step's coefficients reused, the same answer
    yu = AntiAliasState(AntiAlias(fc, order)).apply(tu, np.cos(2 * np.pi * f * tu))
    np.testing.assert_allclose(yu[tu > 0.03], np.abs(H) * np.cos(2 * np.pi * f * tu[tu > 0.03] + np.angle(H)),
                               atol=3e-5)


def test_chunks_change_nothing_and_a_repeated_sample_is_not_a_step() -> None:
    t = np.arange(0, 0.05, 1.7e-5)
    u = np.sin(2 * np.pi * 900 * t) + 0.3 * np.sin(2 * np.pi * 7300 * t) + 5.0
    whole = AntiAliasState(AntiAlias(3000.0, 6)).apply(t, u)
    st = AntiAliasState(AntiAlias(3000.0, 6))
    parts = [st.apply(t[a:b], u[a:b]) for a, b in ((0, 700), (699, 1800), (1800, t.size))]  # one sample repeated
    np.testing.assert_array_equal(np.concatenate([parts[0], parts[1][1:], parts[2]]), whole)
    assert whole[0] == pytest.approx(u[0], rel=1e-12)  # starts at its steady state: no transient
    np.testing.assert_array_equal(AntiAliasState(AntiAlias(3000.0, 0)).apply(t, u), u)  # order 0: none


def test_a_tone_above_nyquist_is_attenuated_as_h_says_instead_of_folding() -> None:
    """7.5 kHz read at 10 kHz folds to 2.5 kHz at full amplitude without the filter; through
    the default filter (order 8 at 10 kHz / 2.56) by |H(7.5 kHz)| = 0.0052."""
    t = np.arange(0, 0.2, 1e-6)
    u = np.cos(2 * np.pi * 7500.0 * t)
    fc = 10000.0 / 2.56
    y = AntiAliasState(AntiAlias(fc, 8)).apply(t, u)
    ts = np.arange(0.05, 0.2, 1e-4)
    folded = np.interp(ts, t, u)
    read = np.interp(ts, t, y)
    assert np.std(folded) * np.sqrt(2) == pytest.approx(1.0, rel=1e-3)
    assert np.std(read) * np.sqrt(2) == pytest.approx(abs(gain(7500.0, 8, fc)[0]), rel=2e-2)
    assert abs(gain(10000.0 - fc, 8, fc)[0]) < 10 ** (-30 / 20)  # 31 dB where folding reaches the passband


@pytest.mark.parametrize("make, name", [(lambda: HousingSensor(anti_alias_order=13), "anti_alias_order"),
                                        (lambda: HousingSensor(anti_alias_hz=-1.0), "anti_alias_hz"),
                                        (lambda: SensorSpec(housing=HousingSensor(anti_alias_hz=5000.0)),
                                         "anti_alias_hz"),
                                        (lambda: AntiAlias(float("nan")), "anti_alias_hz")])
def test_bad_filter_values_name_the_parameter(make, name) -> None:
    with pytest.raises(ParameterError, match=name):
        make()
    SensorSpec(housing=HousingSensor(anti_alias_hz=5000.0, anti_alias_order=0))  # no filter: any cutoff


def test_a_chunk_ending_on_a_repeated_time_with_another_value_changes_nothing() -> None:
    """The state remembers the last sample it took, not the last one handed over: a repeated
    time (not a step) at the end of a chunk does not move the next step's start."""
    t = np.array([0, 1, 2, 2, 3, 4, 5]) * 1e-4
    u = np.array([0.0, 1.0, 2.0, 7.0, 3.0, 4.0, 4.5])
    whole = AntiAliasState(AntiAlias(1000.0, 4)).apply(t, u)
    st = AntiAliasState(AntiAlias(1000.0, 4))
    parts = np.concatenate([st.apply(t[:4], u[:4]), st.apply(t[4:], u[4:])])
    np.testing.assert_array_equal(parts, whole)


def test_the_step_coefficients_are_reused_late_in_a_long_run() -> None:
    """A uniform grid at 1000 s: the rounding of t makes the steps differ by a few ulp of t
    (1e-8 of the step); the reuse tolerance covers that, and the answer is the exact one's
    within 2e-8 of the signal (a coefficient off by dh/h ~ 1e-8)."""
    t = 1000.0 + np.arange(6400) * 1.5625e-5
    u = np.sin(2 * np.pi * 1392.0 * t)
    fast = AntiAliasState(AntiAlias(3906.25, 8))
    y = fast.apply(t, u)
    from sim_core.monitoring import antialias

    exact = AntiAliasState(AntiAlias(3906.25, 8))
    exact._z = -exact._r * u[0] / exact._p
    exact._last[:] = t[0], u[0]
    y_exact = np.empty_like(u)
    y_exact[0] = u[0]
    for i in range(1, t.size):  # one step per call, the coefficients recomputed each time
        exact._h_co[0] = -1.0
        y_exact[i] = antialias._foh_run(t[i:i + 1], u[i:i + 1], exact._p, exact._r, exact._w, exact._z, exact._co,
                                        exact._h_co, exact._last)[0]
    np.testing.assert_allclose(y, y_exact, rtol=0, atol=2e-8)


@pytest.mark.parametrize("t, u, what", [(np.arange(3.0), np.arange(2.0), "t_s/u"),
                                        (np.arange(3.0), np.array([0.0, np.nan, 1.0]), "t_s/u"),
                                        (np.array([0.0, 2.0, 1.0]), np.zeros(3), "t_s")])
def test_bad_samples_name_the_parameter(t, u, what) -> None:
    with pytest.raises(ParameterError, match=what):
        AntiAliasState(AntiAlias(1000.0, 4)).apply(t * 1e-4, u)


def test_times_going_back_across_calls_are_refused() -> None:
    st = AntiAliasState(AntiAlias(1000.0, 4))
    st.apply(np.array([0.0, 1e-4, 2e-4]), np.zeros(3))
    with pytest.raises(ParameterError, match="non-decreasing times"):
        st.apply(np.array([1.5e-4, 3e-4]), np.zeros(2))
