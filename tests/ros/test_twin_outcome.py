"""A run that ends early says so (issue 24, items 4-6): the outcome of a crashed node in
summary.json, the report's status line and the exit status; a full disk (a real one, a small
tmpfs in a mount namespace of its own) refused at the start, and during a run ending the
recording cleanly with nothing empty or temporary left; Ctrl-C during the report skipping the
rest at once; ``--sim-duration 0`` said to run until Ctrl-C.

Each test runs ``wear-reducer twin`` as a user would (a child process, the ROS domain of
conftest's ``ros_env``); the waits are bounded and generous, nothing is timed to the second.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

# 2 s of wear-story with wear blocks of 300 periods (as test_twin_time's SHORT), throttled so
# that the test acts while it runs
SHORT = ["--scenario", "wear-story", "--sim-duration", "2.0", "--set", "sim_node.wear_block_periods=300",
         "--no-progress"]


def _env(ros_env) -> dict:
    e = dict(ros_env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    return e


def _start(env, logs: Path, name: str, *extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name,
                             *extra], env=_env(env), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _lines(stream) -> queue.Queue:
    """The lines of a child's stream as they come (a reader thread), to wait for one."""
    q: queue.Queue = queue.Queue()

    def read():
        for line in stream:
            q.put(line)
        q.put(None)

    threading.Thread(target=read, daemon=True).start()
    return q


