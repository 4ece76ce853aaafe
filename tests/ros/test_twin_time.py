"""The twin on simulation time: the same recording at any speed and in either layout,
recorded from t = 0, nothing lost, wear applied when it is due, Ctrl-C quick and quiet,
a dead recorder replaced.

Each test runs ``wear-reducer twin`` as a user would (a child process, its own ROS domain)
and reads the recording back.  Chaotic motion makes bit-equality the only meaningful
comparison: one ulp grows to O(1) within about a hundred periods.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

# 2 s of wear-story: healthy to worn (chaotic) within the run; wear blocks of 300 periods
# (about 0.22 s), so several wear updates, and an estimate per block.
SHORT = ["--scenario", "wear-story", "--sim-duration", "2.0", "--set", "sim_node.wear_block_periods=300",
         "--no-progress", "--no-report"]


def twin(env, logs: Path, name: str, *extra, timeout=240):
    e = dict(env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name, *extra],
                       env=e, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return logs / name, p


def load(run: Path):
    from wear_reducer.recording.read import decode_twin, read_recording

    d = decode_twin(read_recording(run / "mcap"))
    summary = json.loads((run / "summary.json").read_text())
    return d, summary


def physics(d) -> dict:
    """What a run computed (no /clock cadence, /diagnostics or log times): wear_reducer.recording.compare's,
    which bench/behaviour_harness.py --recording uses too."""
    from wear_reducer.recording.compare import physics as _physics

    return _physics(d)


def assert_same(a: dict, b: dict, what: str):
    from wear_reducer.recording.compare import first_difference

    diff = first_difference(a, b)
    assert diff is None, f"{what}: {diff}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory, twin_env):
    """The short scenario unthrottled and throttled (processes), and unthrottled in one process."""
    env = twin_env
    logs = tmp_path_factory.mktemp("twin_time")
    out = {}
    out["fast"] = twin(env, logs, "fast", *SHORT)[0]
    out["slow"] = twin(env, logs, "slow", *SHORT, "--real-time-factor", "1.0")[0]
    out["single"] = twin(env, logs, "single", *SHORT, "--layout", "single")[0]
    return out


@pytest.fixture(scope="module")
def twin_env():
    """conftest's ros_env for a module: one domain of its own for these runs."""
    # conftest hands out [20, 219] to the other tests; FastDDS allows ids up to 232: a
    # domain no other test of the session uses (a lingering node there would cross-talk).
    from sim_node_helpers import module_domain

    domain = module_domain(0)
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    # the runs' key (wear_reducer.messages.seal): the twin's nodes take lifecycle requests sealed with it
    # only; the deactivation test holds it, as an operator's tool would
    from wear_reducer.messages.seal import ENV_KEY, new_key

    env[ENV_KEY] = new_key()
    return env


def test_same_recording_at_two_speeds_and_in_two_layouts(runs):
    ref, _ = load(runs["fast"])
    a = physics(ref)
    assert len(a["lyapunov"]) >= 5 and len(a["wear"]) >= 6
    # the story is there: healthy periodic at first, chaotic once worn
    assert a["lyapunov"][0][2] == "periodic" and a["lyapunov"][-1][2] == "chaotic"
    for other in ("slow", "single"):
        d, _ = load(runs[other])
        assert_same(a, physics(d), other)


def test_recorded_from_time_zero_without_gaps_and_nothing_lost(runs):
    for name, run in runs.items():
        d, summary = load(run)
        diag = summary["sim_node"]
        # the summary's end of run is sim_node's report_file, whether or not the twin's monitor matched it
        assert json.loads((run / "sim_node_report.json").read_text()) == diag, name
        assert diag["status"] == "finished", (name, diag.get("message"))
        cfg = json.loads((run / "config.json").read_text())
        sim = cfg["params"]["sim_node"]
        t = d.state["time"]
        f_m = d.mesh_frequency
        dt = 1.0 / (f_m * 200) * int(diag["decimation"])
        # the first sample is the first decimated step after t = 0: nothing before it was lost
        assert 0 < t[0] <= dt * (1 + 1e-9), name
        assert np.allclose(np.diff(t), dt, rtol=1e-9, atol=0), name  # no gap anywhere
        assert t[-1] == pytest.approx(sim["duration_s"], abs=1.0 / f_m)
        # a Poincare point for every period, 1..N
        idx = np.array([p["period_index"] for p in d.poincare])
        assert np.array_equal(idx, np.arange(1, idx.size + 1)), name
        assert idx.size == int(diag["period_index"]), (name, idx.size, diag.get("period_index"), diag.get("status"))
        # per-topic counts equal to what sim_node published
        why = (name, d.counts, {k: diag.get(k) for k in ("messages_published", "poincare_published", "wear_blocks",
                                                         "status")})
        assert d.counts["/reducer/state"] == int(diag["messages_published"]), why
        assert d.counts["/reducer/mesh_forces"] == int(diag["messages_published"]), why
        assert d.counts["/reducer/poincare"] == int(diag["poincare_published"]), why
        assert d.counts["/reducer/wear_load"] == int(diag["wear_blocks"]), why


