"""``replay --play``: the recording published again; a subscriber gets every message, byte for byte."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest
from test_replay_common import TOPIC_TYPES, no_traceback, write_twin_recording


class RawCounter:
    """An in-process rclpy node (own context and domain) taking raw messages of the twin topics."""

    def __init__(self, domain: int, topics: dict):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from wear_reducer.messages.ros2msg import import_message
        from wear_reducer.messages.topics import qos_profile

        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("replay_test_counter", context=self.ctx)
        self.got: dict[str, list[bytes]] = {t: [] for t in topics}
        for t, ty in topics.items():
            q = qos_profile("latched" if t == "/reducer/wear_state" else "reliable", depth=5000)
            self.node.create_subscription(import_message(ty), t, lambda b, t=t: self.got[t].append(bytes(b)), q,
                                          raw=True)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._spin, daemon=True)
        self._t.start()

    def _spin(self):
        while not self._stop.is_set():
            self.ex.spin_once(timeout_sec=0.05)

    def counts(self):
        return {t: len(v) for t, v in self.got.items()}

    def close(self):
        self._stop.set()
        self._t.join(timeout=10)
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)


@pytest.fixture
def recording(tmp_path):
    return write_twin_recording(tmp_path / "run", batches=30, samples=100)


def _recorded_bytes(path):
    from mcap.reader import make_reader

    out = {}
    with open(path, "rb") as fh:
        for _, ch, m in make_reader(fh).iter_messages(log_time_order=True):
            out.setdefault(ch.topic, []).append(bytes(m.data))
    return out


@pytest.mark.parametrize("rate", ["2", "0"])
def test_play_republishes_every_message_to_a_subscriber(recording, ros_env, ros_domain, rate):
    expected = recording["counts"]
    assert expected["/reducer/poincare"] == 288 and expected["/reducer/wear_state"] == 3
    counter = RawCounter(ros_domain, TOPIC_TYPES)
    try:
        r = subprocess.run([sys.executable, "-m", "wear_reducer.recording.cli", str(recording["path"]), "--play",
                            "--rate", rate, "--wait-subscribers", "30", "--json"],
                           env=ros_env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout + r.stderr
        assert no_traceback(r.stdout + r.stderr)
        res = json.loads(r.stdout.strip().splitlines()[-1])
        assert res["published"] == expected and res["skipped"] == {} and res["interrupted"] is None
        assert f"replay: published {sum(expected.values())} message(s) on 5 topic(s)" in r.stdout
        # The player waited for every reliable message to be acknowledged before it exited.
        deadline = time.monotonic() + 30
        while counter.counts() != expected and time.monotonic() < deadline:
            time.sleep(0.05)
        assert counter.counts() == expected
        assert counter.got == _recorded_bytes(recording["path"])  # same bytes, same order per topic
    finally:
        counter.close()
    assert not (recording["path"].parent / "report").exists()  # --play without --out writes no report


def test_play_only_the_topics_asked_for(recording, ros_env, ros_domain, tmp_path):
    counter = RawCounter(ros_domain, {"/reducer/wear_state": TOPIC_TYPES["/reducer/wear_state"],
                                      "/reducer/lyapunov": TOPIC_TYPES["/reducer/lyapunov"]})
    try:
        r = subprocess.run([sys.executable, "-m", "wear_reducer.recording.cli", str(recording["path"]), "--play",
                            "--rate", "0", "--topics", "/reducer/wear_state", "/reducer/lyapunov",
                            "--wait-subscribers", "30", "--out", str(tmp_path / "rep")],
                           env=ros_env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout + r.stderr
        deadline = time.monotonic() + 30
        want = {"/reducer/wear_state": 3, "/reducer/lyapunov": 3}
        while counter.counts() != want and time.monotonic() < deadline:
            time.sleep(0.05)
        assert counter.counts() == want
    finally:
        counter.close()
    # With --out the report is written as well (of the same topics).
    text = (tmp_path / "rep" / "report.md").read_text()
    assert "| `/reducer/wear_state` |" in text and "wear.png" in text
