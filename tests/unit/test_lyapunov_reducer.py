"""Rosenstein (model-free, from the X_sp series) against the tangent-space exponent on the reducer.

Operating points of this model (paper's Table 3 parameters, docs/model.md inertias):
Omega_m = 0.3731 is chaotic (tangent-space MLE about 0.29 per excitation period),
Omega_m = 0.9 a stable period-1 orbit (MLE = ln |mu_max| = -0.060 per period).
"""

import pytest

from sim_core.analysis.lyapunov import rosenstein
from sim_core.analysis.tangent import benettin
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint
from sim_core.dynamics.simulate import simulate

SAMPLES_PER_PERIOD = 20


def both(omega):
    st = IntegrationSettings(transient_periods=1500, record_periods=1500)
    op = OperatingPoint(omega_m=omega)
    tan = benettin(op=op, settings=st, periods=1500)
    r = simulate(op=op, settings=st, decimation=200 // SAMPLES_PER_PERIOD)
    ros = rosenstein(r.X["sp"][:, 0], 1.0 / SAMPLES_PER_PERIOD)  # dt in periods: exponent per period
    return tan.per_period, ros.per_time


def test_chaotic_point_agrees_within_20_percent():
    tan, ros = both(0.3731)
    assert tan > 0.1
    assert ros == pytest.approx(tan, rel=0.20)


def test_periodic_point_is_not_positive():
    tan, ros = both(0.9)
    assert tan < 0
    # "At or below zero" within a stated tolerance of 0.01 per period (3 % of the chaotic value).
    assert ros < 0.01
