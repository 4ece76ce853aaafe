"""The sensors of a car (sim_core.monitoring.sensors; issue #15 item 1) on synthetic true signals with known
answers: the resolver's quantisation and latency, the tone ring's edges and the speed from their
intervals, the torque estimate's gain, low-pass and noise, and readings that do not depend on
how a run is cut into chunks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.dynamics.stream import DriveSignals
from sim_core.monitoring.sensors import (
    ResolverSpec,
    SensorBank,
    SensorSpec,
    TorqueEstimateSpec,
    WheelSpeedSpec,
)
from sim_core.validate import ParameterError


def signals(t: np.ndarray, w_wheel: float = 0.0, motor_extra: np.ndarray | None = None,
            torque: np.ndarray | float = 10.0) -> DriveSignals:
    wa = w_wheel * t
    ma = 3.0 * wa + (0.0 if motor_extra is None else motor_extra)
    return DriveSignals(t, ma, np.gradient(ma, t), wa, np.full(t.size, w_wheel), np.broadcast_to(torque, t.shape).astype(float))


def test_resolver_quantises_and_delays() -> None:
    spec = SensorSpec(resolver=ResolverSpec(bits=12, pole_pairs=4, noise_lsb=0.0, latency_s=2e-4))
    t = np.arange(0, 0.5, 2e-5)
    ramp = 0.37 * t  # rad at the motor
    r = SensorBank(spec).measure(signals(t, motor_extra=ramp))
    lsb = spec.resolver.lsb_rad
    assert lsb == pytest.approx(2 * math.pi / (4096 * 4))
    k = np.round(r.motor_angle_rad / lsb)
    np.testing.assert_allclose(r.motor_angle_rad, k * lsb, atol=1e-15)  # on the grid
    truth = 0.37 * np.clip(r.time_s - 2e-4, 0, None)
    assert np.max(np.abs(r.motor_angle_rad - truth)[r.time_s > 3e-4]) <= 0.5 * lsb + 1e-12
    assert np.diff(r.time_s) == pytest.approx(1e-4)  # 10 kHz
    # the converter's speed: the ramp's rate after its low-pass has settled
    assert np.mean(r.motor_speed_rad_s[r.time_s > 0.1]) == pytest.approx(0.37, rel=0.02)


def test_tone_ring_edges_give_the_wheel_speed() -> None:
    w = 40.0  # rad/s at the wheel: an edge every 2 pi / 48 / 40 = 3.27 ms
    spec = SensorSpec(wheel=WheelSpeedSpec(teeth=48, report_s=0.01, latency_s=0.0))
    t = np.arange(0, 1.0, 2e-5)
    r = SensorBank(spec).measure(signals(t, w_wheel=w))
    pitch = 2 * math.pi / 48
    late = r.time_s > 0.05
    assert np.allclose(r.wheel_speed_rad_s[late], w, rtol=1e-3)  # timer 1 us over 3.27 ms
    # the angle is the edge count (with the ring's half-pitch offset): within a pitch of the truth, below it
    err = w * r.time_s - r.wheel_angle_rad
    assert np.all(err[late] > -1e-9) and np.all(err[late] < pitch + w * 0.01 + 1e-9)
    # held between 10 ms reports
    changes = np.nonzero(np.diff(r.wheel_angle_rad))[0]
    assert np.all(np.diff(r.time_s[changes + 1]) >= 0.01 - 1e-9)


def test_wheel_at_rest_reads_zero_and_holds_its_count() -> None:
    t = np.arange(0, 0.5, 2e-5)
    wobble = 2e-3 * np.sin(2 * math.pi * 3 * t)  # the hub on the tyre's compliance, far from an edge
    s = DriveSignals(t, 3 * wobble, 3 * np.gradient(wobble, t), wobble, np.gradient(wobble, t), np.zeros(t.size))
    r = SensorBank(SensorSpec()).measure(s)
    assert np.all(r.wheel_speed_rad_s == 0.0) and np.ptp(r.wheel_angle_rad) == 0.0


def test_torque_estimate_gain_lowpass_and_noise() -> None:
    spec = SensorSpec(torque=TorqueEstimateSpec(gain_error=0.02, noise_nm=0.3, bandwidth_hz=1000.0, latency_s=0.0),
                      seed=3)
    t = np.arange(0, 2.0, 2e-5)
    r = SensorBank(spec).measure(signals(t, torque=50.0))
    tail = r.motor_torque_nm[r.time_s > 0.01]
    assert tail.mean() == pytest.approx(51.0, abs=0.02)
    assert tail.std() == pytest.approx(0.3, rel=0.05)


def test_readings_do_not_depend_on_the_chunks() -> None:
    t = np.arange(0, 0.4, 2e-5)
    s = signals(t, w_wheel=30.0, motor_extra=1e-3 * np.sin(2 * math.pi * 7 * t), torque=20 * np.sin(2 * math.pi * t))
    whole = SensorBank(SensorSpec(seed=5)).measure(s)
    bank = SensorBank(SensorSpec(seed=5))
    parts = []
    for a, b in ((0, 3001), (3001, 7777), (7777, t.size)):
        parts.append(bank.measure(DriveSignals(*(np.asarray(x)[a:b] for x in (s.t_s, s.motor_angle_rad,
                                                                               s.motor_speed_rad_s, s.wheel_angle_rad,
                                                                               s.wheel_speed_rad_s, s.motor_torque_nm)))))
    for key in ("time_s", "motor_angle_rad", "motor_speed_rad_s", "wheel_angle_rad", "wheel_speed_rad_s"):
        np.testing.assert_allclose(np.concatenate([getattr(p, key) for p in parts]), getattr(whole, key), rtol=0,
                                   atol=1e-12, err_msg=key)
    # the noise is drawn in the same order; the low-pass state carries over
    np.testing.assert_allclose(np.concatenate([p.motor_torque_nm for p in parts]), whole.motor_torque_nm, atol=1e-9)


@pytest.mark.parametrize("make,name", [(lambda: ResolverSpec(bits=30), "resolver.bits"),
                                       (lambda: WheelSpeedSpec(teeth=3), "wheel.teeth"),
                                       (lambda: TorqueEstimateSpec(noise_nm=-1), "torque.noise_nm"),
                                       (lambda: SensorSpec(sample_rate_hz=0), "sample_rate_hz"),
                                       (lambda: WheelSpeedSpec(ring_offset=1.0), "wheel.ring_offset")])
def test_bad_sensor_values_name_the_parameter(make, name) -> None:
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        make()


def test_housing_channel_samples_the_mcfadden_smith_signal() -> None:
    """The ring transducer on the sensors' clock: the housing model of the true forces
    (sim_core.monitoring.housing, Eq. H1) through its anti-aliasing filter (sim_core.monitoring.antialias) at the
    sample times, its noise from the bank's own stream (the other readings are those of a bank
    without it), the same whatever the chunks."""
    from sim_core.monitoring.antialias import AntiAlias, AntiAliasState
    from sim_core.monitoring.housing import HousingSensor, housing_signal

    t = np.arange(0, 0.2, 2e-5)
    s = signals(t, w_wheel=30.0)
    F = 1000.0 + 200.0 * np.cos(96 * s.wheel_angle_rad[:, None] + np.array([0.0, 0.3, 0.6]))
    hs = housing_signal(F, s.wheel_angle_rad, HousingSensor())
    raw = SensorBank(SensorSpec(seed=3, housing=HousingSensor(anti_alias_order=0))).measure(s, F)
    np.testing.assert_allclose(raw.housing_n, np.interp(raw.time_s, t, hs), rtol=1e-12)  # no filter: as it is
    spec = SensorSpec(seed=3, housing=HousingSensor(noise_rms_n=0.0))
    r = SensorBank(spec).measure(s, F)
    ref = np.interp(r.time_s, t, AntiAliasState(AntiAlias(10000.0 / 2.56, 8)).apply(t, hs))
    np.testing.assert_allclose(r.housing_n, ref, rtol=1e-12)
    plain = SensorBank(SensorSpec(seed=3)).measure(s)
    np.testing.assert_array_equal(plain.motor_angle_rad, r.motor_angle_rad)  # the other streams unchanged
    assert plain.housing_n.size == 0
    noisy = SensorSpec(seed=3, housing=HousingSensor(noise_rms_n=50.0))
    whole = SensorBank(noisy).measure(s, F)
    assert np.std(whole.housing_n - ref) == pytest.approx(50.0, rel=0.1)
    bank = SensorBank(noisy)
    parts = [bank.measure(DriveSignals(*(np.asarray(x)[a:b] for x in (s.t_s, s.motor_angle_rad, s.motor_speed_rad_s,
                                                                       s.wheel_angle_rad, s.wheel_speed_rad_s,
                                                                       s.motor_torque_nm))), F[a:b])
             for a, b in ((0, 2500), (2500, 6001), (6001, t.size))]
    np.testing.assert_allclose(np.concatenate([p.housing_n for p in parts]), whole.housing_n, atol=1e-9)
    with pytest.raises(ParameterError, match="planet_ring_force_n"):
        SensorBank(spec).measure(s)
