"""MCAP files in the ROS 2 profile, split by size or duration (no ROS import: unit-testable).

A :class:`McapSink` owns one output folder and writes ``<folder>/<name>_<i>.mcap``
(``<name>`` = the folder's name), each file a complete MCAP: header with profile
``ros2``, compressed chunks with message indexes, then (on close or split) the
summary: schemas, channels, statistics, chunk indexes and summary offsets.

Crash safety: the file is written unbuffered, so every finished chunk is with the
OS at once; :meth:`McapSink.flush` finishes the open chunk (the recorder calls it
every ``flush_interval`` s).  After SIGKILL every finished chunk can be read back
with a streaming reader (see :func:`recover_mcap`).

Like rosbag2's MCAP storage plugin (Jazzy, ``rosbag2_storage_mcap``), every file holds
a Metadata record named ``rosbag2`` whose key ``serialized_metadata`` is the bag's
metadata YAML (``YAML::convert<BagMetadata>::encode``: version 9, no
``rosbag2_bagfile_information`` wrapper), written when the file is opened and again
before it is finished (at a split and on close), with the values rosbag2's
``SequentialWriter`` has at those moments: message counts and the topic list only in
the record written on close.  A topic's channel is written as soon as the topic is
created (:meth:`McapSink.add_channel`, rosbag2's ``create_topic``) and again at the start
of every split file, so a topic without messages is in every file's channels.

``metadata.yaml`` (rosbag2 layout, version 9) is rewritten at every split and on
close, so the folder opens as a rosbag2 bag too.

A write that fails (a full disk: ENOSPC) ends the sink instead of raising into the
recorder's callbacks: the partial record is cut off again (the file ends at its last whole
record, readable as after SIGKILL, and the space is free for the run's summary), nothing
more is written (no summary: it would not fit), a file that holds no message chunk is
removed, and :attr:`McapSink.write_error` tells what happened (the recorder then exits
with ``run_outcome.EXIT_DISK_FULL``).
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, TypedDict, cast

from mcap.writer import CompressionType, Writer

if TYPE_CHECKING:
    from mcap.records import Channel, Message, Schema

__all__ = ["SinkError", "ChannelInfo", "McapSink", "RecoveredMcap", "recover_mcap", "COMPRESSIONS",
           "MIN_SPLIT_BYTES"]

COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
MIN_SPLIT_BYTES = 64 * 1024
TIME_MAX_NS = (1 << 63) - 1  # std::chrono::nanoseconds::max(): rosbag2's starting_time before any message
METADATA_VERSION = 9  # rosbag2_storage::BagMetadata::version of Jazzy
_MSG_RECORD_OVERHEAD = 31  # opcode + length + channel id + sequence + two timestamps


class SinkError(ValueError):
    """Bad sink settings or output folder; the message names the setting."""


class _UnbufferedFile:
    """An unbuffered binary file that counts its bytes (cheap tell() for the MCAP writer).

    Deliberately not an io.RawIOBase: mcap's Writer would wrap that in a BufferedWriter.
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self.pos = 0
        self.closed = False

    def write(self, b: bytes | bytearray | memoryview) -> int:
        view = memoryview(b)
        n = 0
        try:
            while n < len(view):
                n += os.write(self._fd, view[n:])
        except OSError:
            if n:  # a record cut short: cut it off, the file ends at its last whole record
                try:
                    os.ftruncate(self._fd, self.pos)
                except OSError:
                    pass
            raise
        self.pos += n
        return n

    def tell(self) -> int:
        return self.pos

    def flush(self) -> None:
        pass

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            os.close(self._fd)


@dataclass
class ChannelInfo:
    """What the MCAP channel of a topic says: type, schema text, QoS YAML, type hash."""

    topic: str
    type: str  # pkg/msg/Type
    schema: str  # ros2msg schema text
    offered_qos_profiles: str = ""  # YAML list, rosbag2 style
    type_hash: str = ""  # RIHS01_...


@dataclass
class _FileStats:
    path: Path
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0
    topic_counts: dict[str, int] = field(default_factory=dict)


