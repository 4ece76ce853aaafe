"""run_outcome in process (issue 24, items 4-5): how each ending of a twin run becomes the
outcome of summary.json, its exit status and the report's status line (the report reading it
from the run's summary.json, as ``wear-reducer replay RUN/mcap`` does); summary.json written
whole or not at all on a full disk (ENOSPC injected); the sweep of what cut-short writes
leave; the refusal of a run whose recording cannot fit."""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path

import pytest

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "recordings" / "format3"


def test_each_ending_is_one_outcome_with_its_exit_status():
    from wear_reducer.framework import run_outcome as ro

    running = {"status": "running", "sim_time_s": "3.7", "message": "running"}
    cases = [  # (ending, sim_node's last diagnostics, asked) -> (status, exit status, complete, text)
        (ro.Ending("child_exited", "wear_node", -9), running, 20.0,
         ("failed", 1, False, "failed: wear_node exited -9 (SIGKILL) at t = 3.7 s")),
        (ro.Ending("finished"), {"status": "finished", "sim_time_s": "20.0001"}, 20.0, ("finished", 0, True, "finished")),
        (ro.Ending("user", "SIGINT"), running, 20.0, ("stopped", 0, False, "stopped by the user (SIGINT) at t = 3.7 s")),
        (ro.Ending("user", "SIGINT"), running, 0.0, ("stopped", 0, True, "stopped by the user (SIGINT) at t = 3.7 s")),
        (ro.Ending("wall_limit", message="--duration 5 s"), running, 20.0,
         ("stopped", 0, False, "stopped at the wall-clock limit (--duration 5 s) at t = 3.7 s")),
        # sim_node's own statuses (its report_file): stalled keeps its sentence, which has its time
        (ro.Ending("node_error", "sim_node"), {"status": "stalled", "sim_time_s": "3.7",
                                               "message": "stalled: waiting for wear_node since t = 3.2 s"}, 20.0,
         ("stalled", 3, False, "stalled: waiting for wear_node since t = 3.2 s")),
        (ro.Ending("node_error", "sim_node"), {"status": "diverged", "sim_time_s": "3.7",
                                               "message": "diverged, integration stopped: divergence: |x| > 1e4"}, 20.0,
         ("diverged", 1, False, "diverged, integration stopped: divergence: |x| > 1e4 at t = 3.7 s")),
        (ro.Ending("node_error", "sim_node"), {"status": "failed", "sim_time_s": "0", "message": "readers not ready"},
         20.0, ("failed", 1, False, "failed: sim_node: readers not ready at t = 0 s")),
        (ro.Ending("disk_full", "recorder", 4, "writing mcap_0.mcap failed: [Errno 28] No space left on device"),
         running, 20.0, ("disk full", 4, False, "disk full (recorder: writing mcap_0.mcap failed: [Errno 28] No space "
                                                "left on device) at t = 3.7 s")),
        (ro.Ending("refused", message="sim_node: configure failed: x"), {}, 20.0,
         ("refused", 2, False, "sim_node: configure failed: x")),
        (ro.Ending("left", message="sim_node was cleaned up"), running, 20.0,
         ("failed", 1, False, "failed: sim_node was cleaned up at t = 3.7 s")),
    ]
    for ending, sim, asked, (status, code, complete, text) in cases:
        got = ro.outcome(ending, sim, asked)
        assert (got["status"], got["exit_code"], got["complete"], got["text"]) == (status, code, complete, text), got
        assert got["sim_duration_s"] == asked
    crash = ro.outcome(cases[0][0], running, 20.0)
    assert ro.report_status(crash) == "incomplete: 3.7 of 20 s, wear_node exited -9 (SIGKILL)"
    assert ro.report_status(ro.outcome(ro.Ending("finished"), {"status": "finished", "sim_time_s": "20"}, 20.0)) is None
    assert ro.report_status(ro.outcome(ro.Ending("user", "SIGINT"), running, 0.0)) is None  # until Ctrl-C: whole


