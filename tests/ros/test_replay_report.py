"""`wear-reducer replay` (wear_reducer.recording.cli): the offline report of a recorded run (figures, report.md, numbers)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import numpy as np
import pytest
from test_replay_common import DT, F_C, F_M, no_traceback, write_twin_recording

FIGURES = {"time_histories.png", "poincare.png", "mle.png", "spectrum.png", "wear.png", "tvms.png"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A synthetic twin run (4 s, 2360 messages), written by McapSink, and its report."""
    from wear_reducer.recording.report import write_report

    d = tmp_path_factory.mktemp("replay")
    rec = write_twin_recording(d / "run")
    res = write_report(rec["path"], d / "report")
    return rec, res, d


def test_report_holds_every_figure_and_the_counts(run):
    import matplotlib.image as mpimg

    rec, res, d = run
    assert res["complete"] is True and res["status"] == "complete"
    assert res["messages"] == rec["counts"]
    assert {f.name for f in res["figures"]} == FIGURES
    for f in res["figures"]:
        img = mpimg.imread(f)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400, f
    text = res["report"].read_text()
    assert "**Status: complete**" in text
    assert "Nothing: every file has its summary and indexes." in text
    for topic, n in rec["counts"].items():
        assert any(line.startswith(f"| `{topic}` |") and line.endswith(f"| {n} | 0 |") for line in text.splitlines()), topic
    for name in FIGURES:
        assert f"]({name})" in text
    total = sum(rec["counts"].values())
    assert total == 200 + 200 + 1920 + 20 + 20
    assert res["files"] == [{"path": str(rec["path"]), "complete": True, "messages": total, "expected": total,
                             "lost": ""}]


def test_report_numbers_follow_the_recorded_signals(run):
    rec, res, _ = run
    s = res["summary"]
    st = s["state"]
    assert st["samples"] == 200 * 100 and st["planets"] == 3 and st["mesh_frequency"] == F_M
    assert st["t_start"] == 0.0 and st["t_end"] == pytest.approx(19999 * DT)
    # The amplitude grows with wear (1 + 0.5 t): the last tenth is louder than the first.
    assert st["rms_sun_planet_last_tenth"] > 1.5 * st["rms_sun_planet_first_tenth"]
    assert s["forces"]["samples"] == 20000
    assert s["poincare"] == {"points": rec["counts"]["/reducer/poincare"], "source": "recorded /reducer/poincare"}
    # Spectrum: the mesh frequency and the carrier sidebands F_M +- F_C, well above their neighbours.
    sp = s["spectrum"]
    assert sp["mesh_frequency"] == F_M and sp["sideband_spacing"] == pytest.approx(F_C)
    for part in sp["parts"].values():
        (f1, a1), *rest = part["peaks"]
        assert f1 == pytest.approx(F_M, abs=2.0)
        h1 = part["harmonics"][0]
        sb = {b["order"]: b["amplitude"] for b in h1["sidebands"]}
        assert sb[-1] == pytest.approx(0.15 * h1["amplitude"], rel=0.05)  # MOD / 2 of the carrier line
        assert sb[1] == pytest.approx(0.15 * h1["amplitude"], rel=0.05)
        assert sb[2] < 1e-2 * sb[1] and sb[-2] < 1e-2 * sb[-1]  # no second-order sidebands
    assert sp["parts"]["end"]["rms"] > sp["parts"]["start"]["rms"]
    # MLE over time: the live node's own windows (issue #20, item 5: one definition of a window
    # verdict), the recorded estimates' 0.1 s ending at their stamps, all finite; each window
    # classified from the recorded Poincare points in it.
    m = s["mle"]
    assert m["windows"] >= 19 and not m["errors"]
    assert m["window_duration"] == pytest.approx(0.1, rel=0.01)
    assert np.isfinite([m["first"], m["last"], m["min"], m["max"]]).all()
    assert len(m["labels"]) == m["windows"] and set(m["class_from"]) == {"poincare"}
    assert s["recorded_mle"]["/reducer/lyapunov"]["estimates"] == 20
    assert s["recorded_mle"]["/reducer/lyapunov"]["last"] == pytest.approx(-0.3)
    # Wear: 20 states, 1e11 .. 2e12 cycles, stiffness falling, backlash growing.
    w = s["wear"]
    assert w["states"] == 20 and w["mesh_cycles_first"] == 1e11 and w["mesh_cycles_last"] == 2e12
    sp_mesh = w["meshes"]["sun_planet[-1]"]
    assert sp_mesh["mean_stiffness"] == (5e8 - 1e6, 5e8 - 2e7)
    assert sp_mesh["backlash"][1] > sp_mesh["backlash"][0]
    assert sp_mesh["driver_wear_max"] == pytest.approx((2e-7, 4e-6))


