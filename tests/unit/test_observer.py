"""The wear observer (sim_core.monitoring.observer; issue #15 item 3) against known answers.

* a synthetic hysteresis D = a + c T + (L / 2) sgn(T): L exactly, with no sensor error; with
  correlated noise (20 ms) on D and white noise on T, the 90 % interval holds L in about 90 of
  100 trials (a binomial band); the interval's leverage correction against its explicit form;
* the paper's model and the drive line at standstill under the active reversal test
  (sim_core.monitoring.active_reversal) with the car's default sensors: the equivalent clearance
  b_sp + b_rp within 10 %, its 90 % interval narrower than 30 % of it; ideal sensors on the
  paper's model: to 0.1 %;
* honest refusals: a turning wheel (ABS-class angle), too few reversals;
* the CSV of ``wear-reducer estimate-wear`` round trip.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import lfilter

from sim_core.dynamics.models import DRIVELINE
from sim_core.dynamics.params import Backlash, ReducerDynamics
from sim_core.monitoring.active_reversal import ReversalTest, run_reversal_test
from sim_core.monitoring.observer import ObserverSettings, estimate_wear, samples_from_csv, samples_to_csv
from sim_core.monitoring.sensors import ResolverSpec, SensorSamples, SensorSpec, TorqueEstimateSpec
from sim_core.validate import ParameterError

IDEAL = SensorSpec(resolver=ResolverSpec(bits=24, noise_lsb=0.0, latency_s=0.0),
                   torque=TorqueEstimateSpec(gain_error=0.0, noise_nm=0.0, bandwidth_hz=1e5, latency_s=0.0))


def synthetic(L: float, n: int = 90000) -> SensorSamples:
    t = np.arange(n) * 1e-4
    T = 20 * np.sin(2 * math.pi * 0.5 * t)
    D = 0.01 + 4e-4 * T + 0.5 * L * np.sign(T)
    z = np.zeros(n)
    return SensorSamples(t, D, z, z, z, T)


def test_synthetic_hysteresis_is_recovered_exactly() -> None:
    est = estimate_wear(synthetic(3.5e-4))
    assert est.observable and est.lost_motion_rad == pytest.approx(3.5e-4, rel=1e-6)
    assert est.backlash_sum_m == pytest.approx(3.5e-4 * 0.056381557247154504 / 2, rel=1e-6)
    assert est.reversals >= 7 and est.compliance_rad_per_nm == pytest.approx(4e-4, rel=1e-6)


def noisy_hysteresis(L: float, seed: int, fs: float = 2000.0) -> SensorSamples:
    """The default test's shape (0.5 s at rest, 8 cycles of 20 N m at 0.5 Hz) at 2 kHz; D with
    AR(1) noise of 3e-5 rad rms and a 20 ms correlation time (longer than the observer's 20 Hz
    filter: the samples of a half-cycle are far from independent), the torque with 0.1 N m of
    white noise (errors in the regressor)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(16.5 * fs)) / fs
    T = 20 * np.sin(2 * math.pi * 0.5 * (t - 0.5)) * (t >= 0.5)
    a = math.exp(-1 / (fs * 0.02))
    e = 3e-5 * lfilter([math.sqrt(1 - a * a)], [1, -a], rng.standard_normal(t.size))
    z = np.zeros(t.size)
    return SensorSamples(t, 0.01 + 4e-4 * T + 0.5 * L * np.sign(T) + e, z, z, z, T + 0.1 * rng.standard_normal(t.size))


def test_the_interval_is_calibrated_on_a_noisy_hysteresis() -> None:
    # 100 independent trials: a calibrated 90 % interval holds L in 90 +- 3 (binomial), in
    # [83, 97] with 98 % probability (these seeds: 94; 91.2 % over 500 trials). The former
    # bootstrap over cycles held 83 here, 82 % over 500, its width 0.89 of the spread's
    L = 3.5e-4
    ests = [estimate_wear(noisy_hysteresis(L, s)) for s in range(100)]
    R = ObserverSettings().sun_base_radius_m
    lo = np.array([e.interval_m[0] for e in ests]) * 2 / R
    hi = np.array([e.interval_m[1] for e in ests]) * 2 / R
    Ls = np.array([e.lost_motion_rad for e in ests])
    assert abs(Ls.mean() / L - 1) < 0.03  # unbiased (the 20 Hz filter removes the torque noise's bias)
    covered = int(np.sum((lo <= L) & (L <= hi)))
    assert 83 <= covered <= 97, covered
    # the width follows the spread: the median half-width against 1.645 times the trials' spread
    assert 0.75 < np.median(hi - lo) / 2 / (1.645 * Ls.std(ddof=1)) < 1.33


def test_the_leverage_correction_is_cr2() -> None:
    # the interval's in-subspace algebra against the explicit X_q' (I - H_qq)^(-1/2) r_q
    from scipy.special import stdtrit

    from sim_core.monitoring.observer import _interval, _normal_equations

    rng = np.random.default_rng(3)
    used = [np.arange(20 * q, 20 * q + 20) for q in range(6)]
    signs = [1, -1, 1, -1, 1, -1]
    n = 120
    T = np.concatenate([sg * (10 + 10 * rng.random(20)) for sg in signs])
    dT = rng.normal(0, 30, n)
    D = 4e-4 * T + 1e-3 * np.repeat(signs, 20) + rng.normal(0, 1e-5, n)
    G, h = _normal_equations(D, T, dT, used, signs)
    coef = np.linalg.solve(G.sum(axis=0), h.sum(axis=0))
    lo, hi = _interval(G, h, coef, 0.9)
    X = np.column_stack([np.ones(n), T, dT, 0.5 * np.repeat(signs, 20)])
    Gi = np.linalg.inv(X.T @ X)
    r = D - X @ coef
    meat = np.zeros((4, 4))
    for u in used:
        w, E = np.linalg.eigh(np.eye(u.size) - X[u] @ Gi @ X[u].T)
        uq = X[u].T @ (E @ ((E.T @ r[u]) / np.sqrt(w)))
        meat += np.outer(uq, uq)
    se = math.sqrt((Gi @ meat @ Gi)[3, 3])
    assert (hi - lo) / 2 == pytest.approx(stdtrit(2, 0.95) * se, rel=1e-6)
    assert (hi + lo) / 2 == pytest.approx(coef[3], rel=1e-12)


