"""The recorder node: raw subscriptions of the twin's topics (and any others) into MCAP files.

What it records and how: the docstring of the ``recorder_node`` executable (wear_reducer.recorder_node).
:class:`RecorderNode` is the node; :mod:`wear_reducer.recorder.managed` runs it as a managed node.
"""


from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any, Callable, Iterable

from wear_reducer.framework.runtime import take_waiting, wall_timer
from wear_reducer.messages.ros2msg import TypeNameError, import_message, normalize_type, schema_text
from wear_reducer.messages.seal import SEALED_TOPICS, admit
from wear_reducer.messages.topics import TOPIC_DIAGNOSTICS, TWIN_QOS, TWIN_TOPICS, canonical, rel
from wear_reducer.recorder.config import RecorderConfig
from wear_reducer.recorder.mcap_sink import ChannelInfo, McapSink
from wear_reducer.recorder.profile import METADATA_NAME, ProfileGate

DIAGNOSTICS_TOPIC = TOPIC_DIAGNOSTICS

if TYPE_CHECKING:
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.subscription import Subscription

    from wear_reducer.framework.flow import ProgressReporter

__all__ = ["RecorderNode", "NODE_NAME"]

NODE_NAME = "recorder"
TAKE_BATCH = 256  # messages taken per executor wake-up at most


