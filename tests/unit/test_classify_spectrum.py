"""Spectrum amplitudes and motion classification on systems with known answers."""

import math

import numpy as np
import pytest

from sim_core.analysis.classify import classify, detect_period
from sim_core.analysis.lyapunov import SeriesError, rosenstein
from sim_core.analysis.spectrum import spectrum


def logistic(r, n=600, x=0.3, burn=2000):
    out = np.empty(n)
    for i in range(burn + n):
        x = r * x * (1 - x)
        if i >= burn:
            out[i - burn] = x
    return out


def test_spectrum_recovers_amplitudes():
    dt, n = 1e-3, 4000
    t = np.arange(n) * dt
    x = 3.0 + 2.0 * np.sin(2 * np.pi * 50 * t) + 0.5 * np.cos(2 * np.pi * 120 * t)
    s = spectrum(x, dt)
    pk = s.peaks(2)
    assert pk[0][0] == pytest.approx(50.0) and pk[0][1] == pytest.approx(2.0, rel=1e-6)
    assert pk[1][0] == pytest.approx(120.0) and pk[1][1] == pytest.approx(0.5, rel=1e-6)
    assert s.amplitude[0] == pytest.approx(0.0, abs=1e-9)  # detrended
    with pytest.raises(SeriesError, match="dt"):
        spectrum(x, 0.0)


@pytest.mark.parametrize("r,n", [(2.8, 1), (3.2, 2), (3.5, 4), (3.55, 8)])
def test_period_doubling_cascade(r, n):
    assert detect_period(logistic(r))[0] == n
    assert classify(logistic(r)).label == f"period-{n}"


def test_chaos_and_quasi_periodicity():
    x = logistic(4.0, n=5000)
    lam = rosenstein(x, 1.0, dimension=1, delay=1, theiler=5, horizon=10, fit=(0, 3)).per_time
    c = classify(x[:600], lam)
    assert c.label == "chaotic" and c.lyapunov_per_period == pytest.approx(math.log(2), rel=0.05)
    # Irrational rotation on a circle: never repeats, zero exponent.
    k = np.arange(600)
    pts = np.c_[np.cos(2 * np.pi * k * (math.sqrt(5) - 1) / 2), np.sin(2 * np.pi * k * (math.sqrt(5) - 1) / 2)]
    assert classify(pts, 0.0).label == "quasi-periodic"
    assert classify(pts).label == "quasi-periodic"  # no exponent: the 0-1 test tells the torus (K ~ 0)
    assert classify(x[:600]).label == "chaotic"  # ... and chaos (K ~ 1)
    # a negative tangent-space exponent without a period: a stable orbit not reached (or of period > 16)
    assert classify(pts, -0.05).label == "converging"
    # a model-free positive exponent alone does not make a torus chaotic
    assert classify(pts, 0.2, exact=False).label == "unknown"
    assert classify(np.full((600, 2), np.nan)).label == "diverged"


def test_bad_points():
    with pytest.raises(ValueError, match="too few"):
        detect_period(np.zeros(10))
