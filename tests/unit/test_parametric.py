"""Parametric instability of the linear time-varying system (sim_core.analysis.parametric)."""

import math

import numpy as np
import pytest

from sim_core.analysis.parametric import floquet_scan, instability_tongues
from sim_core.dynamics.models.base import linear_system
from sim_core.dynamics.models.symmetric import jacobian_table, mean_frequencies
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint
from sim_core.dynamics.stroboscopic import StroboscopicMap
from sim_core.validate import ParameterError


@pytest.fixture(scope="module")
def tongues():
    # coarse 0.01 grid: the narrow tongue 0.1956-0.1987 has no coarse point inside it
    return instability_tongues(np.round(np.arange(0.15, 0.4501, 0.01), 10))


def _near(res, omega):
    hits = [t for t in res.tongues if t.lower <= omega <= t.upper]
    assert len(hits) == 1, f"no tongue (or several) around Omega_m = {omega}: {res.tongues}"
    return hits[0]


def test_narrow_tongue_between_coarse_points_is_found(tongues):
    coarse = tongues.coarse
    assert not np.any(coarse.unstable[(coarse.omega_m > 0.185) & (coarse.omega_m < 0.205)])
    t = _near(tongues, 0.197)
    assert t.lower == pytest.approx(0.1956, abs=2e-4) and t.upper == pytest.approx(0.1987, abs=2e-4)
    assert t.peak_omega_m == pytest.approx(0.1972, abs=2e-4)
    assert t.peak_modulus == pytest.approx(1.014, abs=2e-3)
    assert t.kind.startswith("period-1")  # lambda > 1: u = 2, Omega_m = w_1


def test_principal_tongue(tongues):
    t = _near(tongues, 0.395)
    assert t.lower == pytest.approx(0.3816, abs=5e-4) and t.upper == pytest.approx(0.4079, abs=5e-4)
    assert t.peak_modulus == pytest.approx(1.078, abs=3e-3)
    assert t.kind.startswith("period-2")  # lambda < -1: Omega_m = 2 w_1
    assert len(tongues.tongues) == 2


def test_edges_are_unit_modulus(tongues):
    t = _near(tongues, 0.197)
    m = floquet_scan([t.lower - 1e-5, t.lower + 1e-5, t.upper - 1e-5, t.upper + 1e-5]).max_modulus
    assert m[0] < 1 < m[1] and m[2] > 1 > m[3]


@pytest.mark.parametrize("omega", [0.1, 0.25, 0.3, 0.534, 1.0, 2.0])
def test_outside_the_tongues_every_multiplier_is_inside_the_unit_circle(omega):
    s = floquet_scan([omega])
    assert np.all(np.abs(s.multipliers) < 1.0)


@pytest.mark.parametrize("omega", [0.4, 1.0, 2.0])
def test_liouville(omega):
    """det M = exp(tr J T_ex): tr J is the constant sum of the damping terms."""
    s = floquet_scan([omega])
    tr = float(np.trace(jacobian_table(None, 400)[0]))
    assert s.liouville[0] == pytest.approx(math.exp(tr * 2 * math.pi / omega), rel=1e-12)
    assert s.det[0] == pytest.approx(s.liouville[0], rel=1e-4)


def test_equals_sym_monodromy_of_the_model_without_backlash():
    """The linear kernel is the RK4 map's derivative of the full model with b = 0, E = 0."""
    om = 0.1972
    smap = StroboscopicMap(linear_system(), OperatingPoint(omega_m=om), IntegrationSettings(steps_per_period=400))
    y = np.array([0.2, 0.0, 1.0, 0.0, 0.5, 0.0, 0.2, 0.0])
    _, M = smap(y, 1)
    s = floquet_scan([om])
    ev = np.sort_complex(np.linalg.eigvals(M))
    assert np.allclose(ev, np.sort_complex(s.multipliers[0]), rtol=1e-9, atol=1e-12)
    assert np.abs(ev).max() == pytest.approx(1.014, abs=2e-3)


def test_mean_frequencies():
    w = mean_frequencies()
    assert w == pytest.approx([0.1996, 1.1849, 1.5379, 1.9850], abs=2e-4)


@pytest.mark.parametrize("kw", [{"omega_m": []}, {"omega_m": [0.2, -1.0]}, {"omega_m": [0.2, np.nan]},
                                {"omega_m": [0.2], "steps_per_period": 4}])
def test_floquet_scan_validates(kw):
    with pytest.raises(ParameterError):
        floquet_scan(**kw)


@pytest.mark.parametrize("kw", [{"refine_step": 0.02}, {"refine_step": 0.0}, {"near": 1.5}, {"orders": -1},
                                {"window": 1.0}, {"edge_tol": 1.0}])
def test_instability_tongues_validates(kw):
    with pytest.raises(ParameterError):
        instability_tongues([0.1, 0.11, 0.12], **kw)
    with pytest.raises(ParameterError):
        instability_tongues([0.1, 0.11])
