"""The observer's load-sharing check (sim_core.monitoring.observer_checks; docs/observer.md, "Unequal wear
over the planets"): a knee in D(T) inside the fitted torque range.

* a synthetic hysteresis whose wind-up stiffens beyond 15 N m (a planet joining) is flagged
  "unequal", with the knee's torque and the advice of a larger amplitude;
* a linear one with correlated noise (20 ms) on D and white noise on the torque: the check's
  one-sided test at 1 % fires within a binomial band over 100 trials, and its p-values at 10 %
  are calibrated too (the half-cycle-clustered standard error of the observer);
* the general model with one planet worn to 2e12 cycles (it engages at 160 N m) under a 240 N m
  test and a 16-bit resolver: flagged; the same plant with equal planets: not.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import lfilter

from sim_core.monitoring.observer import ObserverSettings, WearEstimate, estimate_wear
from sim_core.monitoring.sensors import SensorSamples


def hysteresis(seed: int, knee_nm: float | None = None, drop: float = 0.3, fs: float = 2000.0,
               cycles: int = 8) -> SensorSamples:
    """The default test's shape (0.5 s at rest, ``cycles`` of 20 N m at 0.5 Hz); D = 0.01 + c T
    + L/2 sgn T with c = 4e-4 rad/N m, beyond ``knee_nm`` the slope ``drop`` lower on both flanks;
    AR(1) noise on D (3e-5 rad rms, 20 ms), 0.1 N m white noise on the torque."""
    rng = np.random.default_rng(seed)
    t = np.arange(int((0.5 + 2 * cycles) * fs)) / fs
    T = 20 * np.sin(2 * math.pi * 0.5 * (t - 0.5)) * (t >= 0.5)
    D = 0.01 + 4e-4 * T + 0.5 * 3.5e-4 * np.sign(T)
    if knee_nm is not None:
        D -= drop * 4e-4 * np.sign(T) * np.clip(np.abs(T) - knee_nm, 0, None)
    a = math.exp(-1 / (fs * 0.02))
    D = D + 3e-5 * lfilter([math.sqrt(1 - a * a)], [1, -a], rng.standard_normal(t.size))
    z = np.zeros(t.size)
    return SensorSamples(t, D, z, z, z, T + 0.1 * rng.standard_normal(t.size))


def test_defaults_keep_old_constructors() -> None:
    n = math.nan
    e = WearEstimate(False, "x", n, n, (n, n), 0, n, (n, n), n, n, 0, 0.9)
    d = e.as_dict()
    assert e.load_sharing == "unknown" and d["load_sharing"] == "unknown" and d["stiffening"] is None


def test_a_knee_is_flagged() -> None:
    est = estimate_wear(hysteresis(1, knee_nm=15.0))
    assert est.observable and est.load_sharing == "unequal"
    assert est.stiffening > 0.1 and est.stiffening_p < 1e-3
    assert est.knee_torque_nm == pytest.approx(15.0, abs=1.5)
    assert re.search(r"amplitude of at least 3[01] N m", est.advice), est.advice
    assert est.as_dict()["load_sharing"] == "unequal"


def test_a_linear_wind_up_is_not_flagged_beyond_the_binomial_band() -> None:
    ests = [estimate_wear(hysteresis(1000 + s)) for s in range(100)]
    p = np.array([e.stiffening_p for e in ests])
    assert all(e.load_sharing in ("linear", "unknown") or e.stiffening_p < 0.01 for e in ests)
    # one-sided 1 %: 1 expected in 100, P(X >= 5) = 0.3 %
    assert sum(e.load_sharing == "unequal" for e in ests) <= 4
    # and the test is not blind: p < 0.1 in 10 +- 3 of 100 (P(X <= 3 or X >= 19) < 1 %)
    assert 3 < int(np.sum(p < 0.1)) < 19
    # this synthetic wind-up resolves small knees: most verdicts are "linear"
    assert sum(e.load_sharing == "linear" for e in ests) >= 90


def test_settings_of_the_check_are_checked() -> None:
    from sim_core.validate import ParameterError

    with pytest.raises(ParameterError, match="stiffening_alpha"):
        ObserverSettings(stiffening_alpha=0.0)
    with pytest.raises(ParameterError, match="min_stiffening"):
        ObserverSettings(min_stiffening=2.0)


def _general(cycles: list[float]):  # noqa: ANN202
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from observer_unequal_wear import planet_at

    from sim_core.dynamics.params import ReducerDynamics

    base = ReducerDynamics()
    cache: dict = {}
    return replace(base, planets=tuple(cache.setdefault(x, planet_at(base, x)) for x in cycles))


@pytest.mark.parametrize("cycles,verdicts", [([2e12, 0.0, 0.0], ("unequal",)), ([2e12] * 3, ("linear", "unknown"))])
def test_general_model_one_worn_planet_under_a_large_test(cycles, verdicts) -> None:
    from sim_core.dynamics.models import GENERAL
    from sim_core.monitoring.active_reversal import ReversalTest, run_reversal_test
    from sim_core.monitoring.sensors import ResolverSpec, SensorSpec

    S = run_reversal_test(_general(cycles), GENERAL, ReversalTest(amplitude_nm=240.0, cycles=5),
                          SensorSpec(seed=3, resolver=ResolverSpec(bits=16)))
    est = estimate_wear(S)
    assert est.observable and est.load_sharing in verdicts, est.advice
    if verdicts == ("unequal",):
        assert 140 < est.knee_torque_nm < 200 and est.stiffening > 0.2


def test_the_cli_prints_the_check(tmp_path) -> None:
    import json
    import subprocess
    import sys

    from sim_core.monitoring.observer import samples_to_csv

    p = tmp_path / "signals.csv"
    samples_to_csv(hysteresis(2, knee_nm=15.0, fs=1000.0), str(p))
    cmd = [sys.executable, "-m", "sim_core.cli", "estimate-wear", "--signals", str(p)]
    r = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["load_sharing"] == "unequal" and out["stiffening"] > 0.1 and "amplitude" in out["advice"]
    for k in ("stiffening_t", "stiffening_p", "detectable_stiffening", "knee_torque_nm"):
        assert isinstance(out[k], float)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "load sharing: unequal (stiffening +" in r.stdout, r.stdout