def test_the_report_reads_the_outcome_from_the_runs_summary(tmp_path):
    """A whole recording of a run that ended early: ``write_report`` on ``RUN/mcap`` finds
    RUN/summary.json, and its status line says "incomplete" with the span and the reason
    instead of "complete" (the files themselves are whole: ``complete`` stays true)."""
    from wear_reducer.framework import run_outcome as ro
    from wear_reducer.recording.report import write_report

    run = tmp_path / "run"
    shutil.copytree(FIXTURE, run / "mcap")
    out = ro.outcome(ro.Ending("child_exited", "wear_node", -9), {"status": "running", "sim_time_s": "3.7"}, 20.0)
    (run / "summary.json").write_text(json.dumps({"outcome": out}))
    res = write_report(run / "mcap", run / "report", topics=["/reducer/wear_state"])  # one topic: quick
    assert res["complete"] is True and res["status"] == "incomplete"
    assert res["run_status"] == "incomplete: 3.7 of 20 s, wear_node exited -9 (SIGKILL)"
    text = res["report"].read_text()
    assert "**Status: incomplete: 3.7 of 20 s, wear_node exited -9 (SIGKILL)** — the recording holds the run up to " \
           "there; every file was closed cleanly and every message decoded." in text
    assert "Status: complete" not in text


def test_summary_is_written_whole_or_not_at_all_and_the_sweep_removes_what_is_cut_short(tmp_path, monkeypatch):
    from wear_reducer.framework import run_outcome as ro

    path = tmp_path / "summary.json"
    ro.atomic_write_text(path, '{"old": 1}')

    class FullDisk:  # a file whose writes fail as on a full disk, after a part of the text
        def __init__(self, f):
            self.f = f

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

        def write(self, text):
            self.f.write(text[:10])
            self.f.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def fileno(self):
            return self.f.fileno()

    real_open = open
    monkeypatch.setattr("builtins.open", lambda p, *a, **k: FullDisk(real_open(p, *a, **k)))
    with pytest.raises(OSError) as e:
        ro.atomic_write_text(path, json.dumps({"new": "x" * 1000}))
    monkeypatch.undo()
    assert ro.is_disk_full(e.value)
    assert json.loads(path.read_text()) == {"old": 1}  # the old one, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]  # no temporary file
    (tmp_path / "twin.rrd").write_bytes(b"")
    (tmp_path / "sim_node_report.json.12.34.tmp").write_text("{")
    (tmp_path / "report").mkdir()
    (tmp_path / "report" / "mle.png").write_bytes(b"")
    (tmp_path / "sim_node.log").write_text("")  # a quiet node's log is kept
    removed = ro.sweep(tmp_path)
    assert sorted(p.name for p in removed) == ["mle.png", "sim_node_report.json.12.34.tmp", "twin.rrd"]
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == ["sim_node.log", "summary.json"]


def test_a_recording_that_cannot_fit_is_refused_with_what_it_needs(tmp_path):
    from wear_reducer.framework import run_outcome as ro

    rate = ro.recording_rate(25000.0, 3, {"profile": "full", "decimation": 10})
    assert rate == 25000.0 * 8 * (13 + 7)  # state and forces of 3 planets
    assert ro.recording_rate(25000.0, 3, {"profile": "events", "decimation": 10}) == rate / 10
    why = ro.space_problem(tmp_path, rate, 20.0, free=50_000_000)
    assert why == (f"not enough disk space in {tmp_path}: 50 MB free, the recording needs about 80 MB (20 s at 4 MB "
                   "per simulated second); allowed a folder with that much free (--logs), a shorter --sim-duration, "
                   "--record-profile events or --no-record")
    assert ro.space_problem(tmp_path, rate, 20.0, free=90_000_000) is None
    assert "the first 1 s of a run until Ctrl-C" in ro.space_problem(tmp_path, rate, 0.0, free=1_000_000)
    assert ro.space_problem(tmp_path, rate, 0.0, free=5_000_000) is None
