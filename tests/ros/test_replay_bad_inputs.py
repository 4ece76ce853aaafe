"""`wear-reducer replay` (wear_reducer.recording.cli) on recordings it cannot fully read: a clear message, never a traceback.

Truncated file (cut by hand, and left by a SIGKILLed recorder): a partial report from the
recovered chunks that says what was lost, exit status 1.  Empty file, a file that is not
MCAP, an MCAP from another source (json), a missing path: one line naming the file and the
reason, exit status 2, no report.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_replay_common import no_traceback, write_foreign_mcap, write_twin_recording

HERE = Path(__file__).resolve().parent


def replay_cli(env, *args, timeout=180):
    r = subprocess.run([sys.executable, "-m", "wear_reducer.recording.cli", *map(str, args)], env=env,
                       capture_output=True, text=True, timeout=timeout)
    assert no_traceback(r.stdout + r.stderr), r.stdout + r.stderr
    return r


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A shorter synthetic run in 16 kB chunks (many chunks to cut between)."""
    d = tmp_path_factory.mktemp("bad")
    return write_twin_recording(d / "run", batches=60, samples=100, chunk_size=16 * 1024)


def test_truncated_file_gives_a_partial_report_that_says_what_was_lost(small_run, tmp_path, ros_env):
    from wear_reducer.recording.report import write_report

    full = small_run["path"].read_bytes()
    cut = tmp_path / "cut" / "cut_0.mcap"
    cut.parent.mkdir()
    cut.write_bytes(full[: int(len(full) * 0.6)])
    res = write_report(cut, tmp_path / "rep")
    assert res["complete"] is False and res["status"] == "partial"
    (fr,) = res["files"]
    total = sum(small_run["counts"].values())
    assert 0 < fr["messages"] < total
    assert sum(res["messages"].values()) == fr["messages"]
    assert "no summary/footer" in fr["lost"] and f"{fr['messages']} message(s) recovered" in fr["lost"]
    assert f"of {int(len(full) * 0.6)}" in fr["lost"]  # where the file ends
    text = res["report"].read_text()
    assert "**Status: partial**" in text and "`cut_0.mcap`: no summary/footer" in text
    assert "time_histories.png" in text  # what was recovered is still analysed
    # The command line: exit status 1, the loss on stderr, the partial report's path on stdout.
    r = replay_cli(ros_env, cut, "--out", tmp_path / "rep2", "--topics", "/reducer/wear_state", "/reducer/lyapunov")
    assert r.returncode == 1, r.stderr
    assert "no summary/footer" in r.stderr and "the recording is incomplete" in r.stderr
    assert "partial report" in r.stdout and (tmp_path / "rep2" / "report.md").is_file()


