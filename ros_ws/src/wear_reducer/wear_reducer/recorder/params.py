"""The recorder's ROS parameters: every setting of :class:`RecorderConfig` declared read-only
(the command line's values are the defaults), read back and validated, and the summary of
the settings in effect (``recorder_node`` and ``recorder_managed`` use them)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from wear_reducer.recorder.config import RecorderConfig, RecorderConfigError, parse_topic_specs

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["declare_parameters", "read_parameters", "config_summary", "profile_settings"]


def _declare_parameters(node: Node, cfg: RecorderConfig) -> RecorderConfig:
    """Declare every setting as a read-only ROS parameter (flags are the defaults) and read back."""
    return read_parameters(node, cfg, declare_parameters(node, cfg))


def declare_parameters(node: Node, cfg: RecorderConfig) -> dict[str, Any]:
    """Declare every setting as a read-only ROS parameter (flags are the defaults); returns
    the flags' values by name (RecorderConfigError: a value of the wrong type)."""
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

    docs = {
        "output": "output folder; files <folder>/<name>_<i>.mcap",
        "topics": "extra topics: a list of strings (or one comma-separated string), each /name or "
                  "/name:pkg/msg/Type; empty strings are ignored",
        "twin": "record every topic of the twin",
        "all_topics": "record every topic that appears",
        "max_bytes": "split when a file reaches this size [B]; 0 = never, else [65536, 1099511627776]",
        "max_duration": "split after this many seconds [s]; 0 = never, else [1, 1e7]",
        "chunk_size": "uncompressed chunk size [B], [1024, 67108864]",
        "compression": "chunk compression: zstd, lz4 or none",
        "flush_interval": "finish the open chunk at least this often [s], [0.01, 3600]",
        "qos_depth": "subscription history depth, [1, 100000]",
        "discovery_period": "period of the topic and publisher look-up [s], [0.05, 60]",
        "rosbag2_metadata": "write metadata.yaml beside the .mcap files",
        "diagnostics_period": "period of /diagnostics [s] (wall clock); 0 = off, else [0.05, 60]",
        "profile": "recording profile: full (every message) or events (state and mesh forces at full rate "
                   "around events, decimated between them)",
        "decimation": "events profile: keep 1 message in this many of state and mesh forces between events, "
                      "[1, 1000000]",
        "pre_trigger_s": "events profile: full rate this long before each event [s, simulated], [0, 60]",
        "post_trigger_s": "events profile: full rate this long after each event [s, simulated], [0, 600]",
        "event_latency_s": "events profile: how far behind the state stream an event may be reported and still "
                           "reach back [s, simulated], [0, 600]",
        "torque_band_nm": "events profile: a motor-torque reversal crosses from above +band to below -band "
                          "[N m], [0, 1e6]",
        "force_band_n": "events profile: a force reversal: the batch's mean sun-planet force crosses the band "
                        "[N], [0, 1e9]",
    }
    values = {
        "output": cfg.output,
        "topics": [n + (":" + t if t else "") for n, t in cfg.topics] or [""],
        "twin": cfg.twin, "all_topics": cfg.all_topics, "max_bytes": cfg.max_bytes,
        "max_duration": float(cfg.max_duration), "chunk_size": cfg.chunk_size, "compression": cfg.compression,
        "flush_interval": float(cfg.flush_interval), "qos_depth": cfg.qos_depth,
        "discovery_period": float(cfg.discovery_period), "rosbag2_metadata": cfg.rosbag2_metadata,
        "diagnostics_period": float(cfg.diagnostics_period),
        "profile": cfg.profile, "decimation": int(cfg.decimation), "pre_trigger_s": float(cfg.pre_trigger_s),
        "post_trigger_s": float(cfg.post_trigger_s), "event_latency_s": float(cfg.event_latency_s),
        "torque_band_nm": float(cfg.torque_band_nm), "force_band_n": float(cfg.force_band_n),
    }
    from rclpy.exceptions import InvalidParameterTypeException

    for name, value in values.items():
        # topics: a string array in params files (``topics: [""]`` is the empty list: a YAML
        # ``[]`` has no element type), one string from ``-p topics:=/a,/b``: either is taken.
        descriptor = ParameterDescriptor(description=docs[name], read_only=True, dynamic_typing=name == "topics")
        try:
            # a flag given on the command line wins over a params file (ignore_override)
            node.declare_parameter(name, value, descriptor, ignore_override=name in cfg.explicit)
        except InvalidParameterTypeException as exc:
            raise RecorderConfigError(f"{name}: {exc}") from None
    node.add_on_set_parameters_callback(
        lambda params: SetParametersResult(successful=False, reason="recorder parameters are read-only while recording; "
                                           "restart the recorder to change them"))
    return values


def read_parameters(node: Node, cfg: RecorderConfig, values: dict[str, Any]) -> RecorderConfig:
    """The settings from the declared parameters, validated (RecorderConfigError)."""
    got = {n: node.get_parameter(n).value for n in values}
    topics = got["topics"]
    if topics is None:  # ``topics: []`` in a params file: an empty list without a type, left unset
        topics = []
    if isinstance(topics, str):
        topics = [topics]
    if not isinstance(topics, (list, tuple)) or not all(isinstance(t, str) for t in topics):
        raise RecorderConfigError(f"topics = {topics!r} is invalid: allowed a list of strings or one string, "
                                  "each /name or /name:pkg/msg/Type (comma-separated)")
    return RecorderConfig(
        output=got["output"], topics=parse_topic_specs(topics), twin=got["twin"],
        all_topics=got["all_topics"], max_bytes=got["max_bytes"], max_duration=got["max_duration"],
        chunk_size=got["chunk_size"], compression=got["compression"], flush_interval=got["flush_interval"],
        qos_depth=got["qos_depth"], discovery_period=got["discovery_period"],
        rosbag2_metadata=got["rosbag2_metadata"], progress=cfg.progress, ready_topics=cfg.ready_topics,
        split_start=cfg.split_start, use_sim_time=bool(node.get_parameter("use_sim_time").value),
        diagnostics_period=got["diagnostics_period"], explicit=cfg.explicit, **profile_settings(got),
    ).validate()


_PROFILE_KEYS = ("profile", "decimation", "pre_trigger_s", "post_trigger_s", "event_latency_s", "torque_band_nm",
                 "force_band_n")


def profile_settings(src: Any) -> dict[str, Any]:
    """The recording profile's settings of a mapping or an object (argparse, config)."""
    return {k: (src[k] if isinstance(src, dict) else getattr(src, k)) for k in _PROFILE_KEYS}


def config_summary(cfg: RecorderConfig) -> dict[str, Any]:
    """The settings in effect, by parameter name (logged at start)."""
    return {"output": cfg.output, "topics": [n + (":" + t if t else "") for n, t in cfg.topics], "twin": cfg.twin,
            "all_topics": cfg.all_topics, "max_bytes": cfg.max_bytes, "max_duration": cfg.max_duration,
            "chunk_size": cfg.chunk_size, "compression": cfg.compression, "flush_interval": cfg.flush_interval,
            "qos_depth": cfg.qos_depth, "discovery_period": cfg.discovery_period,
            "rosbag2_metadata": cfg.rosbag2_metadata, "diagnostics_period": cfg.diagnostics_period,
            "use_sim_time": cfg.use_sim_time, **profile_settings(cfg)}