def test_wear_states_belong_to_their_blocks(runs):
    """Block b ends at period (b + 1) P: its WearLoad and WearState are stamped there, the
    WearState carries the block's load and cycles (wear_acceleration x P), and every block
    got one (sim_node waited for each before running on)."""
    d, summary = load(runs["fast"])
    cfg = json.loads((runs["fast"] / "config.json").read_text())
    P = cfg["params"]["sim_node"]["wear_block_periods"]
    acc = cfg["params"]["wear_node"]["wear_acceleration"]
    cap = cfg["params"]["wear_node"]["max_cycles"]
    T = 1.0 / d.mesh_frequency
    loads = d.wear_load
    assert [w["block_index"] for w in loads] == list(range(len(loads)))
    for w in loads:
        b = w["block_index"]
        assert w["end_time"] == pytest.approx((b + 1) * P * T, rel=1e-12)
        assert w["mesh_cycles"] == P
    states = d.wear[1:]  # the first is the healthy state (block -1)
    assert d.wear[0]["mesh_cycles"] == 0.0
    assert len(states) == len(loads)
    for b, w in enumerate(states):
        assert w["stamp"] == pytest.approx(loads[b]["end_time"], abs=1e-9)
        assert w["mesh_cycles"] == pytest.approx(min(cap, (b + 1) * P * acc), rel=1e-12)


def _start(env, logs: Path, name: str, *extra):
    e = dict(env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    return subprocess.Popen([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name,
                             *extra], env=e, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_recording(run: Path, sim_s: float, timeout: float = 90.0) -> None:
    """Until the recording holds more than sim_s of simulated time (read from the file)."""
    from wear_reducer.recorder.mcap_sink import recover_mcap  # noqa: F401 - the module loads mcap

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        files = sorted((run / "mcap").glob("*.mcap")) if (run / "mcap").exists() else []
        if files and files[0].stat().st_size > 2_000_000:
            return
        time.sleep(0.1)
    raise AssertionError(f"no recording under {run} after {timeout} s")


def _clock_log_times(run: Path):
    from mcap.reader import make_reader

    out = []
    for f in sorted((run / "mcap").glob("*.mcap")):
        with open(f, "rb") as fh:
            out += [m.log_time * 1e-9 for _s, _c, m in make_reader(fh).iter_messages(topics=["/clock"])]
    return np.array(out)


def _quiet(text: str, where: str) -> None:
    assert "Traceback" not in text, f"{where}:\n{text[-2000:]}"
    assert "never retrieved" not in text, f"{where}:\n{text[-2000:]}"


def test_same_recording_with_every_node_deactivated_for_a_while(runs, twin_env, tmp_path, monkeypatch):
    """During a run, each managed node in turn (recorder, wear_node, analysis_node, sim_node)
    deactivated over its lifecycle services, held so for a while and activated again: the
    recording is bit-equal to the uninterrupted run's and holds every message published
    (what an inactive reader holds is taken later, sim_node holds while inactive)."""
    from lifecycle_helpers import Client

    from wear_reducer.messages.seal import ENV_KEY, Seal

    seal = Seal(twin_env[ENV_KEY])

    for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):  # the client's context as the twin's
        monkeypatch.setenv(k, twin_env[k])
    p = _start(twin_env, tmp_path, "held", *SHORT, "--real-time-factor", "0.25")
    run = tmp_path / "held"
    c = Client(domain_id=int(twin_env["ROS_DOMAIN_ID"]))
    try:
        until_active = time.monotonic() + 90
        while c.state("sim_node", p) != "active":
            assert time.monotonic() < until_active, "the twin's sim_node never became active"
            time.sleep(0.1)
        for node in ("recorder", "wear_node", "analysis_node", "sim_node"):
            assert c.change(node, "deactivate", p, seal=seal), node
            assert c.state(node, p) == "inactive"
            time.sleep(0.3)
            assert c.change(node, "activate", p, seal=seal), node
            assert c.state(node, p) == "active"
    finally:
        c.close()
    out, err = p.communicate(timeout=240)
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    d, summary = load(run)
    diag = summary["sim_node"]
    assert diag["status"] == "finished"
    assert d.counts["/reducer/state"] == int(diag["messages_published"])
    assert d.counts["/reducer/poincare"] == int(diag["poincare_published"])
    ref, _ = load(runs["fast"])
    assert_same(physics(ref), physics(d), "with deactivations")


def test_ctrl_c_stops_within_a_second_closes_the_file_and_writes_the_report(twin_env, tmp_path):
    p = _start(twin_env, tmp_path, "sigint", "--scenario", "steady", "--no-progress")
    run = tmp_path / "sigint"
    _wait_recording(run, 1.0)
    t_int = time.time()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=180)
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    clock = _clock_log_times(run)
    assert clock.size > 10
    assert clock.max() - t_int <= 1.0  # integration stopped within 1 s
    mcap = sorted((run / "mcap").glob("*.mcap"))
    assert mcap and all(f.stat().st_mtime - t_int <= 5.0 for f in mcap)  # file closed within 5 s
    from wear_reducer.recording.read import read_recording

    rec = read_recording(run / "mcap")
    assert all(f.complete for f in rec.files)  # summary and indexes written: a clean close
    assert (run / "report" / "report.md").is_file()
    assert json.loads((run / "summary.json").read_text())["stopped_by"] == "SIGINT"
    _quiet(err, "twin stderr")
    for log in run.glob("*.log"):
        _quiet(log.read_text(), log.name)


