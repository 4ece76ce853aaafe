"""recorder_node: record ROS 2 topics to MCAP (ROS 2 profile), as ``ros2 bag record`` would.

    recorder_node [-o FOLDER] [--twin/--no-twin] [--all] [TOPIC[:pkg/msg/Type] ...]
                  [--max-bytes B] [--max-duration S] [--chunk-size B] [--compression zstd|lz4|none]
                  [--flush-interval S] [--qos-depth N] [--no-metadata] [--use-sim-time]
                  [--diagnostics-period S] [--profile full|events] [--decimation K]
                  [--pre-trigger S] [--post-trigger S] [--event-latency S] [--ros-args ...]
    python -m wear_reducer.recorder_node ...

* Subscribes with ``raw=True`` (the bytes on the wire, exactly) to every topic of the
  twin (``wear_reducer.messages.topics``) unless ``--no-twin``, to the topics named on the command
  line (with an optional type; untyped topics are subscribed once a publisher shows
  their type), and with ``--all`` to every topic that appears.
* QoS follows the publishers (all reliable -> reliable, else best effort; all
  transient-local -> transient-local, else volatile) and is re-chosen when a new
  publisher offers an incompatible QoS; a publisher that restarts is picked up again by
  the same subscription.  Each channel carries ``offered_qos_profiles`` (rosbag2 YAML)
  and ``topic_type_hash`` in its metadata.  A topic's channel is created when it is
  subscribed with a publisher known (for a topic subscribed ahead of its publishers, when
  the first publisher is discovered or the first message arrives, whichever is first):
  the moment rosbag2 creates it.  A topic without messages is in the file's channels.
* Files: ``FOLDER/<name>_<i>.mcap`` (see ``mcap_sink``), split by size and/or duration,
  plus ``metadata.yaml``; each file has rosbag2's ``rosbag2`` Metadata record.
  log_time = receive time, publish_time = source time (system clock, ns).
* ``--use-sim-time`` (or the parameter ``use_sim_time``), as rosbag2's: nothing is
  subscribed until /clock has started; then log_time = the node's ROS time (the latest
  /clock) when the message is taken; publish_time stays the source time.
* ``/diagnostics``: a DiagnosticArray every ``--diagnostics-period`` s (wall clock):
  bytes, messages written, dropped, lost, files, current file.  Its own are not recorded.
* ``--profile events`` (:mod:`wear_reducer.messages.recording_profile`): ReducerState and MeshForces at
  full rate around events (motion-class changes, torque and force reversals, wear updates,
  sim_node's stop), one message in ``--decimation`` between them; every other topic whole.
  Decided on simulation time only.  What was kept: the MCAP Metadata record
  ``wear_reducer_recording_profile`` of the last file.  ``full`` (default): every message.
* SIGINT / SIGTERM: stop subscribing, drain what has arrived, write summary and
  indexes, exit 0.  SIGKILL: every chunk finished (at least every --flush-interval s) is
  in the file.

Every option is also a ROS parameter (read-only once running) of the node ``recorder``:
``--ros-args -p max_bytes:=1048576`` or ``--params-file config/recorder.yaml`` override
the flags.  Bad values exit with status 2 and a message naming the parameter and its
allowed range.  The process runs a managed (lifecycle) node (:mod:`wear_reducer.recorder.managed` over
:class:`wear_reducer.recorder.node.RecorderNode`):
``-p autostart:=false`` leaves it unconfigured until ``~/change_state`` configures (opens
the output) and activates (subscribes) it; deactivated, it holds what arrives.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from wear_reducer.recorder.config import RecorderConfig, RecorderConfigError, parse_topic_specs
from wear_reducer.recorder.managed import run_managed
from wear_reducer.recorder.mcap_sink import COMPRESSIONS
from wear_reducer.recorder.params import profile_settings as _profile_settings

__all__ = ["main"]


# -- command line ------------------------------------------------------------------------
def _arg_parser() -> argparse.ArgumentParser:
    d = RecorderConfig()
    ap = argparse.ArgumentParser(prog="recorder_node", description=__doc__.split("\n\n")[0])
    ap.add_argument("topics", nargs="*", help="extra topics: /name or /name:pkg/msg/Type")
    ap.add_argument("-o", "--output", default=d.output, help="output folder (new or without .mcap files)")
    ap.add_argument("--twin", dest="twin", action="store_true", default=None, help="record the twin's topics (default)")
    ap.add_argument("--no-twin", dest="twin", action="store_false", help="do not add the twin's topics")
    ap.add_argument("-a", "--all", dest="all_topics", action="store_true", help="record every topic that appears")
    ap.add_argument("--max-bytes", type=int, default=d.max_bytes, help="split by size [B]: 0 or [65536, 2^40]")
    ap.add_argument("--max-duration", type=float, default=d.max_duration, help="split by duration [s]: 0 or [1, 1e7]")
    ap.add_argument("--chunk-size", type=int, default=d.chunk_size, help="chunk size [B], [1024, 67108864]")
    ap.add_argument("--compression", default=d.compression, help=f"chunk compression: {', '.join(COMPRESSIONS)}")
    ap.add_argument("--flush-interval", type=float, default=d.flush_interval,
                    help="finish the open chunk at least this often [s], [0.01, 3600]")
    ap.add_argument("--qos-depth", type=int, default=d.qos_depth, help="subscription depth, [1, 100000]")
    ap.add_argument("--discovery-period", type=float, default=d.discovery_period,
                    help="period of the topic/publisher look-up [s], [0.05, 60]")
    ap.add_argument("--no-metadata", dest="rosbag2_metadata", action="store_false",
                    help="do not write metadata.yaml")
    ap.add_argument("--use-sim-time", action="store_true",
                    help="log_time from /clock (the node's ROS time), as rosbag2's --use-sim-time; "
                         "nothing is recorded before the first /clock")
    ap.add_argument("--diagnostics-period", type=float, default=d.diagnostics_period,
                    help="period of the recorder's /diagnostics [s] (wall clock): 0 (off) or [0.05, 60]")
    ap.add_argument("--profile", default=d.profile, help="recording profile: full (every message, default) or "
                    "events (state and forces at full rate around events, decimated between)")
    ap.add_argument("--decimation", type=int, default=d.decimation,
                    help="events profile: keep 1 message in K of state and forces between events, [1, 1e6]")
    ap.add_argument("--pre-trigger", dest="pre_trigger_s", type=float, default=d.pre_trigger_s,
                    help="events profile: full rate this long before an event [s simulated], [0, 60]")
    ap.add_argument("--post-trigger", dest="post_trigger_s", type=float, default=d.post_trigger_s,
                    help="events profile: full rate this long after an event [s simulated], [0, 600]")
    ap.add_argument("--event-latency", dest="event_latency_s", type=float, default=d.event_latency_s,
                    help="events profile: how late (simulated) an event may arrive and still reach back [s], [0, 600]")
    ap.add_argument("--torque-band", dest="torque_band_nm", type=float, default=d.torque_band_nm,
                    help="events profile: motor-torque reversal band [N m], [0, 1e6]")
    ap.add_argument("--force-band", dest="force_band_n", type=float, default=d.force_band_n,
                    help="events profile: mean sun-planet force reversal band [N], [0, 1e9]")
    ap.add_argument("--progress", action="store_true",
                    help="publish ReaderProgress on /twin/reader_progress (sim_node's back-pressure)")
    ap.add_argument("--ready-topics", default="",
                    help="comma-separated topics that must have a matched publisher before the recorder reports ready")
    ap.add_argument("--split-start", type=int, default=0,
                    help="index of the first split file (a recorder restarted in the folder of a run), >= 0")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    from rclpy.utilities import remove_ros_args

    argv = list(sys.argv if argv is None else argv)
    ap = _arg_parser()
    own = remove_ros_args(argv)[1:]
    args = ap.parse_args(own)
    unset = object()  # the flags given explicitly: parsed again with every default unset
    ap.set_defaults(**{k: unset for k in vars(args)})
    explicit = frozenset(k for k, v in vars(ap.parse_args(own)).items() if v is not unset)
    if args.twin is None and explicit & {"topics", "all_topics"}:
        explicit |= {"twin"}  # topics named on the command line: not the twin's unless --twin says so

    def fail(msg: object) -> int:
        print(f"recorder_node: error: {msg}", file=sys.stderr, flush=True)
        return 2

    try:
        cfg = RecorderConfig(
            output=args.output, topics=parse_topic_specs(args.topics),
            twin=(not args.topics and not args.all_topics) if args.twin is None else args.twin,
            all_topics=args.all_topics, max_bytes=args.max_bytes, max_duration=args.max_duration,
            chunk_size=args.chunk_size, compression=args.compression, flush_interval=args.flush_interval,
            qos_depth=args.qos_depth, discovery_period=args.discovery_period,
            rosbag2_metadata=args.rosbag2_metadata, progress=args.progress,
            ready_topics=[t.strip() for t in args.ready_topics.split(",") if t.strip()],
            split_start=args.split_start, use_sim_time=args.use_sim_time,
            diagnostics_period=args.diagnostics_period, explicit=explicit, **_profile_settings(args),
        ).validate()
    except RecorderConfigError as exc:
        return fail(exc)

    return run_managed(cfg, argv)

if __name__ == "__main__":
    sys.exit(main())
