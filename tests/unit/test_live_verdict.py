"""The live verdict (sim_core.analysis.live.window_verdict + VerdictFilter, the analysis node's
whole estimate) against ground truth at the reference operating points.

Ground truth is independent of the live path: the class, period and tangent-space exponent of
tests/fixtures/operating_points.json, established by bench/find_operating_points.py on the model
integrated separately with a long transient (docs/operating-points.md).  Here the model is
streamed as sim_node streams it (Stepper.advance_periods, samples every 11th RK4 step: ~18 per
period, incommensurate with the period like the twin's 25 kHz) and cut into the node's windows.
After the transient (stated per point), 20 windows per point: the published class agrees with
the truth on at least 95 % of them, and so does the class of the windows alone (before
hysteresis) on at least 90 %.

Chaotic points are the exception (issue #20, item 1): a chaotic trajectory differs from CPU to
CPU, so their thresholds come from the spread over 96 trajectories (bench/chaotic_window_spread.py,
start states moved by 1e-9: docs/analysis.md, "Chaotic windows over many trajectories"), and
the test pools three trajectories (60 windows): windows alone >= 0.78, published >= 0.83, each
below the 1e-4 quantile of the pooled agreement over that spread (mean 0.927 alone).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from live_windows import DECIMATION, WINDOW_PERIODS, live_windows, start_state
from live_windows import coords as _coords
from operating_points import POINTS, dynamics_of

from sim_core.analysis.live import WindowSettings, published_exponent, window_verdict
from sim_core.analysis.verdict import VerdictFilter
from sim_core.dynamics_params import IntegrationSettings, OperatingPoint
from sim_core.stepper import Stepper

# pooled trajectories and thresholds of the chaotic points (module docstring)
CHAOTIC_TRAJECTORIES = 3
CHAOTIC_ALONE, CHAOTIC_PUBLISHED = 0.78, 0.83


@pytest.mark.parametrize("name", ["period-1", "period-2", "quasi-periodic", "chaotic", "worn",
                                  "worn-archard-chaotic", "worn-archard-periodic"])
def test_live_class_agrees_with_ground_truth(name):
    p = POINTS[name]
    truth = (p["motion"], p["period"] if p["motion"] == "periodic" else 0)
    chaotic = p["motion"] == "chaotic"
    res = [w for seed in range(CHAOTIC_TRAJECTORIES if chaotic else 1)
           for w in live_windows(p, y0=start_state(p, seed))]
    published = [pub for _, pub in res]
    alone = [(r.verdict.motion, r.verdict.period if r.verdict.motion == "periodic" else 0) for r, _ in res]
    detail = [(r.verdict.label, r.verdict.reason[:80]) for r, _ in res]
    need_pub, need_alone = (CHAOTIC_PUBLISHED, CHAOTIC_ALONE) if chaotic else (0.95, 0.90)
    assert sum(c == truth for c in published) >= need_pub * len(res), (truth, published, detail)
    assert sum(c == truth for c in alone) >= need_alone * len(res), (truth, alone, detail)
    assert all(r.mle is not None for r, _ in res), [r.error for r, _ in res]
    per_period = [r.verdict.exponent.value for r, _ in res if r.verdict.exponent is not None]
    # the published exponent (issue #20, item 7): never positive in a periodic window
    T = 2 * math.pi / Stepper(dynamics_of(p), OperatingPoint(p["omega_m"])).scales.mesh_frequency_rad_s(p["omega_m"])
    for r, shown in res:
        pub = published_exponent(r, T, shown[0])
        if r.verdict.motion == "periodic" or shown[0] == "periodic":  # the window's class or the published one
            assert not pub.value > 0 and "periodic" in pub.note, (pub, r.verdict.reason)
        elif r.mle is not None:
            assert pub.value == r.mle.value and pub.low <= pub.value <= pub.high and not pub.note
    if p["motion"] == "chaotic":
        # the model-free exponent is biased low (docs/analysis.md: -10 to -30 % here) but clearly positive
        assert 0.5 * p["lyapunov_per_period"] < np.median(per_period) < 1.15 * p["lyapunov_per_period"]
    else:
        # regular motion: below half the chaos threshold per period (a settled orbit reads ~0, not its
        # negative Floquet exponent: nothing diverges or converges in the data)
        assert np.median(per_period) < 0.005 + 0.01 * (p["motion"] == "periodic")


def test_window_spanning_a_model_change_reads_the_new_orbit():
    """A parameter change (here the backlash, as a wear update changes it) inside a window: the node
    drops the points before it and the transient after it; the window then reads the new period-1
    orbit, whereas all of its points together do not repeat."""
    p = POINTS["period-1"]
    st = Stepper(dynamics_of(p), OperatingPoint(p["omega_m"]), IntegrationSettings())
    T = 2 * math.pi / st.scales.mesh_frequency_rad_s(p["omega_m"])
    st.advance_periods(1000, DECIMATION)
    a = st.advance_periods(200, DECIMATION)
    st.set_backlash(1.2, 1.2)
    b = st.advance_periods(300, DECIMATION)
    P = np.r_[_coords(a.poincare), _coords(b.poincare)]
    tp = np.r_[a.poincare.t_s, b.poincare.t_s]
    t = np.r_[a.samples.t_s, b.samples.t_s]
    x = np.r_[a.samples.sun_planet_m[:, 0], b.samples.sun_planet_m[:, 0]]
    scale = 0.5 * np.ptp(np.r_[_coords(a.samples), _coords(b.samples)], axis=0)
    whole = window_verdict(t, x, T, P, tp, scale)
    assert whole.verdict.label != "period-1"
    since = window_verdict(t[t > a.end_s - 1e-12], x[t > a.end_s - 1e-12], T, P[199:], tp[199:], scale,
                           changed=True)
    assert since.verdict.label == "period-1", since.verdict.reason
    assert since.first_point > 0  # the transient after the change was dropped
    # too little left after a change: an honest "transient"
    short = window_verdict(t[-200:], x[-200:], T, P[-10:], tp[-10:], scale, changed=True)
    assert short.verdict.motion == "transient"


def test_settings_are_validated():
    for kw, name in (({"dimension": 0}, "dimension"), ({"samples_per_period": 1.0}, "samples_per_period"),
                     ({"chaos_threshold": 0.0}, "chaos_threshold"), ({"min_points": 3}, "min_points")):
        with pytest.raises(ValueError, match=name):
            WindowSettings(**kw)


def test_latency_after_a_regime_change_and_the_confusion_matrix():
    """The operating point jumps from the chaotic point to the period-1 one (as a speed change would
    move it): the published class follows within two windows (hysteresis: confirm = 2) and never
    chatters; class_agreement measures it as the replay report does.  (The other way round the run
    lands on the period-2 orbit that coexists with the chaotic attractor at 0.371, and the verdict
    says so: the chaotic point's truth holds from the static equilibrium.)"""
    from sim_core.analysis.agreement import class_agreement

    a, b = POINTS["chaotic"], POINTS["period-1"]
    st = Stepper(dynamics_of(a), OperatingPoint(a["omega_m"]), IntegrationSettings())
    st.advance_periods(1000, DECIMATION)
    f = VerdictFilter(2)
    live_t, live, truth_t, truth = [], [], [0.0], ["chaotic"]
    for k in range(16):
        if k == 6:
            st.set_operating_point(OperatingPoint(b["omega_m"]))
            truth_t.append(st.time_s)
            truth.append("periodic-1")
        T = 2 * math.pi / st.scales.mesh_frequency_rad_s(st.op.omega_m)
        c = st.advance_periods(WINDOW_PERIODS, DECIMATION)
        s = c.samples
        r = window_verdict(s.t_s, s.sun_planet_m[:, 0], T, _coords(c.poincare), c.poincare.t_s,
                           0.5 * np.ptp(_coords(s), axis=0))
        m, n = f.update(r.verdict)
        live_t.append(c.end_s)
        live.append(f"periodic-{n}" if m == "periodic" else m)
    ag = class_agreement(live_t, live, truth_t, truth, T)
    assert ag.changes == ((truth_t[1], "chaotic", "periodic-1"),)
    # the new orbit is reached within a window (transient 121 periods < 500), then confirmed
    assert ag.latency_periods[0] <= 2 * WINDOW_PERIODS + 1e-6
    assert ag.pairs == 16 and ag.agreement >= 14 / 16
    ix = {c: i for i, c in enumerate(ag.classes)}
    assert ag.matrix[ix["chaotic"], ix["chaotic"]] >= 5
    changes = sum(1 for u, v in zip(live, live[1:]) if u != v)
    assert changes == 1, live


def test_class_agreement_checks_its_input():
    from sim_core.analysis.agreement import class_agreement

    with pytest.raises(ValueError, match="length"):
        class_agreement([0.0], [], [0.0], ["chaotic"], 1e-3)
    with pytest.raises(ValueError, match="excitation_period_s"):
        class_agreement([0.0], ["chaotic"], [0.0], ["chaotic"], 0.0)
