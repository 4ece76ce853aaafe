"""Start-up handshake and back-pressure between sim_node and the readers that must not
miss a message (the recorder, wear_node, analysis_node).

Reliable KEEP_LAST queues never block a writer: when a reader falls behind by more than
the history depth, DDS overwrites what it has not acknowledged.  So the twin does flow
control itself:

* every gated reader publishes a ReaderProgress on ``/twin/reader_progress``
  (:class:`ProgressReporter`, every ``period_s`` of wall time: this is about how fast
  messages move, not about physics): whether all its endpoints of the run are matched
  (``ready``) and how many messages it has taken per topic since its process started;
* sim_node (:class:`FlowGate`) integrates nothing until every reader it waits for is
  ready and its own publishers are matched to them, and never publishes more than
  ``max_in_flight`` messages per topic ahead of what the slowest of them has taken.  The
  history depth of its publishers is larger than that window, so no message is ever
  overwritten: a slow reader slows the twin down instead of losing data.
* A reader that reports the publication sequence number of the last message it took per
  topic (the recorder does) is exact: sim_node's writers number their messages 1, 2, ...
  A reader that restarts (a new ``instance``) is counted from the point where it reports
  ready again; what was in flight to the old instance (at most ``max_in_flight`` + 1
  messages per topic) and what it had not yet written is what a crash can cost.
"""

from __future__ import annotations

import random
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping

from wear_reducer.messages.topics import TOPIC_READER_PROGRESS, canonical, rel

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

    from wear_reducer.framework.diagnostics import NodeDiagnostics, WorkMargin
    from wear_reducer_interfaces.msg import ReaderProgress

__all__ = ["PROGRESS_TOPIC", "ProgressReporter", "FlowGate", "ReaderView", "sensor_reader"]

PROGRESS_TOPIC = TOPIC_READER_PROGRESS  # canonical; relative on the wire (topics.rel)
RESTART_SETTLE_S = 0.5  # wall time between a restarted reader's ready and the next message to it


def _qos() -> QoSProfile:
    from wear_reducer.messages.topics import qos_profile

    return qos_profile("reliable", 50)


class ProgressReporter:
    """Reader side.  ``counts``: a dict {topic: messages taken} the reader updates (only
    integer increments, so no lock is needed for a reader in one thread); ``ready``: a
    predicate evaluated at each report until it first returns True."""

    def __init__(self, node: Node, counts: Mapping[str, int], ready: Callable[[], bool], period_s: float = 0.05,
                 last_sequence: Mapping[str, int] | None = None) -> None:
        from wear_reducer.framework.runtime import wall_timer
        from wear_reducer_interfaces.msg import ReaderProgress

        self.node = node
        self.counts = counts
        self.last_sequence = last_sequence
        self._ready_fn = ready
        self.ready = False
        self.instance = random.getrandbits(63)
        from wear_reducer.messages.seal import sealed_publisher

        self._pub = sealed_publisher(node, node.create_publisher(ReaderProgress, rel(PROGRESS_TOPIC), _qos()),
                                     PROGRESS_TOPIC)
        self._timer = wall_timer(node, period_s, self.report)

    def report(self) -> None:
        from wear_reducer.messages.convert import reader_progress_to_msg

        if not self.ready:
            try:
                self.ready = bool(self._ready_fn())
            except Exception:  # noqa: BLE001 - graph queries fail while closing
                return
        # canonical topic names: a reader keyed by resolved names (the recorder) and sim_node
        # keyed by its own constants compare under any namespace
        msg = reader_progress_to_msg(self.node.get_fully_qualified_name(), self.instance, self.ready,
                                     {canonical(t): n for t, n in self.counts.items()}, time.time_ns(),
                                     {canonical(t): n for t, n in self.last_sequence.items()}
                                     if self.last_sequence is not None else None)
        try:
            self._pub.publish(msg)
        except Exception:  # noqa: BLE001 - context shut down while closing
            pass

    def close(self) -> None:
        try:
            self._timer.cancel()
            self.node.destroy_timer(self._timer)
        except Exception:  # noqa: BLE001
            pass


def subscriptions_matched(subs: Iterable[Any]) -> bool:
    """Every subscription in ``subs`` has at least one matched publisher."""
    return all(s.get_publisher_count() >= 1 for s in subs)


def sensor_reader(node: Node, sub: Any, topic: str, pub: Any, name: str, values: Callable[[], dict],
                  ready_subscribers: int) -> tuple[dict[str, int], WorkMargin, NodeDiagnostics, ProgressReporter]:
    """The wiring both gated readers of reducer/sensors share (wear_observer_node,
    condition_node), around their own subscription ``sub`` of ``topic`` (kept in each node,
    where a reader sees what it takes): its message count, the real-time margin of the node's
    work (diagnostics.WorkMargin) on /diagnostics under ``name`` beside ``values()``, and the
    ready handshake (``sub`` matched and ``ready_subscribers`` readers of ``pub``).
    (counts, margin, diagnostics, progress)."""
    from wear_reducer.framework.diagnostics import NodeDiagnostics, WorkMargin
    from wear_reducer.messages.seal import guard

    counts = {topic: 0}
    margin = WorkMargin()
    rejected = guard(node)[1]
    diagnostics = NodeDiagnostics(node, name, lambda: {**values(), **margin.values(), **rejected.values()},
                                  rejected.health)
    progress = ProgressReporter(node, counts, lambda: subscriptions_matched([sub]) and
                                pub.get_subscription_count() >= ready_subscribers)
    return counts, margin, diagnostics, progress


