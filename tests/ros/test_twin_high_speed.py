"""The live verdict at the top of the paper's speed range (issue #20, item 2).

At Omega_m 0.83 (5375 Hz mesh) sim_node's 25 kHz publish rate gave 4.65 samples per
excitation period, the analysis node refused every window and the run ended without a single
/reducer/lyapunov message (one WARN line in a log).  sim_node now keeps at least its
``min_samples_per_period`` (12) samples per period, raising the publish rate with the mesh
frequency (sim_core.dynamics.stream.publish_decimation); a configuration that still leaves the analysis
too few is refused at bring-up, on the console, with the analysis node's sentence.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


@pytest.mark.parametrize("omega_m", [0.83, 1.0])
def test_the_twin_publishes_verdicts_at_high_speed(tmp_path, ros_env, omega_m):
    from sim_node_helpers import run_twin

    run = run_twin(tmp_path, f"hs{omega_m}", ["--scenario", "steady", "--omega-m", str(omega_m), "--sim-duration",
                                              "0.7", "--set", "analysis_node.estimate_every_periods=1000",
                                              "--layout", "single", "--no-report", "--no-record"], ros_env)
    summary = json.loads((run / "summary.json").read_text())
    sim = {k: float(summary["sim_node"][k]) for k in ("steps_per_period", "decimation", "sample_rate_hz",
                                                         "mesh_frequency_hz")}  # diagnostics' strings
    assert sim["steps_per_period"] / sim["decimation"] >= 12
    assert sim["sample_rate_hz"] >= 11.99 * sim["mesh_frequency_hz"]
    hist = summary["lyapunov_history"]
    # a window ends every 1000 periods; every one is published and in the summary, the last
    # one too (published as the analysis node closes, taken by the twin's monitor before it closes)
    assert len(hist) == int(summary["sim_node"]["period_index"]) // 1000 >= 3, hist
    assert all(h["window_motion"] in ("periodic", "quasi_periodic", "chaotic") for h in hist), hist


def test_a_run_the_analysis_cannot_read_is_refused_at_bring_up(tmp_path, ros_env):
    env = dict(ros_env)
    env["WEAR_REDUCER_TWIN_ENV"] = "1"
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--logs", str(tmp_path), "--run-name", "low",
                        "--scenario", "steady", "--omega-m", "0.83", "--sim-duration", "0.2", "--no-progress",
                        "--set", "sim_node.min_samples_per_period=4"], env=env, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2, p.stdout[-2000:] + p.stderr[-2000:]
    assert "analysis_node cannot read /reducer/state: 4.65 samples per excitation period" in p.stderr
    assert "allowed at least min_samples_per_period = 6" in p.stderr
    assert not (tmp_path / "low").exists() or not any((tmp_path / "low").iterdir())


@pytest.mark.parametrize("rtol", [1e-6, 0.0])
def test_windows_across_an_unmeasurable_wear_update_are_judged_whole(tmp_path, ros_env, rtol):
    """Issue #20, item 3: with wear_acceleration 1 a wear update changes the profiles by
    ~1e-14 m; it used to start a new model revision, and a window ending 10-40 periods after
    one was judged on those few points ("transient").  Wear blocks of 100 periods and windows
    ending every 510: each window ends 10, 20, 30, 40, 50 periods after an update.  With the
    default model_change_rtol (1e-6) sim_node applies such updates without a new revision and
    every window is classified; with 0 (the old behaviour) most windows are transient."""
    from sim_node_helpers import run_twin

    run = run_twin(tmp_path, "noop", ["--scenario", "steady", "--omega-m", "0.34", "--sim-duration", "1.2",
                                      "--set", "sim_node.wear_block_periods=100", "--set", "wear_node.wear_acceleration=1",
                                      "--set", "analysis_node.estimate_every_periods=510", "--set",
                                      f"sim_node.model_change_rtol={rtol}", "--layout", "single", "--no-report",
                                      "--no-record"], ros_env)
    summary = json.loads((run / "summary.json").read_text())
    w, sim = summary["windows"], summary["sim_node"]
    assert int(sim["wear_states_applied"]) >= 20
    assert w["published"] >= 3, w
    if rtol > 0:
        assert w["wear_updates_unmeasurable"] == int(sim["wear_states_applied"]) and w["model_revision"] == 0, w
        # one periodic class throughout (period-2 at 0.34)
        assert w["transient_after_model_change"] == 0 and len(w["by_verdict"]) == 1, w
        assert next(iter(w["by_verdict"])).startswith("period-") and w["classified"] == w["published"], w
    else:
        assert w["wear_updates_unmeasurable"] == 0 and w["model_revision"] == int(sim["wear_states_applied"]), w
        assert w["transient_after_model_change"] >= 2, w
