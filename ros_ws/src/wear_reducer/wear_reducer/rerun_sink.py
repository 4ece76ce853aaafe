"""Rerun sink of the twin: live from the topics (a node) or from a finished MCAP recording.

    rerun_sink --rrd logs/run1/twin.rrd                          # live, to a file
    rerun_sink --connect rerun+http://127.0.0.1:9876/proxy       # live, to a loopback Rerun server
    rerun_sink --from-mcap logs/run1/run1_0.mcap --rrd logs/run1/twin.rrd   # a finished run
    python -m wear_reducer.rerun_sink --help

Everything is logged on the timeline ``sim_time`` (a duration: simulation seconds) with
batched ``send_columns`` (one call per entity and flush, not one ``log`` per sample).
Entity paths (the same live and from MCAP, see :data:`ENTITIES`):

=====================================  =============================================================
``twin/displacement/{mesh}``           Scalars, one series per planet [m] (mesh: sun_planet, planet_ring)
``twin/mesh_force/{mesh}``             Scalars, one series per planet [N]
``twin/mesh_stiffness/{mesh}``         Scalars, instantaneous stiffness per planet [N/m] (when published)
``twin/stiffness/{mesh}``              Scalars, mean mesh stiffness of the wear state [N/m]
``twin/backlash/{mesh}``               Scalars, backlash of the wear state [m]
``twin/wear/{mesh}``                   Scalars, driver and driven maximum wear depth [m]
``twin/mesh_cycles``                   Scalars, meshing cycles [1]
``twin/mle/live``, ``twin/mle/ground_truth``   Scalars, largest Lyapunov exponent [1/s]
``twin/phase_portrait/sun_planet``     Points2D (x_sp [um], v_sp [mm/s]) of planet 0, every sample
``twin/poincare/sun_planet``           Points2D (x_sp [um], v_sp [mm/s]) of planet 0, one per period
``twin/tvms/{mesh}``                   LineStrips2D: stiffness [N/um] over one mesh cycle [% from the
                                       pitch point] of the current wear state
=====================================  =============================================================

A mesh whose wear state is per planet (planet_index >= 0) gets ``{mesh}_p{i}``.  Series
names are set once (static ``SeriesLines``).  To look at it, see docs/viewing.md.

``--profile-json``: the recorder's recording profile (:mod:`wear_reducer.messages.recording_profile`),
so that a live .rrd keeps what the MCAP keeps.

SIGINT / SIGTERM: the node stops taking messages, sends what it has buffered, flushes the
recording and closes the .rrd (a complete file), prints ``rerun_sink: closed ...`` and exits 0.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

from wear_reducer.framework.runtime import take_waiting, wall_timer
from wear_reducer.messages.decode import Decoder, live_decoder
from wear_reducer.recording.read import ReplayError
from wear_reducer.viewing.logger import (
    TWIN_SUBSCRIPTIONS,
    TwinRerunLogger,
    check_grpc_url,
    close_recording,
    mcap_to_rrd,
    open_recording,
)

if TYPE_CHECKING:
    pass

__all__ = ["RerunSinkNode", "main"]

TAKE_BATCH = 256  # messages taken per executor wake-up at most


try:  # the live node needs rclpy; mcap_to_rrd and TwinRerunLogger do not
    from rclpy.node import Node as _Node
except ImportError as _exc:  # pragma: no cover - exercised only without ROS
    _RCLPY_ERROR = str(_exc)

    class _Node:  # type: ignore[no-redef]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            raise ImportError(f"RerunSinkNode needs rclpy ({_RCLPY_ERROR}); build the ROS workspace "
                              "(scripts/build-ros.sh) and source scripts/ros-env.sh")


class RerunSinkNode(_Node):
    """rclpy node: subscribes to the twin topics and logs them to Rerun (see the module docstring).

    rrd_path: .rrd file to write; grpc_url: a loopback Rerun gRPC server
    (``rerun+http://127.0.0.1:PORT/proxy``); at least one.  flush_period [s]: how often the
    buffered columns are sent.  Call :meth:`close` (idempotent) to send the rest and close.
    """

    def __init__(self, rrd_path: str | None = None, grpc_url: str | None = None, *, flush_period: float = 0.25,
                 qos_depth: int = 1000, node_name: str = "rerun_sink",
                 log: Callable[[str], Any] | None = None, profile: dict[str, Any] | None = None) -> None:
        from wear_reducer.messages.ros2msg import import_message
        from wear_reducer.messages.topics import TWIN_QOS, qos_profile, rel

        if not (isinstance(flush_period, (int, float)) and 0.01 <= flush_period <= 60):
            raise ValueError(f"flush_period = {flush_period!r} is invalid: allowed a number in [0.01, 60] s")
        if rrd_path is None and grpc_url is None:
            raise ValueError("rrd_path, grpc_url: give at least one (an .rrd file to write or a loopback Rerun server)")
        if grpc_url is not None:
            check_grpc_url(grpc_url)
        if rrd_path is not None and Path(rrd_path).is_dir():
            raise ValueError(f"rrd_path = {str(rrd_path)!r} is invalid: it is a folder, allowed a file path ending in .rrd")
        super().__init__(node_name)
        self._log = log or (lambda m: print(m, flush=True))
        self.rrd_path, self.grpc_url = rrd_path, grpc_url
        self.recording = open_recording(rrd_path, grpc_url)
        self.logger = TwinRerunLogger(self.recording)
        # the recorder's profile (``profile``: RecordingProfile settings), so that a live .rrd keeps what the MCAP keeps
        from wear_reducer.messages.recording_profile import RecordingProfile
        from wear_reducer.recorder.profile import ProfileGate

        prof = RecordingProfile(**(profile or {}))
        self.gate = None if prof.full else ProfileGate(prof, self._log)
        self._lock = threading.Lock()
        self.closed = False
        self._subs: list[Any] = []  # rclpy Subscriptions
        self._adders: dict[str, Callable[[bytes], None]] = {}  # topic -> decode and log
        for topic, type_name in TWIN_SUBSCRIPTIONS.items():
            cls = import_message(type_name)
            holder: list = []
            sub = self.create_subscription(
                cls, rel(topic), self._make_callback(topic, type_name, live_decoder(type_name, cls), holder),
                qos_profile(TWIN_QOS.get(topic, "reliable"), depth=qos_depth), raw=True)
            holder.append(sub)
            self._subs.append(sub)
            self._log(f"rerun_sink: subscribed {topic} {type_name}")
        self._timer = wall_timer(self, float(flush_period), self.flush)

    def _make_callback(self, topic: str, type_name: str, decode: Decoder,
                       holder: list[Any]) -> Callable[[bytes], None]:
        """Raw subscription callback: decodes (numpy for the bulk types), then takes up to
        TAKE_BATCH more waiting messages itself: one executor wake-up per batch, as the
        recorder does, so the sink keeps up with sim_node's Poincare and state rates."""

        from wear_reducer.messages.seal import SEALED_TOPICS, admit, guard

        sealed = guard(self)[0].enforced and topic in SEALED_TOPICS

        def add(data: bytes) -> None:
            if sealed and not admit(self, data, topic):  # a twin run views only its own nodes' messages
                return
            try:
                msg = decode(data)
            except Exception as exc:  # noqa: BLE001 - counted, never fatal
                self.logger.errors.setdefault(topic, f"{type(exc).__name__}: {exc}")
                return
            self.logger.add(topic, type_name, msg)
        self._adders[topic] = add

        def offer(data: bytes) -> None:
            if self.gate is None:
                add(data)
            else:
                for _t, _ns, d, _i in self.gate.offer(topic, 0, data, {}):
                    self._adders[_t](d)

        def callback(data: bytes) -> None:
            with self._lock:
                if self.closed:
                    return
                offer(data)
                take_waiting(holder, lambda d, _info: offer(d), TAKE_BATCH)

        return callback

    @property
    def message_count(self) -> int:
        return sum(self.logger.messages.values())

    def flush(self) -> None:
        with self._lock:
            if not self.closed:
                self.logger.flush()

    def stop_subscriptions(self) -> None:
        for s in self._subs:
            self.destroy_subscription(s)
        self._subs = []

    def close(self) -> dict[str, int]:
        """Send what is buffered, flush and close the recording; returns messages per topic."""
        with self._lock:
            if self.closed:
                return dict(self.logger.messages)
            self.closed = True
            for t, _ns, d, _i in self.gate.close() if self.gate is not None else []:
                self._adders[t](d)
            self.logger.flush()
            close_recording(self.recording)
        return dict(self.logger.messages)


def _arg_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rerun_sink", description=__doc__.split("\n\n")[0])
    ap.add_argument("--rrd", metavar="FILE", default=None, help="write the recording to this .rrd file")
    ap.add_argument("--connect", metavar="URL", default=None,
                    help="stream to a loopback Rerun gRPC server, e.g. rerun+http://127.0.0.1:9876/proxy "
                         "(start it with: rerun --serve-grpc --bind 127.0.0.1 --port 9876)")
    ap.add_argument("--from-mcap", metavar="RUN.mcap", default=None,
                    help="convert a finished recording (an .mcap file or folder) to --rrd instead of subscribing")
    ap.add_argument("--flush-period", type=float, default=0.25, help="seconds between batched sends (default 0.25)")
    ap.add_argument("--profile-json", default="", help="the recorder's recording profile as JSON (its settings by "
                    "name, wear_reducer.messages.recording_profile), so that the live .rrd keeps what the MCAP keeps")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    try:
        from rclpy.utilities import remove_ros_args

        args_in = remove_ros_args(argv)[1:]
    except ImportError:
        args_in = [a for a in argv[1:]]
    ap = _arg_parser()
    args = ap.parse_args(args_in)

    def fail(msg: object, rc: int = 2) -> int:
        print(f"rerun_sink: error: {msg}", file=sys.stderr, flush=True)
        return rc

    if args.from_mcap is not None:
        if args.rrd is None:
            return fail("--from-mcap needs --rrd FILE (the .rrd to write)")
        try:
            res = mcap_to_rrd(args.from_mcap, args.rrd)
        except (ReplayError, ValueError, OSError) as exc:
            return fail(exc)
        for n in res["notes"]:
            print(f"rerun_sink: note: {n}", file=sys.stderr, flush=True)
        print(f"rerun_sink: wrote {res['rrd']}: {sum(res['messages'].values())} messages, "
              f"{sum(res['rows'].values())} rows in {len(res['entities'])} entities", flush=True)
        return 0 if res["complete"] else 1
    if args.rrd is None and args.connect is None:
        return fail("give --rrd FILE and/or --connect URL (or --from-mcap RUN.mcap --rrd FILE)")
    try:
        from wear_reducer.framework.runtime import ros_session, serve_until_stopped
    except ImportError as exc:
        return fail(f"the live sink needs rclpy ({exc}); build the ROS workspace and source scripts/ros-env.sh")

    rc = 0
    with ros_session(argv) as stop:
        node = None
        try:
            try:
                import json

                node = RerunSinkNode(args.rrd, args.connect, flush_period=args.flush_period,
                                     profile=json.loads(args.profile_json) if args.profile_json else None)
            except (ValueError, TypeError) as exc:
                return fail(exc)
            target = " and ".join(x for x in (args.rrd, args.connect) if x)
            print(f"rerun_sink: logging to {target} (pid {os.getpid()})", flush=True)
            serve_until_stopped(node, stop, node.stop_subscriptions, lambda: node.message_count)
        except Exception as exc:  # noqa: BLE001 - close the recording whatever happened
            print(f"rerun_sink: error: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
            rc = 1
        finally:
            if node is not None:
                counts = node.close()
                why = f" on {stop.first}" if stop.first else ""
                detail = ", ".join(f"{t}: {n}" for t, n in sorted(counts.items()))
                rows = sum(node.logger.rows.values())
                print(f"rerun_sink: closed{why}: {sum(counts.values())} messages ({detail or 'none'}), {rows} rows"
                      + (f", file {node.rrd_path}" if node.rrd_path else ""), flush=True)
                for t, e in node.logger.errors.items():
                    print(f"rerun_sink: warning: {t}: messages not logged ({e})", file=sys.stderr, flush=True)
                node.destroy_node()
    return rc


if __name__ == "__main__":
    sys.exit(main())
