"""The main job's live windows against their ground truth (issue #20, item 7).

``wear-reducer twin`` on its default scenario (the wear story: healthy to 2e12 cycles in 20 s,
periodic to chaotic), as README's first command runs it, with sim_node's ground truth on
(``ground_truth_every_periods`` = 1392, one per live window: a separate integration from a copy
of the state, its own transient, then the tangent-space exponent over ``ground_truth_periods`` =
2000 periods and the Poincare class of the frozen model; computed apart from the live path).
2000 rather than the default 500 periods: the live interval is calibrated against the attractor's
exponent (bench/calibrate_mle.py), and a 500-period tangent-space value scatters by itself by
some 7 % from it (docs/analysis.md).  Window by window:

* the published class agrees with the truth's in at least 18 of 20 windows (measured 19 of
  20: the one miss is the hysteresis' one-window latency at the first chaotic window; the run
  is chaotic from about 14 s, and a chaotic stretch differs from machine to machine, so one
  more miss is allowed);
* no window judged periodic, or published as periodic, carries a positive exponent (the live
  estimators read up to +336 1/s on the period-1 orbit before, and a window held periodic by the
  hysteresis published chaos's exponent);
* every window published chaotic (and chaotic alone) has a positive value within a factor 2 of
  the truth; the first chaotic window, held periodic by the hysteresis, publishes none;
* the interval of the windows published chaotic, where the truth is chaotic, holds the truth in
  all of them but at most one (issue #20, item 7; measured here: 6 of 6, where the old interval
  held it in 1 of 6).  Why one miss is allowed: the interval is the calibration's 99 % range
  (bench/calibrate_mle.py, 448 windows of 7 other chaotic points), held in 954 of 956 windows at
  the reference points 0.371 and 0.21 over 48 trajectories (bench/chaotic_window_spread.py); a
  chaotic stretch differs from machine to machine, and at 0.99 per window two misses in 6-7
  windows happen with probability 0.2 %, one in 6 %.
"""

from __future__ import annotations

import math


def test_main_job_windows_against_their_ground_truth(tmp_path, ros_env):
    from sim_node_helpers import run_twin

    from wear_reducer.recording.read import decode_twin, read_recording

    run = run_twin(tmp_path, "truth", ["--set", "sim_node.ground_truth_every_periods=1392",
                                       "--set", "sim_node.ground_truth_periods=2000", "--no-report"], ros_env, timeout=600)
    d = decode_twin(read_recording(run / "mcap"))
    live, truth = d.lyapunov["/reducer/lyapunov"], d.lyapunov["/reducer/lyapunov_ground_truth"]
    assert len(live) == 20 and len(truth) == 20, (len(live), len(truth))
    pairs = [(a, min(truth, key=lambda e: abs(e["stamp"] - a["stamp"]))) for a in live]
    assert all(abs(a["stamp"] - b["stamp"]) < 1e-6 for a, b in pairs)  # one truth per window, at its end
    table = [(round(a["stamp"], 2), a["motion_class"], a["verdict"], a["value"], a["value_low"], a["value_high"],
              b["motion_class"], b["value"]) for a, b in pairs]
    agree = sum(a["motion_class"] == b["motion_class"] for a, b in pairs)
    assert agree >= 18, table
    for a, b in pairs:
        if a["window_motion_class"] == "periodic" or a["motion_class"] == "periodic":
            assert not a["value"] > 0, table  # neither the window nor its published class allow it
        if a["verdict"] == "chaotic" and a["motion_class"] == "chaotic" and b["motion_class"] == "chaotic":
            assert 0.5 * b["value"] < a["value"] < 2.0 * b["value"], table
    chaotic = [(a, b) for a, b in pairs if a["motion_class"] == "chaotic" and b["motion_class"] == "chaotic"]
    covered = sum(a["value_low"] <= b["value"] <= a["value_high"] for a, b in chaotic)
    assert len(chaotic) >= 3 and covered >= len(chaotic) - 1, table
    # the run ends in chaos, as the wear story does (the last three windows, live and truth)
    assert all(a["motion_class"] == "chaotic" and b["motion_class"] == "chaotic" for a, b in pairs[-3:]), table
    assert all(math.isfinite(b["value"]) for _, b in pairs)
