"""Rosenstein's largest Lyapunov exponent on reference systems with published exponents."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sim_core.analysis.lyapunov import (
    SeriesError,
    embed,
    nearest_neighbours,
    nearest_neighbours_bruteforce,
    rosenstein,
    to_per_period,
)


@pytest.fixture(scope="module")
def lorenz_x():
    def f(t, u, s=10.0, r=28.0, b=8.0 / 3.0):
        x, y, z = u
        return [s * (y - x), x * (r - z) - y, x * y - b * z]

    dt = 0.01
    sol = solve_ivp(f, (0, 350), [1.0, 1.0, 1.0], t_eval=np.arange(0, 350, dt), method="DOP853", rtol=1e-9, atol=1e-9)
    return sol.y[0][5000:], dt


def henon(n, a=1.4, b=0.3):
    x, y, out = 0.1, 0.0, np.empty(n)
    for i in range(n + 1000):
        x, y = 1 - a * x * x + y, b * x
        if i >= 1000:
            out[i - 1000] = x
    return out


def test_lorenz(lorenz_x):
    """Lorenz (10, 28, 8/3): lambda_1 = 0.9056 per unit time (Sprott 2003).  Fit over the
    linear part of the divergence curve, 0.5 to 2.5 time units.  Tolerance 10 %."""
    x, dt = lorenz_x
    r = rosenstein(x, dt, dimension=5, delay=10, theiler=100, horizon=300, fit=(50, 250))
    assert r.per_time == pytest.approx(0.9056, rel=0.10)
    assert r.r2 > 0.98
    assert r.per_sample == pytest.approx(r.per_time * dt)


def test_henon_map():
    """Henon (1.4, 0.3): lambda_1 = 0.419 per iteration.  Tolerance 10 %."""
    r = rosenstein(henon(20000), 1.0, dimension=2, delay=1, theiler=10, horizon=20, fit=(0, 4))
    assert r.per_time == pytest.approx(0.419, rel=0.10)


def test_logistic_map():
    """Logistic map at r = 4: lambda = ln 2 exactly.  Tolerance 3 %."""
    n, q, z = 20000, 0.3, []
    for _ in range(n + 100):
        q = 4 * q * (1 - q)
        z.append(q)
    r = rosenstein(np.array(z[100:]), 1.0, dimension=1, delay=1, theiler=5, horizon=10, fit=(0, 3))
    assert r.per_time == pytest.approx(math.log(2), rel=0.03)


def van_der_pol(t, mu=2.0):
    sol = solve_ivp(lambda _, u: [u[1], mu * (1 - u[0] ** 2) * u[1] - u[0]], (0, t[-1] + 50), [2.0, 0.0],
                    t_eval=t + 50, method="DOP853", rtol=1e-9, atol=1e-9)
    return sol.y[0]


@pytest.mark.parametrize("signal", ["sine", "two_tone", "van_der_pol"])
def test_periodic_and_quasiperiodic_signals_are_not_positive(signal):
    """A limit cycle (van der Pol, mu = 2), a sine and a two-tone quasi-periodic signal."""
    t = np.arange(20000) * 0.05
    x = {"sine": lambda: np.sin(t), "two_tone": lambda: np.sin(t) + 0.5 * np.sin(math.sqrt(5) * t),
         "van_der_pol": lambda: van_der_pol(t)}[signal]()
    r = rosenstein(x, 0.05, dimension=4, delay=8)
    # Chaotic reference above: 0.9 per unit time; a regular signal stays at or below ~0.
    assert r.per_time < 0.02


def test_kdtree_matches_bruteforce():
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.standard_normal(3000))
    Y = embed(x, 3, 2)
    usable = Y.shape[0] - 20
    a = nearest_neighbours(Y, 15, usable)
    b = nearest_neighbours_bruteforce(Y, 15, usable)
    da = np.linalg.norm(Y[:usable] - Y[a], axis=1)
    db = np.linalg.norm(Y[:usable] - Y[b], axis=1)
    assert np.allclose(da, db, rtol=0, atol=1e-12)
    assert np.all(np.abs(a - np.arange(usable)) > 15)


def test_unit_conversion():
    assert to_per_period(0.5, 2 * math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize(
    "x,kw,match",
    [
        (np.ones(1000), {}, "constant"),
        (np.r_[np.sin(np.arange(1000.0)), np.nan], {}, "NaN"),
        (np.sin(np.arange(30.0)), {"dimension": 10, "delay": 5}, "too short"),
        (np.sin(np.arange(300.0) * 0.1), {"dimension": 3, "delay": 2, "theiler": 200}, "too short"),
        (np.sin(np.arange(3000.0) * 0.1), {"fit": (50, 10)}, "fit"),
        (np.sin(np.arange(3000.0) * 0.1), {"dimension": 0}, "dimension"),
        (np.sin(np.arange(3000.0) * 0.1), {"delay": 0}, "delay"),
        (np.sin(np.arange(3000.0) * 0.1), {"dt": -1.0}, "dt"),
        (np.zeros((10, 2)), {}, "one-dimensional"),
        (np.array([]), {}, "empty"),
        (np.sin(np.arange(3000.0) * 0.1), {"horizon": 40, "slope_window": 21}, "slope_window"),
        (np.sin(np.arange(3000.0) * 0.1), {"slope_window": 1}, "slope_window"),
    ],
)
def test_bad_series_are_refused_with_a_reason(x, kw, match):
    with pytest.raises(SeriesError, match=match):
        rosenstein(x, **kw)


def test_slope_window_is_the_local_slope_window_of_both_estimators():
    """A given slope_window replaces the Theiler window as linear_region's local-slope window in
    Rosenstein's and Kantz's estimators (estimate_mle passes it to both); bad values are named."""
    from sim_core.analysis.kantz import kantz
    from sim_core.analysis.lyapunov import linear_region

    x = np.sin(0.3 * np.arange(6000.0)) + 0.5 * np.sin(0.3 * np.sqrt(2) * np.arange(6000.0))
    r = rosenstein(x, horizon=80, slope_window=16)
    assert r.region == linear_region(r.divergence, start=(r.dimension - 1) * r.delay + 1, window=16)
    k = kantz(x, horizon=80, slope_window=16, references=300)
    e = int(np.nanargmin(np.abs(k.slopes - k.per_sample)))
    assert k.regions[e] == linear_region(k.S[e], start=(k.dimension - 1) * k.delay + 1, window=16)
    with pytest.raises(SeriesError, match="slope_window"):
        kantz(x, horizon=80, slope_window=41, references=300)


def test_in_phase_periodic_series_uses_the_clustered_search():
    """A period-20 signal sampled exactly in phase: every state repeats 500 times. The
    clustered search returns neighbours as near as the direct one, outside the window."""
    from sim_core.analysis.lyapunov import _nearest_direct

    k = np.arange(10000)
    x = np.sin(2 * np.pi * k / 20) + 0.3 * np.sin(6 * np.pi * k / 20)
    Y = embed(x, 3, 2)
    usable = Y.shape[0] - 40
    floor = 1e-9
    a = nearest_neighbours(Y, 25, usable, floor)
    b = _nearest_direct(Y[:usable], 25, usable, floor)
    assert np.all(np.abs(a - np.arange(usable)) > 25)
    da = np.linalg.norm(Y[:usable] - Y[a], axis=1)
    db = np.linalg.norm(Y[:usable] - Y[b], axis=1)
    assert np.all(da > floor) and np.allclose(da, db, rtol=1e-9, atol=1e-12)
    r = rosenstein(x, 1.0, dimension=3, delay=2, theiler=25)
    assert r.per_time < 0.02
