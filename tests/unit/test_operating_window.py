"""Is a window's operating point steady (sim_core.analysis.steady)?  Known answers on
synthetic schedules: ramps (PCHIP through two samples is the straight line), steps of
torque, a stop, and the resampling between crossing times of a varying period
(sim_core.analysis.live)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.analysis.steady import CHANGING, SteadyTolerance, operating_window


def test_constant_schedule_is_steady_with_exact_means():
    w = operating_window([0.0, 5.0, 10.0], [200.0] * 3, [30.0] * 3, 2.0, 3.0)
    assert w.steady and w.speed_change == 0.0 and w.torque_change == 0.0
    assert w.motor_speed_mean == pytest.approx(200.0) and w.motor_torque_mean == pytest.approx(30.0)
    assert w.reason.startswith("operating point steady")


def test_speed_ramp_changing_over_a_long_window_steady_over_a_short_one():
    # 100 -> 110 rad/s over 10 s (a straight line): 1 rad/s per second
    t, sp, tq = [0.0, 10.0], [100.0, 110.0], [20.0, 20.0]
    long = operating_window(t, sp, tq, 2.0, 4.0)
    assert (long.motor_speed_min, long.motor_speed_max) == pytest.approx((102.0, 104.0))
    assert long.motor_speed_mean == pytest.approx(103.0)
    assert long.speed_change == pytest.approx(2.0 / 103.0)
    assert not long.steady and "changing (speed)" in long.reason
    short = operating_window(t, sp, tq, 2.0, 2.5)
    assert short.speed_change == pytest.approx(0.5 / 102.25) and short.steady
    # the tolerance is the caller's: 3 % lets the long one pass
    assert operating_window(t, sp, tq, 2.0, 4.0, SteadyTolerance(speed_rtol=0.03)).steady


def test_torque_step_extremes_at_the_samples_and_the_floor():
    t = [0.0, 5.0, 6.0, 10.0]
    sp = [150.0] * 4
    tq = [20.0, 20.0, 30.0, 30.0]  # monotone PCHIP: no overshoot, so the range is the samples'
    assert operating_window(t, sp, tq, 0.5, 4.5).steady
    w = operating_window(t, sp, tq, 4.5, 6.5)
    assert (w.motor_torque_min, w.motor_torque_max) == pytest.approx((20.0, 30.0))
    assert w.torque_change == pytest.approx(10.0 / max(abs(w.motor_torque_mean), 10.0))
    assert not w.steady and "changing (torque)" in w.reason
    # around zero torque the floor (10 N m) sets the scale: 0.5 N m of change is 5 %, steady
    small = operating_window([0.0, 10.0], [150.0, 150.0], [-0.25, 0.25], 0.0, 10.0)
    assert small.torque_change == pytest.approx(0.05) and small.steady
    assert not operating_window([0.0, 10.0], [150.0, 150.0], [-0.25, 0.25], 0.0, 10.0,
                                SteadyTolerance(torque_floor_nm=1.0)).steady


def test_held_outside_the_samples_and_a_stop_is_changing():
    w = operating_window([1.0, 2.0], [100.0, 120.0], [10.0, 10.0], 3.0, 5.0)  # after the last sample: held
    assert w.steady and w.motor_speed_mean == pytest.approx(120.0)
    w = operating_window([1.0, 2.0], [100.0, 120.0], [10.0, 10.0], 0.0, 2.0)  # 1 s held at 100, then the ramp
    assert w.motor_speed_mean == pytest.approx((100.0 + 110.0) / 2.0)
    # a stop inside the window: the speed falls to zero, its range exceeds its mean
    stop = operating_window([0.0, 1.0, 2.0, 3.0], [50.0, 0.0, 0.0, 50.0], [5.0, 0.0, 0.0, 5.0], 0.5, 2.5)
    assert stop.motor_speed_min == 0.0 and stop.speed_change > 1.0 and not stop.steady
    still = operating_window([0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 0.0, 1.0)  # at rest: no change of speed
    assert still.speed_change == 0.0 and still.motor_speed_mean == 0.0


def test_a_drive_cycle_like_schedule_steady_only_on_its_cruises():
    """Cruise at 200 rad/s, accelerate to 240 rad/s over 4 s (the torque up by 40 N m meanwhile),
    cruise; windows of 500 mesh periods at the local mesh frequency (ring 96 teeth, ratio 3)."""
    from scipy.interpolate import PchipInterpolator

    t = np.array([0.0, 10.0, 10.5, 13.5, 14.0, 30.0])
    sp = np.array([200.0, 200.0, 202.0, 238.0, 240.0, 240.0])
    tq = np.array([25.0, 25.0, 65.0, 65.0, 30.0, 30.0])
    f_mesh = PchipInterpolator(t, sp / 3.0 * 96 / (2 * math.pi))
    verdicts = []
    for t_end in np.arange(3.0, 29.0, 0.25):
        dur = 500 / float(f_mesh(t_end))  # about 1.2 s
        w = operating_window(t, sp, tq, t_end - dur, t_end)
        verdicts.append((t_end - dur, t_end, w.steady))
    for a, b, steady in verdicts:
        inside_cruise = b <= 10.0 or a >= 14.0
        assert steady == inside_cruise, (a, b)
    assert CHANGING == "operating-point-changing"


def test_bad_input_named():
    with pytest.raises(ValueError, match="strictly increasing"):
        operating_window([0.0, 0.0], [1.0, 1.0], [1.0, 1.0], 0.0, 1.0)
    with pytest.raises(ValueError, match="t_end_s >= t_start_s"):
        operating_window([0.0, 1.0], [1.0, 1.0], [1.0, 1.0], 1.0, 0.5)
    with pytest.raises(ValueError, match="speed_rtol"):
        SteadyTolerance(speed_rtol=0.0)


def test_resampling_between_crossings_follows_a_varying_period():
    """x = sin(2 pi phase) with a period that grows 2 % over 100 periods (phase linear in each
    period): resampled between the crossings, sample j of every period is at phase j/8, so the
    series repeats every 8 samples; a constant period drifts by a sizeable part of a period."""
    from sim_core.analysis.live import phase_locked

    T = 1e-3 * (1 + 0.02 * np.arange(100) / 99)
    c = np.concatenate([[0.0], np.cumsum(T)])
    t = np.linspace(0.0, c[-1], 100 * 40)  # 40 samples per period
    k = np.clip(np.searchsorted(c, t, side="right") - 1, 0, 99)
    phase = k + (t - c[k]) / T[k]
    x = np.sin(2 * np.pi * phase)
    xs, h = phase_locked(t, x, float(np.mean(T)), 0.0, 8.0, c)
    assert h == pytest.approx(np.mean(T) / 8)
    assert xs.size == 100 * 8 + 1
    assert np.max(np.abs(xs - np.sin(2 * np.pi * np.arange(xs.size) / 8))) < 2e-3
    xc, _ = phase_locked(t, x, float(np.mean(T)), 0.0, 8.0)  # one constant period: the phase drifts
    n = min(xc.size, xs.size)
    assert np.max(np.abs(xc[:n] - np.sin(2 * np.pi * np.arange(n) / 8))) > 0.3
