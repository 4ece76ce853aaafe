"""Seals on the twin's messages: who may write its inputs (issue #24 item 1).

Any node on the twin's ROS domain can publish on its topics, and rclpy does not say who
wrote a message: Jazzy's ``MessageInfo`` holds the source and reception timestamps and
sequence numbers only (measured: ``{'source_timestamp', 'received_timestamp',
'publication_sequence_number', 'reception_sequence_number'}``), not the writer's GID, and
the graph (``get_publishers_info_by_topic``) lists the writers of a topic without tying a
message to one of them.  A node name proves nothing either: a forger can take any name.
The PyPI Fast DDS build has no DDS Security plugins (docs/twin.md, "Who may write"), so
the middleware cannot authenticate writers here.

So the twin authenticates the messages themselves.  ``wear-reducer twin`` makes a key for
the run (:func:`new_key`; or takes the user's, ``WEAR_REDUCER_RUN_KEY`` in its
environment) and hands it to the nodes it starts through the environment (never on the ROS
domain).  Every writer of the run seals each message: ``header.frame_id`` (unused
otherwise) carries ``seal1:`` and a truncated HMAC-SHA256 of the serialized message (with
the tag's place zeroed) and of its canonical topic name, so a seal cannot be moved to
other content or to another topic.  Readers of the run check the seal on the bytes as they
arrive (raw subscriptions need no decoding for that) and drop what fails, counting it.  A
copy of a genuine message passes the seal; the readers' own sequence checks (a second
WearState for a block, an operating point that goes back in time) catch a replay.

A node started without the key (a node script without the twin) seals nothing and checks
nothing: it is open, as ROS is, and only the content checks apply.

Layout of a sealed message in CDR (little endian, every twin message starts with a
``std_msgs/Header``): 4 bytes of encapsulation, the stamp (8 bytes), the frame_id's
length (4 bytes: 39) and its characters from byte 16: ``seal1:`` then 32 hex digits.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from typing import Any, Mapping

from wear_reducer.messages.topics import TOPIC_CLOCK, WRITERS

__all__ = ["CALLER", "ENV_KEY", "Rejected", "admit", "Seal", "SealedPublisher", "SEALED_TOPICS", "guard", "guard_lifecycle",
           "new_key", "refuse_remote_control", "sealed_publisher", "sealed_subscription"]

ENV_KEY = "WEAR_REDUCER_RUN_KEY"
#: the twin topics whose writers seal: all of topics.py's but /clock, whose message has no
#: std_msgs/Header (the twin ends a run on an ERROR in /diagnostics, so that is sealed too)
SEALED_TOPICS = tuple(t for t in WRITERS if t != TOPIC_CLOCK)

_PREFIX = b"seal1:"
_TAG = 32  # hex digits: 128 bits of the HMAC
_LEN_AT, _STR_AT = 12, 16  # frame_id's length and first character in the CDR bytes
_TAG_AT = _STR_AT + len(_PREFIX)
_FRAME_LEN = (len(_PREFIX) + _TAG + 1).to_bytes(4, "little")  # characters and the terminating NUL
_PLACEHOLDER = (_PREFIX + b"0" * _TAG).decode()
_ZEROS = b"0" * _TAG


def _content_end(v: memoryview) -> int:
    """Length of ``v`` without its trailing zero bytes (the tag, never zero bytes, stops it)."""
    n = len(v)
    while n > _TAG_AT + _TAG:
        k = max(_TAG_AT + _TAG, n - 4096)
        chunk = bytes(v[k:n]).rstrip(b"\0")
        if chunk:
            return k + len(chunk)
        n = k
    return n


def new_key() -> str:
    """A fresh run key: 32 random bytes as hex."""
    return secrets.token_hex(32)


class Seal:
    """Seals and checks messages with a run key; without a key (``enforced`` False) it
    passes everything through."""

    def __init__(self, key: str | None) -> None:
        key = (key or "").strip()
        if key and (len(key) < 32 or any(c not in "0123456789abcdefABCDEF" for c in key)):
            raise ValueError(f"{ENV_KEY} is invalid: allowed at least 32 hex digits (wear_reducer.messages.seal.new_key)")
        self._key = bytes.fromhex(key) if key and len(key) % 2 == 0 else key.encode()
        self.enforced = bool(key)

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Seal:
        return cls((os.environ if env is None else env).get(ENV_KEY))

    def _mac(self, topic: str, data: bytes | bytearray) -> bytes:
        """The tag of ``data`` read with its tag's place as zeros (no copy of the message) and
        without its trailing zero bytes: the middleware pads a payload to a multiple of 4
        bytes with zeros (measured: 85 bytes sent, 88 received), which must not matter."""
        from wear_reducer.messages.topics import canonical

        v = memoryview(data)
        h = hmac.new(self._key, canonical(topic).encode() + b"\0", hashlib.sha256)
        h.update(v[:_TAG_AT])
        h.update(_ZEROS)
        h.update(v[_TAG_AT + _TAG:_content_end(v)])
        return h.hexdigest()[:_TAG].encode()

    def seal(self, msg: Any, topic: str) -> Any:
        """What to publish for ``msg`` on ``topic``: its serialized bytes with the seal
        (rclpy publishes bytes as they are), or the message itself when no key is set."""
        if not self.enforced:
            return msg
        from rclpy.serialization import serialize_message

        msg.header.frame_id = _PLACEHOLDER
        b = bytearray(serialize_message(msg))
        b[_TAG_AT:_TAG_AT + _TAG] = self._mac(topic, b)
        return bytes(b)

    def check_raw(self, data: bytes, topic: str) -> str:
        """'' when the serialized message ``data`` on ``topic`` carries this run's seal (or
        no key is set), else why not."""
        if not self.enforced:
            return ""
        if len(data) <= _TAG_AT + _TAG or data[_LEN_AT:_STR_AT] != _FRAME_LEN or \
                data[_STR_AT:_TAG_AT] != _PREFIX:
            return "not sealed"
        tag = bytes(data[_TAG_AT:_TAG_AT + _TAG])
        return "" if hmac.compare_digest(tag, self._mac(topic, data)) else "wrong seal"

    def token(self, node_name: str, transition_id: int, counter: int) -> str:
        """A lifecycle request's seal, in ``transition.label``: the node, the transition and a
        counter that only grows (a recorded request cannot be replayed)."""
        mac = hmac.new(self._key, f"{node_name}:{int(transition_id)}:{int(counter)}".encode(), hashlib.sha256)
        return f"seal1:{int(counter)}:{mac.hexdigest()[:_TAG]}"

    def check_token(self, label: str, node_name: str, transition_id: int, after: int) -> tuple[str, int]:
        """('' or why not, counter) of a lifecycle request's ``label`` for ``node_name``;
        the counter must exceed ``after``, the last one taken."""
        parts = label.split(":")
        if len(parts) != 3 or parts[0] != "seal1" or not parts[1].isdigit():
            return "not sealed", after
        counter = int(parts[1])
        if not hmac.compare_digest(parts[2], self.token(node_name, transition_id, counter).split(":")[2]):
            return "wrong seal", after
        if counter <= after:
            return "a replayed request", after
        return "", counter


class SealedPublisher:
    """A publisher (plain or lifecycle) whose ``publish`` seals; everything else is the
    publisher's own (matching counts, the flow gate's handle)."""

    def __init__(self, pub: Any, topic: str, seal: Seal) -> None:
        self._pub, self._topic, self._seal = pub, topic, seal

    def publish(self, msg: Any) -> None:
        self._pub.publish(self._seal.seal(msg, self._topic))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pub, name)


class Rejected:
    """What a node took from nobody: rejected messages and calls counted per topic (or
    service), writer and reason, for /diagnostics (WARN) and summary.json ``rejected``.

    The writer is named from the graph (rclpy gives no writer per message, module
    docstring): the publishers of the topic other than the run's own writers of it
    (wear_reducer.messages.topics.WRITERS: node names), else "unknown" with every publisher the graph
    lists."""

    GRAPH_EVERY_S = 1.0  # wall time between two graph queries of one topic (a flood costs no more)

    def __init__(self, node: Any) -> None:
        import threading

        self.node = node
        self.own = WRITERS
        self.counts: dict[tuple[str, str, str], int] = {}
        self._writers: dict[str, tuple[float, str]] = {}
        self._lock = threading.Lock()

    def writer(self, topic: str) -> str:
        import time

        from wear_reducer.messages.topics import canonical, rel

        now = time.monotonic()
        with self._lock:
            hit = self._writers.get(topic)
        if hit is not None and now - hit[0] < self.GRAPH_EVERY_S:
            return hit[1]
        try:
            infos = self.node.get_publishers_info_by_topic(rel(canonical(topic)))
            names = sorted({(i.node_namespace.rstrip("/") + "/" + i.node_name) for i in infos})
        except Exception:  # noqa: BLE001 - closing, or a topic name rclpy refuses
            names = []
        own = set(self.own.get(canonical(topic), ()))
        foreign = [n for n in names if n.rsplit("/", 1)[-1] not in own]
        who = ", ".join(foreign) if foreign else f"unknown (publishers: {', '.join(names) or 'none listed'})"
        with self._lock:
            self._writers[topic] = (now, who)
        return who

    def count(self, topic: str, reason: str, writer: str | None = None) -> None:
        """Count one rejection; ``writer`` None: looked up in the graph."""
        from wear_reducer.messages.topics import canonical

        who = self.writer(topic) if writer is None else writer
        key = (canonical(topic), who, reason)
        with self._lock:
            first = key not in self.counts
            self.counts[key] = self.counts.get(key, 0) + 1
        if first:
            try:
                self.node.get_logger().warning(f"rejected on {key[0]} from {who}: {reason}")
            except Exception:  # noqa: BLE001
                pass

    def on(self, topic: str) -> int:
        """Rejections on one topic (canonical name), all writers and reasons."""
        from wear_reducer.messages.topics import canonical

        with self._lock:
            return sum(n for (t, _w, _r), n in self.counts.items() if t == canonical(topic))

    @property
    def total(self) -> int:
        with self._lock:
            return sum(self.counts.values())

    def as_list(self) -> list[dict[str, Any]]:
        """[{topic, writer, reason, count}], for summary.json ``rejected``."""
        with self._lock:
            return [{"topic": t, "writer": w, "reason": r, "count": n} for (t, w, r), n in sorted(self.counts.items())]

    def values(self) -> dict[str, str]:
        """The /diagnostics values of the counts (``rejected_json``: what summary.json gathers)."""
        import json

        return {"rejected": str(self.total), "rejected_detail": self.text(), "rejected_json": json.dumps(self.as_list())}

    def health(self) -> tuple[int, str]:
        """(level, message) for a node's /diagnostics: WARN (1) with the counts once anything
        was refused, else OK (0)."""
        return (1, f"rejected {self.text()}") if self.total else (0, "ok")

    def text(self) -> str:
        """One line per topic and writer for /diagnostics: "<topic> from <writer>: <n> (<reasons>)"."""
        by: dict[tuple[str, str], list[str]] = {}
        with self._lock:
            items = sorted(self.counts.items())
        for (t, w, r), n in items:
            by.setdefault((t, w), []).append(f"{n} {r}")
        return "; ".join(f"{t} from {w}: {', '.join(v)}" for (t, w), v in by.items())


CALLER = "a service client (rclpy does not name callers)"


def refuse_remote_control(node: Any, service: str, what: str) -> str:
    """'' when ``node`` may take ``what`` on ``service`` from any caller (no run key), else
    the refusal (counted): a twin's nodes take no commands from the ROS domain while a run
    key is set, their manager's sealed lifecycle requests aside."""
    seal, rejected = guard(node)
    if not seal.enforced:
        return ""
    rejected.count(service, what, writer=CALLER)
    return (f"refused: {node.get_name()} runs in a twin with a run key ({ENV_KEY}); it takes no {service} from the "
            "ROS domain (docs/twin.md, 'Who may write')")