def test_cli_main_register_and_process(run, tmp_path, ros_env):
    from wear_reducer.recording import cli as replay

    rec, _, _ = run
    # The subcommand as the wear-reducer CLI registers it (entry point group wear_reducer.commands).
    parser = argparse.ArgumentParser(prog="wear-reducer")
    sub = parser.add_subparsers(dest="command", required=True)
    replay.register(sub)
    args = parser.parse_args(["replay", str(rec["path"]), "--out", str(tmp_path / "a"), "--topics",
                              "/reducer/wear_state", "/reducer/lyapunov"])
    assert args.func(args) == 0
    text = (tmp_path / "a" / "report.md").read_text()
    assert "| `/reducer/wear_state` |" in text and "wear.png" in text
    assert "time_histories.png" not in text  # no state/forces asked for
    # The console script's main, with --json, on the recording folder (default --out: <folder>/report).
    r = subprocess.run([sys.executable, "-m", "wear_reducer.recording.cli", str(rec["path"].parent), "--json",
                        "--topics", "/reducer/wear_state"],
                       env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["status"] == "complete" and out["messages"] == {"/reducer/wear_state": 20}
    assert out["report"] == str(rec["path"].parent / "report" / "report.md")
    assert no_traceback(r.stderr)


def test_fast_decoder_equals_mcap_ros2(run):
    """ReducerState / MeshForces / PoincareSample are read with numpy; the values equal mcap_ros2's."""
    from mcap.reader import make_reader
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    from wear_reducer.messages.decode import fast_decoder
    from wear_reducer.messages.fields import forces_fields, poincare_fields, state_fields
    from wear_reducer.messages.topics import TYPE_FORCES as T_FORCES
    from wear_reducer.messages.topics import TYPE_POINCARE as T_POINCARE
    from wear_reducer.messages.topics import TYPE_STATE as T_STATE

    rec, _, _ = run
    factory = DecoderFactory()
    seen = {T_STATE: 0, T_FORCES: 0, T_POINCARE: 0}
    fields_of = {T_STATE: state_fields, T_FORCES: forces_fields, T_POINCARE: poincare_fields}
    with open(rec["path"], "rb") as fh:
        for schema, _ch, m in make_reader(fh).iter_messages():
            if schema.name not in seen:
                continue
            fast = fast_decoder(schema)
            assert fast is not None, schema.name
            fields = fields_of[schema.name]
            a, b = fields(fast(m.data)), fields(factory.decoder_for("cdr", schema)(m.data))
            assert a.keys() == b.keys()
            for k in a:
                if isinstance(a[k], np.ndarray):
                    np.testing.assert_array_equal(a[k], b[k], err_msg=k)
                else:
                    assert a[k] == b[k], k
            seen[schema.name] += 1
            if seen[schema.name] >= 20 and all(seen.values()):
                break
    assert min(seen.values()) >= 1
    # A schema with other fields (another version of the message) is left to mcap_ros2.
    other = Schema(id=99, name=T_STATE, encoding="ros2msg", data=b"std_msgs/Header header\nfloat64[] time\n")
    assert fast_decoder(other) is None


def test_wear_reducer_cli_runs_replay_as_a_plugin(run, tmp_path, monkeypatch):
    """`wear-reducer replay ...` through sim_core.cli: the entry point (group wear_reducer.commands)
    loads replay.register; until the ROS package declares it, a stand-in entry point is used."""
    from importlib.metadata import entry_points

    import sim_core.cli as cli
    from wear_reducer.recording import cli as replay

    declared = [e for e in entry_points(group=cli.PLUGIN_GROUP) if e.name == "replay"]
    if declared:
        assert declared[0].load() is replay.register
    else:
        class EP:
            name = "replay"

            @staticmethod
            def load():
                return replay.register

        monkeypatch.setattr(cli, "_plugins", lambda: [EP()])
    rec, _, _ = run
    assert cli.main(["replay", str(rec["path"]), "--out", str(tmp_path / "r"), "--topics", "/reducer/lyapunov"]) == 0
    assert "| `/reducer/lyapunov` |" in (tmp_path / "r" / "report.md").read_text()
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    assert cli.main(["replay", str(empty)]) == 2
