"""Offline replay of a twin recording: an analysis report, or the messages published again.

    wear-reducer replay RUN.mcap [--out DIR]                 # PNG figures + report.md
    wear-reducer replay RUN.mcap --play [--rate X] [--topics T ...]   # like ros2 bag play
    replay logs/run1            # the console script; a recording folder (its *.mcap files) works too

The analysis needs only the MCAP readers (``mcap``, ``mcap_ros2``): messages are decoded
from the schemas in the file, never through rclpy, so a report can be made on a machine
without the ROS workspace.  ``--play`` needs rclpy and the built message packages.

Reading is forgiving: an empty file, a file that is not MCAP, or an MCAP from another
source (no ROS 2 ``cdr`` twin topics) gives a one-line reason and exit status 2; a file
without summary (the recorder was killed, or the file was cut) is read record by record
with :func:`wear_reducer.mcap_sink.recover_mcap`, the report is written from what was
recovered and says what was lost (exit status 1).

Report (``write_report``): ``time_histories.png`` (mesh displacements and mesh forces per
planet), ``poincare.png`` (Poincare points, and their displacement over time),
``mle.png`` (largest Lyapunov exponent over time by Rosenstein's method on sliding
windows, with the live and ground-truth estimates of the recording and the motion class
of each window), ``spectrum.png`` (amplitude spectrum of the sun-planet displacement at
the start and the end of the run, mesh harmonics and their sidebands marked),
``wear.png`` (wear depth, mean mesh stiffness and backlash against meshing cycles),
``tvms.png`` (the time-varying mesh stiffness over one mesh cycle, first and last wear
state), and ``report.md`` (what was read, what was lost, and the numbers behind the
figures).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import struct
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "ReplayError",
    "Recording",
    "read_recording",
    "TwinData",
    "write_report",
    "play",
    "register",
    "main",
    "state_fields",
    "forces_fields",
    "wear_fields",
    "lyapunov_fields",
    "poincare_fields",
    "stamp_seconds",
    "tvms_curve",
]

MCAP_MAGIC = b"\x89MCAP0\r\n"
PROG = "replay"

# Twin message types (short name -> full ROS type), as in topics.py (kept here so the
# analysis does not import ROS).
T_STATE = "wear_reducer_interfaces/msg/ReducerState"
T_FORCES = "wear_reducer_interfaces/msg/MeshForces"
T_WEAR = "wear_reducer_interfaces/msg/WearState"
T_LYAP = "wear_reducer_interfaces/msg/LyapunovEstimate"
T_POINCARE = "wear_reducer_interfaces/msg/PoincareSample"  # format 1: one message per period
T_POINCARE_BATCH = "wear_reducer_interfaces/msg/PoincareBatch"  # format 2: one message per chunk
T_LOAD = "wear_reducer_interfaces/msg/WearLoad"
TWIN_TYPES = (T_STATE, T_FORCES, T_WEAR, T_LYAP, T_POINCARE, T_POINCARE_BATCH, T_LOAD)
MESHES = ("sun_planet", "planet_ring")
MOTION_NAMES = {0: "unknown", 1: "periodic", 2: "quasi_periodic", 3: "chaotic", 4: "diverged"}


class ReplayError(Exception):
    """A recording that cannot be analysed or played at all; the message says why."""


# ======================================================================================
# Field extraction (duck-typed: works on mcap_ros2 decoded messages and rclpy messages)
# ======================================================================================
def _arr(values) -> np.ndarray:
    if values is None:
        return np.zeros(0)
    try:
        return np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        return np.asarray(list(values), dtype=np.float64).ravel()


def stamp_seconds(stamp) -> float:
    """Seconds of a builtin_interfaces/Time (any object with sec and nanosec)."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def _rows(msg, name: str, n_s: int, n_c: int, allow_empty: bool = False) -> np.ndarray:
    a = _arr(getattr(msg, name))
    if allow_empty and a.size == 0:
        return np.zeros((0, n_c))
    if a.size != n_s * n_c:
        raise ValueError(f"{name}: {a.size} values, expected num_samples * columns = {n_s} * {n_c}")
    return a.reshape(n_s, n_c)


def state_fields(msg) -> dict:
    """Arrays of a ReducerState: time (S,), mesh arrays (S, planets), shaft arrays (S, shafts)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    names = [str(s) for s in msg.shaft_names]
    t = _arr(msg.time)
    if t.size != n_s:
        raise ValueError(f"time: {t.size} values, expected num_samples = {n_s}")
    return {
        "time": t,
        "sun_planet_displacement": _rows(msg, "sun_planet_displacement", n_s, n_p),
        "sun_planet_velocity": _rows(msg, "sun_planet_velocity", n_s, n_p),
        "planet_ring_displacement": _rows(msg, "planet_ring_displacement", n_s, n_p),
        "planet_ring_velocity": _rows(msg, "planet_ring_velocity", n_s, n_p),
        "shaft_names": names,
        "shaft_displacement": _rows(msg, "shaft_displacement", n_s, len(names)),
        "shaft_velocity": _rows(msg, "shaft_velocity", n_s, len(names)),
        "motor_speed": float(msg.motor_speed),
        "mesh_frequency": float(msg.mesh_frequency),
        "stamp": stamp_seconds(msg.header.stamp),
    }


def forces_fields(msg) -> dict:
    """Arrays of a MeshForces: time (S,), forces (S, planets), stiffness (S, planets) or (0, planets)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    t = _arr(msg.time)
    if t.size != n_s:
        raise ValueError(f"time: {t.size} values, expected num_samples = {n_s}")
    return {
        "time": t,
        "sun_planet_force": _rows(msg, "sun_planet_force", n_s, n_p),
        "planet_ring_force": _rows(msg, "planet_ring_force", n_s, n_p),
        "sun_planet_stiffness": _rows(msg, "sun_planet_stiffness", n_s, n_p, True),
        "planet_ring_stiffness": _rows(msg, "planet_ring_stiffness", n_s, n_p, True),
        "stamp": stamp_seconds(msg.header.stamp),
    }


_WEAR_FLOATS = ("driver_wear_mean", "driver_wear_max", "driven_wear_mean", "driven_wear_max",
                "gap_mean", "mean_stiffness", "backlash")


def wear_fields(msg) -> dict:
    """A WearState: stamp, mesh_cycles, wear_acceleration, meshes {(mesh, planet_index): {...}}."""
    meshes = {}
    for w in msg.meshes:
        d = {k: float(getattr(w, k)) for k in _WEAR_FLOATS}
        d["harmonic_amplitude"] = _arr(w.stiffness_harmonic_amplitude)
        d["harmonic_phase"] = _arr(w.stiffness_harmonic_phase)
        if d["harmonic_amplitude"].size != d["harmonic_phase"].size:
            raise ValueError("stiffness_harmonic_amplitude and stiffness_harmonic_phase differ in length")
        meshes[(str(w.mesh), int(w.planet_index))] = d
    return {"stamp": stamp_seconds(msg.header.stamp), "mesh_cycles": float(msg.mesh_cycles),
            "wear_acceleration": float(msg.wear_acceleration), "meshes": meshes}


def lyapunov_fields(msg) -> dict:
    return {"stamp": stamp_seconds(msg.header.stamp), "value": float(msg.value), "units": str(msg.units),
            "method": str(msg.method), "signal": str(msg.signal), "fit_quality": float(msg.fit_quality),
            "window_duration": float(msg.window_duration),
            "motion_class": MOTION_NAMES.get(int(msg.motion_class), "unknown"), "period": int(msg.period)}


def poincare_fields(msg) -> dict:
    d = state_fields(msg.state)
    d.update(stamp=stamp_seconds(msg.header.stamp), period_index=int(msg.period_index),
             excitation_period=float(msg.excitation_period), section_phase=float(msg.section_phase))
    return d


def poincare_batch_fields(msg) -> list[dict]:
    """The points of a PoincareBatch as poincare_fields dicts (one per point, one sample each)."""
    d = state_fields(msg.states)
    n = d["time"].size
    first, stride = int(msg.first_period_index), int(msg.period_stride)
    out = []
    for i in range(n):
        p = {k: (v[i:i + 1] if hasattr(v, "shape") and v.shape[:1] == (n,) else v) for k, v in d.items()}
        p.update(stamp=float(d["time"][i]), period_index=first + stride * i,
                 excitation_period=float(msg.excitation_period), section_phase=float(msg.section_phase))
        out.append(p)
    return out


def wear_load_fields(msg) -> dict:
    return {"stamp": stamp_seconds(msg.header.stamp), "block_index": int(msg.block_index),
            "start_time": float(msg.start_time), "end_time": float(msg.end_time),
            "mesh_cycles": float(msg.mesh_cycles), "mean_sun_planet_force": float(msg.mean_sun_planet_force),
            "mean_planet_ring_force": float(msg.mean_planet_ring_force)}


