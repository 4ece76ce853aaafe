"""The recorder's recording profile: what of the high-rate topics a recording keeps.

``full`` (the default of every scenario but the drive cycle) keeps every message.  ``events``
keeps the batched high-rate topics (:data:`DECIMATED_TOPICS`: ReducerState, MeshForces, SensorSamples) at
full rate around events and one message in ``decimation`` between them; every other topic
(Poincare, wear, Lyapunov, operating point, diagnostics, clock) is kept whole.

Decisions are by whole messages: a kept batch is the publisher's bytes, unchanged, so its
samples stay contiguous at the full sample rate (spectra, phase portraits and windows of
a batch stay valid); thinning the samples inside a batch instead would alias the mesh
frequency and change the bytes.  ReducerState and MeshForces of one chunk are the n-th
message of their topics, so the same n is kept on both.

Every time here is SIMULATION time (the messages' sample times and stamps); nothing reads
a clock.  An event at [t0, t1] (simulated seconds) keeps every message whose samples
overlap [t0 - pre_trigger_s, t1 + post_trigger_s].  A message of a decimated topic waits in
the pre-trigger buffer until the topic's newest sample time is ``pre_trigger_s +
event_latency_s`` past its last sample (an event reported later than that, in simulated
time, cannot reach back to it any more: such late reaches are counted); then it is
decided: kept (inside a window, or its index on its topic is a multiple of
``decimation``) or dropped.  On close every message still buffered is decided by the same
rule, with the end of the recording an event ("stop").  A message decided kept is
written; nothing kept is ever dropped.

This module imports no ROS; :mod:`wear_reducer.recorder.profile` feeds it from raw
subscriptions.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import asdict, dataclass
from typing import Any, Generic, TypeVar

from wear_reducer.messages.topics import TOPIC_FORCES, TOPIC_SENSORS, TOPIC_STATE

__all__ = ["METADATA_NAME", "PROFILES", "DECIMATED_TOPICS", "EVENT_KINDS", "ProfileError", "RecordingProfile",
           "DRIVE_CYCLE_PROFILE", "ProfileFilter", "EventDetector", "describe"]

METADATA_NAME = "wear_reducer_recording_profile"  # the MCAP Metadata record of what was kept
PROFILES = ("full", "events")
#: canonical names (topics.canonical)
DECIMATED_TOPICS = (TOPIC_STATE, TOPIC_FORCES, TOPIC_SENSORS)
EVENT_KINDS = ("motion_class", "torque_reversal", "force_reversal", "wear_update", "sim_stop", "stop")

T = TypeVar("T")


class ProfileError(ValueError):
    """A recording-profile setting is invalid; the message names it and its allowed range."""


# name: (lo, hi, unit, what) of the numeric settings
_RANGES: dict[str, tuple[float, float, str, str]] = {
    "decimation": (1, 1_000_000, "", "keep one message in this many of each decimated topic between events"),
    "pre_trigger_s": (0.0, 60.0, "s", "full rate this long (simulated) before each event"),
    "post_trigger_s": (0.0, 600.0, "s", "full rate this long (simulated) after each event"),
    "event_latency_s": (0.0, 600.0, "s", "how far (simulated) an event may be reported behind the state stream"),
    "torque_band_nm": (0.0, 1e6, "N m", "a motor-torque reversal: from above +band to below -band, or back"),
    "force_band_n": (0.0, 1e9, "N", "a force reversal: the batch's mean sun-planet force from above +band to "
                                    "below -band, or back"),
}


@dataclass(frozen=True)
class RecordingProfile:
    """The profile's settings (validated at construction: :class:`ProfileError`)."""

    profile: str = "full"  # "full" | "events"
    decimation: int = 10  # [1, 1e6]: 1 of this many messages of DECIMATED_TOPICS between events
    pre_trigger_s: float = 0.2  # [0, 60] s simulated
    post_trigger_s: float = 0.5  # [0, 600] s simulated
    event_latency_s: float = 20.0  # [0, 600] s simulated (the buffer holds pre_trigger_s + this)
    torque_band_nm: float = 1.0  # [0, 1e6] N m
    force_band_n: float = 100.0  # [0, 1e9] N

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ProfileError(f"profile = {self.profile!r} is invalid: allowed one of {', '.join(PROFILES)}")
        for name, (lo, hi, unit, _what) in _RANGES.items():
            v = getattr(self, name)
            u = f" {unit}" if unit else ""
            if name == "decimation":
                if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                    raise ProfileError(f"{name} = {v!r} is invalid: allowed an integer in [{lo:g}, {hi:g}]")
                continue
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and lo <= v <= hi
            if not ok:
                raise ProfileError(f"{name} = {v!r} is invalid: allowed a number in [{lo:g}, {hi:g}]{u} "
                                   "(simulated time)" if unit == "s" else
                                   f"{name} = {v!r} is invalid: allowed a number in [{lo:g}, {hi:g}]{u}")
            object.__setattr__(self, name, float(v))

    @property
    def full(self) -> bool:
        return self.profile == "full"

    @property
    def hold_s(self) -> float:
        """How long (simulated) a message waits in the pre-trigger buffer before it is decided."""
        return self.pre_trigger_s + self.event_latency_s

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def describe_settings() -> dict[str, tuple[float, float, str, str]]:
        return dict(_RANGES)