def _qos_yaml(profiles: Iterable[QoSProfile]) -> str:
    """rosbag2 (version 9) YAML of a list of rclpy QoSProfiles."""
    def dur(d: Duration) -> dict[str, int]:
        ns = int(d.nanoseconds)
        return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    import yaml

    items = [{
        "history": q.history.name.lower(),
        "depth": int(q.depth),
        "reliability": q.reliability.name.lower(),
        "durability": q.durability.name.lower(),
        "deadline": dur(q.deadline),
        "lifespan": dur(q.lifespan),
        "liveliness": q.liveliness.name.lower(),
        "liveliness_lease_duration": dur(q.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
    } for q in profiles]
    return yaml.safe_dump(items, sort_keys=False).strip() if items else ""


class RecorderNode:
    """The recorder: an rclpy Node plus its McapSink.  Usable in-process (call close()).
    ``taking`` False: the files are open but nothing is subscribed until :meth:`start_taking`
    (the managed recorder's configure; activate starts taking); while ``taking`` is False
    again (deactivated) what arrives is held, not written nor counted as taken, and written
    when taking resumes: nothing received is lost."""

    def __init__(self, config: RecorderConfig, node: Node | None = None, log: Callable[[str], Any] = print,
                 taking: bool = True) -> None:
        from rclpy.node import Node
        from rclpy.parameter import Parameter

        self.config = config.validate()
        self.log = log
        self.node = node if node is not None else Node(
            NODE_NAME, parameter_overrides=[Parameter("use_sim_time", value=True)] if config.use_sim_time else [])
        if config.use_sim_time and not self.node.get_parameter("use_sim_time").value:
            self.node.set_parameters([Parameter("use_sim_time", value=True)])
        self.use_sim_time = bool(self.node.get_parameter("use_sim_time").value)
        self._ros_clock = self.node.get_clock()
        self._clock_started = not self.use_sim_time
        self.sink = McapSink(config.output, max_bytes=config.max_bytes, max_duration=config.max_duration,
                             chunk_size=config.chunk_size, compression=config.compression,
                             rosbag2_metadata=config.rosbag2_metadata, first_index=config.split_start)
        self._lock = threading.Lock()
        self._wanted: dict[str, str | None] = {}
        if config.twin:
            # the twin's topics resolved under this node's namespace and remappings (topics.rel)
            self._wanted.update({self._resolve(t): typ for t, typ in TWIN_TOPICS.items()})
        for name, typ in config.topics:
            if typ is not None or name not in self._wanted:
                self._wanted[name] = typ
        self._subs: dict[str, Subscription] = {}
        self._sub_types: dict[str, str] = {}
        self._sub_qos: dict[str, tuple[ReliabilityPolicy, DurabilityPolicy]] = {}
        self._resubscribe: set[str] = set()
        self._closed = False
        self._pending_channel: set[str] = set()  # subscribed, channel not created yet (no publisher seen)
        self.counts: dict[str, int] = {}  # messages written
        self.last_sequence: dict[str, int] = {}  # publication sequence number of the last message taken
        profile = config.recording_profile()
        # the recording profile; under "full" every message taken is written at once (no gate)
        self.gate = None if profile.full else ProfileGate(profile, log)
        # messages taken (the flow control's count: a message in the profile's buffer is taken)
        self.taken: dict[str, int] = self.counts if self.gate is None else {}
        self.lost = 0  # messages the middleware reports lost (message_lost events)
        from collections import deque

        self._own_diagnostics: deque[bytes] = deque(maxlen=32)  # our own /diagnostics, not recorded
        from wear_reducer.messages.seal import guard

        self.seal, self.rejected = guard(self.node)  # the run key (wear_reducer.messages.seal)
        self._diag_pub = None
        if config.diagnostics_period > 0:
            from diagnostic_msgs.msg import DiagnosticArray

            from wear_reducer.messages.topics import keep_last

            self._diag_pub = self.node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                        keep_last(1, transient_local=True))  # topics.py
        self.taking = False
        self._held: list[tuple[str, int, bytes, dict[str, Any]]] = []  # arrived while not taking
        self._discovery_timer = None
        self.progress: ProgressReporter | None = None
        self._flush_timer = wall_timer(self.node, config.flush_interval, self.sink.flush)
        self._diag_timer = None
        if self._diag_pub is not None:
            self._diag_timer = wall_timer(self.node, config.diagnostics_period, self.publish_diagnostics)
        if taking:
            self.start_taking()

    def start_taking(self) -> None:
        """Subscribe (the first time) and write what arrives; what was held meanwhile first."""
        if self._closed:
            return
        if self._discovery_timer is None:
            if self.use_sim_time:
                self.log("recorder: use_sim_time set, waiting for /clock before starting recording...")
            else:
                self._subscribe_typed()
            self._discover()
            self._discovery_timer = wall_timer(self.node, self.config.discovery_period, self._discover)
            if self.config.progress:
                from wear_reducer.framework.flow import ProgressReporter

                self.progress = ProgressReporter(self.node, self.taken, self._ready, last_sequence=self.last_sequence)
        held, self._held = self._held, []
        for item in held:
            self._write(*item)
        self.taking = True

    def hold(self) -> None:
        """Stop writing (deactivated): what arrives is held until :meth:`start_taking`."""
        self.taking = False

    def _subscribe_typed(self) -> None:
        for name, typ in list(self._wanted.items()):
            if typ is not None and name not in self._subs:
                self._subscribe(name, typ)

    def publish_diagnostics(self) -> None:
        """One DiagnosticArray on /diagnostics (sim_node's style: one status, hardware_id the
        node's fully qualified name, string values)."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        from rclpy.serialization import serialize_message

        if self._diag_pub is None or self._closed:
            return
        sk = self.sink
        files = sk.files
        level, msg = DiagnosticStatus.OK, "recording"
        if self.use_sim_time and not self._clock_started:
            msg = "waiting for /clock (use_sim_time)"
        if self.lost or sk.dropped_after_close:
            level, msg = DiagnosticStatus.WARN, f"recording; {self.lost} message(s) lost"
        vals = {
            "bytes_written": str(sk.bytes_written), "messages_written": str(sk.message_count),
            "messages_dropped": str(sk.dropped_after_close), "messages_lost": str(self.lost),
            "files": str(len(files)), "current_file": str(files[-1]) if files else "",
            "topics_subscribed": str(len(self._subs)), "use_sim_time": str(self.use_sim_time).lower(),
            "profile": self.config.profile, **self.rejected.values(),
        }
        if self.rejected.total and level == DiagnosticStatus.OK:
            level, msg = DiagnosticStatus.WARN, f"recording; rejected {self.rejected.text()}"
        if self.gate is not None:  # what the profile decided so far (not losses: its rule)
            f = self.gate.filter
            vals.update({"profile_buffered": str(f.buffered), "profile_dropped": str(sum(f.dropped.values())),
                         "profile_windows": str(len(f.windows.items))})
        s = DiagnosticStatus(level=level, name=f"{self.node.get_name()}: recorder", message=msg,
                             hardware_id=self.node.get_fully_qualified_name(),
                             values=[KeyValue(key=k, value=v) for k, v in vals.items()])
        a = DiagnosticArray(status=[s])
        a.header.stamp = self._ros_clock.now().to_msg()
        data = self.seal.seal(a, DIAGNOSTICS_TOPIC) if self.seal.enforced else serialize_message(a)
        self._own_diagnostics.append(data)
        try:
            self._diag_pub.publish(data)
        except Exception:  # noqa: BLE001 - context shut down while closing
            pass

    def _resolve(self, topic: str) -> str:
        """A topic as this node sees it: a twin topic's relative name under the node's namespace
        and remappings, any other name as ROS resolves it."""
        try:
            return self.node.resolve_topic_name(rel(topic))
        except Exception:  # noqa: BLE001 - an invalid name is reported when subscribing
            return topic

    def _ready(self) -> bool:
        """Every topic of ready_topics is subscribed and matched to a publisher (and taking)."""
        if not self.taking:
            return False
        for t in self.config.ready_topics:
            sub = self._subs.get(self._resolve(t))
            if sub is None or sub.get_publisher_count() < 1:
                return False
        return True

    # -- subscriptions -------------------------------------------------------------------
    def _publisher_qos(self, topic: str) -> tuple[list[QoSProfile], list[Any]]:
        try:
            infos = self.node.get_publishers_info_by_topic(topic)
            return [i.qos_profile for i in infos], [i.topic_type_hash for i in infos]
        except Exception:  # noqa: BLE001 - graph queries can fail during shutdown
            return [], []

    def _choose_qos(self, topic: str) -> QoSProfile:
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

        from wear_reducer.messages.topics import keep_last

        pubs, _ = self._publisher_qos(topic)
        if pubs:
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in pubs)
            latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in pubs)
        else:
            kind = TWIN_QOS.get(canonical(topic), "reliable")
            reliable, latched = kind != "sensor", kind == "latched"
        return keep_last(self.config.qos_depth, reliable, latched)

    def _subscribe(self, topic: str, typ: str) -> None:
        from rclpy.event_handler import SubscriptionEventCallbacks

        try:
            cls = import_message(typ)
            schema = schema_text(typ)
        except TypeNameError as exc:
            self.log(f"recorder: cannot record {topic}: {exc}")
            return
        qos = self._choose_qos(topic)
        callbacks = SubscriptionEventCallbacks(incompatible_qos=lambda ev: self._on_incompatible(topic, ev),
                                               message_lost=self._on_message_lost)
        holder: list[Subscription] = []
        sub = self.node.create_subscription(cls, topic, self._make_callback(topic, holder), qos, raw=True,
                                            event_callbacks=callbacks)
        holder.append(sub)
        self._subs[topic] = sub
        self._sub_types[topic] = typ
        self._sub_qos[topic] = (qos.reliability, qos.durability)
        if not self.sink.has_channel(topic):
            self.sink.set_channel(ChannelInfo(topic=topic, type=typ, schema=schema))
        self.counts.setdefault(topic, 0)
        self.taken.setdefault(topic, 0)
        self.log(f"recorder: subscribed {topic} {typ} {qos.reliability.name.lower()}/{qos.durability.name.lower()}")
        if not self.sink.in_bag(topic):
            self._pending_channel.add(topic)
            self._create_channel_if_published(topic)

    def _create_channel_if_published(self, topic: str) -> None:
        """Create the topic's channel once a publisher is known (rosbag2's create_topic, with
        the offered QoS and type hash of the publishers seen then)."""
        pubs, hashes = self._publisher_qos(topic)
        if pubs:
            self._create_channel(topic, pubs, hashes)

    def _create_channel(self, topic: str, pubs: list[QoSProfile], hashes: list[Any]) -> None:
        typ = self._sub_types[topic]
        h = next((str(x) for x in hashes if x is not None and str(x).startswith("RIHS")), "")
        self._pending_channel.discard(topic)
        self.sink.add_channel(ChannelInfo(topic=topic, type=typ, schema=schema_text(typ),
                                          offered_qos_profiles=_qos_yaml(pubs), type_hash=h))

    def _on_message_lost(self, info: Any) -> None:
        self.lost += int(getattr(info, "total_count_change", 0) or 0)

    def _on_incompatible(self, topic: str, _event: Any) -> None:
        # Handled in the discovery timer (not inside the subscription's own event).
        self._resubscribe.add(topic)

    def _make_callback(self, topic: str, holder: list[Subscription]) -> Callable[..., None]:
        """Callback that writes the message, then takes (up to TAKE_BATCH) more that are
        already waiting: one executor wake-up per batch instead of per message, which is
        what limits a Python executor (several times the throughput for small messages).
        It takes (bytes, message info): rclpy passes the info to a two-argument callback,
        though its annotation names the one-argument form only."""
        channel_ready = [False]
        own = self._own_diagnostics if canonical(topic) == DIAGNOSTICS_TOPIC and self._diag_pub is not None else None
        ros_clock = self._ros_clock if self.use_sim_time else None

        sealed = canonical(topic) in SEALED_TOPICS and self.seal.enforced

        def write(data: bytes, info: dict[str, Any]) -> None:
            if own is not None and data in own:  # the recorder's own diagnostics
                own.remove(data)
                return
            if sealed and not admit(self.node, data, topic):  # a twin run records only its own nodes' messages
                return
            if ros_clock is not None:  # rosbag2 --use-sim-time: the node's ROS time when taken
                log_ns = ros_clock.now().nanoseconds
            else:
                log_ns = info.get("received_timestamp") or time.time_ns()
            if self.taking:
                self._write(topic, log_ns, data, info)
            else:
                self._held.append((topic, log_ns, data, info))

        def callback(data: bytes, info: dict[str, Any]) -> None:
            if not channel_ready[0]:
                if not self.sink.in_bag(topic):
                    self._fill_channel_metadata(topic)
                channel_ready[0] = True
            write(data, info)
            take_waiting(holder, write, TAKE_BATCH)

        return callback

    def _write(self, topic: str, log_ns: int, data: bytes, info: dict[str, Any]) -> None:
        if self.gate is None:
            if self.sink.write(topic, log_ns, data, info.get("source_timestamp") or log_ns):
                self.counts[topic] += 1
                self.last_sequence[topic] = info.get("publication_sequence_number") or 0
            return
        self.taken[topic] = self.taken.get(topic, 0) + 1
        self.last_sequence[topic] = info.get("publication_sequence_number") or 0
        for item in self.gate.offer(topic, log_ns, data, info):
            self._write_kept(*item)

    def _write_kept(self, topic: str, log_ns: int, data: bytes, info: dict[str, Any]) -> None:
        """A message the profile keeps (log_time: when it was taken)."""
        if self.sink.write(topic, log_ns, data, info.get("source_timestamp") or log_ns):
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def _fill_channel_metadata(self, topic: str) -> None:
        """Channel QoS and type hash from the publishers seen when the first message arrives."""
        pubs, hashes = self._publisher_qos(topic)
        self._create_channel(topic, pubs, hashes)

    def _discover(self) -> None:
        if self._closed:
            return
        if not self._clock_started:
            if self._ros_clock.now().nanoseconds == 0:
                return
            self._clock_started = True
            self.log("recorder: sim time /clock found, starting recording")
            self._subscribe_typed()
        for topic in list(self._pending_channel):
            if topic in self._subs and not self.sink.in_bag(topic):
                self._create_channel_if_published(topic)
            else:
                self._pending_channel.discard(topic)
        try:
            graph = dict(self.node.get_topic_names_and_types())
        except Exception:  # noqa: BLE001
            return
        for topic in list(self._resubscribe):
            self._resubscribe.discard(topic)
            sub = self._subs.pop(topic, None)
            new_qos = self._choose_qos(topic)
            if sub is not None and self._sub_qos.get(topic) == (new_qos.reliability, new_qos.durability):
                self._subs[topic] = sub  # nothing better to offer
                continue
            if sub is not None:
                self.node.destroy_subscription(sub)
                self.log(f"recorder: {topic}: a publisher offers an incompatible QoS, resubscribing")
            self._subscribe(topic, self._sub_types[topic])
        for topic, types in graph.items():
            if topic in self._subs or not types:
                continue
            if topic in self._wanted or (self.config.all_topics and not _hidden(topic)):
                typ = self._wanted.get(topic) or types[0]
                try:
                    typ = normalize_type(typ)
                except TypeNameError:
                    continue
                self._subscribe(topic, typ)

    # -- shutdown ------------------------------------------------------------------------
    def stop_subscriptions(self) -> None:
        if self._discovery_timer is not None:
            self._discovery_timer.cancel()

    def close(self) -> dict[str, int]:
        """Destroy subscriptions, finish the files; returns {topic: messages recorded}."""
        if self._closed:
            return dict(self.counts)
        self._closed = True
        if self.progress is not None:
            self.progress.close()
        for t in (self._discovery_timer, self._flush_timer, self._diag_timer):
            if t is None:
                continue
            try:
                self.node.destroy_timer(t)
            except Exception:  # noqa: BLE001
                pass
        for sub in list(self._subs.values()):
            try:
                self.node.destroy_subscription(sub)
            except Exception:  # noqa: BLE001
                pass
        self._subs.clear()
        for item in self._held:  # received while deactivated: written, not lost
            self._write(*item)
        self._held = []
        if self.gate is not None:  # the profile's buffer: what it keeps, then what was kept
            for kept in self.gate.close():
                self._write_kept(*kept)
            self.sink.set_final_metadata(METADATA_NAME, self.gate.metadata())
            self.log(f"recorder: {self.gate.summary()['text']}")
        self.sink.close()
        return dict(self.counts)


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)
