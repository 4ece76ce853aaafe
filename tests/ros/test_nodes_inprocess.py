"""sim_node, wear_node and analysis_node in this process, on one executor (own domain).

Nothing here waits on wall-clock timing for its verdict: each test runs the nodes until
a condition on the data holds (with a generous deadline only to fail instead of hang).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from sim_node_helpers import InProcessRos, until


@pytest.fixture
def ros(ros_domain):
    r = InProcessRos()
    yield r.ctx, r.add
    r.close()


def test_wear_message_carries_what_the_coupling_needs():
    """A WearState message, through sim_node's reading of it, gives the model that
    sim_core.dynamics.coupling.dynamics_at_wear gives from the wear state itself (one coupling,
    apply_mesh_wear, serves both; this checks that the message loses nothing)."""
    from sim_core.dynamics.coupling import dynamics_at_wear
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.mesh.excitation import planetary_excitation
    from sim_core.mesh.wear import advance_wear, initial_wear_state
    from wear_reducer.messages.convert import wear_state_to_msg
    from wear_reducer.messages.fields import wear_state_fields
    from wear_reducer.sim_node import dynamics_from_wear_message
    from wear_reducer.wear_node import mesh_wear_fields

    dyn = ReducerDynamics()
    ws = advance_wear(dyn.pset, initial_wear_state(dyn.pset), 1e12, n_blocks=4)
    meshes = mesh_wear_fields(dyn.pset, ws, 10)  # what wear_node publishes
    d = wear_state_fields(wear_state_to_msg(1.0, ws.mesh_cycles, meshes))
    healthy = planetary_excitation(dyn.pset, None, 10)
    got = dynamics_from_wear_message(dyn, d, {k: healthy[k].mean_n_per_m for k in ("sun_planet", "planet_ring")})
    want = dynamics_at_wear(dyn, ws)
    assert got.backlash.sun_planet == pytest.approx(want.backlash.sun_planet, rel=1e-12)
    assert got.backlash.planet_ring == pytest.approx(want.backlash.planet_ring, rel=1e-12)
    for k in ("sun_planet", "planet_ring"):
        a, b = getattr(got, k), getattr(want, k)
        assert a.mean_n_per_m == pytest.approx(b.mean_n_per_m, rel=1e-12)
        assert np.allclose(a.amplitudes_n_per_m, b.amplitudes_n_per_m, rtol=1e-12)
    assert got.k_ref == want.k_ref
    assert got == want  # the same frozen dataclass, field by field


def test_wear_message_carries_the_flank_coupling():
    """The same for the per-flank coupling (wear_coupling 'flanks'): the message's per-flank
    series give sim_core's dynamics_at_wear(coupling='flanks') field by field; a message
    without them is refused with the parameter named."""
    from sim_core.dynamics.coupling import dynamics_at_wear
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.mesh.excitation import planetary_excitation
    from sim_core.mesh.wear import advance_wear, initial_wear_state
    from wear_reducer.messages.convert import wear_state_to_msg
    from wear_reducer.messages.fields import wear_state_fields
    from wear_reducer.sim_node import dynamics_from_wear_message
    from wear_reducer.wear_node import mesh_wear_fields

    dyn = ReducerDynamics()
    ws = advance_wear(dyn.pset, initial_wear_state(dyn.pset), 1e12, n_blocks=4)
    meshes = mesh_wear_fields(dyn.pset, ws, 10)  # what wear_node publishes, flank series included
    d = wear_state_fields(wear_state_to_msg(1.0, ws.mesh_cycles, meshes))
    healthy = planetary_excitation(dyn.pset, None, 10)
    means = {k: healthy[k].mean_n_per_m for k in ("sun_planet", "planet_ring")}
    got = dynamics_from_wear_message(dyn, d, means, "flanks")
    want = dynamics_at_wear(dyn, ws, coupling="flanks")
    assert got.flanks is not None and got.flanks.sun_planet.drive_error.mean_m > 1e-6
    assert got == want
    for m in meshes:
        m["flanks"] = None
    bare = wear_state_fields(wear_state_to_msg(1.0, ws.mesh_cycles, meshes))
    assert bare["meshes"][("sun_planet", -1)]["flanks"] is None
    with pytest.raises(ValueError, match="flank_series"):
        dynamics_from_wear_message(dyn, bare, means, "flanks")


def test_mean_mesh_force_equals_static_load_share(ros):
    """At a stable period-1 point (Omega_m = 0.9) the mean dynamic sun-planet force over whole
    periods equals sim_core's static load share T_m / (N R_s) within 0.5 %."""
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.mesh.wear import nominal_mesh_load
    from wear_reducer.messages.fields import forces_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import MeshForces

    ctx, add = ros
    import rclpy

    got = []
    sub_node = add(rclpy.create_node("probe", context=ctx))
    sub_node.create_subscription(MeshForces, "/reducer/mesh_forces", lambda m: got.append(forces_fields(m)),
                                 qos_profile("reliable", 1000))
    # exactly 20 samples per period (decimation 10 at 200 steps/period) so that a whole number of periods is averaged
    from sim_node_helpers import rate_for
    sim = add(__import__("wear_reducer.sim_node", fromlist=["SimNode"]).SimNode(
        {"omega_m": 0.9, "publish_rate_hz": rate_for(0.9, 20), "poincare_every": 0, "duration_s": 0.2},
        context=ctx))
    until(lambda: sim.finished.is_set(), 60, "sim_node to finish 0.2 s")
    until(lambda: sum(len(g["time"]) for g in got) >= sim.samples_published, 20, "all force samples")
    t = np.concatenate([g["time"] for g in got])
    F = np.concatenate([g["sun_planet_force"] for g in got])
    assert np.all(np.diff(t) > 0)
    T = 1.0 / sim.mesh_frequency_hz
    last = F[t >= 0.1][: int((0.1 // T) * 20)]  # whole periods after the transient
    static = nominal_mesh_load(ReducerDynamics().pset, 1000.0 / 3.0)
    assert static == pytest.approx(1970.7, rel=1e-3)
    assert last.mean() == pytest.approx(static, rel=5e-3)


def test_wear_grows_stiffness_falls_backlash_grows_and_reaches_sim_when_due(ros):
    """Wear blocks of P periods: wear_node answers each WearLoad with the state of that
    block; sim_node applies the state of block b at period (b + 2) P exactly (lag 1)."""
    import rclpy

    from wear_reducer.messages.fields import wear_state_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.sim_node import SimNode
    from wear_reducer.wear_node import WearNode
    from wear_reducer_interfaces.msg import WearState

    ctx, add = ros
    states = []
    P = 200
    add(WearNode({"wear_acceleration": 1e8, "max_cycles": 2e12, "ready_subscribers": 1}, context=ctx))
    sim = add(SimNode({"omega_m": 0.251, "publish_rate_hz": 5000.0, "poincare_every": 0, "wear_block_periods": P,
                       "wait_for": "wear_node", "duration_s": 7 * P / 1630.0}, context=ctx))
    probe = add(rclpy.create_node("probe_wear", context=ctx))
    probe.create_subscription(WearState, "/reducer/wear_state", lambda m: states.append(wear_state_fields(m)),
                              qos_profile("latched", 16))
    until(lambda: sim.finished.is_set(), 120, "sim_node to finish")
    until(lambda: len(states) >= 1 + sim.wear_blocks, 30, "a wear state per block")
    blocks = [s["block_index"] for s in states]
    assert blocks == list(range(-1, len(blocks) - 1))
    cyc = [s["mesh_cycles"] for s in states]
    assert cyc == [pytest.approx(b * P * 1e8) for b in range(len(cyc))]
    sp = [s["meshes"][("sun_planet", -1)] for s in states]
    assert all(b["driver_wear_max"] >= a["driver_wear_max"] for a, b in zip(sp, sp[1:]))
    assert all(b["backlash"] >= a["backlash"] for a, b in zip(sp, sp[1:]))
    assert all(b["mean_stiffness"] <= a["mean_stiffness"] for a, b in zip(sp, sp[1:]))
    assert sp[-1]["backlash"] > sp[0]["backlash"] and sp[-1]["mean_stiffness"] < sp[0]["mean_stiffness"]
    assert states[0]["mesh_cycles"] == 0.0 and sp[0]["backlash"] == pytest.approx(5e-6)
    # applied at the simulated time it is due, not when it arrived
    assert sim.wear_log == [((b + 2) * P, b) for b in range(len(sim.wear_log))]
    assert len(sim.wear_log) >= 4
    assert sim.stepper.dyn.backlash.sun_planet == pytest.approx(
        1.0 + states[1 + sim.wear_log[-1][1]]["meshes"][("sun_planet", -1)]["gap_mean"] / 5e-6, rel=1e-12)


@pytest.mark.parametrize("name", ["period-1", "chaotic"])
def test_live_verdict_against_ground_truth(ros, name):
    """The node's published class at reference points (tests/fixtures/operating_points.json, ground
    truth from the model integrated separately): every estimate after the transient agrees, and
    each carries its evidence (interval, both estimators, the 0-1 test, the Poincare points used).
    The full agreement statistics run without ROS in tests/unit/test_live_verdict.py."""
    import json
    from pathlib import Path

    from wear_reducer.analysis_node import AnalysisNode
    from wear_reducer.sim_node import SimNode

    point = {p["name"]: p for p in json.loads(
        (Path(__file__).parents[1] / "fixtures" / "operating_points.json").read_text())["points"]}[name]
    ctx, add = ros
    from sim_node_helpers import rate_for

    omega = point["omega_m"]
    an = add(AnalysisNode({"window_periods": 500, "estimate_every_periods": 500, "units": "1/T_ex"}, context=ctx))
    sub_msgs = []
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import LyapunovEstimate

    an.create_subscription(LyapunovEstimate, "/reducer/lyapunov", sub_msgs.append, qos_profile("reliable", 100))
    # decimation 13 of 200 steps: ~15 samples per period, not commensurate with the period
    add(SimNode({"omega_m": omega, "publish_rate_hz": rate_for(omega, 200 / 13), "poincare_every": 1}, context=ctx))
    until(lambda: an.estimates >= 8, 180, "8 estimates")
    got = list(an.history)[2:8]  # after 1000 periods (the points' transients are 121 and 250 periods)
    truth = (point["motion"], point["period"] if point["motion"] == "periodic" else 0)
    assert all((g["motion"], g["period"]) == truth for g in got), [(g["motion"], g["label"], g["reason"]) for g in got]
    until(lambda: len(sub_msgs) >= 8, 10, "the published estimates")
    m = sub_msgs[5]
    assert m.method == "rosenstein+kantz" and m.poincare_points == 500
    if point["motion"] == "chaotic":
        # a chaotic window alone reads "unknown" about once in 12 (estimators over 25 % apart: 440 of 480
        # windows alone chaotic over 24 trajectories, bench/chaotic_window_spread.py, docs/analysis.md):
        # of the 6, at least 3 alone (P(fewer) = 6e-4 at 0.917 each); the evidence of the first is checked
        alone = [q for q in sub_msgs[2:8] if q.verdict == "chaotic"]
        assert len(alone) >= 3, [(q.verdict, q.reason) for q in sub_msgs[2:8]]
        m = alone[0]
        assert m.value_low <= m.value <= m.value_high
        assert m.zero_one_k > 0.5 and m.estimators_agree and m.value_low > 0.01
        assert m.motion_class == LyapunovEstimate.MOTION_CHAOTIC
    else:
        assert m.verdict == "period-1" and m.period == 1 and m.motion_class == LyapunovEstimate.MOTION_PERIODIC
        assert m.poincare_spread < 1e-3
        # a periodic window publishes no positive exponent: its contraction rate, or none (issue #20, item 7)
        assert (math.isnan(m.value) or m.value < 0) and math.isnan(m.value_low) and "periodic" in m.reason


def test_bad_parameter_rejected_with_reason_old_value_kept(ros):
    from rclpy.parameter import Parameter

    from wear_reducer.sim_node import SimNode

    ctx, add = ros
    sim = add(SimNode({"poincare_every": 0}, context=ctx))
    for name, bad, word in (("omega_m", 25.0, "omega_m"), ("damping_ratio", -0.1, "damping_ratio"),
                            ("publish_rate_hz", 1e7, "publish_rate_hz"), ("steps_per_period", 100, "read-only")):
        r = sim.set_parameters([Parameter(name, value=bad)])[0]
        assert not r.successful and word in r.reason, r.reason
    assert sim.get_parameter("omega_m").value == 0.251
    assert sim.get_parameter("damping_ratio").value == 0.05
    r = sim.set_parameters([Parameter("omega_m", value=0.3)])[0]
    assert r.successful
    until(lambda: sim.stepper.op.omega_m == 0.3, 20, "the new operating point at a period boundary")
    assert sim.status == "running" and sim.error is None


def test_divergence_reports_error_and_stops(ros):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.sim_node import SimNode
    from wear_reducer_interfaces.msg import ReducerState

    ctx, add = ros
    diags, states = [], []
    probe = add(rclpy.create_node("probe_div", context=ctx))
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, qos_profile("reliable", 100))
    probe.create_subscription(ReducerState, "/reducer/state", states.append, qos_profile("reliable", 100))
    time.sleep(0.5)
    # a bound below the static mesh deflection (x_sp = 2.03): the first period check fails
    sim = add(SimNode({"divergence_bound": 1.5, "diagnostics_period_s": 0.2}, context=ctx))
    until(lambda: any(s.level == DiagnosticStatus.ERROR for d in diags for s in d.status), 30, "an ERROR diagnostic")
    assert sim.status == "diverged" and "diverged" in sim.error
    assert states == [] and sim.samples_published == 0
    t = sim.stepper.time_s
    time.sleep(0.3)
    assert sim.stepper.time_s == t


def test_drive_line_node_carries_the_load_and_stops_at_its_deflection_bound(ros):
    """sim_node with drive_line:=vehicle at a steady point: the mean sun-planet force over whole
    periods is the static load share T_m / (N R_s) (the tyre carries i T_m) within 0.5 %; with a
    deflection_limit the imposed error's vibration exceeds, the run stops with the reason and
    the offending chunk is published."""
    from sim_node_helpers import rate_for

    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.mesh.wear import nominal_mesh_load
    from wear_reducer.messages.fields import forces_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import MeshForces

    ctx, add = ros
    import rclpy

    SimNode = __import__("wear_reducer.sim_node", fromlist=["SimNode"]).SimNode
    got = []
    probe = add(rclpy.create_node("probe_dl", context=ctx))
    probe.create_subscription(MeshForces, "/reducer/mesh_forces", lambda m: got.append(forces_fields(m)),
                              qos_profile("reliable", 1000))
    sim = add(SimNode({"omega_m": 0.9, "publish_rate_hz": rate_for(0.9, 20), "poincare_every": 0, "duration_s": 0.2,
                       "drive_line": "vehicle"}, context=ctx))
    until(lambda: sim.finished.is_set(), 60, "sim_node to finish 0.2 s")
    until(lambda: sum(len(g["time"]) for g in got) >= sim.samples_published, 20, "all force samples")
    assert sim.stepper.model == "driveline" and sim.stepper.y.shape == (15,)
    t = np.concatenate([g["time"] for g in got])
    F = np.concatenate([g["sun_planet_force"] for g in got])
    T = 1.0 / sim.mesh_frequency_hz
    last = F[t >= 0.1][: int((0.1 // T) * 20)]
    assert last.mean() == pytest.approx(nominal_mesh_load(ReducerDynamics().pset, 1000.0 / 3.0), rel=5e-3)

    bounded = add(SimNode({"omega_m": 0.19, "motor_torque_nm": 20.0, "wheel_torque_nm": 60.0, "poincare_every": 0,
                           "publish_rate_hz": rate_for(0.19, 10), "duration_s": 2.0, "drive_line": "vehicle",
                           "deflection_limit": 1.5}, node_name="sim_bounded", context=ctx))
    until(lambda: bounded.status == "diverged", 60, "the deflection bound to stop the run")
    assert "deflection bound" in bounded.error and "deflection_limit = 1.5" in bounded.error
    assert bounded.stepper.time_s < 2.0 and bounded.published["/reducer/state"] >= 1


def test_housing_filter_cutoff_above_nyquist_fails_the_configure_naming_it(ros):
    from rclpy.lifecycle import TransitionCallbackReturn

    from wear_reducer.sim_node import SimNode

    ctx, add = ros
    sim = add(SimNode({"autostart": False, "poincare_every": 0, "sensor_rate_hz": 10000.0, "housing_sensor": True,
                       "housing_anti_alias_hz": 6000.0}, context=ctx))
    assert sim.trigger_configure() != TransitionCallbackReturn.SUCCESS
    assert "housing_anti_alias_hz = 6000 is invalid: allowed below half of sensor_rate_hz, 5000 Hz" in \
        sim.transition_error, sim.transition_error
