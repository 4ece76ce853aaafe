"""recorder_node as a process, fed by publisher processes over DDS (own domain, localhost).

The recorder starts first and the test waits for its subscriptions; publishers wait for a
matched subscriber and for every message to be acknowledged before they exit, so the
counts are exact.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from twin_samples import KINDS, state_arrays

HERE = Path(__file__).resolve().parent
PUBLISHER = HERE / "twin_samples.py"


class Proc:
    """A child process whose stdout lines are collected by a thread."""

    def __init__(self, args, env):
        self.p = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        for line in self.p.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate(self.lines):
                return
            if self.p.poll() is not None:
                time.sleep(0.2)
                if predicate(self.lines):
                    return
                break
            time.sleep(0.05)
        self.kill()
        raise AssertionError(f"timed out waiting for {what}; output:\n" + "\n".join(self.lines[-40:]))

    def finish(self, timeout=60):
        rc = self.p.wait(timeout=timeout)
        self._t.join(timeout=5)
        return rc

    def kill(self):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()


def start_recorder(env, out, *extra):
    return Proc([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(out), *extra], env)


def wait_subscribed(rec, topics):
    rec.wait_for(lambda ls: all(any(line.startswith(f"recorder: subscribed {t} ") for line in ls) for t in topics),
                 60, f"subscriptions to {topics}")


def publish(env, count, start=0, kinds=tuple(KINDS), samples=10, rate=0.0):
    args = [sys.executable, str(PUBLISHER), "--count", str(count), "--start", str(start),
            "--topics", ",".join(kinds), "--samples", str(samples), "--rate", str(rate)]
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["acked"] is True, res
    return res["published"]


def stop(rec, sig):
    rec.p.send_signal(sig)
    rc = rec.finish(timeout=60)
    assert rc == 0, "\n".join(rec.lines[-30:])
    closed = [line for line in rec.lines if line.startswith("recorder: closed")]
    assert closed, "\n".join(rec.lines[-30:])
    return closed[-1]


def mcap_files(out: Path):
    return sorted(out.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))


def read_mcap_ros2(files):
    """Every message decoded by mcap_ros2: {topic: [decoded ...]} plus the summaries."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, summaries = {}, []
    for f in files:
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            summaries.append(reader.get_summary())
            for _, channel, _, ros in reader.iter_decoded_messages(log_time_order=False):
                out.setdefault(channel.topic, []).append(ros)
    return out, summaries