def test_a_damaged_chunk_is_skipped_and_reported(small_run, tmp_path, ros_env):
    """A complete, indexed file whose chunk data was overwritten: the other chunks are read."""
    from mcap.reader import make_reader

    with open(small_run["path"], "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 4
    victim = chunks[len(chunks) // 2]
    b = bytearray(small_run["path"].read_bytes())
    mid = victim.chunk_start_offset + victim.chunk_length // 2
    b[mid:mid + 32] = bytes(32)
    f = tmp_path / "damaged.mcap"
    f.write_bytes(bytes(b))
    # Only two small topics analysed (quicker), yet every chunk is read, so the loss is found.
    r = replay_cli(ros_env, f, "--out", tmp_path / "rep", "--json", "--topics", "/reducer/wear_state",
                   "/reducer/lyapunov")
    assert r.returncode == 1, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    (fr,) = res["files"]
    total = sum(small_run["counts"].values())
    assert res["status"] == "partial" and 0 < fr["messages"] < total
    assert fr["lost"].startswith(f"the chunk at byte {victim.chunk_start_offset} ({victim.chunk_length} bytes")
    assert fr["lost"].endswith(f"{total - fr['messages']} of {total} message(s) lost")
    assert "the chunk at byte" in (tmp_path / "rep" / "report.md").read_text()


def test_cut_inside_the_header_or_after_the_magic(small_run, tmp_path, ros_env):
    full = small_run["path"].read_bytes()
    f = tmp_path / "magic.mcap"
    f.write_bytes(full[:5])
    r = replay_cli(ros_env, f)
    assert r.returncode == 2 and f"{f}: the file is cut inside the MCAP magic (5 bytes)" in r.stderr
    f.write_bytes(full[:40])  # magic + part of the header record
    r = replay_cli(ros_env, f)
    assert r.returncode == 2, r.stderr
    assert "no summary/footer" in r.stderr and "0 message(s) recovered" in r.stderr
    assert "no messages of the twin's types" in r.stderr


def test_empty_file_not_mcap_missing_and_foreign(tmp_path, ros_env):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    r = replay_cli(ros_env, empty)
    assert r.returncode == 2
    assert r.stderr.strip() == f"replay: error: {empty}: the file is empty (0 bytes): no MCAP header, nothing was recorded"
    assert not (tmp_path / "report").exists()

    text = tmp_path / "notes.mcap"
    text.write_text("hello, not an mcap\n")
    r = replay_cli(ros_env, text)
    assert r.returncode == 2 and f"{text}: not an MCAP file (it starts with b'hello, n'" in r.stderr

    r = replay_cli(ros_env, tmp_path / "nope.mcap")
    assert r.returncode == 2 and f"{tmp_path / 'nope.mcap'}: no such file or folder" in r.stderr

    (tmp_path / "emptydir").mkdir()
    r = replay_cli(ros_env, tmp_path / "emptydir")
    assert r.returncode == 2 and "the folder holds no .mcap files" in r.stderr

    foreign = tmp_path / "foreign.mcap"
    write_foreign_mcap(foreign)
    r = replay_cli(ros_env, foreign, "--json")
    assert r.returncode == 2
    assert "no messages of the twin's types (wear_reducer_interfaces/msg/*, cdr) could be read" in r.stderr
    assert "written by 'some-other-tool'" in r.stderr and "/pose (example.Pose, json)" in r.stderr
    assert "not a ROS 2 cdr channel, skipped" in r.stderr
    assert not (tmp_path / "report").exists()
    # mcap_to_rrd says the same kind of thing.
    from wear_reducer.recording.read import ReplayError
    from wear_reducer.viewing.logger import mcap_to_rrd

    with pytest.raises(ReplayError, match=r"no twin topics .* /pose \(example.Pose, json\)"):
        mcap_to_rrd(foreign, tmp_path / "x.rrd")
    with pytest.raises(ReplayError, match="the file is empty"):
        mcap_to_rrd(empty, tmp_path / "x.rrd")


def test_bad_arguments_name_the_parameter(small_run, ros_env):
    r = replay_cli(ros_env, small_run["path"], "--play", "--rate", "-2")
    assert r.returncode == 2 and "'-2' is invalid: allowed a finite number >= 0" in r.stderr
    r = replay_cli(ros_env, small_run["path"], "--play", "--topics", "/not/there")
    assert r.returncode == 2 and "topics: /not/there not in the recording" in r.stderr


def _lines(proc, sink):
    for line in proc.stdout:
        sink.append(line.rstrip("\n"))


def test_replay_of_a_sigkilled_recording_says_what_was_lost(tmp_path, ros_env):
    """recorder_node killed with SIGKILL mid-run: replay recovers the finished chunks and names the loss."""
    from wear_reducer.recorder.mcap_sink import recover_mcap

    out = tmp_path / "killed"
    rec = subprocess.Popen([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(out), "--no-twin",
                            "/reducer/state:wear_reducer_interfaces/msg/ReducerState", "--chunk-size", "8192",
                            "--flush-interval", "0.2"], env=ros_env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    threading.Thread(target=_lines, args=(rec, lines), daemon=True).start()
    try:
        deadline = time.monotonic() + 60
        while not any(ln.startswith("recorder: subscribed /reducer/state ") for ln in lines):
            assert rec.poll() is None and time.monotonic() < deadline, "\n".join(lines)
            time.sleep(0.05)
        pub = subprocess.run([sys.executable, str(HERE / "twin_samples.py"), "--count", "80", "--topics", "state",
                              "--samples", "20"], env=ros_env, capture_output=True, text=True, timeout=120)
        assert pub.returncode == 0, pub.stdout + pub.stderr
        assert json.loads(pub.stdout.strip().splitlines()[-1])["published"] == {"/reducer/state": 80}
        (path,) = out.glob("*.mcap")
        deadline = time.monotonic() + 30
        while len(recover_mcap(path)["messages"]) < 80 and time.monotonic() < deadline:
            time.sleep(0.1)
        os.kill(rec.pid, signal.SIGKILL)
        rec.wait(timeout=30)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.wait()
    r = replay_cli(ros_env, out, "--out", tmp_path / "rep", "--json")
    assert r.returncode == 1, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["status"] == "partial" and res["messages"] == {"/reducer/state": 80}
    (fr,) = res["files"]
    assert fr["complete"] is False and fr["messages"] == 80
    assert fr["lost"].startswith("no summary/footer (the file was cut or its writer was killed); 80 message(s) "
                                 "recovered from complete chunks")
    assert "no summary/footer" in (tmp_path / "rep" / "report.md").read_text()
