"""The share of time in each motion class along a run and the class map over motor speed and
torque (wear_reducer.recording.motion_map), on a synthetic recording whose answers are known
exactly: standstill, windows of several verdicts, a window across a stop, gaps between
windows."""

from __future__ import annotations

import numpy as np
import pytest

from wear_reducer.recording.motion_map import (
    CHANGING,
    NOT_ANALYSED,
    STANDSTILL,
    fig_motion_map,
    motion_map_points,
    motion_shares,
    window_category,
)
from wear_reducer.recording.read import TwinData

# operating-point samples every 10 s: at rest to 20 s, a launch, cruise, a stop from 70 s, at rest from 80 s
T = np.arange(0.0, 101.0, 10.0)
V = np.array([0, 0, 0, 10, 10, 10, 10, 10, 0, 0, 0], dtype=float)  # m/s
W = V * 30.0  # rad/s
Q = np.array([0, 0, 0, 20, 20, 20, 60, 60, 0, 0, 0], dtype=float)  # N m


def _est(end, dur, verdict, motion):
    return {"stamp": end, "window_duration": dur, "verdict": verdict, "window_motion_class": motion,
            "motion_class": motion, "period": 1 if verdict == "period-1" else 0, "value": 0.0, "units": "1/s"}


def _data() -> TwinData:
    d = TwinData()
    d.operating_point = [{"stamp": t, "motor_speed": w, "motor_torque": q, "speed_demand": v}
                         for t, w, q, v in zip(T, W, Q, V)]
    d.lyapunov["/reducer/lyapunov"] = [
        _est(40.0, 10.0, "period-1", "periodic"),  # [30, 40]
        _est(45.0, 5.0, CHANGING, "unknown"),  # [40, 45]
        _est(60.0, 10.0, "chaotic", "chaotic"),  # [50, 60]
        _est(65.0, 5.0, "period-1", "periodic"),  # [60, 65]
        _est(85.0, 10.0, CHANGING, "unknown"),  # [75, 85]: across the stop, half of it at rest
    ]
    return d


def test_shares_partition_the_run_exactly():
    m = motion_shares(_data(), span=(0.0, 100.0))
    assert m is not None
    got = {r["label"]: r["seconds"] for r in m["rows"]}
    # standstill: the steps [0, 20] and [80, 100] (mean vehicle speed 0); [20, 30] and [70, 80] move (mean 5 m/s)
    assert got == pytest.approx({STANDSTILL: 40.0, "period-1": 15.0, CHANGING: 10.0, "chaotic": 10.0,
                                 NOT_ANALYSED: 25.0})
    assert sum(r["share"] for r in m["rows"]) == pytest.approx(1.0)
    assert m["analysed_s"] == pytest.approx(35.0)
    rows = {r["label"]: r for r in m["rows"]}
    assert rows["period-1"]["share"] == pytest.approx(0.15) and rows["period-1"]["windows"] == 2
    assert rows["period-1"]["share_of_analysed"] == pytest.approx(15.0 / 35.0)
    assert rows[CHANGING]["windows"] == 2 and rows["chaotic"]["category"] == "chaotic"
    assert m["share_by_category"]["periodic"] == pytest.approx(0.15)


def test_overlapping_windows_the_later_counts_and_the_span_clips():
    d = _data()
    d.lyapunov["/reducer/lyapunov"] = [_est(40.0, 10.0, "period-2", "periodic"), _est(45.0, 10.0, "chaotic", "chaotic")]
    m = motion_shares(d, span=(30.0, 50.0))
    got = {r["label"]: r["seconds"] for r in m["rows"]}
    assert got == pytest.approx({"period-2": 5.0, "chaotic": 10.0, NOT_ANALYSED: 5.0})
    assert window_category({"verdict": "converging", "window_motion_class": "periodic"}) == "converging"
    assert window_category({"verdict": "", "motion_class": "quasi_periodic", "period": 0}) == "quasi_periodic"


def test_map_points_at_the_windows_mean_operating_point(tmp_path):
    d = _data()
    mm = motion_map_points(d)
    assert mm is not None and len(mm["points"]) == 5
    p = {(q["start"], q["end"]): q for q in mm["points"]}
    # constant stretches of the schedule (PCHIP is flat between equal samples): the means are exact
    assert p[(30.0, 40.0)]["motor_speed"] == pytest.approx(300.0) and p[(30.0, 40.0)]["motor_torque"] == pytest.approx(20.0)
    assert p[(60.0, 65.0)]["motor_torque"] == pytest.approx(60.0) and p[(60.0, 65.0)]["category"] == "periodic"
    # the window [50, 60] rises from 20 to 60 N m (monotone): its mean lies strictly between
    assert 20.0 < p[(50.0, 60.0)]["motor_torque"] < 60.0 and not p[(50.0, 60.0)]["steady"]
    assert p[(30.0, 40.0)]["steady"]
    assert fig_motion_map(d, tmp_path / "motion_map.png", span=(0.0, 100.0))
    assert (tmp_path / "motion_map.png").stat().st_size > 10_000
    assert motion_shares(TwinData()) is None and motion_map_points(TwinData()) is None
