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

The published exponent of the chaotic points (issue #20, item 7): of the windows published
chaotic, at least 90 % have an interval that holds the tangent-space exponent.  Measured over
24 trajectories per point with bench/chaotic_window_spread.py: 474 of 476 windows at 0.371 and
480 of 480 at the worn point 0.21 (docs/analysis.md, "The bias of the model-free exponent in
chaos"); with a per-window coverage of 0.98 (below 0.993, the 95 % lower bound of 954 of 956)
fewer than 54 of 60 happen with probability 2e-4.  The calibration behind the interval
comes from other operating points (bench/calibrate_mle.py), not these two; the third chaotic
point here, "worn" (Tables 4+5 at 0.336), is one of the calibration's, so it is held in sample.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from live_windows import DECIMATION, WINDOW_PERIODS, live_windows, start_state
from live_windows import coords as _coords
from operating_points import POINTS, dynamics_of

from sim_core.analysis.live import (
    CALIBRATION,
    ExponentCalibration,
    WindowSettings,
    phase_locked,
    published_exponent,
    window_verdict,
)
from sim_core.analysis.verdict import VerdictFilter
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint
from sim_core.dynamics.stepper import Stepper

# pooled trajectories and thresholds of the chaotic points (module docstring)
CHAOTIC_TRAJECTORIES = 3
CHAOTIC_ALONE, CHAOTIC_PUBLISHED = 0.78, 0.83
# share of the windows published chaotic whose interval holds the truth (module docstring)
CHAOTIC_COVERED = 0.90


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
    covered = []
    for r, shown in res:
        pub = published_exponent(r, T, shown[0])
        if r.verdict.motion == "periodic" or shown[0] == "periodic":  # the window's class or the published one
            assert not pub.value > 0 and "periodic" in pub.note, (pub, r.verdict.reason)
        elif r.mle is not None and shown[0] == "chaotic" and r.mle.value > 0:  # calibrated (finite-size)
            raw = (r.mle.value, min(r.mle.ci[0], r.mle.value), max(r.mle.ci[1], r.mle.value))
            assert (pub.value, pub.low, pub.high) == CALIBRATION.interval(*raw) and "calibration" in pub.note
            assert pub.low <= raw[1] and raw[2] <= pub.high and pub.value == r.mle.value * CALIBRATION.factor
            covered.append(pub.low * T <= p["lyapunov_per_period"] <= pub.high * T)
        elif r.mle is not None:
            assert pub.value == r.mle.value and pub.low <= pub.value <= pub.high and not pub.note
    if p["motion"] == "chaotic":
        # the model-free exponent itself: about right at 0.371, 15-25 % low at the worn points (the
        # finite-size bias the calibration corrects, docs/analysis.md), clearly positive
        assert 0.5 * p["lyapunov_per_period"] < np.median(per_period) < 1.15 * p["lyapunov_per_period"]
        assert len(covered) >= need_pub * len(res) and sum(covered) >= CHAOTIC_COVERED * len(covered), \
            (sum(covered), len(covered), detail)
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
                     ({"chaos_threshold": 0.0}, "chaos_threshold"), ({"min_points": 3}, "min_points"),
                     ({"slope_window_periods": -1}, "slope_window_periods")):
        with pytest.raises(ValueError, match=name):
            WindowSettings(**kw)
    for kw, name in (({"factor": 0.0}, "factor"), ({"z_high": math.inf}, "z_high"),
                     ({"z_low": 1.0, "z_high": -1.0}, "z_low, z_high"), ({"level": 1.0}, "level")):
        with pytest.raises(ValueError, match=name):
            ExponentCalibration(**kw)
    # the calibrated interval: factor x value x exp(z w), w the relative half-width, widened to [low, high]
    c = ExponentCalibration(1.25, -1.5, 1.5)
    v, lo, hi = c.interval(0.2, 0.18, 0.22)
    assert v == pytest.approx(0.25) and lo == pytest.approx(0.18)
    assert hi == pytest.approx(0.25 * math.exp(1.5 * 0.1))
    with pytest.raises(ValueError, match="value, low, high"):
        c.interval(0.0, -0.1, 0.1)


def test_resampling_with_the_velocity_is_closer_to_the_true_samples():
    """The cause of the old low bias in chaos (docs/analysis.md): the cubic spline of the twin's
    ~18 samples per period is off by about 0.4 % of the signal at 0.371, as far as the nearest
    neighbours; with the velocity (cubic Hermite) the error is several times smaller.  Checked
    against the model's own samples at the 8 phases (every 25th of 200 RK4 steps)."""
    p = POINTS["chaotic"]
    st = Stepper(dynamics_of(p), OperatingPoint(p["omega_m"]), IntegrationSettings())
    T = 2 * math.pi / st.scales.mesh_frequency_rad_s(p["omega_m"])
    st.advance_periods(1000, DECIMATION)
    c = st.advance_periods(50, 1)
    s, t0 = c.samples, c.poincare.t_s[0]
    raw = slice(0, None, DECIMATION)
    tr = s.t_s[raw]
    # the grid's instants are RK4 step ends (every 25th of 200 per period): the model's own values there
    grid = t0 + np.arange(math.ceil((tr[0] - t0) / (T / 8) - 1e-9), math.floor((tr[-1] - t0) / (T / 8) + 1e-9) + 1) * T / 8
    at = np.searchsorted(s.t_s, grid - 1e-6 * T)
    assert np.allclose(s.t_s[at], grid, rtol=0, atol=1e-6 * T)
    exact = s.sun_planet_m[at, 0]
    err = {}
    for name, v in (("cubic", None), ("hermite", s.sun_planet_m_s[raw, 0])):
        xs, h = phase_locked(tr, s.sun_planet_m[raw, 0], T, t0, 8.0, dxdt=v)
        assert h == pytest.approx(T / 8) and abs(xs.size - exact.size) <= 1  # the last instant: round-off
        n = min(xs.size, exact.size)
        err[name] = float(np.sqrt(np.mean((xs[:n] - exact[:n]) ** 2)) / np.std(exact))
    assert err["hermite"] < 0.5 * err["cubic"] and err["cubic"] > 1e-3, err
    with pytest.raises(ValueError, match="dxdt"):
        phase_locked(s.t_s, s.sun_planet_m[:, 0], T, t0, 8.0, dxdt=s.sun_planet_m_s[:-1, 0])
    with pytest.raises(ValueError, match="dxdt"):
        window_verdict(s.t_s, s.sun_planet_m[:, 0], T, np.zeros((0, 6)), np.zeros(0), dxdt=np.zeros(3))
    from sim_core.analysis.windows import sliding_window_mle

    with pytest.raises(ValueError, match="dxdt"):  # the replay report's windows take it too
        sliding_window_mle(s.t_s, s.sun_planet_m[:, 0], 1 / T, dxdt=np.zeros(3))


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