@dataclass
class ReaderView:
    """What sim_node knows of one gated reader."""

    name: str
    instance: int | None = None
    ready: bool = False
    received: dict = field(default_factory=dict)
    last_sequence: dict = field(default_factory=dict)  # publication sequence numbers taken, when reported
    base: dict = field(default_factory=dict)  # own published counts when this instance became ready
    restarts: int = 0
    ready_wall: float = 0.0  # monotonic time at which this instance reported ready

    def taken(self, topic: str) -> int:
        """How many of sim_node's messages on ``topic`` this reader is past: the sequence
        number of the last one it took (exact, also after a restart and a loss), else its
        count since it became ready."""
        return max(int(self.last_sequence.get(topic, 0)), self.base.get(topic, 0) + int(self.received.get(topic, 0)))


class FlowGate:
    """sim_node side: the handshake and the in-flight window (module docstring).

    ``readers``: node names to wait for (matched against the fully qualified name or its
    last component); ``publishers``: {topic: rclpy Publisher} of sim_node; ``published``:
    {topic: messages published}, updated by sim_node."""

    def __init__(self, node: Node, readers: Iterable[str], publishers: Mapping[str, Any], published: Mapping[str, int],
                 max_in_flight: int) -> None:
        from wear_reducer_interfaces.msg import ReaderProgress

        self.node = node
        self.views = {r: ReaderView(r) for r in readers}
        self.publishers = publishers
        self.published = published
        self.max_in_flight = int(max_in_flight)
        self._lock = threading.Lock()
        self.changed = threading.Event()
        from wear_reducer.messages.seal import sealed_subscription

        # sealed: a forged report could let sim_node run ahead of a reader (its messages lost) or hold it
        self._sub = sealed_subscription(node, ReaderProgress, PROGRESS_TOPIC, self._on_progress, _qos())

    def _view(self, fqn: str) -> ReaderView | None:
        v = self.views.get(fqn)
        if v is None:
            v = self.views.get(fqn.rsplit("/", 1)[-1])
        return v

    def _on_progress(self, msg: ReaderProgress) -> None:
        from wear_reducer.messages.convert import reader_progress_from_msg

        d = reader_progress_from_msg(msg)
        with self._lock:
            v = self._view(d["node"])
            if v is None:
                return
            if v.instance != d["instance"]:
                if v.instance is not None:
                    v.restarts += 1
                v.instance, v.ready, v.base = d["instance"], False, {}
            if d["ready"] and not v.ready:
                v.ready = True
                v.ready_wall = time.monotonic()
                v.base = {t: int(self.published.get(t, 0)) for t in d["received"]}
            v.received = d["received"]
            v.last_sequence = d["last_sequence"]
        self.changed.set()

    # -- queries -----------------------------------------------------------------------
    def not_ready(self) -> list[str]:
        """Readers (or 'name: topic not matched') that hold the start back; empty when ready."""
        out = []
        with self._lock:
            views = list(self.views.values())
        need: dict[str, int] = {}
        for v in views:
            if not v.ready:
                out.append(v.name if v.instance is None else f"{v.name} (not matched yet)")
                continue
            for t in v.received:
                if t in self.publishers:
                    need[t] = need.get(t, 0) + 1
        for t, n in need.items():
            if self.publishers[t].get_subscription_count() < n:
                out.append(f"{t} (publisher matched to {self.publishers[t].get_subscription_count()} of {n} readers)")
        return out

    def behind(self) -> list[str]:
        """Readers more than max_in_flight messages behind on a topic (empty: go on)."""
        out = []
        with self._lock:
            for v in self.views.values():
                if not v.ready:
                    out.append(f"{v.name} (restarting)")
                    continue
                if v.restarts and time.monotonic() - v.ready_wall < RESTART_SETTLE_S:
                    # A restarted reader reports ready once it sees our publishers; give our
                    # side of the discovery a moment too before publishing to it.
                    out.append(f"{v.name} (matching after a restart)")
                    continue
                out += [f"{v.name} {t} ({lag} in flight)" for t, lag in self._lags(v) if lag > self.max_in_flight]
        return out

    def _lags(self, v: ReaderView) -> list[tuple[str, int]]:
        """(topic, messages published that ``v`` has not taken) for our topics it reads."""
        return [(t, int(self.published.get(t, 0)) - v.taken(t)) for t in v.received if t in self.publishers]

    def caught_up(self) -> list[str]:
        """Readers that have not yet taken everything published (empty: all delivered)."""
        out = []
        with self._lock:
            for v in self.views.values():
                out += [f"{v.name} {t}" for t, lag in self._lags(v) if lag > 0]
        return out

    def restarts(self) -> int:
        with self._lock:
            return sum(v.restarts for v in self.views.values())
