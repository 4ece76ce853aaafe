"""wear_reducer.rerun_sink: .rrd files that `rerun rrd verify` accepts, with the expected entities
and row counts (read back with rerun's own RrdReader), from a finished MCAP and from the live topics
(SIGINT / SIGTERM), and streamed to a loopback Rerun gRPC server."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from test_replay_common import DT, N_PLANETS, no_traceback, rerun_cli, rrd_rows, write_twin_recording, x_sp

HERE = Path(__file__).resolve().parent
SERIES = ["displacement/sun_planet", "displacement/planet_ring", "mesh_force/sun_planet", "mesh_force/planet_ring"]
WEAR = ["stiffness/sun_planet", "stiffness/planet_ring", "backlash/sun_planet", "backlash/planet_ring",
        "wear/sun_planet", "wear/planet_ring", "mesh_cycles", "tvms/sun_planet", "tvms/planet_ring"]


def verify(path) -> None:
    r = subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 file verified without error" in r.stdout + r.stderr


def scalar_column(path, entity):
    """(sim_time [ns], scalars) of an entity's Scalars, concatenated over its chunks in time order."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    ts, vs = [], []
    for c in RrdReader(str(path)).stream():
        if c.entity_path != entity or c.is_static:
            continue
        rb = c.to_record_batch()
        ts.append(np.asarray(rb.column("sim_time").cast(pa.int64())))
        vs.extend(rb.column("Scalars:scalars").to_pylist())
    t = np.concatenate(ts)
    order = np.argsort(t, kind="stable")
    return t[order], np.asarray(vs, dtype=float)[order]


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    from wear_reducer.viewing.logger import mcap_to_rrd

    d = tmp_path_factory.mktemp("rrd")
    rec = write_twin_recording(d / "run")
    res = mcap_to_rrd(rec["path"], d / "twin.rrd")
    return rec, res, d


def test_mcap_to_rrd_verifies_and_holds_every_entity(converted):
    rec, res, d = converted
    rrd = d / "twin.rrd"
    verify(rrd)
    assert res["complete"] is True and res["messages"] == rec["counts"]
    got = rrd_rows(rrd)
    rows = got["rows"]
    n = 200 * 100
    expected = {f"/twin/{e}": n for e in SERIES + ["mesh_stiffness/sun_planet", "mesh_stiffness/planet_ring"]}
    expected.update({f"/twin/{e}": 20 for e in WEAR})
    expected.update({"/twin/mle/live": 20, "/twin/poincare/sun_planet": rec["counts"]["/reducer/poincare"],
                     "/twin/phase_portrait/sun_planet": 200, "/twin/motion_share": 20})  # (rerun_motion)
    assert rows == expected
    assert res["rows"] == {k.lstrip("/"): v for k, v in expected.items()}
    # The default layout travels in the file as a blueprint store beside the recording.
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    assert [r.application_id for r in reader.recordings()] == ["wear_reducer_twin"]
    assert len(reader.blueprints()) == 1
    # Series names are logged once, static.
    for e in SERIES:
        assert got["static"][f"/twin/{e}"] == 1
    # Values and the simulation-time timeline: the displacement of each planet, sample by sample.
    t, v = scalar_column(rrd, "/twin/displacement/sun_planet")
    assert t.size == n and v.shape == (n, N_PLANETS)
    ts = np.arange(n) * DT
    np.testing.assert_array_equal(t, np.round(ts * 1e9).astype(np.int64))
    for p in range(N_PLANETS):
        np.testing.assert_allclose(v[:, p], x_sp(ts, p), rtol=1e-12, atol=1e-18)
    _, mle = scalar_column(rrd, "/twin/mle/live")
    np.testing.assert_allclose(mle.ravel(), -0.5 + 0.01 * np.arange(1, 21))