def _wait_line(q: queue.Queue, text: str, seen: list, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            line = q.get(timeout=0.5)
        except queue.Empty:
            continue
        if line is None:
            break
        seen.append(line)
        if text in line:
            return
    raise AssertionError(f"no line with {text!r} within {timeout} s:\n" + "".join(seen)[-3000:])


def _rest(q: queue.Queue, seen: list) -> str:
    while True:
        line = q.get(timeout=60)
        if line is None:
            return "".join(seen)
        seen.append(line)


def _wait_recording(run: Path, size: int = 200_000, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    f = run / "mcap" / "mcap_0.mcap"
    while time.monotonic() < end:
        if f.is_file() and f.stat().st_size > size:
            return
        time.sleep(0.1)
    raise AssertionError(f"no recording of {size} bytes under {run} within {timeout} s")


def _child_pid(parent: int, module: str, timeout: float = 60.0) -> int:
    """The pid of the twin's child running ``python -m <module>`` (its own child, by parent pid)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for task in Path(f"/proc/{parent}/task").iterdir():
            for pid in (task / "children").read_text().split():
                try:
                    if module in Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0"):
                        return int(pid)
                except OSError:
                    continue
        time.sleep(0.1)
    raise AssertionError(f"no child {module} of {parent}")


def _quiet(text: str, where: str) -> None:
    assert "Traceback" not in text, f"{where}:\n{text[-3000:]}"


def _leftovers(run: Path) -> list:
    """Temporary or empty files (but logs) anywhere in a run folder: what a cut-short write leaves."""
    return [p for p in run.rglob("*") if p.is_file() and
            (p.name.endswith(".tmp") or (p.stat().st_size == 0 and p.suffix != ".log"))]


def test_a_killed_node_is_the_outcome_of_the_run_in_the_summary_the_report_and_the_exit_status(ros_env, tmp_path):
    """SIGKILL of wear_node while the twin runs: the twin stops (exit 1) with a line naming the
    node and its signal, summary.json's outcome is "failed: wear_node exited -9 (SIGKILL) at
    t = ..." with the simulated span covered, the report's status line says "incomplete: t of
    2 s, wear_node exited -9 (SIGKILL)" instead of "complete", and the recording is whole up to
    there (the files closed, no gap in the state samples, nothing after the outcome's time)."""
    p = _start(ros_env, tmp_path, "crash", *SHORT, "--real-time-factor", "0.5")
    run = tmp_path / "crash"
    try:
        _wait_recording(run)
        os.kill(_child_pid(p.pid, "wear_reducer.wear_node"), signal.SIGKILL)
        out, err = p.communicate(timeout=240)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 1, out[-2000:] + err[-2000:]
    assert "twin: wear_node exited with -9 (SIGKILL)" in err
    _quiet(err, "twin stderr")
    summary = json.loads((run / "summary.json").read_text())
    oc = summary["outcome"]
    assert oc["status"] == "failed" and oc["reason"] == "wear_node exited -9 (SIGKILL)", oc
    assert oc["exit_code"] == 1 and oc["complete"] is False and oc["sim_duration_s"] == 2.0
    t = oc["sim_time_s"]
    assert 0 < t < 2.0 and oc["text"] == f"failed: wear_node exited -9 (SIGKILL) at t = {t:.4g} s"
    md = (run / "report" / "report.md").read_text()
    assert f"**Status: incomplete: {t:.3g} of 2 s, wear_node exited -9 (SIGKILL)**" in md
    assert "Status: complete" not in md
    from wear_reducer.recording.read import decode_twin, read_recording

    rec = read_recording(run / "mcap")
    assert all(f.complete for f in rec.files)  # closed cleanly after the crash
    ts = decode_twin(rec).state["time"]
    assert ts.size and ts[-1] <= t + 1e-9
    dt = ts[1] - ts[0]
    assert (abs(ts[1:] - ts[:-1] - dt) < 1e-3 * dt).all()  # no gap up to the crash


_NS_SCRIPT = textwrap.dedent("""\
    set -u
    D="$1"; shift
    mkdir -p "$D/small" "$D/disk" "$D/copy"
    # an almost full disk from the start: refused before anything is written
    mount -t tmpfs -o size=1m tmpfs "$D/small"
    "$PY" -m wear_reducer.twin --logs "$D/small" --run-name r "$@" >"$D/copy/refused.out" 2>"$D/copy/refused.err"
    echo $? >"$D/copy/refused.rc"
    ls -A "$D/small" >"$D/copy/refused.ls"
    # a disk that fills while the run records
    mount -t tmpfs -o size=48m tmpfs "$D/disk"
    "$PY" -m wear_reducer.twin --logs "$D/disk" --run-name r "$@" --real-time-factor 0.5 \\
        >"$D/copy/full.out" 2>"$D/copy/full.err" &
    pid=$!
    for i in $(seq 1 1200); do
        s=$(stat -c %s "$D/disk/r/mcap/mcap_0.mcap" 2>/dev/null || echo 0)
        [ "$s" -gt 200000 ] && break
        kill -0 $pid 2>/dev/null || break
        sleep 0.1
    done
    # all but 64 kB taken by another writer: the recorder's next chunk (hundreds of kB) cannot be
    # written, the twin's small files (summary.json, sim_node's report) still can.  The recorder
    # writes meanwhile: a fallocate sized from an older df fails (ENOSPC) and is tried again
    for k in $(seq 1 50); do
        avail=$(df --output=avail -B1 "$D/disk" | tail -1)
        [ "$avail" -le 131072 ] && break
        fallocate -l $((avail - 65536)) "$D/disk/filler$k" 2>/dev/null && break
        rm -f "$D/disk/filler$k"
        sleep 0.02
    done
    wait $pid
    echo $? >"$D/copy/full.rc"
    rm -f "$D/disk"/filler*
    cp -a "$D/disk/r" "$D/copy/r"
    """)


def _namespaces_work() -> bool:
    if shutil.which("unshare") is None or shutil.which("fallocate") is None:
        return False
    try:
        r = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
                            "mkdir -p /tmp/.ns_probe_$$ && mount -t tmpfs -o size=1m tmpfs /tmp/.ns_probe_$$ && "
                            "umount /tmp/.ns_probe_$$; rmdir /tmp/.ns_probe_$$"], capture_output=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return False
    return r.returncode == 0


@pytest.mark.skipif(not _namespaces_work(), reason="needs unshare (a user and mount namespace) to mount a small tmpfs")
def test_a_full_disk_is_refused_at_the_start_and_ends_a_run_cleanly(ros_env, tmp_path):
    """A real full disk (tmpfs in a mount namespace of this test's own).  Already full: one
    line naming the free space and what the run needs, exit 4, nothing written.  Filling while
    the run records: the recorder's write fails, the recorder stops cleanly (its file cut back
    to its last whole record) and is not restarted; the twin stops (exit 4, no traceback),
    summary.json is whole with the outcome "disk full", the report and the .rrd are skipped,
    and no empty or temporary file is left in the run folder."""
    env = _env(ros_env)
    env["PY"] = sys.executable
    d = tmp_path / "ns"
    d.mkdir()
    script = tmp_path / "ns.sh"
    script.write_text(_NS_SCRIPT)
    r = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "bash", str(script), str(d), *SHORT],
                       env=env, capture_output=True, text=True, timeout=400)
    copy = d / "copy"
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]

    err = (copy / "refused.err").read_text()
    assert (copy / "refused.rc").read_text().strip() == "4", err
    assert err.startswith("wear-reducer twin: error: not enough disk space in ") and err.count("\n") == 1, err
    assert "the recording needs about 8" in err and "--no-record" in err  # 2 s at about 4 MB/s
    assert (copy / "refused.ls").read_text().strip() == ""  # not even the run folder

    err = (copy / "full.err").read_text()
    run = copy / "r"
    logs = "\n".join(f"{f.name}: {f.read_text()[-800:]}" for f in sorted(run.glob("*.log")))
    assert (copy / "full.rc").read_text().strip() == "4", err[-3000:] + logs
    _quiet(err, "twin stderr")
    assert "not restarted, the run stops" in err and "No space left on device" in err
    assert "the disk is full: the report and the .rrd are not written" in err
    assert "recorder_node: error: writing" in (run / "recorder.log").read_text()
    summary = json.loads((run / "summary.json").read_text())
    oc = summary["outcome"]
    assert oc["status"] == "disk full" and oc["exit_code"] == 4 and oc["complete"] is False, oc
    assert "recorder" in oc["reason"] and "No space left on device" in oc["reason"]
    assert summary["recorder_restarts"] == 0
    assert not _leftovers(run), _leftovers(run)
    assert not (run / "twin.rrd").exists() and not (run / "report").exists()
    from wear_reducer.recorder.mcap_sink import recover_mcap

    files = sorted((run / "mcap").glob("*.mcap"))
    assert len(files) == 1  # no second recorder started into the full disk
    got = recover_mcap(files[0])
    from mcap_ros2.decoder import DecoderFactory

    state = next(c for c in got["channels"].values() if c.topic == "/reducer/state")
    dec = DecoderFactory().decoder_for("cdr", got["schemas"][state.schema_id])
    first = [dec(m.data).time[0] for m in got["messages"] if m.channel_id == state.id]
    assert first and first[0] < 1e-3 and first == sorted(first)  # from t = 0, in order, none garbled


