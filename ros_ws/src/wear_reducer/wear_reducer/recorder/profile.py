"""The recorder's side of the recording profile: raw CDR bytes of a subscription -> the
simulation times and events that :class:`wear_reducer.messages.recording_profile.ProfileFilter`
decides on (its rule is there, with no ROS import; this module decodes).

What is decoded: the sample times of ReducerState and MeshForces (and MeshForces' mean
sun-planet force: force reversals), LyapunovEstimate's motion class, OperatingPoint's motor
torque, WearState's stamp and sim_node's status on /diagnostics.  A message that cannot be
decoded is kept (a decimated topic's message without times is written at once)."""

from __future__ import annotations

import json
from typing import Any, Callable

from wear_reducer.messages.fields import stamp_seconds
from wear_reducer.messages.recording_profile import (
    METADATA_NAME,
    EventDetector,
    ProfileFilter,
    RecordingProfile,
    describe,
)
from wear_reducer.messages.topics import (
    TOPIC_DIAGNOSTICS,
    TOPIC_FORCES,
    TOPIC_LYAPUNOV,
    TOPIC_OPERATING_POINT,
    TOPIC_SENSORS,
    TOPIC_STATE,
    TOPIC_WEAR_STATE,
    canonical,
)

__all__ = ["ProfileGate", "METADATA_NAME"]


Item = tuple[str, int, bytes, dict[str, Any]]  # (topic, log_time_ns, data, message info): the recorder's write


class ProfileGate:
    """One per recorder: :meth:`offer` a message as it is taken, write what it returns."""

    def __init__(self, profile: RecordingProfile, log: Callable[[str], Any] = print) -> None:
        self.profile = profile
        self.filter: ProfileFilter[Item] = ProfileFilter(profile)
        self.detect = EventDetector(profile)
        self.log = log
        self._decoders: dict[str, Callable[[bytes], Any] | None] = {}
        self.undecodable = 0

    def _decoder(self, topic: str) -> Callable[[bytes], Any] | None:
        if topic in self._decoders:
            return self._decoders[topic]
        from wear_reducer.messages.decode import live_decoder
        from wear_reducer.messages.ros2msg import import_message
        from wear_reducer.messages.topics import TWIN_TOPICS

        typ = TWIN_TOPICS.get(topic)
        dec = None
        if typ is not None and topic in _HANDLERS:
            try:
                dec = live_decoder(typ, import_message(typ))
            except Exception as exc:  # noqa: BLE001 - recorded whole, without events
                self.log(f"recorder: profile: no decoder for {topic} ({exc}); its messages are kept whole")
        self._decoders[topic] = dec
        return dec

    def offer(self, topic: str, log_ns: int, data: bytes, info: dict[str, Any]) -> list[Item]:
        item: Item = (topic, log_ns, data, info)
        if self.profile.full:
            return [item]
        name = canonical(topic)
        handler = _HANDLERS.get(name)
        if handler is None:
            return [item]
        dec = self._decoder(name)
        try:
            msg = dec(data) if dec is not None else None
        except Exception:  # noqa: BLE001 - kept whole
            msg = None
        if msg is None:
            self.undecodable += 1
            return [item]
        try:
            span = handler(self, msg)
        except Exception:  # noqa: BLE001 - kept whole
            self.undecodable += 1
            return [item]
        if span is None:
            return [item]
        return self.filter.offer(name, span[0], span[1], item)

    def close(self) -> list[Item]:
        return self.filter.close()

    def summary(self) -> dict[str, Any]:
        s = self.filter.summary()
        s["undecodable"] = self.undecodable
        s["text"] = describe(s)
        return s

    def metadata(self) -> dict[str, str]:
        """The MCAP Metadata record (string values)."""
        s = self.summary()
        return {"profile": s["profile"], "text": s["text"], "summary_json": json.dumps(s, sort_keys=True)}


# -- per-topic handlers: events from the message; (t0, t1) for a decimated topic ----------
def _times(msg: Any) -> tuple[float, float]:
    t = msg.time
    n = len(t)
    if n == 0:
        s = stamp_seconds(msg.header.stamp)
        return s, s
    return float(t[0]), float(t[n - 1])


def _state(gate: ProfileGate, msg: Any) -> tuple[float, float]:
    return _times(msg)


def _forces(gate: ProfileGate, msg: Any) -> tuple[float, float]:
    import numpy as np

    t0, t1 = _times(msg)
    f = np.asarray(msg.sun_planet_force, dtype=float)
    if f.size:
        ev = gate.detect.mesh_forces(t0, t1, float(np.mean(f)))
        if ev is not None:
            gate.filter.event(*ev)
    return t0, t1


def _lyapunov(gate: ProfileGate, msg: Any) -> None:
    ev = gate.detect.lyapunov(stamp_seconds(msg.header.stamp), float(msg.window_duration), int(msg.motion_class))
    if ev is not None:
        gate.filter.event(*ev)
    return None


def _operating_point(gate: ProfileGate, msg: Any) -> None:
    ev = gate.detect.operating_point(stamp_seconds(msg.header.stamp), float(msg.motor_torque))
    if ev is not None:
        gate.filter.event(*ev)
    return None


def _wear(gate: ProfileGate, msg: Any) -> None:
    gate.filter.event(*gate.detect.wear(stamp_seconds(msg.header.stamp)))
    return None


def _diagnostics(gate: ProfileGate, msg: Any) -> None:
    for s in msg.status:
        if not s.name.endswith(": integrator"):  # sim_node's status (sim_reports)
            continue
        values = {kv.key: kv.value for kv in s.values}
        try:
            t = float(values.get("sim_time_s", "nan"))
        except ValueError:
            continue
        ev = gate.detect.sim_status(t, str(values.get("status", "")))
        if ev is not None:
            gate.filter.event(*ev)
    return None


_HANDLERS: dict[str, Callable[[ProfileGate, Any], tuple[float, float] | None]] = {
    TOPIC_STATE: _state, TOPIC_FORCES: _forces, TOPIC_SENSORS: _state, TOPIC_LYAPUNOV: _lyapunov,
    TOPIC_OPERATING_POINT: _operating_point, TOPIC_WEAR_STATE: _wear, TOPIC_DIAGNOSTICS: _diagnostics,
}
