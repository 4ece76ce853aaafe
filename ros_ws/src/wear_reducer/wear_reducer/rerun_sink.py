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

``--profile-json``: the recorder's recording profile (:mod:`wear_reducer.recording_profile`),
so that a live .rrd keeps what the MCAP keeps.

SIGINT / SIGTERM: the node stops taking messages, sends what it has buffered, flushes the
recording and closes the .rrd (a complete file), prints ``rerun_sink: closed ...`` and exits 0.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Collection, Sequence, TypedDict
from urllib.parse import urlparse

import numpy as np
import numpy.typing as npt

from wear_reducer.recording.decode import Decoder, live_decoder, make_decoder
from wear_reducer.recording.fields import (
    T_COND,
    T_EST,
    T_FORCES,
    T_LYAP,
    T_OP,
    T_POINCARE,
    T_POINCARE_BATCH,
    T_STATE,
    T_WEAR,
    TWIN_TYPES,
    forces_fields,
    lyapunov_fields,
    operating_point_fields,
    poincare_batch_fields,
    poincare_fields,
    state_fields,
    tvms_curve,
    wear_fields,
)
from wear_reducer.recording.read import ReplayError, decode_twin, read_recording  # noqa: F401 - decode_twin: re-exported
from wear_reducer.runtime import take_waiting, wall_timer
from wear_reducer.topics import canonical

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

__all__ = ["TIMELINE", "ENTITIES", "TwinRerunLogger", "RerunSinkNode", "RrdConversion", "mcap_to_rrd",
           "check_grpc_url", "main"]

TIMELINE = "sim_time"
APPLICATION_ID = "wear_reducer_twin"
MESHES = ("sun_planet", "planet_ring")
ENTITIES = tuple(
    [f"twin/displacement/{m}" for m in MESHES] + [f"twin/mesh_force/{m}" for m in MESHES]
    + [f"twin/mesh_stiffness/{m}" for m in MESHES] + [f"twin/stiffness/{m}" for m in MESHES]
    + [f"twin/backlash/{m}" for m in MESHES] + [f"twin/wear/{m}" for m in MESHES]
    + ["twin/mesh_cycles", "twin/mle/live", "twin/mle/ground_truth", "twin/phase_portrait/sun_planet",
       "twin/poincare/sun_planet"] + [f"twin/tvms/{m}" for m in MESHES])
MLE_ENTITY = {"/reducer/lyapunov": "twin/mle/live", "/reducer/lyapunov_ground_truth": "twin/mle/ground_truth"}
TWIN_SUBSCRIPTIONS = {  # topic -> type (the twin topics this sink draws)
    "/reducer/state": T_STATE, "/reducer/mesh_forces": T_FORCES, "/reducer/poincare": T_POINCARE_BATCH,
    "/reducer/wear_state": T_WEAR, "/reducer/lyapunov": T_LYAP, "/reducer/lyapunov_ground_truth": T_LYAP,
    "/reducer/operating_point": T_OP, "/reducer/wear_estimate": T_EST, "/reducer/condition": T_COND,
}