def test_sim_duration_zero_is_said_and_a_ctrl_c_during_the_report_skips_it_at_once(ros_env, tmp_path):
    """``--sim-duration 0`` says at the start that the run goes until Ctrl-C; the first Ctrl-C
    ends it (exit 0, the outcome "stopped by the user", complete: that was the run asked for),
    the second, while the report is being written, stops that step at once: no report.md (the
    old check between steps let the report finish), the .rrd written before it kept, the
    display's "Ctrl-C again to skip" honoured, no traceback."""
    p = _start(ros_env, tmp_path, "forever", "--scenario", "steady", "--sim-duration", "0", "--no-progress")
    run = tmp_path / "forever"
    out_q, seen = _lines(p.stdout), []
    try:
        _wait_line(out_q, "twin: no simulated end (--sim-duration 0): runs until Ctrl-C", seen)
        _wait_recording(run, 1_000_000)
        p.send_signal(signal.SIGINT)
        _wait_line(out_q, "twin: writing the replay report (Ctrl-C again to skip)", seen, timeout=180)
        p.send_signal(signal.SIGINT)
        err = p.stderr.read()
        p.wait(timeout=120)
        out = _rest(out_q, seen)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    assert "the free space holds about" in out
    assert "second interrupt: the rest of the report skipped" in err
    _quiet(err, "twin stderr")
    assert not (run / "report" / "report.md").exists()
    assert (run / "twin.rrd").stat().st_size > 0  # the step before the interrupt: whole
    summary = json.loads((run / "summary.json").read_text())
    oc = summary["outcome"]
    assert oc["status"] == "stopped" and oc["reason"] == "stopped by the user (SIGINT)" and oc["complete"], oc
    assert oc["sim_duration_s"] == 0.0 and oc["sim_time_s"] > 0 and summary["stopped_by"] == "SIGINT"
    assert "report" not in summary["outputs"] and summary["outputs"]["rrd"] == str(run / "twin.rrd")
    assert not _leftovers(run), _leftovers(run)
