"""The recording profile's keep/decimate rule as a pure function (no ROS, no clock), its
event detection, and the validation of its settings (recorder, twin command line).

Synthetic streams: messages of 0.1 s of simulated time each on /reducer/state, offered in
order; events as (t0, t1, kind)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pytest

from wear_reducer.messages.recording_profile import (
    EventDetector,
    ProfileError,
    ProfileFilter,
    RecordingProfile,
    describe,
)

STATE = "/reducer/state"
DT = 0.1  # simulated seconds per message


def events_profile(**kw) -> RecordingProfile:
    base = {"profile": "events", "decimation": 1000, "pre_trigger_s": 0.3, "post_trigger_s": 0.2,
            "event_latency_s": 1.0}
    return RecordingProfile(**{**base, **kw})


def run(profile: RecordingProfile, n: int, events: dict[int, tuple[float, float]] | None = None,
        topic: str = STATE) -> tuple[list[int], ProfileFilter]:
    """Offer n messages (index i covers [i DT, (i + 1) DT]); events[i] is raised just before
    message i is offered.  Returns the indices written, in the order written."""
    f: ProfileFilter[int] = ProfileFilter(profile)
    out: list[int] = []
    for i in range(n):
        if events and i in events:
            f.event(*events[i], "wear_update")
        out += f.offer(topic, i * DT, (i + 1) * DT - 1e-9, i)
    out += f.close()
    return out, f


def overlapping(a: float, b: float, n: int) -> set[int]:
    return {i for i in range(n) if i * DT <= b and (i + 1) * DT - 1e-9 >= a}


def test_full_profile_passes_everything_at_once():
    f: ProfileFilter[int] = ProfileFilter(RecordingProfile())
    assert [f.offer(STATE, i * DT, (i + 1) * DT, i) for i in range(5)] == [[0], [1], [2], [3], [4]]
    assert f.close() == [] and f.buffered == 0


def test_other_topics_are_whole_and_immediate():
    f: ProfileFilter[str] = ProfileFilter(events_profile())
    for topic in ("/reducer/poincare", "/reducer/wear_state", "/reducer/lyapunov", "/reducer/operating_point",
                  "/diagnostics", "/clock"):
        assert f.offer(topic, 1.0, 1.0, topic) == [topic]


def test_pre_trigger_buffer_holds_the_samples_before_an_event():
    n = 100
    # the event (t = 5.0) is reported 0.5 s (simulated) after it happened: within event_latency_s
    kept, f = run(events_profile(), n, {55: (5.0, 5.0)})
    want = overlapping(5.0 - 0.3, 5.0 + 0.2, n) | {0}  # the window and the decimation's index 0
    end = n * DT - 1e-9  # the last sample
    stop = overlapping(end - 0.3, end + 0.2, n)  # the end of the recording is an event
    assert set(kept) == want | stop
    assert {47, 48, 49} <= set(kept)  # before the event
    assert kept == sorted(kept)  # in order
    assert f.summary()["late_events"] == 0


def test_post_window_after_an_event():
    n = 60
    kept, _ = run(events_profile(pre_trigger_s=0.0, post_trigger_s=0.45), n, {20: (2.0, 2.0)})
    assert {20, 21, 22, 23, 24} <= set(kept) and 25 not in kept and 19 not in kept  # 19 ends before 2.0


def test_decimation_between_events():
    n = 50
    kept, f = run(events_profile(decimation=7, pre_trigger_s=0.0, post_trigger_s=0.0), n)
    assert set(kept) == {i for i in range(n) if i % 7 == 0} | {n - 1}  # and the stop event at the end
    s = f.summary()["topics"][STATE]
    assert s["kept_full_rate"] + s["kept_decimated"] == len(kept) and s["dropped"] == n - len(kept)


def test_event_at_the_very_start_and_end():
    n = 30
    kept, _ = run(events_profile(pre_trigger_s=0.25, post_trigger_s=0.25), n, {0: (0.0, 0.0)})
    assert {0, 1, 2} <= set(kept) and 3 not in kept
    assert {27, 28, 29} <= set(kept) and 26 not in kept  # close(): the last pre_trigger_s
    # an event at the last sample, reported with the last message
    kept, f = run(events_profile(), n, {n - 1: ((n - 1) * DT, n * DT)})
    assert {26, 27, 28, 29} <= set(kept)


def test_overlapping_windows_merge():
    n = 80
    kept, f = run(events_profile(), n, {31: (3.0, 3.0), 34: (3.3, 3.4)})
    assert set(range(27, 37)) <= set(kept)  # [2.7, 3.6] whole
    s = f.summary()
    assert s["full_rate_windows"] == 2  # the merged one and the end
    assert math.isclose(s["full_rate_s"], (3.6 - 2.7) + 0.3, rel_tol=1e-9)


def test_an_event_later_than_the_latency_cannot_reach_back():
    n = 100
    kept, f = run(events_profile(event_latency_s=0.5), n, {80: (5.0, 5.0)})  # reported 3 s late
    assert 48 not in kept and f.summary()["late_events"] == 1
    assert "too late" in describe(f.summary())


def test_the_rule_is_per_message_index_so_state_and_forces_match():
    p = events_profile(decimation=3)
    f: ProfileFilter[tuple[str, int]] = ProfileFilter(p)
    out = []
    for i in range(40):  # one chunk = one message on each topic, interleaved as they arrive
        if i == 20:
            f.event(2.0, 2.0, "wear_update")
        out += f.offer(STATE, i * DT, (i + 1) * DT, (STATE, i))
        out += f.offer("/reducer/mesh_forces", i * DT, (i + 1) * DT, ("/reducer/mesh_forces", i))
    out += f.close()
    by = {t: [i for tt, i in out if tt == t] for t in (STATE, "/reducer/mesh_forces")}
    assert by[STATE] == by["/reducer/mesh_forces"] == sorted(by[STATE])


def test_uses_no_clock():
    src = Path(__import__("wear_reducer.messages.recording_profile", fromlist=["x"]).__file__).read_text()
    for word in ("import time", "monotonic", "datetime", "time.time"):
        assert word not in src


def test_event_detector():
    d = EventDetector(events_profile(torque_band_nm=1.0, force_band_n=10.0))
    assert d.lyapunov(1.0, 0.5, 1) is None  # the first verdict is no change
    assert d.lyapunov(2.0, 0.5, 1) is None
    assert d.lyapunov(3.0, 0.5, 3) == (2.5, 3.0, "motion_class")
    assert d.operating_point(0.0, 5.0) is None
    assert d.operating_point(1.0, 0.5) is None and d.operating_point(2.0, -0.5) is None  # inside the band
    assert d.operating_point(3.0, -2.0) == (3.0, 3.0, "torque_reversal")
    assert d.mesh_forces(0.0, 0.1, 100.0) is None
    assert d.mesh_forces(0.1, 0.2, -50.0) == (0.1, 0.2, "force_reversal")
    assert d.sim_status(4.0, "running") is None
    assert d.sim_status(5.0, "finished") == (5.0, 5.0, "sim_stop")
    assert d.sim_status(5.0, "finished") is None  # repeated diagnostics: one event


@pytest.mark.parametrize("kw, words", [
    ({"profile": "sometimes"}, ["profile", "full, events"]),
    ({"decimation": 0}, ["decimation", "[1, 1e+06]"]),
    ({"decimation": 2.5}, ["decimation", "integer"]),
    ({"decimation": True}, ["decimation"]),
    ({"pre_trigger_s": -0.1}, ["pre_trigger_s", "[0, 60] s", "simulated"]),
    ({"post_trigger_s": float("nan")}, ["post_trigger_s", "[0, 600] s"]),
    ({"event_latency_s": "1"}, ["event_latency_s"]),
    ({"torque_band_nm": -1.0}, ["torque_band_nm", "N m"]),
    ({"force_band_n": float("inf")}, ["force_band_n", "N"]),
])
def test_settings_are_validated(kw, words):
    with pytest.raises(ProfileError) as e:
        RecordingProfile(**kw)
    for w in words:
        assert w in str(e.value)


def test_recorder_config_names_the_bad_setting():
    from wear_reducer.recorder.config import RecorderConfig, RecorderConfigError

    RecorderConfig(profile="events").validate()
    with pytest.raises(RecorderConfigError, match=r"pre_trigger_s = 100.0 is invalid: allowed a number in \[0, 60\]"):
        RecorderConfig(profile="events", pre_trigger_s=100.0).validate()
    with pytest.raises(RecorderConfigError, match="profile = 'some' is invalid"):
        RecorderConfig(profile="some").validate()


def _twin_args(*argv):
    from wear_reducer.twin import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(list(argv))


def test_twin_profile_defaults_and_overrides():
    from wear_reducer.messages.recording_profile import DRIVE_CYCLE_PROFILE
    from wear_reducer.orchestration.children import recorder_arguments, rerun_arguments
    from wear_reducer.orchestration.scenarios import SCENARIOS, record_profile

    a = _twin_args()
    a.recorder_set = {}
    assert record_profile(a, SCENARIOS["steady"])["profile"] == "full"
    assert record_profile(a, SCENARIOS["wear-story"])["profile"] == "full"
    assert record_profile(a, SCENARIOS["drive-cycle"]) == DRIVE_CYCLE_PROFILE.as_dict()
    a = _twin_args("--record-profile", "full")
    a.recorder_set = {}
    assert record_profile(a, SCENARIOS["drive-cycle"])["profile"] == "full"
    a = _twin_args("--record-profile", "events")
    a.recorder_set = {"decimation": 4}
    prof = record_profile(a, SCENARIOS["steady"])
    assert prof["profile"] == "events" and prof["decimation"] == 4
    args = recorder_arguments("/x", {"sim_node": {}}, 0, prof)
    assert args[args.index("--profile") + 1] == "events" and args[args.index("--decimation") + 1] == "4"
    full = RecordingProfile().as_dict()
    assert "--profile" not in recorder_arguments("/x", {"sim_node": {}}, 0, full)  # today's command line
    assert rerun_arguments("/x.rrd", full) == ["--rrd", "/x.rrd"]
    assert "--profile-json" in rerun_arguments("/x.rrd", prof)
    a.recorder_set = {"decimation": 0}
    with pytest.raises(ValueError, match=r"recorder\.decimation = 0 is invalid"):
        record_profile(a, SCENARIOS["steady"])
    a.recorder_set = {"nonsense": 1}
    with pytest.raises(ValueError, match=r"recorder\.nonsense: unknown setting"):
        record_profile(a, SCENARIOS["steady"])


def test_twin_set_recorder_through_build_config():
    from wear_reducer.orchestration.scenarios import build_config

    cfg = build_config(_twin_args("--scenario", "steady", "--record-profile", "events",
                                  "--set", "recorder.post_trigger_s=0.05"))
    assert cfg["record_profile"]["post_trigger_s"] == 0.05
    with pytest.raises(ValueError, match=r"recorder\.pre_trigger_s = -1 is invalid"):
        build_config(_twin_args("--scenario", "steady", "--record-profile", "events",
                                "--set", "recorder.pre_trigger_s=-1"))


def test_full_rate_runs_split_at_gaps():
    import numpy as np

    from wear_reducer.recording.read import full_rate_runs

    t = np.concatenate([np.arange(10) * 0.1, 5 + np.arange(5) * 0.1, [9.0]])
    assert full_rate_runs(t) == [(0, 10), (10, 15), (15, 16)]
    assert full_rate_runs(np.arange(4.0)) == [(0, 4)]
    assert full_rate_runs(np.zeros(0)) == []


# -- the recorder process with the events profile (synthetic publishers over DDS) ---------------
def test_recorder_events_profile_decides_its_buffer_on_sigint(ros_env, tmp_path):
    """Everything stays in the pre-trigger buffer (latency far beyond the stream) until SIGINT;
    then the rule decides it: every 5th message and the last pre_trigger_s (the end is an
    event) are written, intact and in order, and the metadata record says so."""
    import signal

    from test_recorder_process import publish, read_mcap_ros2, start_recorder, stop, wait_subscribed
    from twin_samples import DT as SAMPLE_DT

    from wear_reducer.recording.read import read_recording

    out = tmp_path / "rec"
    samples = 10  # 1 ms of simulated time per message
    rec = start_recorder(ros_env, out, "--profile", "events", "--decimation", "5", "--pre-trigger", "0.0035",
                         "--post-trigger", "0", "--event-latency", "600")
    try:
        wait_subscribed(rec, ["/reducer/state", "/reducer/mesh_forces"])
        n = publish(ros_env, 40, kinds=("state", "forces"), samples=samples)
        assert n["/reducer/state"] == n["/reducer/mesh_forces"] == 40
        closed = stop(rec, signal.SIGINT)
    finally:
        rec.kill()
    assert "events profile" in "\n".join(rec.lines)
    by_topic, _ = read_mcap_ros2(sorted(out.glob("*.mcap")))
    end = 40 * samples * SAMPLE_DT
    want = [i for i in range(40) if i % 5 == 0 or (i + 1) * samples * SAMPLE_DT > end - 0.0035 - SAMPLE_DT]
    for topic in ("/reducer/state", "/reducer/mesh_forces"):
        got = [int(round(m.time[0] / (samples * SAMPLE_DT))) for m in by_topic[topic]]
        assert got == want, (topic, got)
        assert all(len(m.time) == samples for m in by_topic[topic])  # whole batches
    (p,) = read_recording(out).profiles
    assert p["topics"]["/reducer/state"] == {"kept_full_rate": 4, "kept_decimated": len(want) - 4,
                                             "dropped": 40 - len(want)}
    assert closed.startswith("recorder: closed on SIGINT")


def test_recorder_profile_bad_arguments_exit_2(ros_env, tmp_path):
    import subprocess
    import sys

    cases = [(["--profile", "often"], "profile = 'often' is invalid: allowed one of full, events"),
             (["--decimation", "0"], "decimation = 0 is invalid: allowed an integer in [1, 1e+06]"),
             (["--ros-args", "-p", "pre_trigger_s:=-1.0"], "pre_trigger_s = -1.0 is invalid")]
    for args, expected in cases:
        r = subprocess.run([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(tmp_path / "x"), *args],
                           env=ros_env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and expected in r.stderr, (args, r.stdout, r.stderr)