def test_from_mcap_command_line(converted, tmp_path, ros_env):
    rec, _, _ = converted
    out = tmp_path / "cli.rrd"
    r = subprocess.run([sys.executable, "-m", "wear_reducer.rerun_sink", "--from-mcap", str(rec["path"]), "--rrd",
                        str(out)], env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"rerun_sink: wrote {out}: {sum(rec['counts'].values())} messages" in r.stdout
    verify(out)
    r = subprocess.run([sys.executable, "-m", "wear_reducer.rerun_sink"], env=ros_env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "give --rrd FILE and/or --connect URL" in r.stderr and no_traceback(r.stderr)


def test_grpc_url_must_be_loopback_and_a_sink_is_required():
    from wear_reducer.rerun_sink import RerunSinkNode
    from wear_reducer.viewing.logger import check_grpc_url

    assert check_grpc_url("rerun+http://127.0.0.1:9876/proxy")
    for bad in ("rerun+http://0.0.0.0:9876/proxy", "rerun+http://10.1.2.3:9876/proxy", "http//x"):
        with pytest.raises(ValueError, match="grpc_url = .* is invalid"):
            check_grpc_url(bad)
    with pytest.raises(ValueError, match="rrd_path, grpc_url: give at least one"):
        RerunSinkNode()
    with pytest.raises(ValueError, match="allowed a loopback host"):
        RerunSinkNode(grpc_url="rerun+http://192.168.0.1:9876/proxy")


class Proc:
    def __init__(self, args, env):
        self.p = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.p.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, pred, timeout, what):
        deadline = time.monotonic() + timeout
        while not pred(self.lines):
            if time.monotonic() > deadline or self.p.poll() is not None:
                self.kill()
                raise AssertionError(f"timed out waiting for {what}:\n" + "\n".join(self.lines[-30:]))
            time.sleep(0.05)

    def kill(self):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()


def _publish(env, count, samples):
    r = subprocess.run([sys.executable, str(HERE / "twin_samples.py"), "--count", str(count), "--samples",
                        str(samples)], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["acked"] is True
    return res["published"]


def _live_sink(env, *args):
    sink = Proc([sys.executable, "-m", "wear_reducer.rerun_sink", *args], env)
    topics = ["/reducer/state", "/reducer/mesh_forces", "/reducer/poincare", "/reducer/wear_state", "/reducer/lyapunov"]
    sink.wait_for(lambda ls: all(any(x.startswith(f"rerun_sink: subscribed {t} ") for x in ls) for t in topics),
                  60, "the sink's subscriptions")
    return sink


def _stop(sink, sig):
    sink.p.send_signal(sig)
    rc = sink.p.wait(timeout=60)
    time.sleep(0.1)
    assert rc == 0, "\n".join(sink.lines[-30:])
    closed = [x for x in sink.lines if x.startswith("rerun_sink: closed")]
    assert closed, "\n".join(sink.lines[-30:])
    assert no_traceback("\n".join(sink.lines)), "\n".join(sink.lines[-40:])
    return closed[-1]


def _check_live_rows(rows, count, samples):
    expected = {f"/twin/{e}": count * samples for e in SERIES}
    expected.update({f"/twin/{e}": count for e in WEAR})
    expected.update({"/twin/mle/live": count, "/twin/poincare/sun_planet": count,
                     "/twin/phase_portrait/sun_planet": count, "/twin/motion_share": count})
    assert rows == expected


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_live_sink_writes_a_complete_rrd_on_signal(ros_env, tmp_path, sig):
    out = tmp_path / "live.rrd"
    sink = _live_sink(ros_env, "--rrd", str(out))
    try:
        published = _publish(ros_env, 30, 10)
        assert sum(published.values()) == 150
        closed = _stop(sink, sig)
    finally:
        sink.kill()
    assert closed.startswith(f"rerun_sink: closed on {sig.name}: 150 messages")
    verify(out)
    _check_live_rows(rrd_rows(out)["rows"], 30, 10)
    t, v = scalar_column(out, "/twin/displacement/sun_planet")
    assert v.shape == (300, 3) and t[-1] == round(299 * 1e-4 * 1e9)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_live_sink_streams_to_a_loopback_grpc_server(ros_env, tmp_path):
    port = _free_port()
    saved = tmp_path / "server.rrd"
    server = Proc([rerun_cli(), "--serve-grpc", "--bind", "127.0.0.1", "--port", str(port), "--save", str(saved)],
                  dict(ros_env, RUST_LOG="info"))
    sink = None
    try:
        server.wait_for(lambda ls: any(f"127.0.0.1:{port}" in x for x in ls), 60, "the Rerun gRPC server")
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        out = tmp_path / "also.rrd"
        sink = _live_sink(ros_env, "--connect", url, "--rrd", str(out))
        _publish(ros_env, 20, 10)
        _stop(sink, signal.SIGINT)
        verify(out)  # the sink's own file is complete
        _check_live_rows(rrd_rows(out)["rows"], 20, 10)
        # The server saved the same stream (a stream capture: read it whole).
        deadline = time.monotonic() + 30
        while True:
            try:
                rows = rrd_rows(saved)["rows"]
                if rows.get("/twin/mle/live") == 20:
                    break
            except Exception:  # noqa: BLE001 - the file may still be being written
                rows = {}
            assert time.monotonic() < deadline, rows
            time.sleep(0.2)
        _check_live_rows(rows, 20, 10)
    finally:
        if sink is not None:
            sink.kill()
        if server.p.poll() is None:
            os.kill(server.p.pid, signal.SIGTERM)
            try:
                server.p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                server.kill()
