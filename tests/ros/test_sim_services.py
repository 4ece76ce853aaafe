"""sim_node's services ~/pause, ~/reset and ~/step, in this process (own domain).

The nodes spin as in a node process (a SingleThreadedExecutor, ``spin_once`` at a time,
wear_reducer.framework.runtime) and, for the step across wear blocks, also on the
MultiThreadedExecutor of test_nodes_inprocess.py: ~/step waits for the integration
thread, which waits for wear_node's WearState, which the same executor delivers (no
deadlock either way).  Verdicts are conditions on the data; deadlines only fail a hang.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from sim_node_helpers import InProcessRos, until


@pytest.fixture(params=["single", "multi"])
def ros(request, ros_domain):
    r = InProcessRos(request.param)
    yield r.ctx, r.add
    r.close()




class Probe:
    """Service clients of sim_node and a /clock subscriber."""

    def __init__(self, ctx, add):
        import rclpy
        from rosgraph_msgs.msg import Clock
        from std_srvs.srv import SetBool, Trigger

        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.srv import Step

        self.node = add(rclpy.create_node("probe", context=ctx))
        self.clock: list[float] = []
        self.node.create_subscription(Clock, "/clock", lambda m: self.clock.append(m.clock.sec + 1e-9 * m.clock.nanosec),
                                      qos_profile("reliable", 1000))
        self.pause_cli = self.node.create_client(SetBool, "/sim_node/pause")
        self.reset_cli = self.node.create_client(Trigger, "/sim_node/reset")
        self.step_cli = self.node.create_client(Step, "/sim_node/step")
        self.SetBool, self.Trigger, self.Step = SetBool, Trigger, Step

    def _call(self, cli, req, timeout=60.0):
        assert cli.wait_for_service(timeout_sec=20), f"service {cli.srv_name} not available"
        fut = cli.call_async(req)
        until(fut.done, timeout, f"the answer of {cli.srv_name}")
        return fut.result()

    def pause(self, on: bool):
        return self._call(self.pause_cli, self.SetBool.Request(data=on))

    def reset(self):
        return self._call(self.reset_cli, self.Trigger.Request())

    def step(self, n: int, timeout=60.0):
        return self._call(self.step_cli, self.Step.Request(periods=n), timeout)


def _sim(ctx, **over):
    from sim_node_helpers import rate_for

    from wear_reducer.sim_node import SimNode

    cfg = {"omega_m": 0.9, "publish_rate_hz": rate_for(0.9, 20), "poincare_every": 1, "chunk_periods": 16}
    cfg.update(over)
    return SimNode(cfg, context=ctx)


def _quiesce(probe, sim):
    """Pause and let what is in flight arrive, so that nothing is delivered during teardown."""
    assert probe.pause(True).success
    until(lambda: sim.status == "paused", 10, "the integration to hold")
    until(lambda: len(probe.clock) == sim.published["/clock"], 10, "the /clock messages in flight")


def _param(node, name):
    return node.get_parameter(name).value


def test_pause_service_is_the_paused_parameter(ros):
    from rclpy.parameter import Parameter

    ctx, add = ros
    probe = Probe(ctx, add)
    sim = add(_sim(ctx))
    until(lambda: sim.stepper.periods_total >= 32 and probe.clock, 60, "the run to start")
    r = probe.pause(True)
    assert r.success, r.message
    assert _param(sim, "paused") is True
    until(lambda: sim.status == "paused", 10, "the integration to hold")
    p, t = sim.stepper.periods_total, sim.stepper.time_s
    until(lambda: len(probe.clock) == sim.published["/clock"], 10, "the /clock messages in flight")
    n_clock = len(probe.clock)
    time.sleep(0.5)
    assert (sim.stepper.periods_total, sim.stepper.time_s) == (p, t)
    assert len(probe.clock) == n_clock and probe.clock[-1] == pytest.approx(t, abs=1e-9)
    # the parameter resumes it, the service shows in the parameter
    assert sim.set_parameters([Parameter("paused", value=False)])[0].successful
    until(lambda: sim.stepper.periods_total > p, 20, "the run to go on")
    assert sim.set_parameters([Parameter("paused", value=True)])[0].successful
    until(lambda: sim.status == "paused", 10, "the integration to hold")
    assert probe.pause(False).success and _param(sim, "paused") is False
    p = sim.stepper.periods_total
    until(lambda: sim.stepper.periods_total > p, 20, "the run to go on after ~/pause false")
    assert np.all(np.diff(probe.clock) > 0)
    _quiesce(probe, sim)


def test_step_refused_while_running(ros):
    ctx, add = ros
    probe = Probe(ctx, add)
    sim = add(_sim(ctx))
    until(lambda: sim.stepper.periods_total >= 16, 60, "the run to start")
    r = probe.step(3)
    assert not r.success and "only while paused" in r.message
    assert r.state.num_samples == 0
    assert probe.pause(True).success
    r = probe.step(0)
    assert not r.success and "at least 1" in r.message


def test_step_while_paused_advances_exactly_n_periods_across_wear_blocks(ros):
    """Paused from the start, with the wear handshake (blocks of 50 periods, lag 0: the
    integration waits for each block's WearState right after its WearLoad): steps of 7 and
    120 periods end exactly at period 7 and 127; the second crosses the block boundaries at
    50 and 100, where it waits for the WearState of blocks 0 and 1 and applies them."""
    from wear_reducer.messages.fields import state_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.wear_node import WearNode
    from wear_reducer_interfaces.msg import PoincareBatch

    ctx, add = ros
    probe = Probe(ctx, add)
    pts: list[int] = []
    probe.node.create_subscription(
        PoincareBatch, "/reducer/poincare",
        lambda m: pts.extend(range(m.first_period_index, m.first_period_index + m.states.num_samples)),
        qos_profile("reliable", 1000))
    add(WearNode({"wear_acceleration": 1e8, "ready_subscribers": 1}, context=ctx))
    sim = add(_sim(ctx, paused=True, wear_block_periods=50, wear_lag_blocks=0,
                   wait_for="wear_node"))
    until(lambda: sim.status == "paused", 60, "sim_node to start paused")
    assert sim.stepper.periods_total == 0
    r = probe.step(7)
    assert r.success, r.message
    T = 1.0 / sim.mesh_frequency_hz
    assert r.period_index == 7 and sim.stepper.periods_total == 7
    assert r.sim_time == pytest.approx(7 * T, rel=1e-12)
    s = state_fields(r.state)
    assert r.state.num_samples == 1 and s["time"][0] == pytest.approx(r.sim_time, abs=1e-9)
    assert np.all(np.isfinite(s["sun_planet_displacement"])) and s["sun_planet_displacement"].shape == (1, 3)
    r = probe.step(120)
    assert r.success, r.message
    assert r.period_index == 127 and sim.stepper.periods_total == 127
    assert r.sim_time == pytest.approx(127 * T, rel=1e-12)
    assert sim.wear_log == [(50, 0), (100, 1)]
    assert sim.wear_blocks == 2
    until(lambda: len(pts) >= 127, 10, "the Poincare points of the steps")
    assert pts == list(range(1, 128))
    time.sleep(0.3)
    assert sim.stepper.periods_total == 127 and sim.status == "paused" and _param(sim, "paused") is True


def _equilibrium_state(sim, dyn, op):
    from sim_core.dynamics.models.equilibrium import static_equilibrium
    from sim_core.dynamics.stepper import state_samples_now

    return state_samples_now(sim.stepper, static_equilibrium(dyn, op))


def test_reset_returns_to_static_equilibrium_time_goes_on(ros):
    from sim_core.dynamics.params import OperatingPoint
    from sim_core.dynamics.stepper import state_samples_now
    from wear_reducer.framework.gear_set import base_dynamics

    ctx, add = ros
    probe = Probe(ctx, add)
    sim = add(_sim(ctx))
    until(lambda: sim.stepper.periods_total >= 200, 60, "the run to leave the equilibrium")
    assert probe.pause(True).success
    until(lambda: sim.status == "paused", 10, "the integration to hold")
    p, t = sim.stepper.periods_total, sim.stepper.time_s
    healthy = base_dynamics(sim._cfg)
    op = OperatingPoint(0.9, sim._cfg["motor_torque_nm"], sim._cfg["wheel_torque_nm"])
    want = _equilibrium_state(sim, healthy, op)
    assert np.any(state_samples_now(sim.stepper).sun_planet_m_s != 0)  # off the equilibrium (on its orbit)
    r = probe.reset()
    assert r.success and "static equilibrium" in r.message, r.message
    got = state_samples_now(sim.stepper)
    for f in ("sun_planet_m", "sun_planet_m_s", "planet_ring_m", "planet_ring_m_s", "shaft_rad", "shaft_rad_s"):
        assert np.allclose(getattr(got, f), getattr(want, f), rtol=1e-12, atol=0), f
    assert np.all(got.sun_planet_m_s == 0)
    assert (sim.stepper.periods_total, sim.stepper.time_s) == (p, t)  # time does not go back
    r = probe.step(5)
    assert r.success and r.period_index == p + 5 and r.sim_time > t
    # a reset while running: applied at a chunk boundary, time keeps increasing
    assert probe.pause(False).success
    n0 = len(probe.clock)
    assert probe.reset().success
    until(lambda: len(probe.clock) > n0 + 3, 20, "the run to go on after the reset")
    _quiesce(probe, sim)
    assert np.all(np.diff(probe.clock) > 0) and sim.resets == 2


def _wear_message():
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.mesh.wear import advance_wear, initial_wear_state
    from wear_reducer.messages.convert import wear_state_to_msg
    from wear_reducer.wear_node import mesh_wear_fields

    dyn = ReducerDynamics()
    ws = advance_wear(dyn.pset, initial_wear_state(dyn.pset), 1e12, n_blocks=4)
    return wear_state_to_msg(0.0, ws.mesh_cycles, mesh_wear_fields(dyn.pset, ws, 10))


def test_reset_keeps_or_resets_wear_per_parameter(ros):
    from rclpy.parameter import Parameter

    from sim_core.dynamics.models.equilibrium import static_equilibrium
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import WearState

    ctx, add = ros
    probe = Probe(ctx, add)
    pub = probe.node.create_publisher(WearState, "/reducer/wear_state", qos_profile("latched", 100))
    sim = add(_sim(ctx, paused=True))
    assert _param(sim, "reset_keeps_wear") is True
    until(lambda: sim.status == "paused", 60, "sim_node to start paused")
    pub.publish(_wear_message())
    until(lambda: sim._wear_live is not None, 20, "the WearState at sim_node")
    assert probe.step(2).success  # applied at the next chunk boundary
    worn = sim.stepper.dyn
    assert worn.backlash.sun_planet > 1.0 + 1e-6 and sim.wear_applied == 1
    assert probe.step(3).success
    r = probe.reset()
    assert r.success and "wear kept" in r.message, r.message
    assert sim.stepper.dyn.backlash.sun_planet == worn.backlash.sun_planet
    assert np.array_equal(sim.stepper.y, static_equilibrium(sim.stepper.dyn, sim.stepper.op))
    assert sim.set_parameters([Parameter("reset_keeps_wear", value=False)])[0].successful
    r = probe.reset()
    assert r.success and "healthy" in r.message, r.message
    assert sim.stepper.dyn.backlash.sun_planet == pytest.approx(1.0, abs=1e-15)
    assert sim.stepper.dyn.sun_planet.mean_n_per_m > worn.sun_planet.mean_n_per_m
    assert np.array_equal(sim.stepper.y, static_equilibrium(sim.stepper.dyn, sim.stepper.op))
    assert sim.stepper.periods_total == 5


def test_step_refused_after_divergence_reset_clears_it(ros):
    """A bound below the static deflection: the first chunk diverges.  ~/step is refused
    with the reason; ~/reset clears the error and integration starts again (and, with this
    bound, diverges again at once)."""
    ctx, add = ros
    probe = Probe(ctx, add)
    sim = add(_sim(ctx, divergence_bound=1.5))
    until(lambda: sim.error is not None, 30, "the divergence")
    assert probe.pause(True).success
    r = probe.step(1)
    assert not r.success and "integration stopped" in r.message and "~/reset" in r.message
    r = probe.reset()
    assert r.success and "cleared: divergence" in r.message, r.message
    assert probe.pause(False).success
    until(lambda: sim.error is not None, 30, "the next divergence")
    assert sim.resets == 1 and sim.samples_published == 0
