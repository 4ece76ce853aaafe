"""Condition indicators in the twin (issue #15 item 5): ``wear-reducer twin --condition`` as a
user runs it, the wear story's first seconds with the ring's transducer on.

Checked: condition_node publishes a window of whole carrier revolutions per R revolutions of
simulation time; its indicators are those of sim_core's ConditionMonitor on the recorded
sensors (the node adds nothing of its own: the same windows, to rounding); the replay report
trends them against the worn mesh cycles."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest


def test_condition_node_windows_are_the_monitors_on_the_recorded_sensors(tmp_path, ros_env):
    from sim_node_helpers import run_twin

    from sim_core.monitoring.condition import ConditionSettings
    from sim_core.monitoring.condition_stream import ConditionMonitor
    from sim_core.monitoring.sensors import SensorSamples
    from wear_reducer.messages.decode import make_decoder
    from wear_reducer.messages.sensors import SENSOR_FIELDS
    from wear_reducer.recording.read import decode_twin, read_recording
    from wear_reducer.recording.report import write_report

    run = run_twin(tmp_path, "cond", ["--sim-duration", "3.0", "--condition", "--no-report"], ros_env)
    rec = read_recording(run / "mcap")
    d = decode_twin(rec)
    assert d.condition and {r["signal"] for r in d.condition} == {"housing"}
    dec = None
    mon = ConditionMonitor(ConditionSettings(sideband_orders=3), 3.0)
    offline = []
    parts = []
    for _ch, schema, m in rec.iter_raw(["/reducer/sensors"], log_time_order=False):
        dec = dec or make_decoder(schema)
        msg = dec(m.data)  # (mcap_ros2 decodes arrays to lists)
        parts.append(SensorSamples(*(np.asarray(getattr(msg, f), dtype=float) for f, _ in SENSOR_FIELDS),
                                   housing_n=np.asarray(msg.housing, dtype=float)))
    parts.sort(key=lambda s: float(s.time_s[0]))
    for s in parts:
        assert s.housing_n.size == s.time_s.size
        offline += mon.feed(s)
    assert len(offline) == len(d.condition) >= 5
    for a, b in zip(offline, d.condition):
        assert b["window_start"] == pytest.approx(a.start_s, abs=1e-9) and b["stamp"] == pytest.approx(a.end_s, abs=1e-9)
        for k, v in a.indicators.as_dict().items():
            assert b[k] == pytest.approx(v, rel=1e-9), k
    # a window is 4 carrier revolutions: 4 x 96 mesh periods of simulation time
    dur = np.array([r["stamp"] - r["window_start"] for r in d.condition])
    f_mesh = d.mesh_frequency
    np.testing.assert_allclose(dur, 4 * 96 / f_mesh, rtol=2e-3)
    assert all(math.isfinite(r[k]) for r in d.condition for k in ("rms", "fm0", "fm4", "na4", "sideband_ratio"))
    rep = write_report(run / "mcap", run / "report")
    ct = rep["summary"]["condition"]["housing"]
    assert ct["windows"] == len(d.condition) and ct["mesh_cycles"][1] > ct["mesh_cycles"][0]
    assert (run / "report" / "condition.png").is_file()
    assert "### Condition indicators against wear" in Path(rep["report"]).read_text()
    from wear_reducer.viewing.logger import mcap_to_rrd  # and in Rerun: one row per window and indicator

    rows = mcap_to_rrd(run / "mcap", run / "twin.rrd")["rows"]
    assert rows.get("twin/condition/housing/fm4") == rows.get("twin/condition/housing/na4") == len(d.condition)
