"""``replay --play``: a recording published again onto its topics, like ``ros2 bag play``.

Needs rclpy and the built message packages (imported when :func:`play` is called, so the
rest of :mod:`wear_reducer.recording` works without them).
"""

from __future__ import annotations

import math
import os
import signal
import time
from typing import TYPE_CHECKING, Any, Callable, Iterable, TypedDict

from wear_reducer.framework.runtime import StopFlag, install_signal_handlers
from wear_reducer.recording import PROG
from wear_reducer.recording.read import ReplayError, read_recording

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

__all__ = ["PlayResult", "play"]


class PlayResult(TypedDict):
    """What :func:`play` published."""

    published: dict[str, int]  # [1] messages published per topic
    skipped: dict[str, str]  # topic -> why it was not played
    interrupted: str | None  # what stopped the play early (a signal's name), None when it ran to the end
    wall_s: float  # [s] wall-clock time of the play


def _qos_from_yaml(text: str, fallback: str, depth: int) -> QoSProfile:
    from wear_reducer.messages.topics import keep_last, qos_profile

    try:
        import yaml

        q = (yaml.safe_load(text) or [None])[0] if text else None
    except Exception:  # noqa: BLE001
        q = None
    if not isinstance(q, dict):
        return qos_profile(fallback, depth=depth)
    return keep_last(depth, reliable=str(q.get("reliability")) != "best_effort",
                     transient_local=str(q.get("durability")) == "transient_local")


def play(mcap_path: str | os.PathLike[str], rate: float = 1.0, topics: Iterable[str] | None = None,
         wait_subscribers: float = 1.0, log: Callable[[str], Any] = print) -> PlayResult:
    """Publish a recording back onto its topics, at ``rate`` x the recorded rate (0: as fast as possible).

    The messages go out as recorded (raw cdr bytes, in log-time order, paced by their log
    times); every topic gets a publisher of its recorded type and QoS (reliability and
    durability from ``offered_qos_profiles``).  Waits up to ``wait_subscribers`` s for a
    subscriber on every topic, and at the end until reliable subscribers acknowledged every
    message.  Returns {"published": {topic: n}, "skipped": {topic: reason}, "interrupted": the
    signal's name or None, "wall_s": s}.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate >= 0):
        raise ReplayError(f"rate = {rate!r} is invalid: allowed a finite number > 0 (x the recorded rate) or 0 "
                          "(as fast as possible)")
    if not (math.isfinite(wait_subscribers) and wait_subscribers >= 0):
        raise ReplayError(f"wait_subscribers = {wait_subscribers!r} is invalid: allowed a number of seconds >= 0")
    try:
        import rclpy
        from rclpy.duration import Duration
    except ImportError as exc:
        raise ReplayError(f"--play needs rclpy ({exc}): build the ROS workspace (scripts/build-ros.sh) and "
                          "source scripts/ros-env.sh") from None
    from wear_reducer.messages.ros2msg import TypeNameError, import_message
    from wear_reducer.messages.topics import TWIN_QOS

    rec = read_recording(mcap_path)
    for n in rec.notes:
        log(f"{PROG}: note: {n}")
    want = set(topics) if topics else None
    if want:
        missing = sorted(want - set(rec.channels))
        if missing:
            raise ReplayError(f"topics: {', '.join(missing)} not in the recording (it holds "
                              f"{', '.join(sorted(rec.channels)) or 'no topics'})")
    # Counts per topic, for the publishers' history depth.
    counts: dict[str, int] = {}
    sizes: dict[str, int] = {}
    for ch, _, m in rec.iter_raw(want):
        counts[ch.topic] = counts.get(ch.topic, 0) + 1
        sizes[ch.topic] = sizes.get(ch.topic, 0) + len(m.data)
    skipped: dict[str, str] = {}
    own_context = not rclpy.ok()
    if own_context:
        rclpy.init()
    node = rclpy.create_node("replay_player")
    pubs: dict[str, Any] = {}  # topic -> rclpy Publisher
    stop = StopFlag()  # the runtime's: SIGINT/SIGTERM end the play between two messages
    old = install_signal_handlers(stop)
    published: dict[str, int] = {}
    t_start = time.monotonic()
    try:
        for topic, ch in rec.channels.items():
            if topic not in counts:
                continue
            if ch.message_encoding != "cdr" or ch.schema_encoding != "ros2msg":
                skipped[topic] = f"message encoding {ch.message_encoding!r} is not ROS 2 cdr"
                continue
            try:
                cls = import_message(ch.type)
            except TypeNameError as exc:
                skipped[topic] = str(exc)
                continue
            avg = max(1, sizes[topic] // counts[topic])
            depth = int(max(10, min(counts[topic] + 10, (256 << 20) // avg, 100000)))
            pubs[topic] = node.create_publisher(cls, topic, _qos_from_yaml(ch.qos_yaml, TWIN_QOS.get(topic, "reliable"),
                                                                           depth))
        for t, why in skipped.items():
            log(f"{PROG}: {t}: not played ({why})")
        if not pubs:
            raise ReplayError(f"{mcap_path}: no topic can be played (" +
                              "; ".join(f"{t}: {w}" for t, w in skipped.items()) + ")")
        deadline = time.monotonic() + wait_subscribers
        while time.monotonic() < deadline and any(p.get_subscription_count() < 1 for p in pubs.values()):
            if stop.is_set():
                break
            rclpy.spin_once(node, timeout_sec=0.05)
        if wait_subscribers > 0 and all(p.get_subscription_count() >= 1 for p in pubs.values()):
            time.sleep(0.2)  # let the matched readers finish their handshake
        t0_log = None
        w0 = time.monotonic()
        for ch, _, m in rec.iter_raw(list(pubs)):
            if stop.is_set():
                break
            if t0_log is None:
                t0_log = m.log_time
            if rate > 0:
                target = w0 + (m.log_time - t0_log) * 1e-9 / rate
                while True:
                    d = target - time.monotonic()
                    if d <= 0 or stop.is_set():
                        break
                    time.sleep(min(d, 0.1))
                if stop.is_set():
                    break
            pubs[ch.topic].publish(bytes(m.data))
            published[ch.topic] = published.get(ch.topic, 0) + 1
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=10))
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        node.destroy_node()
        if own_context:
            rclpy.try_shutdown()
    return {"published": published, "skipped": skipped, "interrupted": stop.first,
            "wall_s": time.monotonic() - t_start}