def read_rosbags(paths):
    """Every message decoded by rosbags (an independent implementation)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out = {}
    with AnyReader([Path(p) for p in paths], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages(connections=reader.connections):
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    return out


def frame_ids(msgs):
    return [int(m.header.frame_id.split(":")[1]) for m in msgs]


def test_bad_arguments_exit_2_naming_the_parameter(ros_env, tmp_path):
    cases = [
        (["--max-bytes", "1000"], "max_bytes = 1000 is invalid: allowed 0"),
        (["--max-duration", "0.5"], "max_duration = 0.5 is invalid"),
        (["/bad topic!"], "topics: '/bad topic!' is invalid"),
        (["/ok:not_a_type"], "message type 'not_a_type' is invalid"),
        (["--ros-args", "-p", "chunk_size:=5"], "chunk_size = 5 is invalid: allowed an integer in [1024, 67108864]"),
    ]
    for args, expected in cases:
        r = subprocess.run([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(tmp_path / "x"), *args],
                           env=ros_env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert expected in r.stderr, (args, r.stderr)
    assert not list(tmp_path.glob("x/*.mcap"))


def test_twin_topics_recorded_across_publisher_restart_and_read_by_two_readers(ros_env, tmp_path):
    import yaml

    out = tmp_path / "run"
    rec = start_recorder(ros_env, out)  # default: every twin topic
    try:
        wait_subscribed(rec, [t for t, _ in KINDS.values()])
        first = publish(ros_env, 40, start=0, samples=12)
        second = publish(ros_env, 25, start=40, samples=12)  # the publisher restarts: new process
        closed = stop(rec, signal.SIGINT)
    finally:
        rec.kill()
    expected = Counter(first) + Counter(second)
    assert closed.startswith("recorder: closed on SIGINT: 325 messages")
    files = mcap_files(out)
    assert len(files) == 1

    by_topic, (summary,) = read_mcap_ros2(files)
    assert {t: len(v) for t, v in by_topic.items()} == dict(expected)
    assert summary.statistics.message_count == sum(expected.values())
    assert summary.chunk_indexes and summary.statistics.chunk_count == len(summary.chunk_indexes)
    for ch in summary.channels.values():
        qos = yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert qos and qos[0]["reliability"] == "reliable"
        want = "transient_local" if ch.topic in ("/reducer/wear_state", "/diagnostics") else "volatile"  # topics.py: latched
        assert qos[0]["durability"] == want
        assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        assert summary.schemas[ch.schema_id].encoding == "ros2msg"
    # Every message of both publisher runs, in order, with its values.
    for topic, msgs in by_topic.items():
        assert frame_ids(msgs) == list(range(65)), topic
    for m in by_topic["/reducer/state"]:
        i = int(m.header.frame_id.split(":")[1])
        a = state_arrays(i, 12)
        np.testing.assert_array_equal(np.reshape(m.sun_planet_displacement, (12, 3)), a["sun_planet_displacement"])
        np.testing.assert_array_equal(m.time, a["time"])
        assert m.motor_speed == 100.0 + i and list(m.shaft_names) == ["input", "output"]
    w = by_topic["/reducer/wear_state"][-1]
    assert w.mesh_cycles == 64e10 and w.meshes[0].mesh == "sun_planet"
    assert list(w.meshes[0].stiffness_harmonic_phase) == pytest.approx([0.1, 0.2, 64.3])
    p = by_topic["/reducer/poincare"][10]
    assert p.first_period_index == 10 and list(p.states.sun_planet_displacement) == pytest.approx([1e-5, 1.01e-5, 1.02e-5])

    # rosbags, on the bare file and on the folder (metadata.yaml): same counts, same values.
    for source in (files, [out]):
        rb = read_rosbags(source)
        assert {t: len(v) for t, v in rb.items()} == dict(expected), source
        for topic, msgs in rb.items():
            assert frame_ids(msgs) == list(range(65)), (source, topic)
        st = rb["/reducer/state"][5]
        np.testing.assert_array_equal(st.planet_ring_velocity.reshape(12, 3), state_arrays(5, 12)["planet_ring_velocity"])
        ly = rb["/reducer/lyapunov"][3]
        assert ly.value == pytest.approx(-0.17) and ly.motion_class == 3
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 325
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
            if t["message_count"]} == dict(expected)


def test_sigterm_with_size_split_leaves_complete_indexed_files(ros_env, tmp_path):
    out = tmp_path / "split"
    rec = start_recorder(ros_env, out, "--no-twin", "/reducer/state:wear_reducer_interfaces/msg/ReducerState",
                         "--max-bytes", str(256 * 1024), "--chunk-size", str(32 * 1024))
    try:
        wait_subscribed(rec, ["/reducer/state"])
        published = publish(ros_env, 150, kinds=("state",), samples=200)  # ~20 kB each, ~3 MB
        closed = stop(rec, signal.SIGTERM)
    finally:
        rec.kill()
    assert closed.startswith("recorder: closed on SIGTERM: 150 messages")
    files = mcap_files(out)
    assert len(files) >= 5
    by_topic, summaries = read_mcap_ros2(files)
    assert len(by_topic["/reducer/state"]) == published["/reducer/state"] == 150
    assert frame_ids(by_topic["/reducer/state"]) == list(range(150))
    for f, s in zip(files, summaries):
        assert s is not None and s.statistics.message_count > 0 and s.chunk_indexes, f
        assert f.stat().st_size <= 256 * 1024 + 64 * 1024, f  # at most about one chunk over
    rb = read_rosbags([out])
    assert frame_ids(rb["/reducer/state"]) == list(range(150))


def test_sigkill_leaves_every_finished_chunk_recoverable(ros_env, tmp_path):
    from mcap.writer import MCAP0_MAGIC
    from mcap_ros2.decoder import DecoderFactory

    from wear_reducer.recorder.mcap_sink import recover_mcap

    out = tmp_path / "killed"
    rec = start_recorder(ros_env, out, "--no-twin", "/reducer/mesh_forces:wear_reducer_interfaces/msg/MeshForces",
                         "--chunk-size", "4096", "--flush-interval", "0.2")
    try:
        wait_subscribed(rec, ["/reducer/mesh_forces"])
        publish(ros_env, 200, kinds=("forces",), samples=10)
        (path,) = mcap_files(out)
        # Wait until the periodic flush has put all 200 messages into finished chunks, then SIGKILL.
        deadline = time.monotonic() + 30
        while len(recover_mcap(path)["messages"]) < 200 and time.monotonic() < deadline:
            time.sleep(0.1)
        os.kill(rec.p.pid, signal.SIGKILL)
        assert rec.finish(timeout=30) == -signal.SIGKILL
    finally:
        rec.kill()
    assert not any(line.startswith("recorder: closed") for line in rec.lines)
    got = recover_mcap(path)
    assert got["complete"] is False  # no footer: the process never closed the file
    (schema,) = got["schemas"].values()
    dec = DecoderFactory().decoder_for("cdr", schema)
    msgs = [dec(m.data) for m in got["messages"]]
    assert frame_ids(msgs) == list(range(200))
    a = state_arrays(199, 10)
    np.testing.assert_array_equal(np.reshape(msgs[-1].planet_ring_force, (10, 3)), 2e3 + a["planet_ring_displacement"] * 1e9)
    assert path.read_bytes()[-8:] != MCAP0_MAGIC  # no footer: not closed, yet nothing finished is lost


def test_all_topics_discovers_untyped_topics_from_the_graph(ros_env, tmp_path):
    out = tmp_path / "all"
    rec = start_recorder(ros_env, out, "--no-twin", "--all", "--discovery-period", "0.1")
    try:
        rec.wait_for(lambda ls: any(line.startswith("recorder: recording to") for line in ls), 60, "recorder start")
        # The types are learned from the publishers; the publisher waits until it is matched.
        published = publish(ros_env, 20, kinds=("wear", "lyapunov"))
        stop(rec, signal.SIGINT)
    finally:
        rec.kill()
    by_topic, (summary,) = read_mcap_ros2(mcap_files(out))
    assert {t: len(by_topic.get(t, [])) for t in published} == published
    assert frame_ids(by_topic["/reducer/wear_state"]) == list(range(20))
    subscribed = [line for line in rec.lines if line.startswith("recorder: subscribed /reducer/wear_state ")]
    # QoS chosen from the publisher: reliable and transient local (latched).
    assert subscribed and subscribed[0].endswith("reliable/transient_local")