# The drive-cycle scenario's default: a UDDS in well under 1 GB of MCAP and .rrd together
# (docs/drive-cycle.md, "Recording profile").
DRIVE_CYCLE_PROFILE = RecordingProfile(profile="events")


class _Windows:
    """Merged, sorted, disjoint full-rate windows [a, b] in simulated seconds."""

    def __init__(self) -> None:
        self.items: list[list[float]] = []
        self._starts: list[float] = []

    def add(self, a: float, b: float) -> None:
        i = bisect.bisect_right(self._starts, a)
        if i > 0 and self.items[i - 1][1] >= a:  # joins the window before
            i -= 1
            self.items[i][1] = max(self.items[i][1], b)
        else:
            self.items.insert(i, [a, b])
            self._starts.insert(i, a)
        while i + 1 < len(self.items) and self.items[i + 1][0] <= self.items[i][1]:  # swallows those after
            self.items[i][1] = max(self.items[i][1], self.items[i + 1][1])
            del self.items[i + 1]
            del self._starts[i + 1]

    def overlaps(self, a: float, b: float) -> bool:
        i = bisect.bisect_right(self._starts, b) - 1  # the last window starting at or before b
        return i >= 0 and self.items[i][1] >= a

    def covered(self, lo: float, hi: float) -> tuple[int, float]:
        """(windows, seconds) of the windows within [lo, hi]."""
        n, s = 0, 0.0
        for w0, w1 in self.items:
            a, b = max(w0, lo), min(w1, hi)
            if b >= a:
                n += 1
                s += b - a
        return n, s


@dataclass
class _Pending(Generic[T]):
    t0: float
    t1: float
    index: int
    item: T


class ProfileFilter(Generic[T]):
    """The keep/decimate decision (a pure function of the messages and events offered, in
    their order; no clock).  ``offer`` returns what to write now, in order; ``close`` the
    rest.  Items are opaque (the recorder passes its write arguments)."""

    def __init__(self, profile: RecordingProfile, decimated: tuple[str, ...] = DECIMATED_TOPICS) -> None:
        self.profile = profile
        self.decimated = set(decimated)
        self.windows = _Windows()
        self._pending: dict[str, deque[_Pending[T]]] = {}
        self._index: dict[str, int] = {}
        self._newest: dict[str, float] = {}
        self._decided_until: dict[str, float] = {}  # last sample time of the newest decided message
        self.kept_window: dict[str, int] = {}
        self.kept_decimated: dict[str, int] = {}
        self.dropped: dict[str, int] = {}
        self.events: dict[str, int] = {k: 0 for k in EVENT_KINDS}
        self.late_events = 0  # events whose window reached messages already decided
        self.t_min = math.inf
        self.t_max = -math.inf
        self.closed = False

    def event(self, t0: float, t1: float, kind: str) -> None:
        """An event over [t0, t1] (simulated seconds): full rate from t0 - pre to t1 + post."""
        if self.profile.full or not (math.isfinite(t0) and math.isfinite(t1)):
            return
        a, b = min(t0, t1) - self.profile.pre_trigger_s, max(t0, t1) + self.profile.post_trigger_s
        self.events[kind] = self.events.get(kind, 0) + 1
        if any(a < until for until in self._decided_until.values()):
            self.late_events += 1
        self.windows.add(a, b)

    def offer(self, topic: str, t0: float, t1: float, item: T) -> list[T]:
        """A message of ``topic`` (canonical name) with samples over [t0, t1] (simulated s)."""
        if self.profile.full or topic not in self.decimated or self.closed:
            return [item]
        n = self._index.get(topic, 0)
        self._index[topic] = n + 1
        q = self._pending.setdefault(topic, deque())
        q.append(_Pending(t0, t1, n, item))
        if t1 > self._newest.get(topic, -math.inf):
            self._newest[topic] = t1
        self.t_min = min(self.t_min, t0)
        self.t_max = max(self.t_max, t1)
        return self._release(topic, self._newest[topic] - self.profile.hold_s)

    def close(self) -> list[T]:
        """Decide everything still buffered (the end of the recording is an event)."""
        if self.closed:
            return []
        if self._newest and not self.profile.full:
            end = max(self._newest.values())
            self.event(end, end, "stop")
        self.closed = True
        out: list[T] = []
        for topic in list(self._pending):
            out.extend(self._release(topic, math.inf))
        return out

    def _release(self, topic: str, until: float) -> list[T]:
        q = self._pending.get(topic)
        out: list[T] = []
        k = self.profile.decimation
        while q and q[0].t1 <= until:
            p = q.popleft()
            self._decided_until[topic] = max(self._decided_until.get(topic, -math.inf), p.t1)
            if self.windows.overlaps(p.t0, p.t1):
                self.kept_window[topic] = self.kept_window.get(topic, 0) + 1
                out.append(p.item)
            elif p.index % k == 0:
                self.kept_decimated[topic] = self.kept_decimated.get(topic, 0) + 1
                out.append(p.item)
            else:
                self.dropped[topic] = self.dropped.get(topic, 0) + 1
        return out

    @property
    def buffered(self) -> int:
        return sum(len(q) for q in self._pending.values())

    def summary(self) -> dict[str, Any]:
        """What was kept (JSON-able): the recording's metadata, summary.json and the report."""
        lo, hi = (self.t_min, self.t_max) if self.t_max >= self.t_min else (0.0, 0.0)
        n, s = self.windows.covered(lo, hi)
        topics = sorted(set(self.kept_window) | set(self.kept_decimated) | set(self.dropped))
        return {
            "profile": self.profile.profile, "settings": self.profile.as_dict(),
            "decimated_topics": sorted(self.decimated),
            "t_start_s": lo, "t_end_s": hi, "full_rate_windows": n, "full_rate_s": s,
            "events": {k: v for k, v in self.events.items() if v}, "late_events": self.late_events,
            "topics": {t: {"kept_full_rate": self.kept_window.get(t, 0), "kept_decimated": self.kept_decimated.get(t, 0),
                           "dropped": self.dropped.get(t, 0)} for t in topics},
        }