def test_second_ctrl_c_skips_the_report(twin_env, tmp_path):
    p = _start(twin_env, tmp_path, "sigint2", "--scenario", "steady", "--no-progress")
    run = tmp_path / "sigint2"
    _wait_recording(run, 1.0)
    p.send_signal(signal.SIGINT)
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    assert "report skipped" in err
    assert not (run / "report" / "report.md").exists()
    from wear_reducer.recording.read import read_recording

    assert all(f.complete for f in read_recording(run / "mcap").files)
    _quiet(err, "twin stderr")


def test_a_killed_recorder_is_replaced_on_the_next_split_file(twin_env, tmp_path):
    """SIGKILL the recorder mid-run: the twin pauses (back-pressure), starts a recorder on
    the next split file and finishes; replay reads the splits as one run, and what was
    lost is at most the messages in flight (max_in_flight per topic)."""
    p = _start(twin_env, tmp_path, "kill", *SHORT[:3], "6.0", *SHORT[4:], "--real-time-factor", "2.0")
    run = tmp_path / "kill"
    _wait_recording(run, 1.0)
    pid = None
    for line in (run / "recorder.log").read_text().splitlines():
        if "recording to" in line and "pid" in line:
            pid = int(line.rsplit("pid", 1)[1].strip(" )"))
    assert pid
    os.kill(pid, signal.SIGKILL)
    out, err = p.communicate(timeout=240)
    assert p.returncode == 0, out[-2000:] + err[-2000:]
    assert "records on the next split file" in err
    files = sorted((run / "mcap").glob("*.mcap"))
    assert len(files) >= 2
    d, summary = load(run)
    diag = summary["sim_node"]
    lost = int(diag["messages_published"]) - d.counts["/reducer/state"]
    # in flight: at most max_in_flight + 1 (32 + 1); plus the recorder's open MCAP chunk
    # (1 MiB uncompressed: one or two of these 316 kB state messages with their forces)
    t = d.state["time"]
    dt = np.median(np.diff(t))
    gaps = [(float(t[i]), float(t[i + 1])) for i in np.nonzero(np.diff(t) > 1.5 * dt)[0]]
    logs = "\n".join(f.read_text()[-1500:] for f in sorted(run.glob("*.log")))
    assert 0 <= lost <= 32 + 1 + 3, (lost, gaps, summary.get("recorder_restarts"), diag, err[-1500:], logs)
    assert summary["recorder_restarts"] == 1
    stamps = [w["stamp"] for w in d.wear]  # the latched states the new recorder got again: read once
    assert len(set(stamps)) == len(stamps)
    t = d.state["time"]
    assert t[-1] == pytest.approx(6.0, abs=1e-3)  # recorded to the end


def test_a_node_that_never_comes_up_is_named_and_the_twin_stops(twin_env, tmp_path):
    e = dict(twin_env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--logs", str(tmp_path), "--run-name", "ghost",
                        *SHORT, "--set", "sim_node.wait_for=recorder,wear_node,analysis_node,ghost_node",
                        "--set", "sim_node.start_timeout_s=3"], env=e, capture_output=True, text=True, timeout=120)
    assert p.returncode == 1
    assert "readers not ready after 3 s: ghost_node" in p.stderr
    _quiet(p.stderr, "twin stderr")
    d, _ = load(tmp_path / "ghost")
    assert d.counts.get("/reducer/state", 0) == 0  # nothing was integrated