class McapSink:
    """Thread-safe MCAP writer for one recording folder (see the module docstring)."""

    def __init__(self, folder: str | os.PathLike[str], *, max_bytes: int = 0, max_duration: float = 0.0,
                 chunk_size: int = 1 << 20, compression: str = "zstd", rosbag2_metadata: bool = True,
                 ros_distro: str | None = None, first_index: int = 0) -> None:
        validate_sink_settings(max_bytes=max_bytes, max_duration=max_duration, chunk_size=chunk_size,
                               compression=compression)
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise SinkError(f"output = {str(self.folder)!r} is invalid: allowed a folder (it is a file)")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.first_index = int(first_index)
        if self.first_index < 0:
            raise SinkError(f"first_index = {first_index!r} is invalid: allowed an integer >= 0")
        if self.first_index == 0 and any(self.folder.glob("*.mcap")):
            raise SinkError(f"output = {str(self.folder)!r} is invalid: allowed a new or empty folder "
                            "(it already holds .mcap files, which would be mixed with this recording)")
        self.name = self.folder.resolve().name or "recording"
        self.max_bytes = int(max_bytes)
        self.max_duration_ns = int(float(max_duration) * 1e9)
        self.chunk_size = int(chunk_size)
        self.compression = compression
        self.rosbag2_metadata = bool(rosbag2_metadata)
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self._lock = threading.Lock()
        self._channels_known: dict[str, ChannelInfo] = {}
        self._bag_topics: dict[str, None] = {}  # topics created in the bag, in order (rosbag2 create_topic)
        self._closed_bytes = 0  # size of the files already finished
        self._files: list[_FileStats] = []
        self._writer: Writer | None = None
        self._stream: _UnbufferedFile | None = None
        self._file_channels: dict[str, int] = {}
        self._file_schemas: dict[str, int] = {}
        self._seq: dict[str, int] = {}
        self._pending = 0
        self._pos_at_pending = 0
        self.message_count = 0
        self.first_write_s: float | None = None  # time.monotonic() of the first write
        self.last_write_s: float | None = None  # time.monotonic() of the last write
        self.dropped_after_close = 0
        self.closed = False
        self.write_error: OSError | None = None  # the write that ended the sink (a full disk), if any
        self.failed_file: Path | None = None  # the file it was writing
        self.on_write_error: Any = None  # called (no argument) once, after a write failed
        self._open_path: Path | None = None  # the file open for writing
        self._pos_at_open = 0  # its bytes before its first chunk (header, schemas, channels)
        self._final_metadata: dict[str, dict[str, str]] = {}  # Metadata records written on close

    # -- public --------------------------------------------------------------------------
    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    def topic_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for f in self._files:
            for t, n in f.topic_counts.items():
                out[t] = out.get(t, 0) + n
        return out

    def set_channel(self, info: ChannelInfo) -> None:
        """Declare (or update, for files not yet started) the channel of a topic."""
        with self._lock:
            self._channels_known[info.topic] = info

    def has_channel(self, topic: str) -> bool:
        return topic in self._channels_known

    def add_channel(self, info: ChannelInfo) -> None:
        """Create the topic in the bag now (rosbag2's ``create_topic``): its channel is
        written in the open file at once (the first file is opened if none is) and at the
        start of every later split file, whether or not it ever has a message."""
        with self._lock:
            if self.closed:
                return
            if info.topic not in self._bag_topics:
                self._channels_known[info.topic] = info
            try:
                self._create_topic(info.topic)
                return
            except OSError as exc:
                self._failed(exc)
        self._notify()

    def in_bag(self, topic: str) -> bool:
        """The topic has been created (a channel written or a message recorded)."""
        return topic in self._bag_topics

    @property
    def bytes_written(self) -> int:
        """Bytes handed to the OS so far, every file of this sink together."""
        stream = self._stream
        return self._closed_bytes + (stream.pos if stream is not None else 0)

    def write(self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int = 0) -> bool:
        """Append one serialized message; False (and counted) if the sink is already closed
        or this write failed (:attr:`write_error`)."""
        with self._lock:
            if self.closed:
                self.dropped_after_close += 1
                return False
            try:
                return self._write_locked(topic, log_time_ns, data, publish_time_ns)
            except OSError as exc:
                self._failed(exc)
        self._notify()
        return False

    def _write_locked(self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int) -> bool:
        """The body of write(), under its lock: a message counts once it is handed to the writer."""
        if self._writer is None:
            self._open_next()
        else:
            f = self._files[-1]
            if f.count and self.max_duration_ns and log_time_ns - f.start_ns >= self.max_duration_ns:
                self._rotate()
            elif self.max_bytes and self._size_estimate() + len(data) + _MSG_RECORD_OVERHEAD > self.max_bytes and f.count:
                self._rotate()
        writer, stream = self._writer, self._stream
        assert writer is not None and stream is not None  # opened above
        cid = self._file_channels.get(topic)
        if cid is None:
            self._bag_topics.setdefault(topic, None)
            cid = self._register(topic)
        seq = self._seq.get(topic, 0) + 1
        self._seq[topic] = seq
        writer.add_message(cid, log_time_ns, data, publish_time_ns or log_time_ns, sequence=seq & 0xFFFFFFFF)
        f = self._files[-1]
        if f.count == 0:
            f.start_ns = f.end_ns = log_time_ns
        else:
            f.start_ns = min(f.start_ns, log_time_ns)
            f.end_ns = max(f.end_ns, log_time_ns)
        f.count += 1
        f.topic_counts[topic] = f.topic_counts.get(topic, 0) + 1
        self.message_count += 1
        now = time.monotonic()
        if self.first_write_s is None:
            self.first_write_s = now
        self.last_write_s = now
        if stream.pos != self._pos_at_pending:
            self._pos_at_pending = stream.pos
            self._pending = 0
        self._pending += len(data) + _MSG_RECORD_OVERHEAD
        return True

    def flush(self) -> None:
        """Finish the open chunk and hand it to the OS (bounds what SIGKILL can lose)."""
        with self._lock:
            if self._writer is None or self.closed:
                return
            try:
                self._writer.flush()
                return
            except OSError as exc:
                self._failed(exc)
        self._notify()

    def set_final_metadata(self, name: str, values: dict[str, str]) -> None:
        """A Metadata record ``name`` (string values) written into the last file on close."""
        with self._lock:
            self._final_metadata[name] = {str(k): str(v) for k, v in values.items()}

    def close(self) -> None:
        """Finish the current file (summary and indexes) and write metadata.yaml. Idempotent."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            try:
                if self._writer is not None:
                    for name, values in self._final_metadata.items():
                        self._writer.add_metadata(name, values)
                self._write_rosbag2_record(final=True)
                self._finish_file()
                self._write_metadata()
                return
            except OSError as exc:
                self._failed(exc)
        self._notify()

    def _failed(self, exc: OSError) -> None:
        """A write failed (under the lock): end the sink without writing anything more (a
        summary would not fit on a full disk); the open file keeps its whole records, and a
        file without a message chunk is removed (an empty or header-only file is no recording)."""
        first = self.write_error is None
        if first:
            self.write_error = exc
        self.closed = True
        stream, self._writer, self._stream = self._stream, None, None
        if stream is not None:
            path = self._open_path
            if first:
                self.failed_file = path
            written = stream.pos
            self._closed_bytes += written
            stream.close()
            if path is not None and written <= self._pos_at_open:
                try:
                    path.unlink()
                except OSError:
                    pass
        tmp = self.folder / "metadata.yaml.tmp"
        try:
            tmp.unlink()
        except OSError:
            pass

    def _notify(self) -> None:
        """The owner's on_write_error, once, outside the lock."""
        cb, self.on_write_error = self.on_write_error, None
        if cb is not None and self.write_error is not None:
            cb()

    # -- internals -----------------------------------------------------------------------
    def _size_estimate(self) -> int:
        stream = self._stream
        assert stream is not None  # a file is open
        pending = self._pending if stream.pos == self._pos_at_pending else 0
        return stream.pos + pending

    def _open_next(self) -> None:
        path = self.folder / f"{self.name}_{self.first_index + len(self._files)}.mcap"
        if path.exists():
            raise SinkError(f"split file {path} exists already (first_index = {self.first_index})")
        self._stream = stream = _UnbufferedFile(path)
        self._open_path, self._pos_at_open = path, 1 << 62  # a failure before the header is whole removes it
        # An IO to mcap's Writer by duck typing (a real IO it would wrap in a BufferedWriter).
        self._writer = writer = Writer(cast("IO[bytes]", stream), chunk_size=self.chunk_size,
                                       compression=COMPRESSIONS[self.compression])
        writer.start(profile="ros2", library="wear_reducer recorder_node (mcap-python)")
        self._file_channels, self._file_schemas, self._seq = {}, {}, {}
        # rosbag2: the first file is in the metadata of its open-time record (init_metadata);
        # a split file's open-time record is written before the file joins the list.
        if not self._files:
            self._files.append(_FileStats(path))
            self._write_rosbag2_record(final=False)
        else:
            self._write_rosbag2_record(final=False)
            self._files.append(_FileStats(path))
        # Every topic already created gets its channel at once (rosbag2 re-registers all
        # topics in a split file), whether or not it has messages in this file.
        for topic in self._bag_topics:
            self._register(topic)
        self._pending, self._pos_at_pending = 0, stream.pos
        self._pos_at_open = stream.pos

    def _create_topic(self, topic: str) -> None:
        self._bag_topics.setdefault(topic, None)
        if self._writer is None:
            self._open_next()  # registers every created topic
        elif topic not in self._file_channels:
            self._register(topic)

    def _register(self, topic: str) -> int:
        info = self._channels_known.get(topic)
        if info is None:
            raise KeyError(f"topic {topic!r} has no channel: call set_channel first")
        writer = self._writer
        assert writer is not None  # a file is open
        sid = self._file_schemas.get(info.type)
        if sid is None:
            sid = writer.register_schema(name=info.type, encoding="ros2msg", data=info.schema.encode("utf-8"))
            self._file_schemas[info.type] = sid
        meta = {"offered_qos_profiles": info.offered_qos_profiles}
        if info.type_hash:
            meta["topic_type_hash"] = info.type_hash
        cid = writer.register_channel(topic=topic, message_encoding="cdr", schema_id=sid, metadata=meta)
        self._file_channels[topic] = cid
        return cid

    def _finish_file(self) -> None:
        writer, stream = self._writer, self._stream
        if writer is None:
            return
        assert stream is not None  # opened with the writer
        try:
            writer.finish()
            stream.fsync()
        finally:
            self._closed_bytes += stream.pos
            stream.close()
            self._writer = self._stream = None

    def _rotate(self) -> None:
        self._write_rosbag2_record(final=False)
        self._finish_file()
        self._write_metadata()
        self._open_next()

    def bag_metadata(self, final: bool = True) -> dict[str, Any]:
        """The bag's metadata as rosbag2's ``YAML::convert<BagMetadata>::encode`` writes it
        (version 9, keys in its order).  ``final``: as ``SequentialWriter`` has it on close
        (``finalize_metadata``: the topics with their counts and the total count); before
        that (the records at open and at a split) ``message_count`` is 0 and
        ``topics_with_message_count`` empty, as in rosbag2."""
        import yaml  # PyYAML comes with the ROS wheels

        written = [f for f in self._files if f.count]
        start = min((f.start_ns for f in written), default=TIME_MAX_NS)
        end = max((f.end_ns for f in written), default=start)
        counts = self.topic_counts()
        topics = []
        if final:
            for t in self._bag_topics:
                info = self._channels_known[t]
                qos = yaml.safe_load(info.offered_qos_profiles) if info.offered_qos_profiles else []
                topics.append({
                    "topic_metadata": {"name": t, "type": info.type, "serialization_format": "cdr",
                                       "offered_qos_profiles": qos or [], "type_description_hash": info.type_hash},
                    "message_count": counts.get(t, 0),
                })
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": end - start if written else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.count for f in self._files) if final else 0,
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path.name for f in self._files],
            "files": [{"path": f.path.name,
                       "starting_time": {"nanoseconds_since_epoch": f.start_ns if f.count else TIME_MAX_NS},
                       "duration": {"nanoseconds": max(0, f.end_ns - f.start_ns) if f.count else 0},
                       "message_count": f.count}
                      for f in self._files],
            "custom_data": {"recorder": "wear_reducer recorder_node",
                            "note": "the last file may be incomplete if the recorder was killed"},
            "ros_distro": self.ros_distro,
        }

    def _write_rosbag2_record(self, final: bool) -> None:
        """rosbag2 MCAP storage's ``update_metadata``: Metadata record ``rosbag2``."""
        if self._writer is None:
            return
        import yaml

        text = yaml.safe_dump(self.bag_metadata(final), sort_keys=False, default_flow_style=False)
        self._writer.add_metadata("rosbag2", {"serialized_metadata": text})

    def _write_metadata(self) -> None:
        if not self.rosbag2_metadata or not self._files:
            return
        import yaml

        meta = {"rosbag2_bagfile_information": self.bag_metadata(final=True)}
        tmp = self.folder / "metadata.yaml.tmp"
        try:
            with open(tmp, "w", encoding="utf-8") as fh:
                yaml.safe_dump(meta, fh, sort_keys=False)
            os.replace(tmp, self.folder / "metadata.yaml")
        except OSError:
            tmp.unlink(missing_ok=True)  # the last whole metadata.yaml stays; no temporary file left
            raise