def describe(summary: dict[str, Any] | None) -> str:
    """One sentence of what a profile kept, e.g. "events profile: full rate in 34 windows
    covering 212 s of 1369 s; decimated 1:8 elsewhere"."""
    if not summary:
        return "full profile: every message kept"
    if summary.get("profile") == "full":
        return "full profile: every message kept"
    st = summary.get("settings", {})
    span = float(summary.get("t_end_s", 0.0)) - float(summary.get("t_start_s", 0.0))
    tops = summary.get("topics", {})
    kept = sum(v["kept_full_rate"] + v["kept_decimated"] for v in tops.values())
    total = kept + sum(v["dropped"] for v in tops.values())
    ev = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in summary.get("events", {}).items()) or "none"
    late = f"; {summary['late_events']} event(s) reported too late to reach back fully" \
        if summary.get("late_events") else ""
    return (f"events profile: full rate in {summary.get('full_rate_windows', 0)} windows covering "
            f"{summary.get('full_rate_s', 0.0):.4g} s of {span:.4g} s (pre-trigger {st.get('pre_trigger_s', 0):g} s, "
            f"post-trigger {st.get('post_trigger_s', 0):g} s); decimated 1:{st.get('decimation', 1)} elsewhere "
            f"({', '.join(summary.get('decimated_topics', []))}: {kept} of {total} messages kept); events: {ev}{late}")


class EventDetector:
    """Events from the twin's messages (pure: decoded values in, (t0, t1, kind) out)."""

    def __init__(self, profile: RecordingProfile) -> None:
        self.profile = profile
        self._motion: int | None = None
        self._torque_sign = 0
        self._force_sign = 0
        self._status = ""

    def lyapunov(self, stamp: float, window_duration: float, motion_class: int) -> tuple[float, float, str] | None:
        """A change of the live motion class: the whole window whose verdict changed."""
        prev, self._motion = self._motion, int(motion_class)
        if prev is None or prev == self._motion:
            return None
        return (stamp - max(window_duration, 0.0), stamp, "motion_class")

    def operating_point(self, stamp: float, motor_torque: float) -> tuple[float, float, str] | None:
        s = _sign(motor_torque, self.profile.torque_band_nm)
        prev = self._torque_sign
        if s:
            self._torque_sign = s
        return (stamp, stamp, "torque_reversal") if s and prev and s != prev else None

    def mesh_forces(self, t0: float, t1: float, mean_sun_planet_force: float) -> tuple[float, float, str] | None:
        s = _sign(mean_sun_planet_force, self.profile.force_band_n)
        prev = self._force_sign
        if s:
            self._force_sign = s
        return (t0, t1, "force_reversal") if s and prev and s != prev else None

    @staticmethod
    def wear(stamp: float) -> tuple[float, float, str]:
        return (stamp, stamp, "wear_update")

    def sim_status(self, sim_time: float, status: str) -> tuple[float, float, str] | None:
        """sim_node stopped or diverged (its /diagnostics status turns to one of
        sim_status.ENDED; repeated diagnostics of the same status are one event)."""
        from wear_reducer.messages.status import ENDED

        prev, self._status = self._status, status
        return (sim_time, sim_time, "sim_stop") if status in ENDED and prev != status else None


def _sign(x: float, band: float) -> int:
    if not math.isfinite(x):
        return 0
    return 1 if x > band else (-1 if x < -band else 0)
