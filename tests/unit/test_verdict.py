"""The motion verdict (sim_core.analysis.verdict) and the 0-1 test on sequences whose class is known."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.analysis.verdict import ExponentEvidence, VerdictFilter, assess_motion, settled_from
from sim_core.analysis.zero_one import zero_one_k


def logistic(r: float, n: int = 500, skip: int = 500, x: float = 0.3) -> np.ndarray:
    out = np.empty(n)
    for i in range(n + skip):
        x = r * x * (1 - x)
        if i >= skip:
            out[i - skip] = x
    return out


def henon(n: int = 500) -> np.ndarray:
    x, y, out = 0.1, 0.1, []
    for i in range(n + 500):
        x, y = 1 - 1.4 * x * x + y, 0.3 * x
        if i >= 500:
            out.append((x, y))
    return np.array(out)


def torus(n: int = 500) -> np.ndarray:
    """Points of a circle map with the golden rotation number on a deformed closed curve."""
    i = np.arange(n)
    rho = 0.5 * (np.sqrt(5) - 1)
    return np.c_[np.cos(2 * np.pi * rho * i) * (1 + 0.2 * np.cos(4 * np.pi * rho * i)), np.sin(2 * np.pi * rho * i)] + 3


CHAOS = ExponentEvidence(0.4, 0.3, 0.5, True)
ZERO = ExponentEvidence(0.001, -0.004, 0.006, True)


# -- the 0-1 test -----------------------------------------------------------------------------
def test_zero_one_separates_chaos_from_regular_motion():
    assert zero_one_k(logistic(4.0)) > 0.9  # lambda = ln 2
    assert zero_one_k(henon()[:, 0]) > 0.9
    assert abs(zero_one_k(logistic(3.83))) < 0.1  # period 3
    assert abs(zero_one_k(torus()[:, 0])) < 0.1
    assert zero_one_k(np.full(100, 2.0)) == 0.0


def test_zero_one_rejects_bad_input():
    with pytest.raises(ValueError, match="at least 40"):
        zero_one_k(np.arange(10.0))
    with pytest.raises(ValueError, match="NaN"):
        zero_one_k(np.r_[np.arange(50.0), np.nan])
    with pytest.raises(ValueError, match="n_c"):
        zero_one_k(np.arange(50.0), n_c=0)


# -- the verdict --------------------------------------------------------------------------------
def test_chaos_needs_the_0_1_test_and_an_agreed_positive_interval():
    v = assess_motion(logistic(4.0), CHAOS)
    assert (v.label, v.motion) == ("chaotic", "chaotic") and v.zero_one_k > 0.9
    assert assess_motion(henon(), CHAOS).label == "chaotic"
    # the estimators disagree, or the interval reaches below the threshold: not trusted
    assert assess_motion(logistic(4.0), ExponentEvidence(0.69, 0.6, 0.75, False)).label == "unknown"
    assert assess_motion(logistic(4.0), ExponentEvidence(0.05, 0.005, 0.1, True)).label == "unknown"
    # without an exponent the 0-1 test alone decides
    assert assess_motion(logistic(4.0)).label == "chaotic"


def test_periodic_from_the_poincare_sequence_relative_to_the_attractors_size():
    v = assess_motion(logistic(3.83))
    assert (v.label, v.period, v.motion) == ("period-3", 3, "periodic")
    # a period-2 orbit with round-off-sized wobble, at a scale of micrometres (SI units)
    P = 1e-6 * np.c_[np.tile([1.0, 2.0], 250), np.tile([3.0, -1.0], 250)]
    P = P * (1 + 1e-9 * np.random.default_rng(0).standard_normal(P.shape))
    assert assess_motion(P, scale=[1e-6, 2e-6]).label == "period-2"
    # the exponent does not overrule an exact repetition
    assert assess_motion(logistic(3.83), CHAOS).label == "period-3"


def test_a_slowly_contracting_orbit_is_converging_not_quasi_periodic():
    # the 0.534 case: a period-1 orbit with a complex pair of multipliers 0.996 exp(+-i 2 pi 0.29)
    i = np.arange(500)
    P = np.c_[1 + 0.3 * 0.996**i * np.cos(2 * np.pi * 0.29 * i), 2 + 0.3 * 0.996**i * np.sin(2 * np.pi * 0.29 * i)]
    v = assess_motion(P, ZERO)
    assert (v.label, v.motion, v.period) == ("converging", "periodic", 1)
    assert v.contraction_per_period == pytest.approx(np.log(0.996), rel=0.1)
    assert v.periods_to_settle > 0
    # the same curve at constant size is a torus
    Pq = np.c_[1 + 0.3 * np.cos(2 * np.pi * 0.2913 * i), 2 + 0.3 * np.sin(2 * np.pi * 0.2913 * i)]
    assert assess_motion(Pq, ZERO).label == "quasi-periodic"


def test_growth_is_transient_and_nan_is_diverged():
    i = np.arange(500)
    P = np.c_[1 + 0.01 * 1.01**i * np.cos(2 * np.pi * 0.29 * i), 2 + 0.01 * 1.01**i * np.sin(2 * np.pi * 0.29 * i)]
    assert assess_motion(P).label == "transient"
    P[-1, 0] = np.nan
    assert assess_motion(P).motion == "diverged"


def test_torus_with_a_positive_exponent_is_not_called_quasi_periodic():
    assert assess_motion(torus(), ZERO).label == "quasi-periodic"
    assert assess_motion(torus(), CHAOS).label == "unknown"


def test_too_few_points_is_unknown_and_bad_arguments_are_named():
    assert assess_motion(logistic(4.0, 30)).label == "unknown"
    for kw, name in (({"rtol": 0.0}, "rtol"), ({"n_max": 0}, "n_max"), ({"k_regular": 0.7}, "k_regular"),
                     ({"scale": [-1.0]}, "scale")):
        with pytest.raises(ValueError, match=name):
            assess_motion(logistic(4.0), **kw)
    with pytest.raises(ValueError, match="interval"):
        ExponentEvidence(1.0, 1.5, 2.0)


def test_settled_from_finds_the_end_of_a_transient():
    P = np.r_[np.linspace(0, 1, 100)[:, None] * [1.0, 2.0], np.tile([1.0, 2.0], (300, 1))]
    assert settled_from(P) == 99  # the last point of the ramp is already on the fixed point
    assert settled_from(logistic(4.0)) == -1


# -- hysteresis ---------------------------------------------------------------------------------
def test_verdict_filter_does_not_chatter_and_follows_a_change():
    per = assess_motion(logistic(3.83))
    cha = assess_motion(logistic(4.0), CHAOS)
    f = VerdictFilter(confirm=2)
    out = [f.update(v) for v in (per, per, cha, per, per, cha, cha, cha)]
    assert out == [("periodic", 3)] * 6 + [("chaotic", 0)] * 2  # one odd window does not flip it
    nan = assess_motion(np.full((100, 2), np.nan))
    assert f.update(nan) == ("diverged", 0)  # at once
    f.reset()
    assert f.update(cha) == ("chaotic", 0)
    with pytest.raises(ValueError, match="confirm"):
        VerdictFilter(0)


def test_the_slow_transient_at_0534_reads_converging_then_period_1():
    """Omega_m = 0.534 (docs/reproduction.md, row 3): a period-1 orbit whose multipliers are a
    complex pair of modulus 0.9964.  After the paper's 800 transient periods (and after 3000) the
    sweep's classifier says "converging", not quasi-periodic; after 9000 periods, period-1."""
    from sim_core.analysis.classify import classify
    from sim_core.analysis.tangent import benettin
    from sim_core.dynamics.models.equilibrium import static_equilibrium
    from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
    from sim_core.dynamics.stroboscopic import StroboscopicMap

    sm = StroboscopicMap(ReducerDynamics(), OperatingPoint(0.534), IntegrationSettings())
    y = static_equilibrium(sm.dyn, sm.op)
    done = 0
    for until, label, period in ((800, "converging", None), (3000, "converging", 1), (9000, "period-1", 1)):
        y = sm.orbit(y, until - done)[-1]
        done = until
        lam = benettin(sm.dyn, sm.op, IntegrationSettings(), periods=300, transient_periods=0, y0=y).per_period
        c = classify(sm.orbit(y, 200), lam)
        assert c.label == label and (period is None or c.period == period), (until, c)
