"""McapSink in-process: ROS 2 profile, splitting, metadata.yaml, settings errors, recovery."""

from __future__ import annotations

import shutil

import pytest
from twin_samples import make_message

STATE_TYPE = "wear_reducer_interfaces/msg/ReducerState"


@pytest.fixture(scope="module")
def ser():
    from rclpy.serialization import serialize_message

    return serialize_message


def _sink(tmp_path, **kw):
    from wear_reducer.messages.ros2msg import schema_text
    from wear_reducer.recorder.mcap_sink import ChannelInfo, McapSink

    sink = McapSink(tmp_path / "run", **kw)
    sink.set_channel(ChannelInfo("/reducer/state", STATE_TYPE, schema_text(STATE_TYPE),
                                 offered_qos_profiles="- history: keep_last\n  depth: 10\n  reliability: reliable\n"
                                 "  durability: volatile\n  deadline: {sec: 0, nsec: 0}\n  lifespan: {sec: 0, nsec: 0}\n"
                                 "  liveliness: automatic\n  liveliness_lease_duration: {sec: 0, nsec: 0}\n"
                                 "  avoid_ros_namespace_conventions: false"))
    return sink


def _decode_all(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        msgs = [(ch.topic, m.log_time, ros) for _, ch, m, ros in reader.iter_decoded_messages()]
        header = reader.get_header()
    return header, summary, msgs


def test_split_by_size_gives_complete_indexed_files(tmp_path, ser):
    import yaml
    from mcap.well_known import SchemaEncoding

    sink = _sink(tmp_path, max_bytes=64 * 1024, chunk_size=16 * 1024)
    n = 120
    for i in range(n):
        sink.write("/reducer/state", 1_000_000 + i, ser(make_message("state", i, 40)))
    sink.close()
    files = sink.files
    assert len(files) >= 4  # ~4.2 kB messages, 120 of them, 64 kB files
    seen = []
    for f in files:
        assert f.stat().st_size <= 64 * 1024 + 16 * 1024 + 8 * 1024  # one chunk + summary of slack
        header, summary, msgs = _decode_all(f)
        assert header.profile == "ros2"
        assert summary is not None and summary.statistics.message_count == len(msgs) > 0
        assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
        (schema,) = summary.schemas.values()
        assert schema.name == STATE_TYPE and schema.encoding == SchemaEncoding.ROS2
        (channel,) = summary.channels.values()
        assert channel.message_encoding == "cdr"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
        seen += [int(ros.header.frame_id.split(":")[1]) for _, _, ros in msgs]
    assert seen == list(range(n))  # nothing lost or duplicated across the splits, in order
    meta = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == n
    assert meta["relative_file_paths"] == [f.name for f in files]
    assert sum(x["message_count"] for x in meta["files"]) == n


def test_split_by_duration(tmp_path, ser):
    sink = _sink(tmp_path, max_duration=1.0)
    data = ser(make_message("state", 0, 2))
    for i in range(10):  # 0.5 s apart -> two messages per file
        sink.write("/reducer/state", i * 500_000_000, data)
    sink.close()
    counts = [_decode_all(f)[1].statistics.message_count for f in sink.files]
    assert counts == [2, 2, 2, 2, 2]


def test_bad_settings_name_the_parameter_and_range(tmp_path):
    from wear_reducer.recorder.mcap_sink import McapSink, SinkError

    with pytest.raises(SinkError, match=r"max_bytes = 1000 is invalid: allowed 0 .* \[65536, 1099511627776\]"):
        McapSink(tmp_path / "a", max_bytes=1000)
    with pytest.raises(SinkError, match=r"max_duration = -5 is invalid: allowed 0 .* \[1, 1e7\]"):
        McapSink(tmp_path / "a", max_duration=-5)
    with pytest.raises(SinkError, match=r"chunk_size = 10 is invalid: allowed an integer in \[1024, 67108864\]"):
        McapSink(tmp_path / "a", chunk_size=10)
    with pytest.raises(SinkError, match="compression = 'gzip' is invalid: allowed zstd, lz4, none"):
        McapSink(tmp_path / "a", compression="gzip")


def test_existing_recording_is_never_overwritten(tmp_path, ser):
    from wear_reducer.recorder.mcap_sink import SinkError

    sink = _sink(tmp_path)
    sink.write("/reducer/state", 1, ser(make_message("state", 0, 2)))
    sink.close()
    before = sink.files[0].read_bytes()
    with pytest.raises(SinkError, match="already holds .mcap files"):
        _sink(tmp_path)
    assert sink.files[0].read_bytes() == before
    # Writing after close is refused and counted, never silently lost from the count.
    assert sink.write("/reducer/state", 2, b"x") is False and sink.dropped_after_close == 1


def test_truncated_file_recovers_every_finished_chunk(tmp_path, ser):
    from mcap_ros2.decoder import DecoderFactory

    from wear_reducer.recorder.mcap_sink import recover_mcap

    sink = _sink(tmp_path, chunk_size=4096)
    for i in range(50):
        sink.write("/reducer/state", 10 + i, ser(make_message("state", i, 20)))
        if i == 29:
            sink.flush()
            cut = sink._stream.pos  # everything up to here is in finished chunks
    sink.close()
    full = sink.files[0]
    trunc = tmp_path / "trunc.mcap"
    data = full.read_bytes()
    trunc.write_bytes(data[: cut + 100])  # a crash in the middle of the next chunk
    got = recover_mcap(trunc)
    assert got["complete"] is False and got["error"]
    dec = DecoderFactory().decoder_for("cdr", next(iter(got["schemas"].values())))
    ids = [int(dec(m.data).header.frame_id.split(":")[1]) for m in got["messages"]]
    assert ids == list(range(30))
    whole = recover_mcap(full)
    assert whole["complete"] is True and whole["error"] is None and len(whole["messages"]) == 50
    shutil.rmtree(tmp_path / "run")


def test_a_full_disk_ends_the_sink_with_whole_records_and_no_empty_file(tmp_path, ser, monkeypatch):
    """ENOSPC injected into the sink's writes after a byte budget (a disk that fills): the
    write that fails returns False instead of raising into the recorder's callback, the owner
    is told once, the file is cut back to its last whole record (every message of the chunks
    written before reads back, the partial chunk's bytes are free again), close() writes
    nothing more and raises nothing, and neither a temporary nor an empty file is left; a
    sink that fails on its first file's header leaves no file at all."""
    import errno
    import os

    from mcap_ros2.decoder import DecoderFactory

    from wear_reducer.recorder import mcap_sink
    from wear_reducer.recorder.mcap_sink import recover_mcap

    real = os.write
    budget = {"left": 0}

    def write(fd, b):  # a disk with `left` bytes free, as a real one: a short write, then ENOSPC
        if budget["left"] <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = real(fd, bytes(b[:budget["left"]]))
        budget["left"] -= n
        return n

    monkeypatch.setattr(mcap_sink.os, "write", write)
    budget["left"] = 3 * 4096 + 700  # the header and about three chunks of 4 kB
    sink = _sink(tmp_path, chunk_size=4096)
    told = []
    sink.on_write_error = lambda: told.append(sink.write_error)
    results = [sink.write("/reducer/state", 10 + i, ser(make_message("state", i, 20))) for i in range(60)]
    assert True in results and results[-1] is False
    first_false = results.index(False)
    assert all(results[:first_false]) and not any(results[first_false:])
    assert len(told) == 1 and told[0].errno == errno.ENOSPC and sink.write_error is told[0]
    sink.flush()
    sink.close()  # nothing more written, nothing raised
    path = sink.failed_file
    assert path is not None and path.is_file()
    got = recover_mcap(path)
    assert got["complete"] is False and got["messages"]
    dec = DecoderFactory().decoder_for("cdr", next(iter(got["schemas"].values())))
    ids = [int(dec(m.data).header.frame_id.split(":")[1]) for m in got["messages"]]
    assert ids == list(range(len(ids)))  # the first messages, in order, none garbled
    assert path.stat().st_size == sink.bytes_written  # the partial chunk was cut off again
    assert not [p for p in (tmp_path / "run").iterdir() if p.suffix == ".tmp" or p.stat().st_size == 0]

    budget["left"] = 20  # a full disk from the start: the header does not fit
    empty = _sink(tmp_path / "again", chunk_size=4096)
    assert empty.write("/reducer/state", 10, ser(make_message("state", 0, 20))) is False
    assert empty.write_error is not None and empty.write_error.errno == errno.ENOSPC
    empty.close()
    assert not list((tmp_path / "again" / "run").iterdir())