def tvms_curve(mean: float, amplitude, phase, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(tau, k) of k(tau) = mean + sum_u a_u cos(2 pi u tau + phi_u), tau in [0, 1) of a mesh
    cycle from the pitch-point passage (``sim_core.stiffness.MeshStiffness.harmonics``)."""
    tau = np.arange(n) / n
    a, ph = np.asarray(amplitude, float), np.asarray(phase, float)
    u = np.arange(1, a.size + 1)
    k = mean + (a[None, :] * np.cos(2 * np.pi * u[None, :] * tau[:, None] + ph[None, :])).sum(axis=1) if a.size \
        else np.full(n, float(mean))
    return tau, k


# ======================================================================================
# Reading a recording
# ======================================================================================
@dataclass
class FileReport:
    path: Path
    size: int = 0
    complete: bool = False
    messages: int = 0  # messages read from this file
    expected: int | None = None  # messages the file's summary or metadata.yaml says it holds
    lost: str = ""  # what could not be read (empty when nothing)
    profile: str = ""
    library: str = ""


@dataclass
class ChannelDesc:
    topic: str
    type: str  # schema name
    schema_encoding: str
    message_encoding: str
    qos_yaml: str = ""


@dataclass
class Recording:
    """What could be read: files, channels by topic, notes, and a message iterator factory."""

    source: Path
    files: list = field(default_factory=list)  # FileReport
    channels: dict = field(default_factory=dict)  # topic -> ChannelDesc
    notes: list = field(default_factory=list)  # human-readable remarks (skips, losses)
    # per file: ("complete", path) or ("recovered", schemas, channels, messages)
    _sources: list = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return all(f.complete and not f.lost for f in self.files)

    def iter_raw(self, topics=None, log_time_order: bool = True):
        """(ChannelDesc, schema record, message record) of every message, per file in log-time
        order (or in file order, which is cheaper, with ``log_time_order=False``)."""

        want = set(topics) if topics else None
        for src in self._sources:
            if src[0] == "complete":
                yield from self._iter_complete(src[1], src[2], src[3], want, log_time_order)
            else:
                _, schemas, channels, messages = src
                for m in (sorted(messages, key=lambda r: r.log_time) if log_time_order else messages):
                    ch = channels.get(m.channel_id)
                    if ch is None or (want is not None and ch.topic not in want):
                        continue
                    yield self.channels[ch.topic], schemas.get(ch.schema_id), m


    def _iter_complete(self, path, fr, summary, want, log_time_order):
        """Messages of an indexed file, chunk by chunk in file order (messages of a chunk in
        log-time order when asked); a chunk that cannot be read is skipped and reported."""
        from mcap.data_stream import ReadDataStream
        from mcap.reader import make_reader
        from mcap.records import Chunk, Message
        from mcap.stream_reader import breakup_chunk

        n, bad = 0, []
        chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        with open(path, "rb") as fh:
            if not chunks:  # an unchunked file: mcap's reader
                try:
                    for schema, channel, message in make_reader(fh).iter_messages(log_time_order=log_time_order):
                        n += 1
                        if want is None or channel.topic in want:
                            yield self.channels[channel.topic], schema, message
                except Exception as exc:  # noqa: BLE001
                    bad.append(f"reading stopped after {n} message(s) ({type(exc).__name__}: {exc})")
            for ci in chunks:
                try:
                    fh.seek(ci.chunk_start_offset + 1 + 8)
                    records = breakup_chunk(Chunk.read(ReadDataStream(fh)), validate_crc=True)
                except Exception as exc:  # noqa: BLE001 - a damaged chunk: skip it, say so
                    bad.append(f"the chunk at byte {ci.chunk_start_offset} ({ci.chunk_length} bytes, messages "
                               f"logged over {(ci.message_end_time - ci.message_start_time) * 1e-9:.3f} s) could "
                               f"not be read ({type(exc).__name__}: {str(exc) or 'no detail'})")
                    continue
                msgs = [r for r in records if isinstance(r, Message)]
                if log_time_order:
                    msgs.sort(key=lambda r: r.log_time)
                for m in msgs:
                    ch = summary.channels.get(m.channel_id)
                    if ch is None:
                        continue
                    n += 1
                    if want is None or ch.topic in want:
                        yield self.channels[ch.topic], summary.schemas.get(ch.schema_id), m
        if bad and not fr.lost:
            lost = (fr.expected - n) if fr.expected is not None else None
            fr.lost = "; ".join(bad) + (f"; {lost} of {fr.expected} message(s) lost" if lost is not None else "")
            fr.messages = n
            self.notes.append(f"{fr.path.name}: {fr.lost}")


def _recording_files(path: Path) -> list[Path]:
    if not path.exists():
        raise ReplayError(f"{path}: no such file or folder")
    if path.is_dir():
        files = sorted(path.glob("*.mcap"), key=_split_index)
        if not files:
            raise ReplayError(f"{path}: the folder holds no .mcap files")
        return files
    return [path]


def _split_index(p: Path):
    stem = p.stem.rsplit("_", 1)
    return (int(stem[1]) if len(stem) == 2 and stem[1].isdigit() else -1, p.name)


def _metadata_counts(folder: Path) -> dict:
    """Message counts per file name from a rosbag2 metadata.yaml beside the files ({} if none)."""
    meta = folder / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        import yaml

        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        return {f["path"]: int(f["message_count"]) for f in info.get("files", [])}
    except Exception:  # noqa: BLE001 - a broken metadata.yaml only loses the expected counts
        return {}


def _tail(path: Path) -> dict:
    """Where the top-level records of an MCAP stop: {"end": last whole record's end, "partial":
    (opcode, offset, declared length) of a cut record or None, "chunk_times": (start, end) ns of a
    cut chunk}."""
    out = {"end": 8, "partial": None, "chunk_times": None}
    size = path.stat().st_size
    with open(path, "rb") as fh:
        pos = 8
        while pos + 9 <= size:
            fh.seek(pos)
            head = fh.read(9)
            op, length = head[0], int.from_bytes(head[1:9], "little")
            if pos + 9 + length > size:
                out["partial"] = (op, pos, length)
                if op == 0x06 and pos + 9 + 16 <= size:
                    t = fh.read(16)
                    out["chunk_times"] = (int.from_bytes(t[:8], "little"), int.from_bytes(t[8:], "little"))
                break
            pos += 9 + length
            out["end"] = pos
        else:
            if pos < size:
                out["partial"] = (None, pos, None)
    return out


def _describe_loss(path: Path, rec: dict, n: int, expected: int | None) -> str:
    size = path.stat().st_size
    tail = _tail(path)
    parts = [f"no summary/footer (the file was cut or its writer was killed); {n} message(s) recovered from "
             "complete chunks"]
    if expected is not None and expected > n:
        parts.append(f"{expected - n} of {expected} message(s) listed in metadata.yaml are lost")
    if tail["partial"] is not None:
        op, off, length = tail["partial"]
        lost = size - off
        what = "a chunk" if op == 0x06 else (f"a record (opcode 0x{op:02x})" if op is not None else "a record header")
        s = f"the file ends inside {what} at byte {off} of {size} ({lost} byte(s) unreadable"
        if length is not None:
            s += f", {length + 9 - lost} byte(s) missing"
        s += ")"
        msgs = rec.get("messages") or []
        t0 = min((m.log_time for m in msgs), default=None)
        if msgs:
            t1 = max(m.log_time for m in msgs)
            s += f"; the recovered messages span {(t1 - t0) * 1e-9:.3f} s of log time"
        if tail["chunk_times"]:
            a, b = tail["chunk_times"]
            ref = t0 if t0 is not None else a
            s += (f"; the cut chunk held the messages logged {(a - ref) * 1e-9:.3f} s to {(b - ref) * 1e-9:.3f} s "
                  "after the first recovered one")
        parts.append(s)
    if rec.get("error"):
        parts.append(f"reader stopped with {rec['error'].rstrip(': ')}")
    return "; ".join(parts)


def read_recording(path) -> Recording:
    """Open a recording (an .mcap file or a folder of them) for analysis or play.

    Raises :class:`ReplayError` (with the file and the reason) when nothing can be read.
    """
    from mcap.reader import make_reader

    from .mcap_sink import recover_mcap

    path = Path(path)
    rec = Recording(source=path)
    files = _recording_files(path)
    counts = _metadata_counts(files[0].parent)
    problems = []
    for f in files:
        fr = FileReport(path=f)
        try:
            fr.size = f.stat().st_size
        except OSError as exc:
            problems.append(f"{f}: cannot be read ({exc.strerror or exc})")
            continue
        if f.is_dir():
            problems.append(f"{f}: is a folder, not an .mcap file")
            continue
        if fr.size == 0:
            problems.append(f"{f}: the file is empty (0 bytes): no MCAP header, nothing was recorded")
            continue
        try:
            with open(f, "rb") as fh:
                magic = fh.read(8)
        except OSError as exc:
            problems.append(f"{f}: cannot be read ({exc.strerror or exc})")
            continue
        if magic != MCAP_MAGIC:
            if MCAP_MAGIC.startswith(magic):
                problems.append(f"{f}: the file is cut inside the MCAP magic ({fr.size} bytes): nothing recorded")
            else:
                problems.append(f"{f}: not an MCAP file (it starts with {magic[:8]!r}, not the MCAP magic)")
            continue
        fr.expected = counts.get(f.name)
        summary = None
        try:
            with open(f, "rb") as fh:
                reader = make_reader(fh)
                header = reader.get_header()
                fr.profile, fr.library = header.profile, header.library
                if _has_footer(f):
                    summary = reader.get_summary()
        except Exception:  # noqa: BLE001 - malformed files: fall back to record-by-record reading
            summary = None
        if summary is not None and summary.statistics is not None:
            # A summary is present: trust it (a chunk that fails to read later is reported
            # by iter_raw, which then marks the file as not fully read).
            fr.complete = True
            fr.expected = fr.messages = summary.statistics.message_count
            for ch in summary.channels.values():
                _add_channel(rec, ch, summary.schemas.get(ch.schema_id))
            rec._sources.append(("complete", f, fr, summary))
            rec.files.append(fr)
            continue
        got = recover_mcap(f)
        fr.messages = len(got["messages"])
        if got["complete"] and not got["error"]:
            fr.complete = True
        else:
            fr.lost = _describe_loss(f, got, fr.messages, fr.expected)
            rec.notes.append(f"{f.name}: {fr.lost}")
        if got["complete"] and got["error"]:
            fr.lost = f"a record failed to read ({got['error']}); {fr.messages} message(s) recovered"
            rec.notes.append(f"{f.name}: {fr.lost}")
        for ch in got["channels"].values():
            _add_channel(rec, ch, got["schemas"].get(ch.schema_id))
        rec._sources.append(("recovered", got["schemas"], got["channels"], got["messages"]))
        rec.files.append(fr)
    if not rec.files:
        raise ReplayError("; ".join(problems))
    rec.notes[:0] = problems
    return rec


def _has_footer(f: Path) -> bool:
    with open(f, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        size = fh.tell()
        if size < 8 + 8 + 29:
            return False
        fh.seek(size - 8)
        return fh.read(8) == MCAP_MAGIC


def _add_channel(rec: Recording, ch, schema) -> None:
    if ch.topic in rec.channels:
        return
    rec.channels[ch.topic] = ChannelDesc(
        topic=ch.topic, type=schema.name if schema is not None else "",
        schema_encoding=schema.encoding if schema is not None else "",
        message_encoding=ch.message_encoding, qos_yaml=(ch.metadata or {}).get("offered_qos_profiles", ""))


# ======================================================================================
# Decoding into arrays
# ======================================================================================
class TwinData:
    """The twin's streams of a recording as arrays (sorted by simulation time)."""

    def __init__(self):
        self.counts: dict[str, int] = {}  # messages decoded per topic
        self.failed: dict[str, int] = {}  # messages that failed to decode per topic
        self.fail_reason: dict[str, str] = {}
        self._state: list = []
        self._forces: list = []
        self.poincare: list = []
        self.wear: list = []
        self.wear_load: list = []
        self.lyapunov: dict[str, list] = {}
        self.shaft_names: list = []
        self.mesh_frequency = float("nan")
        self.motor_speed = float("nan")

    def add(self, topic: str, type_name: str, msg) -> None:
        if type_name == T_STATE:
            d = state_fields(msg)
            self._state.append(d)
            if d["shaft_names"]:
                self.shaft_names = d["shaft_names"]
        elif type_name == T_FORCES:
            self._forces.append(forces_fields(msg))
        elif type_name == T_POINCARE:
            self.poincare.append(poincare_fields(msg))
        elif type_name == T_POINCARE_BATCH:
            self.poincare.extend(poincare_batch_fields(msg))
        elif type_name == T_LOAD:
            self.wear_load.append(wear_load_fields(msg))
        elif type_name == T_WEAR:
            self.wear.append(wear_fields(msg))
        elif type_name == T_LYAP:
            self.lyapunov.setdefault(topic, []).append(lyapunov_fields(msg))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def finish(self) -> None:
        self.state = _concat(self._state, ("sun_planet_displacement", "sun_planet_velocity",
                                           "planet_ring_displacement", "planet_ring_velocity",
                                           "shaft_displacement", "shaft_velocity"))
        self.forces = _concat(self._forces, ("sun_planet_force", "planet_ring_force",
                                             "sun_planet_stiffness", "planet_ring_stiffness"))
        mf = [d["mesh_frequency"] for d in self._state if d["mesh_frequency"] > 0]
        self.mesh_frequency = float(np.median(mf)) if mf else float("nan")
        ms = [d["motor_speed"] for d in self._state]
        self.motor_speed = float(np.median(ms)) if ms else float("nan")
        self.poincare.sort(key=lambda d: d["stamp"])
        self.wear.sort(key=lambda d: d["stamp"])
        # A recorder restarted within a run receives the latched recent wear states again
        # (transient local): keep one of each.
        seen: set = set()
        self.wear = [w for w in self.wear if not ((w["stamp"], w["mesh_cycles"]) in seen
                                                  or seen.add((w["stamp"], w["mesh_cycles"])))]
        for v in self.lyapunov.values():
            v.sort(key=lambda d: d["stamp"])
        self._state = self._forces = []


def _concat(parts: list, keys) -> dict | None:
    if not parts:
        return None
    widths = {k: max(p[k].shape[1] for p in parts) for k in keys}
    out = {"time": np.concatenate([p["time"] for p in parts])}
    for k in keys:
        w = widths[k]
        rows = [p[k] if p[k].shape[1] == w and p[k].shape[0] == p["time"].size
                else np.full((p["time"].size, w), np.nan) for p in parts]
        out[k] = np.concatenate(rows) if rows else np.zeros((0, w))
    order = np.argsort(out["time"], kind="stable")
    if np.any(np.diff(order) != 1):
        out = {k: v[order] for k, v in out.items()}
    # Drop samples repeated at the same time (a publisher that resent a batch).
    keep = np.concatenate([[True], np.diff(out["time"]) > 0]) if out["time"].size else np.zeros(0, bool)
    if not keep.all():
        out = {k: v[keep] for k, v in out.items()}
    return out


# -- fast decoding of the bulk types (numpy views of the CDR arrays) ------------------
# mcap_ros2 decodes float64[] element by element (~2 us per value); ReducerState and
# MeshForces are nearly all float64[] and PoincareSample is the most frequent message, so
# they are read here with numpy, but only when the schema in the file declares exactly
# these fields (otherwise mcap_ros2 decodes them).
_STATE_FIELDS = (("std_msgs/Header", "header"), ("uint32", "num_planets"), ("uint32", "num_samples"),
                 ("float64[]", "time"), ("float64[]", "sun_planet_displacement"),
                 ("float64[]", "sun_planet_velocity"), ("float64[]", "planet_ring_displacement"),
                 ("float64[]", "planet_ring_velocity"), ("string[]", "shaft_names"),
                 ("float64[]", "shaft_displacement"), ("float64[]", "shaft_velocity"),
                 ("float64", "motor_speed"), ("float64", "mesh_frequency"))
_FAST_FIELDS = {
    T_STATE: _STATE_FIELDS,
    T_FORCES: (("std_msgs/Header", "header"), ("uint32", "num_planets"), ("uint32", "num_samples"),
               ("float64[]", "time"), ("float64[]", "sun_planet_force"), ("float64[]", "planet_ring_force"),
               ("float64[]", "sun_planet_stiffness"), ("float64[]", "planet_ring_stiffness")),
    T_POINCARE: (("std_msgs/Header", "header"), ("uint64", "period_index"), ("float64", "excitation_period"),
                 ("float64", "section_phase"), (T_STATE, "state")),
    T_POINCARE_BATCH: (("std_msgs/Header", "header"), ("uint64", "first_period_index"), ("uint32", "period_stride"),
                       ("float64", "excitation_period"), ("float64", "section_phase"), (T_STATE, "states")),
}
_ALIASES = {"Header": "std_msgs/Header", "std_msgs/msg/Header": "std_msgs/Header",
            "ReducerState": T_STATE, "wear_reducer_interfaces/ReducerState": T_STATE}


def _fields_of(section: str) -> tuple:
    out = []
    for raw in section.splitlines():
        line = raw.split("#", 1)[0].strip()
        parts = line.split()
        if len(parts) >= 2 and "=" not in line:
            out.append((_ALIASES.get(parts[0], parts[0]), parts[1]))
    return tuple(out)


def _schema_sections(text: str) -> dict:
    """{"": top-level fields, "pkg/msg/Type": fields, ...} of a ros2msg schema text."""
    parts = text.split("=" * 80)
    out = {"": _fields_of(parts[0])}
    for part in parts[1:]:
        lines = part.strip("\n").splitlines()
        if lines and lines[0].startswith("MSG: "):
            name = lines[0][5:].strip()
            pkg, _, typ = name.rpartition("/")
            out[f"{pkg.split('/')[0]}/msg/{typ}"] = _fields_of("\n".join(lines[1:]))
    return out


class _Obj:
    def __init__(self, **kw):
        self.__dict__.update(kw)


_U32 = struct.Struct("<I")
_I32U32 = struct.Struct("<iI")
_U64 = struct.Struct("<Q")
_F64 = struct.Struct("<d")


class _FastCdr:
    """Little-endian CDR reader of the messages in _FAST_FIELDS (alignment counted from
    after the 4-byte encapsulation header, nested structs inline)."""

    def __init__(self, type_name: str):
        self.type_name = type_name

    def __call__(self, data):
        b = bytes(data) if not isinstance(data, bytes) else data
        if len(b) < 4 or b[1] != 1:  # encapsulation CDR_LE (0x0001) only
            raise ValueError("not little-endian CDR")
        obj, _ = self._read(b, 4, _FAST_FIELDS[self.type_name])
        return obj

    def _read(self, b, pos, fields):
        out = {}
        size = len(b)
        for ftype, name in fields:
            if ftype == "float64[]":
                pos += (-(pos - 4)) % 4
                (n,) = _U32.unpack_from(b, pos)
                pos += 4
                if n:
                    pos += (-(pos - 4)) % 8
                    if pos + 8 * n > size:
                        raise ValueError(f"{name}: {n} values past the end of the message")
                    out[name] = np.frombuffer(b, dtype="<f8", count=n, offset=pos)
                    pos += 8 * n
                else:
                    out[name] = ()
            elif ftype == "uint32":
                pos += (-(pos - 4)) % 4
                (out[name],) = _U32.unpack_from(b, pos)
                pos += 4
            elif ftype == "float64":
                pos += (-(pos - 4)) % 8
                (out[name],) = _F64.unpack_from(b, pos)
                pos += 8
            elif ftype == "std_msgs/Header":
                pos += (-(pos - 4)) % 4
                sec, nsec = _I32U32.unpack_from(b, pos)
                (n,) = _U32.unpack_from(b, pos + 8)
                frame = b[pos + 12:pos + 12 + n].rstrip(b"\0").decode("utf-8", "replace")
                pos += 12 + n
                out[name] = _Obj(stamp=_Obj(sec=sec, nanosec=nsec), frame_id=frame)
            elif ftype == "uint64":
                pos += (-(pos - 4)) % 8
                (out[name],) = _U64.unpack_from(b, pos)
                pos += 8
            elif ftype == "string[]":
                pos += (-(pos - 4)) % 4
                (count,) = _U32.unpack_from(b, pos)
                pos += 4
                names = []
                for _ in range(count):
                    pos += (-(pos - 4)) % 4
                    (n,) = _U32.unpack_from(b, pos)
                    names.append(b[pos + 4:pos + 4 + n].rstrip(b"\0").decode("utf-8", "replace"))
                    pos += 4 + n
                out[name] = names
            elif ftype in _FAST_FIELDS:
                out[name], pos = self._read(b, pos, _FAST_FIELDS[ftype])
            else:  # pragma: no cover - _FAST_FIELDS holds only the types above
                raise ValueError(ftype)
        return _Obj(**out), pos


def fast_decoder(schema):
    """A numpy decoder for a ReducerState / MeshForces / PoincareSample schema (an object
    with name and data) whose fields match, else None."""
    if schema is None or schema.name not in _FAST_FIELDS:
        return None
    try:
        sections = _schema_sections(bytes(schema.data).decode("utf-8"))
    except UnicodeDecodeError:
        return None
    if sections[""] != _FAST_FIELDS[schema.name]:
        return None
    for ftype, _ in _FAST_FIELDS[schema.name]:
        if ftype in _FAST_FIELDS and sections.get(ftype) != _FAST_FIELDS[ftype]:
            return None
    return _FastCdr(schema.name)


def make_decoder(schema, factory=None):
    """A cdr decoder for a schema: numpy for matching ReducerState / MeshForces, mcap_ros2 otherwise
    (and for any message the fast path cannot read)."""
    if factory is None:
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
    slow = factory.decoder_for("cdr", schema)
    fast = fast_decoder(schema)
    if fast is None:
        return slow
    def decode(data):
        # Lengths are checked against the counts where the fields are read (state_fields ...).
        try:
            return fast(data)
        except Exception:  # noqa: BLE001 - let mcap_ros2 read it (and raise its own error)
            return slow(data)

    return decode


def decode_twin(rec: Recording, topics=None) -> TwinData:
    """Decode the twin topics of a recording with mcap_ros2 (schemas from the file)."""
    from mcap_ros2.decoder import DecoderFactory

    data = TwinData()
    factory = DecoderFactory()
    decoders: dict = {}
    usable = {}
    for topic, ch in rec.channels.items():
        if topics and topic not in topics:
            continue
        if ch.message_encoding != "cdr" or ch.schema_encoding != "ros2msg":
            rec.notes.append(f"{topic}: message encoding {ch.message_encoding!r}, schema encoding "
                             f"{ch.schema_encoding!r} (schema {ch.type!r}): not a ROS 2 cdr channel, skipped")
            continue
        if ch.type in TWIN_TYPES:
            usable[topic] = ch.type
        elif not ch.type.startswith(("rosgraph_msgs/", "diagnostic_msgs/")):
            rec.notes.append(f"{topic}: type {ch.type!r} is not a twin message type, counted but not analysed")
    for ch, schema, m in rec.iter_raw(topics, log_time_order=False):  # sorted by sim time later
        t = ch.topic
        if t not in usable:
            if ch.message_encoding == "cdr":
                data.counts[t] = data.counts.get(t, 0) + 1
            continue
        try:
            key = schema.id if schema is not None else None
            dec = decoders.get(key)
            if dec is None:
                if schema is None:
                    raise ValueError("the channel has no schema")
                dec = decoders[key] = make_decoder(schema, factory)
            data.add(t, usable[t], dec(m.data))
        except Exception as exc:  # noqa: BLE001 - one bad message must not end the report
            data.failed[t] = data.failed.get(t, 0) + 1
            data.fail_reason.setdefault(t, f"{type(exc).__name__}: {exc}")
    for t, n in data.failed.items():
        rec.notes.append(f"{t}: {n} message(s) could not be decoded ({data.fail_reason[t]})")
    data.finish()
    return data


# ======================================================================================
# Analyses
# ======================================================================================
def _uniform(t: np.ndarray, x: np.ndarray):
    """(dt, x) on a uniform grid (x interpolated when the sampling is not uniform)."""
    d = np.diff(t)
    dt = float(np.median(d))
    if dt <= 0:
        raise ValueError("time does not increase")
    if np.max(np.abs(d - dt)) > 1e-3 * dt:
        tg = np.arange(t[0], t[-1], dt)
        return dt, np.interp(tg, t, x), tg
    return dt, x, t


def _decimate(t, y, nmax=2000):
    """(t, y) with at most ~2*nmax points: per bin its min and max (an envelope that keeps peaks)."""
    n = t.size
    if n <= 2 * nmax:
        return t, y
    b = n // nmax
    m = b * nmax
    yb = y[:m].reshape(nmax, b)
    yb = np.where(np.isfinite(yb), yb, np.nan)
    ok = ~np.all(np.isnan(yb), axis=1)
    yb, base = yb[ok], (np.arange(nmax) * b)[ok]
    i = base + np.nanargmin(yb, axis=1)
    j = base + np.nanargmax(yb, axis=1)
    idx = np.sort(np.concatenate([i, j, np.arange(m, n)]))
    return t[idx], y[idx]


def _poincare_matrix(data: TwinData):
    """(times, points) of the recorded Poincare samples: every mesh coordinate of every planet."""
    if not data.poincare:
        return None
    rows, ts = [], []
    for d in data.poincare:
        v = np.concatenate([d["sun_planet_displacement"].ravel(), d["sun_planet_velocity"].ravel(),
                            d["planet_ring_displacement"].ravel(), d["planet_ring_velocity"].ravel()])
        if rows and v.size != rows[0].size:
            continue
        rows.append(v)
        ts.append(d["stamp"])
    return (np.asarray(ts), np.vstack(rows)) if rows else None


def sliding_mle(data: TwinData, max_windows: int = 30, window_periods: int = 300, tol: float = 0.01) -> dict | None:
    """Rosenstein's MLE of the sun-planet displacement (planet 0) on sliding windows, with the
    settings of analysis_node (windows of ``window_periods`` excitation periods, m = 5, default
    delay, Theiler window and horizon), and the motion class of each window from the recorded
    Poincare points (``classify``, tol per period) or, without them, from the exponent alone."""
    from sim_core.analysis.classify import classify
    from sim_core.analysis.lyapunov import SeriesError, rosenstein

    s = data.state
    if s is None or s["time"].size < 400:
        return None
    dt, x, tg = _uniform(s["time"], s["sun_planet_displacement"][:, 0])
    fm = data.mesh_frequency
    per_period = 1.0 / (fm * dt) if fm > 0 else None
    stride = 1
    if per_period and per_period > 40:  # finely sampled: keep >= 20 samples per mesh period
        stride = int(per_period // 20)
        x, tg, dt = x[::stride], tg[::stride], dt * stride
        per_period /= stride
    n = x.size
    w = int(min(max(400, window_periods * per_period if per_period else 2000), 12000))
    if w > n:
        w = n if n < 800 else n // 2
    step = max(w // 2, (n - w) // max(1, max_windows - 1)) if n > w else w
    pm = _poincare_matrix(data)
    rows, errors = [], {}
    for a in range(0, n - w + 1, step):
        seg = x[a:a + w]
        row = {"t_start": float(tg[a]), "t_end": float(tg[a + w - 1]), "t_mid": float(tg[a + w // 2]),
               "per_s": float("nan"), "per_period": float("nan"), "r2": float("nan"), "label": "unknown",
               "class_from": ""}
        try:
            if not np.all(np.isfinite(seg)):
                raise SeriesError("non-finite values (the motion diverged)")
            r = rosenstein(seg, dt=dt, dimension=5)
            row["per_s"], row["r2"] = r.per_time, r.r2
            if fm > 0:
                row["per_period"] = r.per_time / fm
        except (SeriesError, ValueError, FloatingPointError) as exc:
            key = str(exc).split(":")[0][:80]
            errors[key] = errors.get(key, 0) + 1
        lam = row["per_period"] if math.isfinite(row["per_period"]) else None
        pts = None
        if pm is not None:
            sel = (pm[0] >= row["t_start"]) & (pm[0] <= row["t_end"] + 0.5 * dt)
            pts = pm[1][sel]
        try:
            if pts is not None and pts.shape[0] >= 34:
                row["label"], row["class_from"] = classify(pts, lam, tol=tol).label, "poincare"
            elif lam is not None:
                row["label"] = "chaotic" if lam > tol else ("periodic" if lam < -tol else "quasi-periodic")
                row["class_from"] = "exponent"
        except ValueError:
            pass
        rows.append(row)
    return {"signal": "sun_planet_displacement[0]", "dt": dt, "stride": stride, "window_samples": w,
            "step_samples": step, "window_duration": w * dt, "window_periods": (w / per_period) if per_period
            else float("nan"), "windows": rows, "errors": errors}


def carrier_frequency(mesh_frequency: float, motor_speed: float):
    """(f_c [Hz], how) of the carrier rotation, f_m / Z_r, with the teeth of sim_core's planetary set
    when they agree with the recorded motor speed (f_m / f_sun = Z_s Z_r / (Z_s + Z_r) within 1 %);
    (nan, reason) otherwise."""
    from sim_core.params import PlanetarySet

    ps = PlanetarySet()
    zs, zr = ps.sun.teeth, ps.ring.teeth
    f_sun = motor_speed / (2 * np.pi) if motor_speed and math.isfinite(motor_speed) else float("nan")
    if not (mesh_frequency > 0 and f_sun > 0):
        return float("nan"), "no motor speed and mesh frequency in the messages"
    ratio = mesh_frequency / f_sun
    want = zs * zr / (zs + zr)
    if abs(ratio / want - 1) > 0.01:
        return float("nan"), (f"f_m / f_sun = {ratio:.4g} does not match the gear set's Z_s Z_r / (Z_s + Z_r) = "
                              f"{want:.4g}")
    return mesh_frequency / zr, f"carrier rotation frequency f_m / Z_r (Z_s = {zs}, Z_r = {zr})"


def _amp_near(sp, f, df):
    m = (sp.frequency >= f - df) & (sp.frequency <= f + df)
    return float(sp.amplitude[m].max()) if m.any() else float("nan")


def spectra(data: TwinData) -> dict | None:
    """Spectra of the start and the end of the run with mesh harmonics and sidebands."""
    from sim_core.analysis.spectrum import spectrum

    s = data.state
    if s is None or s["time"].size < 64:
        return None
    dt, x, _ = _uniform(s["time"], s["sun_planet_displacement"][:, 0])
    n = x.size
    seg = n // 4 if n >= 1024 else n
    parts = {"start": x[:seg]} if seg == n else {"start": x[:seg], "end": x[n - seg:]}
    out = {"dt": dt, "segment_samples": seg, "segment_duration": seg * dt, "parts": {}}
    fm = data.mesh_frequency
    first = spectrum(parts["start"], dt)
    if not fm > 0:
        pk = first.peaks(1)
        fm = pk[0][0] if pk else float("nan")
        out["mesh_frequency_source"] = "largest spectral peak (no mesh_frequency in the messages)"
    else:
        out["mesh_frequency_source"] = "ReducerState.mesh_frequency"
    out["mesh_frequency"] = fm
    # Sideband spacing: the carrier rotation frequency (ReducerState's shafts are twists, not speeds).
    fmod, src = carrier_frequency(fm, data.motor_speed)
    out["sideband_spacing"], out["sideband_source"] = fmod, src
    for name, seg_x in parts.items():
        sp = first if name == "start" else spectrum(seg_x, dt)
        df = 2.5 * (sp.frequency[1] - sp.frequency[0]) if sp.frequency.size > 1 else 0.0
        harm = []
        if fm > 0:
            for h in range(1, 4):
                fh = h * fm
                if fh > sp.frequency[-1]:
                    break
                entry = {"harmonic": h, "frequency": fh, "amplitude": _amp_near(sp, fh, df), "sidebands": []}
                if fmod > 0 and fmod > df:  # resolvable: more than 2.5 bins from the line
                    dsb = min(df, 0.4 * fmod)
                    for k in (-3, -2, -1, 1, 2, 3):
                        f = fh + k * fmod
                        if 0 < f < sp.frequency[-1]:
                            entry["sidebands"].append({"order": k, "frequency": f, "amplitude": _amp_near(sp, f, dsb)})
                else:  # no spacing known: the largest local maxima within half a mesh frequency
                    from scipy.signal import find_peaks

                    pk, _ = find_peaks(sp.amplitude)
                    pk = pk[(np.abs(sp.frequency[pk] - fh) > 2 * df) & (np.abs(sp.frequency[pk] - fh) < 0.5 * fm)]
                    pk = pk[np.argsort(sp.amplitude[pk])[::-1][:4]]
                    entry["sidebands"] = [{"order": None, "frequency": float(sp.frequency[i]),
                                           "amplitude": float(sp.amplitude[i])} for i in sorted(pk)]
                harm.append(entry)
        out["parts"][name] = {"spectrum": sp, "peaks": sp.peaks(6), "harmonics": harm,
                              "rms": float(np.sqrt(np.mean((seg_x - seg_x.mean()) ** 2)))}
    return out


# ======================================================================================
# Figures and the report
# ======================================================================================
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _fig_time(data: TwinData, path: Path) -> bool:
    s, f = data.state, data.forces
    if s is None and f is None:
        return False
    plt = _plt()
    rows = [r for r in (("sun_planet_displacement", "planet_ring_displacement") if s is not None else ())]
    frows = ("sun_planet_force", "planet_ring_force") if f is not None else ()
    n = len(rows) + len(frows)
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.4 * n), sharex=True, squeeze=False)
    i = 0
    for key in rows:
        ax = axes[i, 0]
        for p in range(s[key].shape[1]):
            tt, yy = _decimate(s["time"], s[key][:, p] * 1e6)
            ax.plot(tt, yy, lw=0.6, label=f"planet {p}")
        ax.set_ylabel(f"{key.split('_disp')[0]}\n[um]")
        ax.legend(fontsize=7, loc="upper right")
        i += 1
    for key in frows:
        ax = axes[i, 0]
        for p in range(f[key].shape[1]):
            tt, yy = _decimate(f["time"], f[key][:, p] * 1e-3)
            ax.plot(tt, yy, lw=0.6, label=f"planet {p}")
        ax.set_ylabel(f"{key.replace('_force', '')} force\n[kN]")
        ax.legend(fontsize=7, loc="upper right")
        i += 1
    axes[-1, 0].set_xlabel("simulation time [s]")
    fig.suptitle("Mesh displacements (along the line of action) and dynamic mesh forces")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _poincare_points(data: TwinData):
    """(t, x, v, source) of the Poincare points: recorded ones, else computed from the state."""
    if data.poincare:
        t = np.array([d["stamp"] for d in data.poincare])
        x = np.array([d["sun_planet_displacement"][0, 0] if d["sun_planet_displacement"].size else np.nan
                      for d in data.poincare])
        v = np.array([d["sun_planet_velocity"][0, 0] if d["sun_planet_velocity"].size else np.nan
                      for d in data.poincare])
        return t, x, v, "recorded /reducer/poincare"
    s = data.state
    if s is not None and data.mesh_frequency > 0 and s["time"].size > 10:
        from sim_core.analysis.bifurcation import poincare_section

        P = poincare_section(s["time"], np.column_stack([s["sun_planet_displacement"][:, 0],
                                                         s["sun_planet_velocity"][:, 0]]), 1.0 / data.mesh_frequency)
        t0 = s["time"][0]
        t = t0 + np.arange(P.shape[0]) / data.mesh_frequency
        t = t[:P.shape[0]]
        return t, P[:, 0], P[:, 1], "sampled from /reducer/state once per mesh period"
    return None


def _fig_poincare(pp, path: Path) -> bool:
    if pp is None or pp[0].size == 0:
        return False
    plt = _plt()
    t, x, v, src = pp
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    sc = a.scatter(x * 1e6, v * 1e3, c=t, s=4, cmap="viridis")
    a.set_xlabel("sun-planet displacement x_sp [um]")
    a.set_ylabel("sun-planet velocity v_sp [mm/s]")
    a.set_title("Poincare map (colour: time)")
    fig.colorbar(sc, ax=a, label="simulation time [s]")
    b.plot(t, x * 1e6, ".", ms=2)
    b.set_xlabel("simulation time [s]")
    b.set_ylabel("x_sp at the section [um]")
    b.set_title("Poincare points over time")
    fig.suptitle(f"Poincare section, planet 0 ({src})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _fig_mle(mle, data: TwinData, path: Path) -> bool:
    if mle is None and not data.lyapunov:
        return False
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    if mle is not None:
        w = mle["windows"]
        a.plot([r["t_mid"] for r in w], [r["per_s"] for r in w], "o-", ms=3,
               label=f"Rosenstein, {mle['window_duration']:.3g} s windows (this report)")
    for topic, est in data.lyapunov.items():
        si = [e for e in est if e["units"] == "1/s"]
        if si:
            a.plot([e["stamp"] for e in si], [e["value"] for e in si], ".", ms=3, label=f"{topic} (recorded)")
    a.axhline(0.0, color="k", lw=0.5)
    a.set_ylabel("MLE [1/s]")
    a.legend(fontsize=7)
    a.set_title("Largest Lyapunov exponent over time")
    classes = ["period-1", "period-2", "period-3", "period-4", "periodic", "periodic-unresolved", "quasi-periodic",
               "aperiodic", "chaotic", "diverged", "unknown"]
    if mle is not None:
        labels = [r["label"] for r in mle["windows"]]
        seen = [c for c in classes if c in labels] + sorted({l_ for l_ in labels if l_ not in classes})
        b.plot([r["t_mid"] for r in mle["windows"]], [seen.index(l_) for l_ in labels], "s", ms=4)
        b.set_yticks(range(len(seen)))
        b.set_yticklabels(seen, fontsize=7)
    b.set_xlabel("simulation time [s]")
    b.set_ylabel("motion")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _fig_spectrum(spec, path: Path) -> bool:
    if spec is None:
        return False
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for name, part in spec["parts"].items():
        sp = part["spectrum"]
        ax.semilogy(sp.frequency[1:], np.maximum(sp.amplitude[1:], 1e-30) * 1e6, lw=0.7, label=f"{name} of the run")
    fm = spec["mesh_frequency"]
    part = spec["parts"].get("end") or spec["parts"]["start"]
    for h in part["harmonics"]:
        ax.axvline(h["frequency"], color="r", lw=0.8, ls="--")
        for sb in h["sidebands"]:
            ax.axvline(sb["frequency"], color="orange", lw=0.5, ls=":")
    if fm > 0:
        ax.set_xlim(0, min(spec["parts"]["start"]["spectrum"].frequency[-1], 3.5 * fm))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude of x_sp [um]")
    ax.set_title(f"Spectrum of the sun-planet displacement (planet 0); mesh frequency {fm:.4g} Hz (red), "
                 "sidebands (orange)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _wear_series(data: TwinData):
    keys = sorted({k for w in data.wear for k in w["meshes"]})
    t = np.array([w["stamp"] for w in data.wear])
    cyc = np.array([w["mesh_cycles"] for w in data.wear])
    series = {}
    for k in keys:
        series[k] = {f: np.array([w["meshes"][k][f] if k in w["meshes"] else np.nan for w in data.wear])
                     for f in _WEAR_FLOATS}
        series[k]["harmonic_1"] = np.array([w["meshes"][k]["harmonic_amplitude"][0]
                                            if k in w["meshes"] and w["meshes"][k]["harmonic_amplitude"].size
                                            else np.nan for w in data.wear])
    return t, cyc, series


def _fig_wear(data: TwinData, path: Path) -> bool:
    if not data.wear:
        return False
    plt = _plt()
    t, cyc, series = _wear_series(data)
    use_cycles = cyc.size > 1 and np.all(np.diff(cyc) >= 0) and cyc[-1] > cyc[0]
    x = cyc if use_cycles else t
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for i, ((mesh, pi), s) in enumerate(series.items()):
        lab = mesh + ("" if pi < 0 else f" planet {pi}")
        c = f"C{i % 10}"  # one colour per mesh in every panel
        axes[0, 0].plot(x, s["driver_wear_max"] * 1e6, "-", color=c, label=f"{lab} driver max")
        axes[0, 0].plot(x, s["driven_wear_max"] * 1e6, "--", color=c, label=f"{lab} driven max")
        axes[0, 1].plot(x, s["mean_stiffness"] * 1e-6, "-", color=c, label=lab)
        axes[1, 0].plot(x, s["backlash"] * 1e6, "-", color=c, label=lab)
        axes[1, 1].plot(x, s["harmonic_1"] * 1e-6, "-", color=c, label=lab)
    axes[0, 0].set_ylabel("wear depth [um]")
    axes[0, 1].set_ylabel("mean mesh stiffness [N/um]")
    axes[1, 0].set_ylabel("backlash [um]")
    axes[1, 1].set_ylabel("1st stiffness harmonic [N/um]")
    for ax in axes.ravel():
        ax.legend(fontsize=6)
    for ax in axes[1]:
        ax.set_xlabel("meshing cycles" if use_cycles else "simulation time [s]")
    fig.suptitle("Wear, stiffness and backlash")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _fig_tvms(data: TwinData, path: Path) -> bool:
    if not data.wear:
        return False
    plt = _plt()
    first, last = data.wear[0], data.wear[-1]
    keys = sorted(set(first["meshes"]) | set(last["meshes"]))
    fig, axes = plt.subplots(1, len(keys), figsize=(5 * len(keys), 3.8), squeeze=False)
    for ax, k in zip(axes[0], keys):
        for w, style in ((first, "-"), (last, "--")):
            if k in w["meshes"]:
                m = w["meshes"][k]
                tau, kk = tvms_curve(m["mean_stiffness"], m["harmonic_amplitude"], m["harmonic_phase"])
                ax.plot(tau, kk * 1e-6, style, label=f"{w['mesh_cycles']:.3g} cycles (t = {w['stamp']:.3g} s)")
        ax.set_title(k[0] + ("" if k[1] < 0 else f" planet {k[1]}"))
        ax.set_xlabel("mesh cycle from the pitch point")
        ax.set_ylabel("mesh stiffness [N/um]")
        ax.legend(fontsize=7)
    fig.suptitle("Time-varying mesh stiffness: first and last wear state")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _g(x, fmt=".4g"):
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def write_report(mcap_path, out_dir=None, topics=None) -> dict:
    """Analyse a recording offline into ``out_dir`` (PNG figures and report.md).

    mcap_path: an .mcap file or a recording folder; out_dir: default ``<folder>/report``.
    Returns {"report": path of report.md, "figures": [paths], "complete": bool, "status":
    "complete" | "partial", "messages": {topic: decoded count}, "files": [...], "notes": [...],
    "summary": {...}}.  Raises :class:`ReplayError` when nothing can be read (empty file, not
    MCAP, no readable twin data).
    """
    src = Path(mcap_path)
    rec = read_recording(src)
    data = decode_twin(rec, topics)
    twin_topics = [t for t, ch in rec.channels.items() if ch.type in TWIN_TYPES and ch.message_encoding == "cdr"]
    if not twin_topics or not any(data.counts.get(t) for t in twin_topics):
        found = ", ".join(f"{t} ({c.type or '?'}, {c.message_encoding})" for t, c in rec.channels.items()) or "none"
        lib = rec.files[0].library if rec.files else ""
        prof = rec.files[0].profile if rec.files else ""
        why = "no messages of the twin's types (wear_reducer_interfaces/msg/*, cdr) could be read"
        extra = "; ".join(rec.notes[:4])
        raise ReplayError(f"{src}: {why}; profile {prof!r}, written by {lib!r}; channels found: {found}"
                          + (f"; {extra}" if extra else ""))
    out = Path(out_dir) if out_dir is not None else (src if src.is_dir() else src.parent) / "report"
    out.mkdir(parents=True, exist_ok=True)
    figures, summary = [], {}
    analysis_notes = []

    def step(name, fn):
        try:
            return fn()
        except Exception as exc:  # noqa: BLE001 - a figure that cannot be made is reported, not raised
            analysis_notes.append(f"{name}: not made ({type(exc).__name__}: {exc})")
            return None

    if step("time histories", lambda: _fig_time(data, out / "time_histories.png")):
        figures.append(out / "time_histories.png")
    pp = step("Poincare points", lambda: _poincare_points(data))
    if step("Poincare figure", lambda: _fig_poincare(pp, out / "poincare.png")):
        figures.append(out / "poincare.png")
    mle = step("sliding-window MLE", lambda: sliding_mle(data))
    if step("MLE figure", lambda: _fig_mle(mle, data, out / "mle.png")):
        figures.append(out / "mle.png")
    spec = step("spectrum", lambda: spectra(data))
    if step("spectrum figure", lambda: _fig_spectrum(spec, out / "spectrum.png")):
        figures.append(out / "spectrum.png")
    if step("wear figure", lambda: _fig_wear(data, out / "wear.png")):
        figures.append(out / "wear.png")
    if step("TVMS figure", lambda: _fig_tvms(data, out / "tvms.png")):
        figures.append(out / "tvms.png")

    # -- numbers ------------------------------------------------------------------------
    s, f = data.state, data.forces
    if s is not None:
        n = s["time"].size
        q = max(1, n // 10)
        summary["state"] = {
            "samples": int(n), "t_start": float(s["time"][0]), "t_end": float(s["time"][-1]),
            "planets": int(s["sun_planet_displacement"].shape[1]),
            "mesh_frequency": data.mesh_frequency, "motor_speed": data.motor_speed,
            "rms_sun_planet_first_tenth": float(np.sqrt(np.nanmean(s["sun_planet_displacement"][:q] ** 2))),
            "rms_sun_planet_last_tenth": float(np.sqrt(np.nanmean(s["sun_planet_displacement"][-q:] ** 2))),
            "max_abs_sun_planet": float(np.nanmax(np.abs(s["sun_planet_displacement"]))),
            "max_abs_planet_ring": float(np.nanmax(np.abs(s["planet_ring_displacement"]))),
        }
    if f is not None:
        summary["forces"] = {"samples": int(f["time"].size),
                             "max_sun_planet": float(np.nanmax(f["sun_planet_force"])),
                             "min_sun_planet": float(np.nanmin(f["sun_planet_force"])),
                             "max_planet_ring": float(np.nanmax(f["planet_ring_force"])),
                             "min_planet_ring": float(np.nanmin(f["planet_ring_force"])),
                             "contact_loss_fraction_sun_planet": float(np.mean(f["sun_planet_force"] <= 0))}
    if pp is not None:
        summary["poincare"] = {"points": int(pp[0].size), "source": pp[3]}
    if mle is not None:
        vals = np.array([r["per_s"] for r in mle["windows"]])
        summary["mle"] = {"windows": len(mle["windows"]), "window_duration": mle["window_duration"],
                          "first": float(vals[0]) if vals.size else float("nan"),
                          "last": float(vals[-1]) if vals.size else float("nan"),
                          "min": float(np.nanmin(vals)) if np.isfinite(vals).any() else float("nan"),
                          "max": float(np.nanmax(vals)) if np.isfinite(vals).any() else float("nan"),
                          "labels": [r["label"] for r in mle["windows"]],
                          "class_from": [r["class_from"] for r in mle["windows"]], "errors": mle["errors"]}
    for topic, est in data.lyapunov.items():
        summary.setdefault("recorded_mle", {})[topic] = {
            "estimates": len(est), "first": est[0]["value"], "last": est[-1]["value"], "units": est[-1]["units"],
            "last_class": est[-1]["motion_class"]}
    if spec is not None:
        summary["spectrum"] = {
            "mesh_frequency": spec["mesh_frequency"], "sideband_spacing": spec["sideband_spacing"],
            "parts": {k: {"peaks": v["peaks"], "rms": v["rms"],
                          "harmonics": [{kk: vv for kk, vv in h.items()} for h in v["harmonics"]]}
                      for k, v in spec["parts"].items()}}
    if data.wear:
        a, b = data.wear[0], data.wear[-1]
        ws = {"states": len(data.wear), "mesh_cycles_first": a["mesh_cycles"], "mesh_cycles_last": b["mesh_cycles"],
              "meshes": {}}
        for k in sorted(set(a["meshes"]) & set(b["meshes"])):
            ma, mb = a["meshes"][k], b["meshes"][k]
            ws["meshes"][f"{k[0]}[{k[1]}]"] = {
                "driver_wear_max": (ma["driver_wear_max"], mb["driver_wear_max"]),
                "driven_wear_max": (ma["driven_wear_max"], mb["driven_wear_max"]),
                "mean_stiffness": (ma["mean_stiffness"], mb["mean_stiffness"]),
                "backlash": (ma["backlash"], mb["backlash"])}
        summary["wear"] = ws

    notes = list(rec.notes) + analysis_notes
    complete = rec.complete and not data.failed
    report = out / "report.md"
    report.write_text(_markdown(src, rec, data, figures, summary, mle, spec, notes, complete), encoding="utf-8")
    return {"report": report, "figures": figures, "complete": complete,
            "status": "complete" if complete else "partial", "messages": dict(data.counts),
            "failed": dict(data.failed),
            "files": [{"path": str(fr.path), "complete": fr.complete, "messages": fr.messages,
                       "expected": fr.expected, "lost": fr.lost} for fr in rec.files],
            "notes": notes, "summary": summary}


def _markdown(src, rec, data, figures, summary, mle, spec, notes, complete) -> str:
    L = [f"# Replay report: `{src}`", ""]
    L.append("**Status: complete** — every file was closed cleanly and every message decoded." if complete else
             "**Status: partial** — some data could not be read; the figures show what was recovered "
             "(see *What was lost*).")
    L += ["", "## Files", "", "| file | bytes | complete | messages read | messages expected |",
          "| --- | --- | --- | --- | --- |"]
    for fr in rec.files:
        L.append(f"| `{fr.path.name}` | {fr.size} | {'yes' if fr.complete and not fr.lost else 'no'} | {fr.messages} | "
                 f"{fr.expected if fr.expected is not None else 'unknown'} |")
    L += ["", "## Topics", "", "| topic | type | messages decoded | failed |", "| --- | --- | --- | --- |"]
    for t, ch in rec.channels.items():
        L.append(f"| `{t}` | `{ch.type}` | {data.counts.get(t, 0)} | {data.failed.get(t, 0)} |")
    lost = [fr for fr in rec.files if fr.lost]
    L += ["", "## What was lost", ""]
    if lost:
        L += [f"- `{fr.path.name}`: {fr.lost}" for fr in lost]
    else:
        L.append("Nothing: every file has its summary and indexes.")
    if notes:
        L += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    L += ["", "## Summary", ""]
    st = summary.get("state")
    if st:
        L += [f"- State: {st['samples']} samples of {st['planets']} planet(s), simulation time "
              f"{st['t_start']:.6g} to {st['t_end']:.6g} s; mesh frequency {_g(st['mesh_frequency'])} Hz, motor "
              f"speed {_g(st['motor_speed'])} rad/s.",
              f"- Sun-planet displacement: RMS {_g(st['rms_sun_planet_first_tenth'] * 1e6)} um in the first tenth of "
              f"the run, {_g(st['rms_sun_planet_last_tenth'] * 1e6)} um in the last; largest |x_sp| "
              f"{_g(st['max_abs_sun_planet'] * 1e6)} um, |x_rp| {_g(st['max_abs_planet_ring'] * 1e6)} um."]
    fo = summary.get("forces")
    if fo:
        L.append(f"- Mesh forces ({fo['samples']} samples): sun-planet {_g(fo['min_sun_planet'])} to "
                 f"{_g(fo['max_sun_planet'])} N, planet-ring {_g(fo['min_planet_ring'])} to {_g(fo['max_planet_ring'])} N; "
                 f"sun-planet contact lost (force <= 0) in {_g(100 * fo['contact_loss_fraction_sun_planet'], '.3g')} % "
                 "of the samples.")
    po = summary.get("poincare")
    if po:
        L.append(f"- Poincare points: {po['points']} ({po['source']}).")
    if mle:
        m = summary["mle"]
        L.append(f"- MLE (Rosenstein, m = 5, {m['windows']} windows of {_g(m['window_duration'])} s = "
                 f"{_g(mle['window_periods'], '.3g')} excitation periods, signal {mle['signal']}): first "
                 f"{_g(m['first'])} 1/s, last {_g(m['last'])} 1/s, range [{_g(m['min'])}, {_g(m['max'])}] 1/s.")
        if m["labels"]:
            src = {r["class_from"] for r in mle["windows"]} - {""}
            how = ("recorded Poincare points and the exponent" if src == {"poincare"} else
                   "the exponent alone (no recorded Poincare points)" if src == {"exponent"} else
                   "Poincare points where recorded, else the exponent")
            L.append(f"- Motion class of the windows (from {how}): first `{m['labels'][0]}`, last "
                     f"`{m['labels'][-1]}` (all: {', '.join(sorted(set(m['labels'])))}).")
        if m["errors"]:
            L.append("- Windows without an exponent: " + "; ".join(f"{n} x {k}" for k, n in m["errors"].items()) + ".")
    for topic, r in summary.get("recorded_mle", {}).items():
        L.append(f"- Recorded `{topic}`: {r['estimates']} estimates, first {_g(r['first'])}, last {_g(r['last'])} "
                 f"{r['units']}, last class `{r['last_class']}`.")
    if spec:
        L.append(f"- Spectrum: mesh frequency {_g(spec['mesh_frequency'])} Hz ({spec['mesh_frequency_source']}); "
                 f"segments of {_g(spec['segment_duration'])} s; sideband spacing "
                 + (f"{_g(spec['sideband_spacing'])} Hz ({spec['sideband_source']})." if spec["sideband_spacing"] > 0
                    else f"unknown ({spec['sideband_source']}): the largest peaks near each mesh harmonic are listed."))
        L += ["", "| segment | harmonic | f [Hz] | amplitude [um] | sidebands: f [Hz] (amplitude [um]) |",
              "| --- | --- | --- | --- | --- |"]
        for name, part in spec["parts"].items():
            for h in part["harmonics"]:
                sbs = ", ".join(f"{_g(sb['frequency'])} ({_g(sb['amplitude'] * 1e6, '.3g')})" for sb in h["sidebands"])
                L.append(f"| {name} | {h['harmonic']} | {_g(h['frequency'])} | {_g(h['amplitude'] * 1e6, '.3g')} | "
                         f"{sbs or '-'} |")
        L.append("")
        for name, part in spec["parts"].items():
            L.append(f"- Largest peaks ({name}): " + ", ".join(f"{_g(f_)} Hz ({_g(a * 1e6, '.3g')} um)"
                                                               for f_, a in part["peaks"]) + ".")
    ws = summary.get("wear")
    if ws:
        L.append(f"- Wear: {ws['states']} wear states, {_g(ws['mesh_cycles_first'])} to "
                 f"{_g(ws['mesh_cycles_last'])} meshing cycles.")
        L += ["", "| mesh | driver wear max [um] | driven wear max [um] | mean stiffness [N/um] | change | "
              "backlash [um] |", "| --- | --- | --- | --- | --- | --- |"]
        for k, m in ws["meshes"].items():
            k0, k1 = m["mean_stiffness"]
            ch = f"{100 * (k1 - k0) / k0:+.3g} %" if k0 and math.isfinite(k0) and math.isfinite(k1) else "n/a"
            L.append(f"| {k} | {_g(m['driver_wear_max'][0] * 1e6)} -> {_g(m['driver_wear_max'][1] * 1e6)} | "
                     f"{_g(m['driven_wear_max'][0] * 1e6)} -> {_g(m['driven_wear_max'][1] * 1e6)} | "
                     f"{_g(k0 * 1e-6)} -> {_g(k1 * 1e-6)} | {ch} | "
                     f"{_g(m['backlash'][0] * 1e6)} -> {_g(m['backlash'][1] * 1e6)} |")
    L += ["", "## Figures", ""]
    captions = {
        "time_histories.png": "Mesh displacements and mesh forces per planet over time (min/max envelope when long).",
        "poincare.png": "Poincare map of planet 0 coloured by time, and the section's displacement over time.",
        "mle.png": "Largest Lyapunov exponent over time (sliding Rosenstein windows; recorded estimates as dots) "
                   "and the motion class of each window.",
        "spectrum.png": "Amplitude spectrum of x_sp at the start and the end of the run; mesh harmonics red, "
                        "sidebands orange.",
        "wear.png": "Wear depth, mean mesh stiffness, backlash and the first stiffness harmonic against meshing cycles.",
        "tvms.png": "Time-varying mesh stiffness over one mesh cycle, first and last wear state.",
    }
    for fig in figures:
        L += [f"### {fig.stem.replace('_', ' ')}", "", captions.get(fig.name, ""), "", f"![{fig.stem}]({fig.name})", ""]
    if not figures:
        L.append("No figure could be made from the data that was read.")
    return "\n".join(L) + "\n"


# ======================================================================================
# Play
# ======================================================================================
def _qos_from_yaml(text: str, fallback: str, depth: int):
    from .topics import keep_last, qos_profile

    try:
        import yaml

        q = (yaml.safe_load(text) or [None])[0] if text else None
    except Exception:  # noqa: BLE001
        q = None
    if not isinstance(q, dict):
        return qos_profile(fallback, depth=depth)
    return keep_last(depth, reliable=str(q.get("reliability")) != "best_effort",
                     transient_local=str(q.get("durability")) == "transient_local")


def play(mcap_path, rate: float = 1.0, topics=None, wait_subscribers: float = 1.0, log=print) -> dict:
    """Publish a recording back onto its topics, at ``rate`` x the recorded rate (0: as fast as possible).

    The messages go out as recorded (raw cdr bytes, in log-time order, paced by their log
    times); every topic gets a publisher of its recorded type and QoS (reliability and
    durability from ``offered_qos_profiles``).  Waits up to ``wait_subscribers`` s for a
    subscriber on every topic, and at the end until reliable subscribers acknowledged every
    message.  Returns {"published": {topic: n}, "skipped": {topic: reason}, "interrupted": bool,
    "wall_s": s}.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate >= 0):
        raise ReplayError(f"rate = {rate!r} is invalid: allowed a finite number > 0 (x the recorded rate) or 0 "
                          "(as fast as possible)")
    if not (math.isfinite(wait_subscribers) and wait_subscribers >= 0):
        raise ReplayError(f"wait_subscribers = {wait_subscribers!r} is invalid: allowed a number of seconds >= 0")
    try:
        import rclpy
        from rclpy.duration import Duration
    except ImportError as exc:
        raise ReplayError(f"--play needs rclpy ({exc}): build the ROS workspace (scripts/build-ros.sh) and "
                          "source scripts/ros-env.sh") from None
    from .ros2msg import TypeNameError, import_message
    from .topics import TWIN_QOS

    rec = read_recording(mcap_path)
    for n in rec.notes:
        log(f"{PROG}: note: {n}")
    want = set(topics) if topics else None
    if want:
        missing = sorted(want - set(rec.channels))
        if missing:
            raise ReplayError(f"topics: {', '.join(missing)} not in the recording (it holds "
                              f"{', '.join(sorted(rec.channels)) or 'no topics'})")
    # Counts per topic, for the publishers' history depth.
    counts: dict[str, int] = {}
    sizes: dict[str, int] = {}
    for ch, _, m in rec.iter_raw(want):
        counts[ch.topic] = counts.get(ch.topic, 0) + 1
        sizes[ch.topic] = sizes.get(ch.topic, 0) + len(m.data)
    skipped = {}
    own_context = not rclpy.ok()
    if own_context:
        rclpy.init()
    node = rclpy.create_node("replay_player")
    pubs = {}
    stop = {"sig": None}

    def on_signal(sig, _frame):
        stop["sig"] = signal.Signals(sig).name

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    published = {}
    t_start = time.monotonic()
    try:
        for topic, ch in rec.channels.items():
            if topic not in counts:
                continue
            if ch.message_encoding != "cdr" or ch.schema_encoding != "ros2msg":
                skipped[topic] = f"message encoding {ch.message_encoding!r} is not ROS 2 cdr"
                continue
            try:
                cls = import_message(ch.type)
            except TypeNameError as exc:
                skipped[topic] = str(exc)
                continue
            avg = max(1, sizes[topic] // counts[topic])
            depth = int(max(10, min(counts[topic] + 10, (256 << 20) // avg, 100000)))
            pubs[topic] = node.create_publisher(cls, topic, _qos_from_yaml(ch.qos_yaml, TWIN_QOS.get(topic, "reliable"),
                                                                           depth))
        for t, why in skipped.items():
            log(f"{PROG}: {t}: not played ({why})")
        if not pubs:
            raise ReplayError(f"{mcap_path}: no topic can be played (" +
                              "; ".join(f"{t}: {w}" for t, w in skipped.items()) + ")")
        deadline = time.monotonic() + wait_subscribers
        while time.monotonic() < deadline and any(p.get_subscription_count() < 1 for p in pubs.values()):
            if stop["sig"]:
                break
            rclpy.spin_once(node, timeout_sec=0.05)
        if wait_subscribers > 0 and all(p.get_subscription_count() >= 1 for p in pubs.values()):
            time.sleep(0.2)  # let the matched readers finish their handshake
        t0_log = None
        w0 = time.monotonic()
        for ch, _, m in rec.iter_raw(list(pubs)):
            if stop["sig"]:
                break
            if t0_log is None:
                t0_log = m.log_time
            if rate > 0:
                target = w0 + (m.log_time - t0_log) * 1e-9 / rate
                while True:
                    d = target - time.monotonic()
                    if d <= 0 or stop["sig"]:
                        break
                    time.sleep(min(d, 0.1))
                if stop["sig"]:
                    break
            pubs[ch.topic].publish(bytes(m.data))
            published[ch.topic] = published.get(ch.topic, 0) + 1
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=10))
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        node.destroy_node()
        if own_context:
            rclpy.try_shutdown()
    return {"published": published, "skipped": skipped, "interrupted": stop["sig"],
            "wall_s": time.monotonic() - t_start}


# ======================================================================================
# Command line
# ======================================================================================
def _positive_or_zero(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"rate = {text!r} is invalid: allowed a number > 0 or 0") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a finite number >= 0")
    return v


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", metavar="RUN.mcap", help="an .mcap file, or a recording folder (its *.mcap files)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="report folder (default: <recording folder>/report); with --play the report is "
                        "written only when --out is given")
    p.add_argument("--play", action="store_true",
                   help="publish the recording back onto its topics (needs rclpy and the built workspace)")
    p.add_argument("--rate", type=_positive_or_zero, default=1.0,
                   help="with --play: factor on the recorded rate (1: as recorded, 10: ten times faster, "
                        "0: as fast as possible; default 1)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", default=None,
                   help="only these topics (for --play and the report)")
    p.add_argument("--wait-subscribers", type=_positive_or_zero, default=1.0, metavar="SEC",
                   help="with --play: wait up to SEC s for a subscriber on every topic before publishing (default 1)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON line")


def run(args) -> int:
    """Run the parsed command; returns the exit status (0 complete, 1 partial, 2 nothing read / error)."""
    try:
        rc = 0
        if args.play:
            res = play(args.recording, rate=args.rate, topics=args.topics, wait_subscribers=args.wait_subscribers)
            total = sum(res["published"].values())
            print(f"{PROG}: published {total} message(s) on {len(res['published'])} topic(s) in "
                  f"{res['wall_s']:.2f} s" + (f" (interrupted by {res['interrupted']})" if res["interrupted"] else ""))
            for t, n in sorted(res["published"].items()):
                print(f"{PROG}:   {t}: {n}")
            if args.json:
                print(json.dumps({"published": res["published"], "skipped": res["skipped"],
                                  "interrupted": res["interrupted"]}))
            if res["interrupted"]:
                rc = 130
            if args.out is None:
                return rc
        res = write_report(args.recording, args.out, topics=args.topics)
        for n in res["notes"]:
            print(f"{PROG}: note: {n}", file=sys.stderr)
        total = sum(res["messages"].values())
        print(f"{PROG}: {'partial ' if not res['complete'] else ''}report {res['report']} "
              f"({len(res['figures'])} figure(s), {total} message(s) read)")
        if not res["complete"]:
            print(f"{PROG}: warning: the recording is incomplete; the report shows what could be read "
                  f"(see 'What was lost' in {res['report']})", file=sys.stderr)
        if args.json:
            print(json.dumps({"report": str(res["report"]), "figures": [str(f) for f in res["figures"]],
                              "status": res["status"], "messages": res["messages"], "files": res["files"],
                              "notes": res["notes"]}, default=str))
        return max(rc, 0 if res["complete"] else 1)
    except ReplayError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback for a bad recording: say what failed
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"{PROG}: error: {args.recording}: {type(exc).__name__}: {exc} (in {Path(where.filename).name}:"
              f"{where.lineno}; please report it)", file=sys.stderr)
        return 2


def register(subparsers) -> None:
    """Add the ``replay`` subcommand to the wear-reducer CLI (entry-point group wear_reducer.commands)."""
    p = subparsers.add_parser("replay", help="analyse a recording into a report, or publish it again (--play)",
                              description=__doc__.split("\n\n")[0])
    _add_arguments(p)
    p.set_defaults(func=run)


def main(argv=None) -> int:
    """The ``replay`` console script (same arguments as ``wear-reducer replay``)."""
    p = argparse.ArgumentParser(prog=PROG, description="Analyse a twin recording into a report (PNG figures + "
                                "report.md), or publish it back onto its topics with --play.")
    _add_arguments(p)
    args = p.parse_args(argv)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
