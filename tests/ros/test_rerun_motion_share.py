"""The live share of the analysed time in each motion class (rerun_sink: twin/motion_share), read
back from the .rrd: known window lengths and verdicts give known percentages after each window."""

from __future__ import annotations

import numpy as np
import pytest
from test_rerun_sink import scalar_column


def points_at_last(path, entity):
    """Positions of the last row of an entity's Points2D."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    rows = []
    for c in RrdReader(str(path)).stream():
        if c.entity_path != entity or c.is_static:
            continue
        rb = c.to_record_batch()
        t = np.asarray(rb.column("sim_time").cast(pa.int64()))
        rows += list(zip(t, rb.column("Points2D:positions").to_pylist()))
    return np.asarray(max(rows, key=lambda r: r[0])[1], dtype=float)


def test_motion_share_after_each_window(tmp_path):
    from wear_reducer.messages.convert import lyapunov_to_msg
    from wear_reducer.recording.motion_map import CATEGORIES, CHANGING
    from wear_reducer.viewing.logger import TwinRerunLogger, close_recording, open_recording
    from wear_reducer_interfaces.msg import LyapunovEstimate

    T = "wear_reducer_interfaces/msg/LyapunovEstimate"
    assert LyapunovEstimate  # the type the sink dispatches on
    from wear_reducer.messages.convert import operating_point_to_msg

    rec = open_recording(tmp_path / "share.rrd", None)
    log = TwinRerunLogger(rec)
    # the operating point: 100 rad/s and 20 N m to 2 s, then 200 rad/s and -30 N m from 2.5 s (PCHIP: flat on each)
    for t, w, q in ((0.0, 100.0, 20.0), (2.0, 100.0, 20.0), (2.5, 200.0, -30.0), (5.0, 200.0, -30.0)):
        log.add("/reducer/operating_point", "wear_reducer_interfaces/msg/OperatingPoint",
                operating_point_to_msg(t, w, q))
    # (end [s], window [s], published class, window class, verdict)
    wins = [(1.0, 0.4, "periodic", "periodic", "period-1"), (2.0, 0.6, "unknown", "unknown", CHANGING),
            (3.0, 0.5, "chaotic", "chaotic", "chaotic"), (4.0, 0.5, "unknown", "unknown", CHANGING)]
    for end, dur, motion, wm, verdict in wins:
        log.add("/reducer/lyapunov", T, lyapunov_to_msg(end, 1.0, motion_class=motion, window_duration=dur,
                                                        window_motion_class=wm, verdict=verdict,
                                                        method="rosenstein+kantz"))
    log.flush()
    close_recording(rec)
    t, v = scalar_column(tmp_path / "share.rrd", "/twin/motion_share")
    assert t.tolist() == [1_000_000_000, 2_000_000_000, 3_000_000_000, 4_000_000_000]
    col = {c: i for i, c in enumerate(CATEGORIES)}
    assert v.shape == (4, len(CATEGORIES))
    assert v[0, col["periodic"]] == pytest.approx(100.0)
    assert v[1, col["periodic"]] == pytest.approx(40.0) and v[1, col[CHANGING]] == pytest.approx(60.0)
    # the live map: each window at its mean (speed, -torque), all windows so far at each window's end
    pos = points_at_last(tmp_path / "share.rrd", "/twin/motion_map/windows")
    assert pos == pytest.approx(np.array([[100.0, -20.0], [100.0, -20.0], [200.0, 30.0], [200.0, 30.0]]))
    assert v[3] == pytest.approx(np.array([20.0 if c == "periodic" else 25.0 if c == "chaotic" else
                                           55.0 if c == CHANGING else 0.0 for c in CATEGORIES]))
