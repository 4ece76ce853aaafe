"""The streaming condition monitor (sim_core.monitoring.condition_stream): its windows are those of
sim_core.monitoring.condition.condition_windows on the whole series, whatever the batching; the carrier
angle is the resolver's over the ratio; where the carrier stops, windows start again at the
next revolution boundary; a mesh tone with planet-pass modulation gives the closed-form
sideband ratio."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.monitoring.condition import ConditionSettings, condition_windows
from sim_core.monitoring.condition_stream import ConditionMonitor
from sim_core.monitoring.sensors import SensorSamples
from sim_core.validate import ParameterError

RATIO = 3.0
F_C = 12.5  # carrier revolutions per second
FS = 10000.0


def _samples(t: np.ndarray, theta_c: np.ndarray, x: np.ndarray) -> SensorSamples:
    z = np.zeros(t.size)
    return SensorSamples(t, RATIO * theta_c, z, theta_c, z, z, x)


def _signal(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    th = 2 * math.pi * F_C * t
    # mesh order 96 modulated at the planet-pass order 3: sidebands at 93 and 99, each m/2
    x = 1000.0 * np.cos(96 * th) * (1 + 0.3 * np.cos(3 * th)) + 50.0 * np.cos(th)
    return th, x


def test_batches_give_the_windows_of_the_whole_series():
    t = np.arange(int(2.0 * FS)) / FS  # 25 revolutions
    th, x = _signal(t)
    s = ConditionSettings(revolutions_per_window=4, sideband_orders=3)
    whole = condition_windows(t, x, th, s)
    assert len(whole) == 6
    for batch in (1000, 137, 20000):
        mon = ConditionMonitor(s, RATIO)
        recs = []
        for a in range(0, t.size, batch):
            recs += mon.feed(_samples(t[a:a + batch], th[a:a + batch], x[a:a + batch]))
        assert [r.signal for r in recs] == ["housing"] * 6
        for r, w in zip(recs, whole):
            assert r.start_s == pytest.approx(w.start_s, abs=1e-12) and r.end_s == pytest.approx(w.end_s, abs=1e-12)
            for k, v in w.indicators.as_dict().items():
                assert getattr(r.indicators, k) == pytest.approx(v, rel=1e-9, abs=1e-12), k
    # a modulated tone: sidebands of m/2 each about the mesh order (within +-3: K = 3)
    assert recs[0].indicators.sideband_ratio == pytest.approx(0.3, rel=1e-3)


def test_a_stopped_carrier_restarts_the_windows():
    t = np.arange(int(1.0 * FS)) / FS
    th, x = _signal(t)
    w = 2 * math.pi * F_C
    th2 = np.where(t <= 0.5, th, np.where(t < 0.6, w * 0.5, th - w * 0.1))  # stands still 0.5-0.6 s
    mon = ConditionMonitor(ConditionSettings(revolutions_per_window=2), RATIO)
    recs = mon.feed(_samples(t, th2, x))
    assert mon.dropped_samples >= 0.6 * FS - 1
    assert len(recs) == 2  # 4.9 revolutions after the stop: two windows of 2
    assert all(r.start_s >= 0.6 - 1e-9 for r in recs)


def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="ratio"):
        ConditionMonitor(ratio=1.0)
    with pytest.raises(ParameterError, match="signals"):
        ConditionMonitor(signals=("vibration",))
    t = np.arange(10) / FS
    z = np.zeros(10)
    with pytest.raises(ParameterError, match="housing_n"):
        ConditionMonitor().feed(SensorSamples(t, t, z, t, z, z))
