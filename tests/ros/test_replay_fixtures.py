"""Recordings of earlier formats replay forever: small MCAP fixtures recorded by the twin.

* ``format1``: the landed twin before the simulation-time rewrite (one PoincareSample per
  excitation period, WearState without ``block_index``): 0.1 s at Omega_m 0.251.
* ``format2``: this twin (PoincareBatch per chunk, WearLoad per block, WearState with
  ``block_index``): 0.15 s of the wear story at Omega_m 0.215, wear blocks of 60 periods.
* ``format3``: LyapunovEstimate with the verdict's evidence (interval, Kantz's value, the 0-1
  test, the window's own class), PoincareBatch with the model revision, and the ground truth:
  0.3 s of the wear story, wear blocks and analysis windows of 100 periods.

The decoded values are pinned: a change of the readers that alters one of them is a break
of old recordings (docs/ros.md, "Message versions and old recordings").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "recordings"

EXPECTED = {
    "format1": {
        "counts": {"/clock": 6, "/reducer/state": 18, "/reducer/mesh_forces": 18, "/reducer/poincare": 190,
                   "/diagnostics": 2, "/reducer/wear_state": 1},
        "poincare_type": "wear_reducer_interfaces/msg/PoincareSample",
        "samples": 2923, "points": 190,
        "pinned": (0.004038862903095301, 1.469333836854909e-05, 4397.121138868044, 1.5371010736463004e-05),
    },
    "format2": {
        "counts": {"/reducer/wear_state": 4, "/diagnostics": 4, "/reducer/state": 4, "/reducer/mesh_forces": 4,
                   "/clock": 4, "/reducer/poincare": 4, "/reducer/wear_load": 3, "/reducer/lyapunov": 3},
        "poincare_type": "wear_reducer_interfaces/msg/PoincareBatch",
        "samples": 3800, "points": 209,
        "pinned": (0.003989731833791101, 6.373222906656097e-07, 217.57391067863387, 6.5352987869133425e-06),
    },
    "format3": {
        "counts": {"/reducer/wear_state": 5, "/diagnostics": 4, "/reducer/state": 5, "/reducer/mesh_forces": 5,
                   "/clock": 5, "/reducer/poincare": 5, "/reducer/wear_load": 4,
                   "/reducer/lyapunov_ground_truth": 4, "/reducer/lyapunov": 4},
        "poincare_type": "wear_reducer_interfaces/msg/PoincareBatch",
        "samples": 3634, "points": 418,
        "pinned": (0.00834216656156321, 2.3635247424946454e-05, 8682.360469232966, 6.5352987869133425e-06),
    },
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_old_and_current_recordings_decode_to_the_pinned_values(name):
    from wear_reducer.recording.read import decode_twin, read_recording

    exp = EXPECTED[name]
    rec = read_recording(FIXTURES / name)
    assert all(f.complete for f in rec.files)
    assert rec.channels["/reducer/poincare"].type == exp["poincare_type"]
    d = decode_twin(rec)
    assert d.counts == exp["counts"]
    s = d.state
    assert s["time"].size == exp["samples"] and len(d.poincare) == exp["points"]
    assert np.all(np.diff(s["time"]) > 0)
    got = (float(s["time"][100]), float(s["sun_planet_displacement"][100, 0]),
           float(d.forces["sun_planet_force"][100, 0]), float(d.poincare[10]["sun_planet_displacement"][0, 0]))
    assert got == exp["pinned"]  # bit for bit
    assert [p["period_index"] for p in d.poincare] == list(range(1, exp["points"] + 1))
    cyc = [w["mesh_cycles"] for w in d.wear]
    assert cyc == sorted(cyc) and cyc[-1] > 0


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_fast_reader_and_mcap_ros2_agree_on_every_bulk_message(name):
    """The numpy CDR reader is used only for schemas it matches; on those it must give
    what the generic decoder gives."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from wear_reducer.messages.decode import fast_decoder

    factory = DecoderFactory()
    n = 0
    with open(FIXTURES / name / "mcap_0.mcap", "rb") as fh:
        for schema, ch, m in make_reader(fh).iter_messages(topics=["/reducer/state", "/reducer/poincare"]):
            fast = fast_decoder(schema)
            assert fast is not None, schema.name
            a, b = fast(m.data), factory.decoder_for("cdr", schema)(m.data)
            inner_a, inner_b = (a, b) if ch.topic == "/reducer/state" else (
                (a.state, b.state) if hasattr(b, "state") else (a.states, b.states))
            for f in ("time", "sun_planet_displacement", "shaft_velocity"):
                assert np.array_equal(np.asarray(getattr(inner_a, f)), np.asarray(getattr(inner_b, f))), (name, f)
            n += 1
    assert n > 0


def test_current_recording_makes_a_complete_report(tmp_path):
    from wear_reducer.recording.report import write_report

    for name in EXPECTED:
        res = write_report(FIXTURES / name, tmp_path / name)
        assert res["status"] == "complete", (name, res.get("notes"))
        assert res["messages"] == EXPECTED[name]["counts"]
    # format 3 records the ground truth: the report pairs the live classes with it
    ag = write_report(FIXTURES / "format3", tmp_path / "f3")["summary"]["live_vs_truth"]
    # the live class follows only after two windows agree (hysteresis): the last two disagree
    assert ag["pairs"] == 4 and ag["agreement"] == 0.5 and len(ag["changes"]) == 2
    assert "truth \\ live" in (tmp_path / "f3" / "report.md").read_text()


def test_verdict_fields_of_format3_and_their_defaults_in_older_recordings():
    """Format 3 carries the evidence of each verdict; older estimates decode with the defaults
    (NaN interval, the class alone) instead of failing."""
    import math

    from wear_reducer.recording.read import decode_twin, read_recording

    d = decode_twin(read_recording(FIXTURES / "format3"))
    live = d.lyapunov["/reducer/lyapunov"]
    assert [e["verdict"] for e in live] == ["converging", "period-1", "converging", "unknown"]
    assert all(e["value_low"] <= e["value"] <= e["value_high"] and e["poincare_points"] == 100 for e in live)
    assert live[-1]["zero_one_k"] > 0.5 and live[-1]["motion_class"] == "periodic"  # hysteresis held it
    truth = d.lyapunov["/reducer/lyapunov_ground_truth"]
    assert [(e["motion_class"], e["period"]) for e in truth] == [("periodic", 1), ("periodic", 1),
                                                                 ("periodic", 4), ("chaotic", 0)]
    old = decode_twin(read_recording(FIXTURES / "format2")).lyapunov["/reducer/lyapunov"]
    assert all(math.isnan(e["value_low"]) and e["verdict"] == "" and e["window_motion_class"] == e["motion_class"]
               for e in old)
