"""A real twin run with the events recording profile against the same run at full rate:
the recording is smaller, every kept ReducerState / MeshForces batch is one of the full
run's messages byte for byte (intact, contiguous at the full sample rate) and in order,
every message around a wear update is kept, the other topics are whole, and what was kept
is in the MCAP metadata, summary.json and the replay report.

The twin is deterministic on simulation time (tests/ros/test_twin_time.py: bit-equal
recordings at any speed), so the full run is the reference for the events run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SHORT = ["--scenario", "wear-story", "--sim-duration", "1.0", "--set", "sim_node.wear_block_periods=300",
         "--no-progress", "--no-report"]
PRE, POST = 0.01, 0.02
EVENTS = ["--record-profile", "events", "--set", "recorder.decimation=4", "--set", f"recorder.pre_trigger_s={PRE}",
          "--set", f"recorder.post_trigger_s={POST}"]
BATCHED = ("/reducer/state", "/reducer/mesh_forces")


def _twin(env, logs: Path, name: str, *extra) -> Path:
    e = dict(env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name, *extra],
                       env=e, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return logs / name


def _batches(run: Path) -> dict[str, list[tuple]]:
    """Every ReducerState / MeshForces message of a run as a tuple of its decoded fields (the
    CDR padding bytes are not deterministic, so bytes are not compared), in log order; other
    topics' messages as their header stamps."""
    from wear_reducer.messages.decode import make_decoder
    from wear_reducer.recording.read import read_recording

    out: dict[str, list[tuple]] = {}
    decoders: dict = {}
    for ch, schema, m in read_recording(run / "mcap").iter_raw(None, log_time_order=False):
        if ch.topic in ("/diagnostics", "/clock"):
            continue
        dec = decoders.get(ch.topic) or decoders.setdefault(ch.topic, make_decoder(schema))
        msg = dec(m.data)
        if ch.topic in BATCHED:
            fields = ("time", "sun_planet_displacement", "sun_planet_velocity", "sun_planet_force", "planet_ring_force")
            key = tuple(np.asarray(getattr(msg, f)).tobytes() for f in fields if hasattr(msg, f))
        else:  # the other topics: by stamp
            h = getattr(msg, "header", None)
            key = (int(h.stamp.sec), int(h.stamp.nanosec)) if h is not None else ()
        out.setdefault(ch.topic, []).append(key)
    return out


def _batched_bytes(run: Path) -> int:
    from wear_reducer.recording.read import read_recording

    return sum(len(m.data) for _, _, m in read_recording(run / "mcap").iter_raw(BATCHED, log_time_order=False))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    import os

    env = dict(os.environ)
    from sim_node_helpers import module_domain

    env["ROS_DOMAIN_ID"] = str(module_domain(1))  # a domain of this module's runs (test_twin_time's rule)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    logs = tmp_path_factory.mktemp("record_profile")
    return _twin(env, logs, "full", *SHORT), _twin(env, logs, "events", *SHORT, *EVENTS)


def test_events_profile_keeps_whole_batches_in_order(runs):
    from wear_reducer.recording.read import decode_twin, read_recording

    full_run, ev_run = runs
    full, ev = _batches(full_run), _batches(ev_run)
    # The profile's saving is on the batched topics, and there it is deterministic (the kept set
    # is a function of simulation-time events): 11 of this run's 14 chunks lie within a wear
    # update's window or on the 1:4 grid, 0.72 of the bytes.  The compressed file sizes also
    # hold /diagnostics (wall-clock cadence) and sat at 0.79-0.80 of the full run's: only
    # "smaller" is asserted on them.
    size = {r: _batched_bytes(r) for r in runs}
    assert size[ev_run] < 0.8 * size[full_run], size
    files = {r: sum(f.stat().st_size for f in (r / "mcap").glob("*.mcap")) for r in runs}
    assert files[ev_run] < files[full_run]
    kept_index = {}
    for topic in BATCHED:
        assert 0 < len(ev[topic]) < len(full[topic])
        pos = {b: i for i, b in enumerate(full[topic])}
        idx = [pos.get(b, -1) for b in ev[topic]]
        assert min(idx) >= 0, f"{topic}: a kept message is not one of the full run's (not intact)"
        assert idx == sorted(set(idx)), f"{topic}: kept messages out of order or repeated"
        kept_index[topic] = idx
    assert kept_index["/reducer/state"] == kept_index["/reducer/mesh_forces"]  # the same chunks on both
    # the first message, and the last ones: in the pre-trigger buffer when the run stopped, kept by the rule
    assert kept_index["/reducer/state"][0] == 0 and kept_index["/reducer/state"][-1] == len(full["/reducer/state"]) - 1
    for topic in full:  # every other topic whole (diagnostics and clock, on the wall clock's cadence, left out)
        if topic not in BATCHED:
            assert ev.get(topic) == full[topic], topic
    # intact batches: contiguous sample times at the full rate inside every kept message
    d = decode_twin(read_recording(ev_run / "mcap"))
    dt_full = np.diff(decode_twin(read_recording(full_run / "mcap")).state["time"])
    step = float(np.median(dt_full))
    from wear_reducer.recording.read import full_rate_runs

    t = d.state["time"]
    assert np.all(np.diff(t) > 0)
    for i0, i1 in full_rate_runs(t):
        assert np.allclose(np.diff(t[i0:i1]), step, rtol=1e-6)
    # full rate around every wear update: every full-run batch overlapping [stamp - pre, stamp + post] kept
    dfull = decode_twin(read_recording(full_run / "mcap"))
    tf = dfull.state["time"]
    have = set(np.round(t, 9))
    for w in d.wear:
        near = tf[(tf >= w["stamp"] - PRE) & (tf <= w["stamp"] + POST)]
        assert near.size and set(np.round(near, 9)) <= have, f"wear update at {w['stamp']}: samples dropped"


def test_what_was_kept_is_recorded(runs):
    from wear_reducer.recording.read import read_recording
    from wear_reducer.recording.report import write_report

    full_run, ev_run = runs
    rec = read_recording(ev_run / "mcap")
    assert len(rec.profiles) == 1
    p = rec.profiles[0]
    assert p["profile"] == "events" and p["settings"]["decimation"] == 4 and p["events"].get("wear_update", 0) >= 3
    tops = p["topics"]["/reducer/state"]
    assert tops["dropped"] > 0 and tops["kept_full_rate"] > 0
    summary = json.loads((ev_run / "summary.json").read_text())
    assert summary["recording_profile"]["text"].startswith("events profile: full rate in ")
    assert json.loads((full_run / "summary.json").read_text())["recording_profile"]["text"].startswith("full profile")
    assert read_recording(full_run / "mcap").profiles == []
    rep = write_report(ev_run / "mcap", ev_run / "report")
    text = Path(rep["report"]).read_text()
    assert "## What was kept" in text and "decimated 1:4 elsewhere" in text
    assert rep["complete"]
