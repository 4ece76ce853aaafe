"""The McFadden-Smith housing transducer (sim_core.monitoring.housing): the window, its Fourier
coefficients, and the sideband structure of Eq. H3 against synthetic mesh forces whose
spectrum is analytic (constant-amplitude sinusoids with given phases)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.monitoring.condition import order_amplitudes
from sim_core.monitoring.housing import (
    HousingSensor,
    housing_line_amplitudes,
    housing_signal,
    transfer_window,
    window_coefficient,
)
from sim_core.validate import ParameterError

ZR, N = 96, 3
M = 4096  # samples per carrier revolution


def _synthetic(lags: np.ndarray, amp: float = 100.0, phase: float = 0.3, harmonic: int = 1,
               revs: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Planet j's force A cos(m Z_r theta - 2 pi m g_j + a) on exact samples of whole revolutions."""
    th = 2 * np.pi * np.arange(revs * M) / M
    F = amp * np.cos(harmonic * ZR * th[:, None] - 2 * np.pi * harmonic * lags[None, :] + phase)
    return th, F


def _orders(a: np.ndarray) -> np.ndarray:
    return order_amplitudes(a)  # a is one revolution (M samples): integer carrier orders


def test_window_shape_and_coefficients() -> None:
    b = 0.7
    assert transfer_window(0.0, b) == pytest.approx(1.0)
    assert transfer_window(b / 2, b) == pytest.approx(0.5)
    assert transfer_window(b * 1.01, b) == 0.0
    assert transfer_window(2 * np.pi + 0.1, b) == pytest.approx(transfer_window(0.1, b))  # wrapped
    d = np.linspace(-np.pi, np.pi, 200001)
    w = transfer_window(d, b)
    for k in (0, 1, 2, 3, 6, 7):  # closed form against the numerical integral
        num = np.trapezoid(w * np.cos(k * d), d) / (2 * np.pi)
        assert window_coefficient(k, b) == pytest.approx(num, abs=1e-6)
    assert window_coefficient(0, np.pi) == pytest.approx(0.5)
    assert window_coefficient(1, np.pi) == pytest.approx(0.25)
    assert window_coefficient(2, np.pi) == pytest.approx(0.0, abs=1e-15)


def test_in_phase_full_window_is_a_pure_mesh_line() -> None:
    """beta = pi: w = (1 + cos d)/2, sum_j cos(theta + 2 pi j/N) = 0, so a = (N/2) F: one line."""
    th, F = _synthetic(np.zeros(N))
    a = housing_signal(F, th, HousingSensor(window_half_width_rad=np.pi))
    np.testing.assert_allclose(a, 1.5 * F[:, 0], atol=1e-9)


@pytest.mark.parametrize("beta", [math.pi / 2, 1.0, math.pi / 3])
@pytest.mark.parametrize("s", [0, 1, 2])
def test_sideband_lines_match_mcfadden_smith(beta: float, s: int) -> None:
    """Lags g_j = s j / N: lines only at orders Z_r + k with k = s mod N, amplitude A |c_k| N."""
    lags = (s * np.arange(N) / N) % 1.0
    th, F = _synthetic(lags)
    sensor = HousingSensor(position_rad=0.4, window_half_width_rad=beta)
    amp = _orders(housing_signal(F, th, sensor))
    want = housing_line_amplitudes(1, ZR, lags, 100.0, beta, range(-12, 13))
    top = max(want.values())
    for q, v in want.items():  # exact up to the mirror term c_{2 Z_r + k} (the window's far tail, ~1e-4)
        assert amp[q] == pytest.approx(v, abs=2e-4 * top)
        k = q - ZR
        if (k - s) % N:
            assert v == pytest.approx(0.0, abs=1e-9)  # the cancellation itself
            assert amp[q] < 2e-4 * top
        else:
            assert v == pytest.approx(100.0 * N * abs(window_coefficient(k, beta)), rel=1e-12)
    # nothing else in the spectrum beyond what Eq. H3 lists (the window's far coefficients are small)
    others = np.delete(amp, list(want))
    assert others.max() < 0.02 * max(want.values())