def guard_lifecycle(node: Any) -> None:
    """Make ``node``'s ~/change_state take only requests sealed with the run key (the
    twin's manager: :meth:`Seal.token`); nothing changes without a key."""
    seal, rejected = guard(node)
    srv = getattr(node, "_service_change_state", None)
    if not seal.enforced or srv is None:
        return
    inner = srv.callback
    last = [0]

    def callback(req: Any, resp: Any) -> Any:
        why, last[0] = seal.check_token(req.transition.label, node.get_name(), req.transition.id, last[0])
        if why:
            rejected.count("~/change_state", f"transition {req.transition.id}: {why}", writer=CALLER)
            resp.success = False
            return resp
        req.transition.label = ""  # rclpy would read it as a transition's name
        return inner(req, resp)

    srv.callback = callback


def guard(node: Any) -> tuple[Seal, Rejected]:
    """The node's seal (from the environment) and its rejection counts, made once per node."""
    g = getattr(node, "_seal_guard", None)
    if g is None:
        g = (Seal.from_env(), Rejected(node))
        node._seal_guard = g
    return g


def admit(node: Any, data: bytes, topic: str) -> bool:
    """True when the raw message ``data`` on ``topic`` carries the run's seal (or the node has
    no key); else False, and counted in the node's Rejected."""
    seal, rejected = guard(node)
    why = seal.check_raw(data, topic)
    if why:
        rejected.count(topic, why)
    return not why


def sealed_publisher(node: Any, pub: Any, topic: str) -> Any:
    """``pub`` (created on ``topic``) sealing with the node's key; ``pub`` itself without one."""
    seal, _ = guard(node)
    return SealedPublisher(pub, topic, seal) if seal.enforced else pub


def sealed_subscription(node: Any, msg_type: Any, topic: str, callback: Any, qos: Any, **kw: Any) -> Any:
    """A subscription of the canonical ``topic`` whose ``callback`` gets only messages with
    the run's seal (the others are counted in the node's Rejected); a plain one without a key."""
    from rclpy.serialization import deserialize_message

    from wear_reducer.messages.topics import rel

    if not guard(node)[0].enforced:
        return node.create_subscription(msg_type, rel(topic), callback, qos, **kw)

    def on_raw(data: bytes) -> None:
        if admit(node, data, topic):
            callback(deserialize_message(data, msg_type))

    return node.create_subscription(msg_type, rel(topic), on_raw, qos, raw=True, **kw)
