"""Periodic orbits, monodromy matrices (Liouville, finite differences) and the tangent-space MLE."""

import math

import numpy as np
import pytest

from sim_core.analysis.floquet import (
    StroboscopicMap,
    find_periodic_orbits,
    liouville_determinant,
    pseudo_fixed_points,
)
from sim_core.analysis.tangent import benettin
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint


@pytest.fixture(scope="module")
def smap_09():
    return StroboscopicMap(op=OperatingPoint(omega_m=0.9))


@pytest.fixture(scope="module")
def orbit_09(smap_09):
    orbs = find_periodic_orbits(smap_09, periods=(1,))
    assert orbs, "no period-1 orbit found at Omega_m = 0.9"
    return orbs[0]


def test_newton_finds_a_true_fixed_point(smap_09, orbit_09):
    y = orbit_09.state
    yp, _ = smap_09(y, 1)
    assert orbit_09.converged and orbit_09.residual < 1e-10
    assert np.linalg.norm(yp - y) < 1e-9 * max(1, np.linalg.norm(y))


def test_monodromy_matches_finite_differences(smap_09, orbit_09):
    y = orbit_09.state
    _, M = smap_09(y, 1)
    eps = 1e-6
    fd = np.empty((8, 8))
    for i in range(8):
        e = np.zeros(8)
        e[i] = eps * max(1.0, abs(y[i]))
        fd[:, i] = (smap_09(y + e, 1)[0] - smap_09(y - e, 1)[0]) / (2 * e[i])
    assert np.allclose(M, fd, rtol=1e-4, atol=1e-6 * np.abs(M).max())


@pytest.mark.parametrize("omega", [0.251, 0.9])
def test_liouville_formula(omega):
    """det M = exp(int tr J dt); RK4's error shrinks with the step."""
    errs = []
    for n in (200, 800):
        sm = StroboscopicMap(op=OperatingPoint(omega_m=omega), settings=IntegrationSettings(steps_per_period=n))
        y = pseudo_fixed_points(sm, period=1, periods=50, count=1)[0]
        _, M = sm(y, 2)
        errs.append(abs(np.linalg.det(M) / liouville_determinant(sm, y, 2) - 1))
    assert errs[0] < 2e-2 and errs[1] < errs[0] / 10


def test_stability_agrees_with_simulation(smap_09, orbit_09):
    """A stable orbit (all |mu| < 1) attracts a perturbed start at the rate of its
    largest multiplier."""
    assert orbit_09.stable
    y = orbit_09.state + 1e-4 * np.linspace(1, 2, 8)
    d0 = np.linalg.norm(y - orbit_09.state)
    d = np.linalg.norm(smap_09.orbit(y, 100)[-1] - orbit_09.state)
    assert d < d0 * orbit_09.max_multiplier ** 100 * 50


def test_unstable_orbit_at_0251_repels():
    sm = StroboscopicMap(op=OperatingPoint(omega_m=0.251))
    orb = find_periodic_orbits(sm, periods=(1,), trace_periods=300, transient=300)[0]
    assert not orb.stable and orb.max_multiplier > 1
    y = orb.state + 1e-8 * np.ones(8)
    traj = sm.orbit(y, 60)
    assert np.linalg.norm(traj[-1] - orb.state) > 1e-4


def test_benettin_equals_log_of_the_largest_multiplier(orbit_09):
    """On an attracting period-1 orbit the tangent-space exponent per period tends to
    ln |mu_max| (independent check of the two tangent computations)."""
    r = benettin(op=OperatingPoint(omega_m=0.9), periods=1500, transient_periods=400)
    assert r.per_period == pytest.approx(math.log(orbit_09.max_multiplier), rel=0.05)
    assert r.per_time == pytest.approx(r.per_period / (2 * math.pi / 0.9))


def test_bad_periods():
    with pytest.raises(ValueError, match="periods"):
        benettin(periods=0)


def test_batched_tangent_exponent_matches_the_single_lane():
    from sim_core.analysis.tangent import benettin_sweep

    st = IntegrationSettings(transient_periods=300)
    lam = benettin_sweep(None, [0.9, 0.9], st, periods=400)
    one = benettin(op=OperatingPoint(omega_m=0.9), settings=st, periods=400, transient_periods=301)
    assert lam[0] == lam[1]
    assert lam[0] == pytest.approx(one.per_period, rel=0.05)