def test_sequential_phasing_moves_the_dominant_line_off_the_mesh_order() -> None:
    """McFadden and Smith's asymmetry: in phase the mesh order dominates; sequentially phased
    (g_j = j/N) the mesh order cancels and the strongest line is Z_r + 1, with Z_r - 2 next."""
    beta = math.pi / 2
    sensor = HousingSensor(window_half_width_rad=beta)
    th, F = _synthetic(np.zeros(N))
    a0 = _orders(housing_signal(F, th, sensor))
    assert int(np.argmax(a0)) == ZR
    th, F = _synthetic(np.arange(N) / N)
    a1 = _orders(housing_signal(F, th, sensor))
    assert a1[ZR] < 1e-5 * a1.max()
    assert int(np.argmax(a1)) == ZR + 1
    assert a1[ZR - 2] > a1[ZR + 4]
    assert a1[ZR - 1] < 1e-5 * a1.max()  # not a symmetric pair about the mesh order
    # second harmonic: k = 2 mod 3, the strongest line at 2 Z_r - 1
    th, F = _synthetic(np.arange(N) / N, harmonic=2)
    a2 = _orders(housing_signal(F, th, sensor))
    assert int(np.argmax(a2)) == 2 * ZR - 1


def test_geometric_phasing_puts_every_line_on_multiples_of_n() -> None:
    """McFadden and Smith's rule: with the geometric ring-mesh lags g_j = -Z_r j / N (mod 1), the
    lines sit only at carrier orders that are multiples of N, whatever Z_r; Z_r = 97, N = 3: the
    strongest at 96 or 99, none at 97."""
    zr = 97
    lags = (-zr * np.arange(N) / N) % 1.0
    th = 2 * np.pi * np.arange(M) / M
    F = 50.0 * np.cos(zr * th[:, None] - 2 * np.pi * lags[None, :])
    amp = _orders(housing_signal(F, th, HousingSensor(window_half_width_rad=1.2)))
    big = np.flatnonzero(amp > 1e-5 * amp.max())
    assert np.all(big % N == 0)
    assert amp[zr] < 1e-5 * amp.max()
    assert int(np.argmax(amp)) in (96, 99)


def test_noise_is_seeded_and_has_its_rms() -> None:
    th, F = _synthetic(np.zeros(N), revs=4)
    clean = housing_signal(F, th, HousingSensor())
    a = housing_signal(F, th, HousingSensor(noise_rms_n=2.0, seed=7))
    b = housing_signal(F, th, HousingSensor(noise_rms_n=2.0, seed=7))
    np.testing.assert_array_equal(a, b)
    assert np.std(a - clean) == pytest.approx(2.0, rel=0.03)


def test_parameters_are_validated_with_their_names() -> None:
    with pytest.raises(ParameterError, match="window_half_width_rad"):
        HousingSensor(window_half_width_rad=4.0)
    with pytest.raises(ParameterError, match="position_rad"):
        HousingSensor(position_rad=float("nan"))
    with pytest.raises(ParameterError, match="noise_rms_n"):
        HousingSensor(noise_rms_n=-1.0)
    with pytest.raises(ParameterError, match="planet_ring_force_n"):
        housing_signal(np.zeros((10, 3)), np.zeros(9))


def test_identical_in_phase_planets_have_a_sideband_ratio_of_the_window_alone() -> None:
    """a = F(t) W(theta_c) for identical in-phase planets, W = sum_j w(theta_c + 2 pi j/N - phi_s)
    with orders k N only (amplitudes N c_kN): whatever the mesh force's harmonics (any wear
    that acts on every planet alike), the sideband level +-1..N about each mesh harmonic over
    the harmonics is 2 |c_N| / c_0."""
    from sim_core.monitoring.condition import ConditionSettings, indicators

    beta = math.pi / 2
    sensor = HousingSensor(position_rad=0.3, window_half_width_rad=beta)
    cs = ConditionSettings(samples_per_revolution=M, mesh_order=ZR, mesh_harmonics=3, sideband_orders=N)
    want = 2 * abs(window_coefficient(N, beta)) / window_coefficient(0, beta)
    th = 2 * np.pi * np.arange(M) / M
    for amps in ((1.0, 0.0, 0.0), (1.0, 0.4, 0.1), (0.3, 1.0, 0.5)):
        f = 2000.0 + sum(a * 500.0 * np.cos((m + 1) * ZR * th + 0.7 * m) for m, a in enumerate(amps))
        F = np.repeat(f[:, None], N, axis=1)
        assert indicators(housing_signal(F, th, sensor), cs).sideband_ratio == pytest.approx(want, rel=1e-3)