def _ns(t: npt.ArrayLike) -> np.ndarray:
    """Seconds -> timedelta64[ns], rounded to the nearest ns (rerun would truncate float seconds)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _mesh_key(mesh: str, planet_index: int) -> str:
    return mesh if planet_index < 0 else f"{mesh}_p{planet_index}"


class TwinRerunLogger:
    """Buffers twin messages as columns and sends them to a Rerun recording in batches.

    ``add(topic, type_name, msg)`` takes a decoded message (rclpy or mcap_ros2); ``flush()``
    sends every buffered column with ``send_columns``.  ``rows`` counts the rows sent per
    entity.  Not thread-safe by itself (the node holds a lock).
    """

    def __init__(self, recording: rr.RecordingStream, max_portrait_points: int = 0) -> None:
        import rerun as rr

        self.rr = rr
        self.rec = recording
        self.max_portrait_points = int(max_portrait_points)  # 0: every sample
        self._scalars: dict[str, tuple[list, list]] = {}
        self._points: dict[str, tuple[list, list]] = {}
        self._names_sent: set[str] = set()
        self.rows: dict[str, int] = {}
        self.messages: dict[str, int] = {}
        self.errors: dict[str, str] = {}
        self.mesh_frequency = float("nan")
        from wear_reducer.rerun_motion import MotionLog
        from wear_reducer.rerun_readers import ReaderLog

        self.motion = MotionLog(self)  # twin/motion_share and twin/motion_map (the live windows' classes)
        self.readers = ReaderLog(self)  # twin/observer and twin/condition (the sensors' readers)

    # -- buffering -----------------------------------------------------------------------
    def _scalar(self, entity: str, t: npt.ArrayLike, values: npt.ArrayLike, names: Sequence[str]) -> None:
        t = np.atleast_1d(np.asarray(t, float))
        v = np.asarray(values, float).reshape(t.size, -1)
        if t.size == 0:
            return
        if entity not in self._names_sent:
            self.rec.log(entity, self.rr.SeriesLines(names=list(names)), static=True)
            self._names_sent.add(entity)
        buf = self._scalars.setdefault(entity, ([], []))
        buf[0].append(t)
        buf[1].append(v)

    def _point(self, entity: str, t: float, xy: npt.ArrayLike) -> None:
        buf = self._points.setdefault(entity, ([], []))
        buf[0].append(float(t))
        buf[1].append(np.asarray(xy, float).reshape(-1, 2))

    def add(self, topic: str, type_name: str, msg: Any) -> None:
        try:
            self._add(topic, type_name, msg)
            self.messages[topic] = self.messages.get(topic, 0) + 1
        except Exception as exc:  # noqa: BLE001 - a malformed message is counted, never fatal
            self.errors.setdefault(topic, f"{type(exc).__name__}: {exc}")

    def _add(self, topic: str, type_name: str, msg: Any) -> None:
        if type_name == T_STATE:
            d = state_fields(msg)
            n_p = d["sun_planet_displacement"].shape[1]
            names = [f"planet {p}" for p in range(n_p)]
            self._scalar("twin/displacement/sun_planet", d["time"], d["sun_planet_displacement"], names)
            self._scalar("twin/displacement/planet_ring", d["time"], d["planet_ring_displacement"], names)
            if d["mesh_frequency"] > 0:
                self.mesh_frequency = d["mesh_frequency"]
            if n_p and d["time"].size:
                xy = np.column_stack([d["sun_planet_displacement"][:, 0] * 1e6, d["sun_planet_velocity"][:, 0] * 1e3])
                if self.max_portrait_points and xy.shape[0] > self.max_portrait_points:
                    xy = xy[:: int(math.ceil(xy.shape[0] / self.max_portrait_points))]
                # One row per message: the batch's samples, at the time of its last sample.
                self._point("twin/phase_portrait/sun_planet", d["time"][-1], xy)
        elif type_name == T_FORCES:
            f = forces_fields(msg)
            names = [f"planet {p}" for p in range(f["sun_planet_force"].shape[1])]
            self._scalar("twin/mesh_force/sun_planet", f["time"], f["sun_planet_force"], names)
            self._scalar("twin/mesh_force/planet_ring", f["time"], f["planet_ring_force"], names)
            if f["sun_planet_stiffness"].shape[0]:
                self._scalar("twin/mesh_stiffness/sun_planet", f["time"], f["sun_planet_stiffness"], names)
                self._scalar("twin/mesh_stiffness/planet_ring", f["time"], f["planet_ring_stiffness"], names)
        elif type_name == T_POINCARE:
            pf = poincare_fields(msg)
            if pf["sun_planet_displacement"].size:
                self._point("twin/poincare/sun_planet", pf["stamp"],
                            [pf["sun_planet_displacement"][0, 0] * 1e6, pf["sun_planet_velocity"][0, 0] * 1e3])
        elif type_name == T_POINCARE_BATCH:
            for pf in poincare_batch_fields(msg):
                if pf["sun_planet_displacement"].size:
                    self._point("twin/poincare/sun_planet", pf["stamp"],
                                [pf["sun_planet_displacement"][0, 0] * 1e6, pf["sun_planet_velocity"][0, 0] * 1e3])
        elif type_name == T_WEAR:
            w = wear_fields(msg)
            t = w["stamp"]
            self.readers.wear_state(w)
            self._scalar("twin/mesh_cycles", [t], [w["mesh_cycles"]], ["mesh cycles"])
            for (mesh, pi), m in w["meshes"].items():
                key = _mesh_key(mesh, pi)
                self._scalar(f"twin/stiffness/{key}", [t], [m["mean_stiffness"]], ["mean stiffness"])
                self._scalar(f"twin/backlash/{key}", [t], [m["backlash"]], ["backlash"])
                self._scalar(f"twin/wear/{key}", [t], [[m["driver_wear_max"], m["driven_wear_max"]]],
                             ["driver max", "driven max"])
                tau, k = tvms_curve(m["mean_stiffness"], m["harmonic_amplitude"], m["harmonic_phase"], n=200)
                # The current TVMS curve: logged at once (one strip per wear state, a few per run).
                # (a 0-d timedelta64[ns] array, which rerun takes though its stubs name scalars only)
                self.rec.set_time(TIMELINE, duration=_ns(t))  # type: ignore[call-overload]
                self.rec.log(f"twin/tvms/{key}", self.rr.LineStrips2D([np.column_stack([tau * 100.0, k * 1e-6])]))
                self.rows[f"twin/tvms/{key}"] = self.rows.get(f"twin/tvms/{key}", 0) + 1
        elif type_name == T_LYAP:
            ly = lyapunov_fields(msg)
            ent = MLE_ENTITY.get(canonical(topic), "twin/mle/" + topic.strip("/").split("/")[-1])
            v = ly["value"]
            if ly["units"] == "1/T_ex":
                if not self.mesh_frequency > 0:
                    raise ValueError("an MLE per excitation period before any mesh frequency is known")
                v = v * self.mesh_frequency
            self._scalar(ent, [ly["stamp"]], [v], [f"MLE {ly['method']} [1/s]"])
            if canonical(topic) == "/reducer/lyapunov":
                self.motion.window(ly)
        elif type_name == T_OP:  # a drive cycle's operating point: speed and torque against simulated time
            op = operating_point_fields(msg)
            self._scalar("twin/operating_point/motor_speed", [op["stamp"]], [op["motor_speed"]], ["motor speed [rad/s]"])
            self._scalar("twin/operating_point/motor_torque", [op["stamp"]], [op["motor_torque"]], ["motor torque [N m]"])
            self.motion.operating_point(op)
        else:
            self.readers.add(type_name, msg)

    # -- sending -------------------------------------------------------------------------
    def flush(self) -> int:
        """Send every buffered column (one send_columns per entity); returns the rows sent."""
        rr = self.rr
        sent = 0
        for ent, (ts, vs) in self._scalars.items():
            if not ts:
                continue
            t = np.concatenate(ts)
            width = max(v.shape[1] for v in vs)
            v = np.concatenate([v if v.shape[1] == width else np.pad(v, ((0, 0), (0, width - v.shape[1])),
                                                                     constant_values=np.nan) for v in vs])
            col = rr.Scalars.columns(scalars=v if width > 1 else v[:, 0])
            rr.send_columns(ent, indexes=[rr.TimeColumn(TIMELINE, duration=_ns(t))], columns=col, recording=self.rec)
            self.rows[ent] = self.rows.get(ent, 0) + t.size
            sent += t.size
            ts.clear()
            vs.clear()
        for ent, (ts, ps) in self._points.items():
            if not ts:
                continue
            pos = np.concatenate(ps)
            col = rr.Points2D.columns(positions=pos).partition([p.shape[0] for p in ps])
            rr.send_columns(ent, indexes=[rr.TimeColumn(TIMELINE, duration=_ns(ts))], columns=col,
                            recording=self.rec)
            self.rows[ent] = self.rows.get(ent, 0) + len(ts)
            sent += len(ts)
            ts.clear()
            ps.clear()
        return sent


def blueprint() -> rrb.Blueprint:
    """The default layout: time series of the twin, the phase portrait (last 20 ms) and the
    Poincare map (all points so far) in 2D, the current TVMS curves."""
    import rerun.blueprint as rrb

    so_far = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                  end=rrb.TimeRangeBoundary.cursor_relative())
    recent = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.cursor_relative(seconds=-0.02),
                                  end=rrb.TimeRangeBoundary.cursor_relative())
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.TimeSeriesView(origin="twin/displacement", name="mesh displacement [m]"),
                rrb.TimeSeriesView(origin="twin/mesh_force", name="mesh force [N]"),
                rrb.TimeSeriesView(origin="twin/mesh_stiffness", name="mesh stiffness [N/m]"),
                rrb.TimeSeriesView(origin="twin/mle", name="MLE [1/s]"),
            ),
            rrb.Vertical(
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="twin/phase_portrait", name="phase portrait (x_sp um, v_sp mm/s)",
                                      time_ranges=[recent]),
                    rrb.Spatial2DView(origin="twin/poincare", name="Poincare map (x_sp um, v_sp mm/s)",
                                      time_ranges=[so_far]),
                ),
                rrb.Horizontal(
                    rrb.TimeSeriesView(origin="twin/stiffness", name="mean stiffness [N/m]"),
                    rrb.TimeSeriesView(origin="twin/backlash", name="backlash [m]"),
                    rrb.TimeSeriesView(origin="twin/wear", name="wear depth [m]"),
                ),
                rrb.Spatial2DView(origin="twin/tvms", name="TVMS [N/um] over a mesh cycle [%]"),
            ),
        ),
        collapse_panels=True,
    )


def check_grpc_url(url: str) -> str:
    """A Rerun gRPC URL on loopback (rerun+http://127.0.0.1:PORT/proxy); ValueError otherwise."""
    u = urlparse(url)
    if u.scheme not in ("rerun+http", "rerun", "rerun+https") or not u.hostname:
        raise ValueError(f"grpc_url = {url!r} is invalid: allowed rerun+http://127.0.0.1:PORT/proxy")
    if u.hostname not in ("127.0.0.1", "localhost", "::1"):
        raise ValueError(f"grpc_url = {url!r} is invalid: allowed a loopback host (127.0.0.1, localhost or ::1); "
                         "the twin never streams off the machine")
    return url


def _recording(rrd_path: str | os.PathLike[str] | None, grpc_url: str | None, application_id: str = APPLICATION_ID,
               recording_id: str | None = None) -> rr.RecordingStream:
    import rerun as rr

    if rrd_path is None and grpc_url is None:
        raise ValueError("rrd_path, grpc_url: give at least one (an .rrd file to write or a loopback Rerun server)")
    sinks: list[Any] = []
    if rrd_path is not None:
        p = Path(rrd_path)
        if p.is_dir():
            raise ValueError(f"rrd_path = {str(p)!r} is invalid: it is a folder, allowed a file path ending in .rrd")
        p.parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(p)))
    if grpc_url is not None:
        sinks.append(rr.GrpcSink(check_grpc_url(grpc_url)))
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    rec.set_sinks(*sinks)
    try:
        rec.send_blueprint(blueprint())
    except Exception as exc:  # noqa: BLE001 - a layout problem must not stop the data
        print(f"rerun_sink: warning: default layout not sent ({type(exc).__name__}: {exc})", file=sys.stderr)
    return rec


