"""recorder_node as rosbag2 would record: a channel for a topic without messages, the
``rosbag2`` Metadata record, --use-sim-time log times, and the recorder's /diagnostics."""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

from test_recorder_process import (
    mcap_files,
    publish,
    read_mcap_ros2,
    read_rosbags,
    start_recorder,
    stop,
    wait_subscribed,
)

EMPTY = "/rec_test/empty"  # a topic with a publisher that never publishes


class InProcess:
    """rclpy in this process on its own context: publishers and a /diagnostics listener."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("rec_test_peer", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._t = threading.Thread(target=self._spin, daemon=True)
        self._t.start()

    def _spin(self):
        try:
            self.ex.spin()
        except Exception:  # noqa: BLE001 - shut down while spinning
            pass

    def close(self):
        import rclpy

        self.ex.shutdown(timeout_sec=2)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def wait(pred, timeout, what):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def rosbag2_records(path):
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        return [m for m in make_reader(fh).iter_metadata() if m.name == "rosbag2"]


def test_empty_topic_has_a_channel_metadata_record_and_diagnostics(ros_env, tmp_path):
    import yaml
    from diagnostic_msgs.msg import DiagnosticArray
    from rosbags.highlevel import AnyReader
    from std_msgs.msg import String

    from wear_reducer.messages.topics import keep_last

    out = tmp_path / "run"
    peer = InProcess()
    diags: list = []
    peer.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, keep_last(10))
    empty_pub = peer.node.create_publisher(String, EMPTY, keep_last(10))
    rec = start_recorder(ros_env, out, "--twin", f"{EMPTY}:std_msgs/msg/String")
    try:
        wait_subscribed(rec, ["/reducer/state", EMPTY])
        wait(lambda: empty_pub.get_subscription_count() >= 1, 30, "the recorder's subscription to the empty topic")
        sent = publish(ros_env, 20, kinds=("state", "wear"), samples=4)
        wait(lambda: any(s.hardware_id == "/recorder" for d in diags for s in d.status), 10, "recorder diagnostics")
        closed = stop(rec, signal.SIGINT)
    finally:
        rec.kill()
        peer.close()
    assert closed.startswith("recorder: closed on SIGINT: 40 messages")

    # /diagnostics: once a second, hardware_id the node's fully qualified name, the figures.
    st = next(s for d in diags for s in d.status if s.hardware_id == "/recorder")
    vals = {kv.key: kv.value for kv in st.values}
    assert {"bytes_written", "messages_written", "messages_dropped", "messages_lost", "files",
            "current_file"} <= set(vals)
    assert vals["files"] == "1" and vals["current_file"].endswith("run_0.mcap") and int(vals["bytes_written"]) > 0

    (f,) = mcap_files(out)
    by_topic, (summary,) = read_mcap_ros2([f])
    assert {t: len(v) for t, v in by_topic.items()} == sent  # the recorder's own diagnostics are not recorded
    topics = {ch.topic: ch for ch in summary.channels.values()}
    # The empty topic has its channel (created at subscription, with its publisher's QoS), as
    # has /diagnostics (the recorder's own publisher); topics nobody publishes have none.
    assert EMPTY in topics and "/diagnostics" in topics
    assert yaml.safe_load(topics[EMPTY].metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
    assert topics[EMPTY].metadata["topic_type_hash"].startswith("RIHS01_")
    assert "/reducer/lyapunov_ground_truth" not in topics
    assert summary.statistics.channel_message_counts.get(topics[EMPTY].id, 0) == 0

    # rosbags from the file alone and from the folder: the same topics, the empty one included.
    for source in ([f], [out]):
        with AnyReader([Path(p) for p in source]) as reader:
            assert {c.topic for c in reader.connections} == set(topics), source
    assert {t: len(v) for t, v in read_rosbags([f]).items()} == sent

    # The rosbag2 Metadata record: at open (empty) and on close (the bag's final metadata).
    recs = rosbag2_records(f)
    assert len(recs) == 2 and all(set(r.metadata) == {"serialized_metadata"} for r in recs)
    first, last = (yaml.safe_load(r.metadata["serialized_metadata"]) for r in recs)
    keys = ["version", "storage_identifier", "duration", "starting_time", "message_count",
            "topics_with_message_count", "compression_format", "compression_mode", "relative_file_paths",
            "files", "custom_data", "ros_distro"]
    assert list(first) == keys and list(last) == keys
    assert first["message_count"] == 0 and first["topics_with_message_count"] == []
    assert first["starting_time"] == {"nanoseconds_since_epoch": (1 << 63) - 1}
    assert last["version"] == 9 and last["storage_identifier"] == "mcap"
    assert last["message_count"] == 40 and last["relative_file_paths"] == ["run_0.mcap"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in last["topics_with_message_count"]}
    assert counts == {**{t: 0 for t in topics}, **sent}
    tm = next(t["topic_metadata"] for t in last["topics_with_message_count"] if t["topic_metadata"]["name"] == EMPTY)
    assert tm["type"] == "std_msgs/msg/String" and tm["serialization_format"] == "cdr"
    assert tm["offered_qos_profiles"][0]["durability"] == "volatile"
    assert last["files"][0]["message_count"] == 40 and last["files"][0]["path"] == "run_0.mcap"
    stats = summary.statistics
    assert last["starting_time"]["nanoseconds_since_epoch"] == stats.message_start_time
    assert last["duration"]["nanoseconds"] == stats.message_end_time - stats.message_start_time
    # metadata.yaml holds the same metadata under rosbag2_bagfile_information.
    assert yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"] == last


def test_split_files_repeat_every_channel_and_the_metadata_record(tmp_path):
    """In-process McapSink: a topic created once is in every split file; each file has the
    open-time and the pre-finish records; only the last one carries the counts."""
    import yaml
    from rclpy.serialization import serialize_message
    from twin_samples import make_message

    from wear_reducer.messages.ros2msg import schema_text
    from wear_reducer.recorder.mcap_sink import ChannelInfo, McapSink

    t_state = "wear_reducer_interfaces/msg/ReducerState"
    sink = McapSink(tmp_path / "b", max_duration=1.0)
    sink.add_channel(ChannelInfo("/empty", "std_msgs/msg/String", schema_text("std_msgs/msg/String")))
    sink.add_channel(ChannelInfo("/s", t_state, schema_text(t_state)))
    data = serialize_message(make_message("state", 0, 2))
    for i in range(4):
        sink.write("/s", 10**9 + i * 600_000_000, data)
    sink.close()
    files = sink.files
    assert len(files) == 2
    for f in files:
        _, (summary,) = read_mcap_ros2([f])
        assert {c.topic for c in summary.channels.values()} == {"/empty", "/s"}
        assert len(rosbag2_records(f)) == 2
    metas = [[yaml.safe_load(r.metadata["serialized_metadata"]) for r in rosbag2_records(f)] for f in files]
    assert metas[0][1]["message_count"] == 0 and metas[0][1]["topics_with_message_count"] == []
    assert metas[1][0]["relative_file_paths"] == ["b_0.mcap"]  # rosbag2: written before the new file joins
    final = metas[1][1]
    assert final["relative_file_paths"] == ["b_0.mcap", "b_1.mcap"] and final["message_count"] == 4
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in final["topics_with_message_count"]} == \
        {"/empty": 0, "/s": 4}
    assert [x["message_count"] for x in final["files"]] == [2, 2]


def test_use_sim_time_log_times_are_the_simulated_clock(ros_env, tmp_path):
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Header

    from wear_reducer.messages.topics import keep_last

    out = tmp_path / "sim"
    peer = InProcess()
    clock = peer.node.create_publisher(Clock, "/clock", keep_last(10))
    hdr = peer.node.create_publisher(Header, "/rec_test/header", keep_last(100))
    rec = start_recorder(ros_env, out, "--use-sim-time", "--no-twin", "/clock", "/rec_test/header:std_msgs/msg/Header")
    stamps = [(5 + k, 1000 * k) for k in range(12)]  # (sec, nanosec) of simulated time
    try:
        rec.wait_for(lambda ls: any("waiting for /clock" in line for line in ls), 30, "the wait for /clock")
        assert not any(line.startswith("recorder: subscribed") for line in rec.lines)
        t0 = Clock()
        t0.clock.sec = 1
        # rosbag2: nothing is subscribed (or recorded) before /clock has started
        wait(lambda: (clock.publish(t0), any("/clock found" in line for line in rec.lines))[1], 30, "/clock found")
        wait_subscribed(rec, ["/rec_test/header"])
        wait(lambda: hdr.get_subscription_count() >= 1, 30, "the recorder's header subscription")
        for sec, ns in stamps:
            c = Clock()
            c.clock.sec, c.clock.nanosec = sec, ns
            clock.publish(c)
            time.sleep(0.15)  # the recorder's clock takes it before the message comes
            h = Header(frame_id=f"{sec}")
            h.stamp.sec, h.stamp.nanosec = sec, ns
            hdr.publish(h)
            time.sleep(0.05)
        time.sleep(0.5)
        stop(rec, signal.SIGINT)
    finally:
        rec.kill()
        peer.close()
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (f,) = mcap_files(out)
    with open(f, "rb") as fh:
        got = [(m.log_time, m.publish_time, ros) for _, ch, m, ros in
               make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
               if ch.topic == "/rec_test/header"]
    assert len(got) == len(stamps)
    for (log_ns, pub_ns, msg), (sec, ns) in zip(got, stamps):
        assert log_ns == sec * 10**9 + ns == msg.stamp.sec * 10**9 + msg.stamp.nanosec
        assert pub_ns > 10**18  # publish_time: the source's system clock
    import yaml

    (last,) = [yaml.safe_load(r.metadata["serialized_metadata"]) for r in rosbag2_records(f)][-1:]
    assert last["starting_time"]["nanoseconds_since_epoch"] < 10**12  # simulated time, not wall time
    # the project's replay reads it too
    from wear_reducer.recording.read import read_recording

    assert read_recording(out).channels["/rec_test/header"].type == "std_msgs/msg/Header"


def test_replay_reads_a_recording_with_empty_channels(ros_env, tmp_path):
    from wear_reducer.recording.read import decode_twin, read_recording

    out = tmp_path / "rp"
    rec = start_recorder(ros_env, out)
    try:
        wait_subscribed(rec, ["/reducer/state"])
        sent = publish(ros_env, 6, kinds=("state", "forces", "poincare", "wear"), samples=5)
        stop(rec, signal.SIGINT)
    finally:
        rec.kill()
    r = read_recording(out)
    assert "/diagnostics" in r.channels  # channel without messages
    d = decode_twin(r)
    assert d.state["time"].size == sent["/reducer/state"] * 5
