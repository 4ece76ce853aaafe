"""The recorder's configuration: what to record, where, how (validated once), and the topic
specifications of its command line (``recorder_node`` uses it; no ROS import here)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

from wear_reducer.messages.recording_profile import ProfileError, RecordingProfile
from wear_reducer.messages.ros2msg import TypeNameError, normalize_type
from wear_reducer.recorder.mcap_sink import SinkError, validate_sink_settings

__all__ = ["RecorderConfigError", "RecorderConfig", "parse_topic_specs"]


class RecorderConfigError(ValueError):
    """A recorder setting is invalid; the message names it and its allowed range."""


@dataclass
class RecorderConfig:
    output: str = "logs/recording"
    topics: list[tuple[str, str | None]] = field(default_factory=list)  # [(name, type or None)]
    twin: bool = True
    all_topics: bool = False
    max_bytes: int = 0
    max_duration: float = 0.0
    chunk_size: int = 1 << 20
    compression: str = "zstd"
    flush_interval: float = 1.0
    qos_depth: int = 1000
    discovery_period: float = 0.5
    rosbag2_metadata: bool = True
    progress: bool = False  # publish ReaderProgress (the twin's back-pressure, wear_reducer.framework.flow)
    ready_topics: list[str] = field(default_factory=list)  # topics that must have a matched publisher to be ready
    split_start: int = 0  # index of the first split file (a recorder restarted within a run)
    use_sim_time: bool = False  # log_time from /clock (rosbag2 --use-sim-time)
    diagnostics_period: float = 1.0  # /diagnostics period [s] (wall clock); 0 = off
    # the recording profile (wear_reducer.messages.recording_profile; its times are simulated seconds)
    profile: str = "full"
    decimation: int = RecordingProfile.decimation
    pre_trigger_s: float = RecordingProfile.pre_trigger_s
    post_trigger_s: float = RecordingProfile.post_trigger_s
    event_latency_s: float = RecordingProfile.event_latency_s
    torque_band_nm: float = RecordingProfile.torque_band_nm
    force_band_n: float = RecordingProfile.force_band_n
    #: the settings given as command-line flags: they win over a params file's values (an
    #: explicit flag over a file's default, as later arguments do in ROS)
    explicit: frozenset[str] = frozenset()

    def recording_profile(self) -> RecordingProfile:
        """The profile of these settings (RecorderConfigError naming a bad one)."""
        try:
            return RecordingProfile(profile=self.profile, decimation=self.decimation,
                                    pre_trigger_s=self.pre_trigger_s, post_trigger_s=self.post_trigger_s,
                                    event_latency_s=self.event_latency_s, torque_band_nm=self.torque_band_nm,
                                    force_band_n=self.force_band_n)
        except ProfileError as exc:
            raise RecorderConfigError(str(exc)) from None

    def validate(self) -> "RecorderConfig":
        if not isinstance(self.output, str) or not self.output.strip():
            raise RecorderConfigError(f"output = {self.output!r} is invalid: allowed a non-empty folder path")
        try:
            validate_sink_settings(max_bytes=self.max_bytes, max_duration=self.max_duration,
                                   chunk_size=self.chunk_size, compression=self.compression)
        except SinkError as exc:
            raise RecorderConfigError(str(exc)) from None
        _check_float("flush_interval", self.flush_interval, 0.01, 3600.0)
        _check_float("discovery_period", self.discovery_period, 0.05, 60.0)
        if not (self.diagnostics_period == 0 and not isinstance(self.diagnostics_period, bool)):
            try:
                _check_float("diagnostics_period", self.diagnostics_period, 0.05, 60.0)
            except RecorderConfigError:
                raise RecorderConfigError(f"diagnostics_period = {self.diagnostics_period!r} is invalid: "
                                          "allowed 0 (off) or a number in [0.05, 60] s") from None
        if isinstance(self.qos_depth, bool) or not isinstance(self.qos_depth, int) or not 1 <= self.qos_depth <= 100000:
            raise RecorderConfigError(f"qos_depth = {self.qos_depth!r} is invalid: allowed an integer in [1, 100000]")
        self.recording_profile()
        if not (self.twin or self.all_topics or self.topics):
            raise RecorderConfigError("topics = [] is invalid with twin = false and all_topics = false: "
                                      "allowed at least one topic, --twin or --all")
        return self


def _check_float(name: str, value: Any, lo: float, hi: float) -> None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not lo <= v <= hi:
        raise RecorderConfigError(f"{name} = {value!r} is invalid: allowed a number in [{lo:g}, {hi:g}] s")


def parse_topic_specs(specs: Iterable[object]) -> list[tuple[str, str | None]]:
    """'/name' or '/name:pkg/msg/Type' (also comma-separated) -> [(full name, type or None)].

    Names without a leading '/' are taken from the root namespace.  Raises
    RecorderConfigError naming the bad entry.
    """
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name

    items: list[str] = []
    for spec in specs:
        items.extend(s.strip() for s in str(spec).split(",") if s.strip())
    out: list[tuple[str, str | None]] = []
    seen: set[str] = set()
    for item in items:
        name, _, typ = item.partition(":")
        name = name.strip()
        if not name.startswith("/"):
            name = "/" + name
        try:
            validate_full_topic_name(name)
        except InvalidTopicNameException as exc:
            reason = str(exc).splitlines()[0]
            raise RecorderConfigError(
                f"topics: {item!r} is invalid ({reason}): allowed a ROS 2 topic name such as /reducer/state, "
                "optionally followed by :pkg/msg/Type") from None
        t = None
        if typ.strip():
            try:
                t = normalize_type(typ)
            except TypeNameError as exc:
                raise RecorderConfigError(f"topics: {item!r}: {exc}") from None
        if name not in seen:
            seen.add(name)
            out.append((name, t))
    return out