def validate_sink_settings(*, max_bytes: Any, max_duration: Any, chunk_size: Any, compression: Any) -> None:
    """Raise SinkError naming the setting and its allowed range."""
    def is_int(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    if not is_int(max_bytes) or (max_bytes != 0 and not MIN_SPLIT_BYTES <= max_bytes <= 1 << 40):
        raise SinkError(f"max_bytes = {max_bytes!r} is invalid: allowed 0 (no split by size) or an integer "
                        f"in [{MIN_SPLIT_BYTES}, {1 << 40}] bytes")
    try:
        d = float(max_duration)
    except (TypeError, ValueError):
        d = float("nan")
    if isinstance(max_duration, bool) or not (d == 0.0 or 1.0 <= d <= 1e7):
        raise SinkError(f"max_duration = {max_duration!r} is invalid: allowed 0 (no split by duration) "
                        "or a number in [1, 1e7] s")
    if not is_int(chunk_size) or not 1024 <= chunk_size <= 64 * 1024 * 1024:
        raise SinkError(f"chunk_size = {chunk_size!r} is invalid: allowed an integer in [1024, 67108864] bytes")
    if compression not in COMPRESSIONS:
        raise SinkError(f"compression = {compression!r} is invalid: allowed {', '.join(COMPRESSIONS)}")


class RecoveredMcap(TypedDict):
    """What :func:`recover_mcap` could read of an MCAP file."""

    complete: bool  # footer and summary present
    schemas: dict[int, Schema]  # by schema id
    channels: dict[int, Channel]  # by channel id
    messages: list[Message]  # every message of every fully written chunk, in file order
    error: str | None  # why reading stopped early (None: it did not)


def recover_mcap(path: str | os.PathLike[str]) -> RecoveredMcap:
    """Read what a possibly truncated MCAP holds, record by record.

    Returns {"complete": bool (footer and summary present), "schemas": {id: Schema},
    "channels": {id: Channel}, "messages": [Message, ...] (every message of every fully
    written chunk, in file order), "error": str or None (why reading stopped early)}.
    """
    from mcap.records import Channel, Footer, Message, Schema
    from mcap.stream_reader import StreamReader

    out: RecoveredMcap = {"complete": False, "schemas": {}, "channels": {}, "messages": [], "error": None}
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    out["schemas"][rec.id] = rec
                elif isinstance(rec, Channel):
                    out["channels"][rec.id] = rec
                elif isinstance(rec, Message):
                    out["messages"].append(rec)
                elif isinstance(rec, Footer):
                    out["complete"] = True
        except Exception as exc:  # noqa: BLE001 - a truncated file ends anywhere: report, never raise
            out["error"] = f"{type(exc).__name__}: {exc}"
    return out