@pytest.mark.parametrize("model", ["symmetric", "driveline"])
@pytest.mark.parametrize("b", [1.0, 1.5])
def test_reversal_test_recovers_the_clearance(model: str, b: float) -> None:
    dyn = ReducerDynamics(backlash=Backlash(b, b))
    truth = 2 * b * dyn.displacement_scale_m  # b_sp + b_rp
    S = run_reversal_test(dyn, DRIVELINE if model == "driveline" else model, ReversalTest(cycles=6),
                          SensorSpec(seed=1))
    est = estimate_wear(S, ObserverSettings(healthy_backlash_sum_m=2 * dyn.displacement_scale_m))
    assert est.observable, est.reason
    assert est.backlash_sum_m == pytest.approx(truth, rel=0.10)
    lo, hi = est.interval_m
    assert hi - lo < 0.3 * truth and lo < est.backlash_sum_m < hi
    assert est.mean_flank_wear_m == pytest.approx((est.backlash_sum_m - 2 * dyn.displacement_scale_m) / 4)


def test_ideal_sensors_on_the_paper_model_to_a_thousandth() -> None:
    dyn = ReducerDynamics()
    S = run_reversal_test(dyn, "symmetric", ReversalTest(cycles=4), IDEAL)
    est = estimate_wear(S)
    assert est.backlash_sum_m == pytest.approx(1e-5, rel=1e-3)


def test_a_turning_wheel_is_not_observable() -> None:
    n = 20000
    t = np.arange(n) * 1e-4
    w = 20.0
    T = 20 * np.sin(2 * math.pi * t)
    pitch = 2 * math.pi / 48
    wa = pitch * np.floor(w * t / pitch)
    S = SensorSamples(t, 3 * w * t, np.full(n, 3 * w), wa, np.full(n, w), T)
    est = estimate_wear(S)
    assert not est.observable and "ABS" in est.reason and math.isnan(est.backlash_sum_m)


def test_too_few_reversals_say_so() -> None:
    S = synthetic(3.5e-4, n=12000)  # 1.2 s of a 0.5 Hz test: one reversal
    est = estimate_wear(S)
    assert not est.observable and "reversals" in est.reason


def test_csv_round_trip_and_cli(tmp_path) -> None:
    S = synthetic(3.5e-4)
    p = tmp_path / "signals.csv"
    samples_to_csv(S, str(p))
    back = samples_from_csv(str(p))
    np.testing.assert_array_equal(back.motor_angle_rad, S.motor_angle_rad)
    r = subprocess.run([sys.executable, "-m", "sim_core.cli", "estimate-wear", "--signals", str(p), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["observable"] and out["backlash_sum_m"] == pytest.approx(estimate_wear(S).backlash_sum_m)
    assert len(out["interval_m"]) == 2 and out["reversals"] >= 7
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,motor_angle_rad\n0,0\n")
    r = subprocess.run([sys.executable, "-m", "sim_core.cli", "estimate-wear", "--signals", str(bad)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "missing" in r.stderr and "motor_torque_nm" in r.stderr


def test_bad_settings_name_the_parameter() -> None:
    with pytest.raises(ParameterError, match="torque_fraction"):
        ObserverSettings(torque_fraction=1.5)
    with pytest.raises(ParameterError, match="cycles"):
        ReversalTest(cycles=0)


def test_a_bad_csv_value_is_named_by_line_and_column(tmp_path) -> None:
    """estimate-wear's CSV: a ragged row, a word, a NaN, time going back and a binary file are
    each refused with the line (the header is line 1) and the column; the command says it in one
    line (exit 2)."""
    head = "time_s,motor_angle_rad,motor_speed_rad_s,wheel_angle_rad,wheel_speed_rad_s,motor_torque_nm\n"
    good = "0,0,0,0,0,0\n0.1,0,0,0,0,1\n"
    cases = {
        "ragged": (head + good + "0.2,0,0\n", "line 4: 3 values, the header has 6 columns"),
        "word": (head + good + "0.2,0,0,0,0,abc\n", "line 4, column motor_torque_nm: 'abc'"),
        "nan": (head + good + "0.2,0,0,0,nan,0\n", "finite numbers (line 4, column wheel_speed_rad_s: nan)"),
        "order": (head + good + "0.05,0,0,0,0,0\n", "increasing time_s (line 4, column time_s: 0.05 after 0.1 on line 3)"),
    }
    for name, (text, where) in cases.items():
        p = tmp_path / f"{name}.csv"
        p.write_text(text)
        with pytest.raises(ParameterError) as e:
            samples_from_csv(str(p))
        assert where in str(e.value) and "signals" in str(e.value), (name, str(e.value))
    binary = tmp_path / "binary.csv"
    binary.write_bytes(head.encode() + bytes(range(128, 256)) * 8)
    with pytest.raises(ParameterError, match=r"a UTF-8 text CSV \(line 2, byte 1: invalid start byte; a binary file\?\)"):
        samples_from_csv(str(binary))
    r = subprocess.run([sys.executable, "-m", "sim_core.cli", "estimate-wear", "--signals", str(binary)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "UTF-8" in r.stderr and "Traceback" not in r.stderr, r.stderr