def _close_recording(rec: rr.RecordingStream) -> None:
    try:
        rec.flush(timeout_sec=30.0)
    except TypeError:  # older signature
        rec.flush()
    rec.disconnect()


class RrdConversion(TypedDict):
    """What :func:`mcap_to_rrd` wrote."""

    rrd: Path  # the .rrd file
    messages: dict[str, int]  # [1] messages logged per topic
    rows: dict[str, int]  # [1] rows sent per entity path
    entities: list[str]  # the entity paths logged, sorted
    notes: list[str]  # what could not be read or converted
    complete: bool  # the recording was read whole and every message converted


def mcap_to_rrd(mcap_path: str | os.PathLike[str], rrd_path: str | os.PathLike[str],
                topics: Collection[str] | None = None) -> RrdConversion:
    """Convert a finished (or recovered) twin recording to an .rrd with the live sink's entity paths.

    Returns {"rrd": path, "messages": {topic: n}, "rows": {entity: rows}, "entities": [...],
    "notes": [...], "complete": bool}.  Raises ReplayError when the MCAP cannot be read at all.
    """
    from mcap_ros2.decoder import DecoderFactory

    rec_in = read_recording(mcap_path)
    usable = {t: ch.type for t, ch in rec_in.channels.items()
              if ch.type in TWIN_TYPES and ch.message_encoding == "cdr" and ch.schema_encoding == "ros2msg"
              and (not topics or t in topics)}
    if not usable:
        found = ", ".join(f"{t} ({c.type or '?'}, {c.message_encoding})" for t, c in rec_in.channels.items()) or "none"
        raise ReplayError(f"{mcap_path}: no twin topics (wear_reducer_interfaces/msg/*, cdr) to convert; "
                          f"channels found: {found}")
    rec = _recording(rrd_path, None, recording_id=f"mcap:{Path(mcap_path).resolve()}")
    log = TwinRerunLogger(rec)
    factory = DecoderFactory()
    decoders: dict[tuple[str, bytes], Decoder] = {}
    notes = list(rec_in.notes)
    try:
        n = 0
        for ch, schema, m in rec_in.iter_raw(list(usable), log_time_order=False):
            try:
                # ids are per file (split files differ); no schema: raises, counted in log.errors
                key = (schema.name, bytes(schema.data))  # type: ignore[union-attr]
                dec = decoders.get(key)
                if dec is None:
                    dec = decoders[key] = make_decoder(schema, factory)
                msg = dec(m.data)
            except Exception as exc:  # noqa: BLE001
                log.errors.setdefault(ch.topic, f"{type(exc).__name__}: {exc}")
                continue
            log.add(ch.topic, usable[ch.topic], msg)
            n += 1
            if n % 2000 == 0:
                log.flush()
        log.flush()
    finally:
        _close_recording(rec)
    for t, e in log.errors.items():
        notes.append(f"{t}: some messages could not be converted ({e})")
    return {"rrd": Path(rrd_path), "messages": dict(log.messages), "rows": dict(log.rows),
            "entities": sorted(log.rows), "notes": notes, "complete": rec_in.complete and not log.errors}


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
        from wear_reducer.ros2msg import import_message
        from wear_reducer.topics import TWIN_QOS, qos_profile, rel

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
        self.recording = _recording(rrd_path, grpc_url)
        self.logger = TwinRerunLogger(self.recording)
        # the recorder's profile (``profile``: RecordingProfile settings), so that a live .rrd keeps what the MCAP keeps
        from wear_reducer.recorder_profile import ProfileGate
        from wear_reducer.recording_profile import RecordingProfile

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

        from wear_reducer.seal import SEALED_TOPICS, admit, guard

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
            _close_recording(self.recording)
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
                    "name, wear_reducer.recording_profile), so that the live .rrd keeps what the MCAP keeps")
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
        from wear_reducer.runtime import ros_session, serve_until_stopped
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
