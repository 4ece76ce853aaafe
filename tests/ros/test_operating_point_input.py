"""sim_node following a time-varying operating point (issue #14, item 1): OperatingPoint
samples on reducer/operating_point, in-process nodes.

Physics and time checked: the published motor speed follows the samples' schedule, the mean
sun-planet force at constant speed and torque is T_m / (N r_b), a standstill keeps time
going with the phase frozen, the run ends at the last sample, and the recording is the same
whether the samples come all at once or a little ahead of /clock (the schedule is used only
where it is final).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from sim_node_helpers import InProcessRos, until

SCHEDULE_T = (0.0, 0.15, 0.3, 0.6, 0.9, 1.2, 1.45, 1.55, 1.75)  # s
# Omega_m: standstill, launch, cruise, accelerate, cruise, brake to a stop (regeneration), stand, drive off
SCHEDULE_OM = (0.0, 0.0, 0.25, 0.25, 0.32, 0.32, 0.0, 0.0, 0.1)
SCHEDULE_TQ = (120.0, 120.0, 200.0, 200.0, 200.0, 200.0, -80.0, 0.0, 100.0)  # N m


def _run(lookahead_s: float):
    """sim_node with operating_point_input and a feeder publishing the schedule's samples as
    far as lookahead_s ahead of /clock; returns (ReducerState dicts, MeshForces dicts, sim)."""
    r = InProcessRos()  # each run its own context: no latched samples or probes cross between runs
    try:
        return _feed_and_follow(r, lookahead_s)
    finally:
        r.close()


def _feed_and_follow(r: InProcessRos, lookahead_s: float):
    import rclpy
    from rosgraph_msgs.msg import Clock

    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales
    from wear_reducer.messages.convert import operating_point_to_msg
    from wear_reducer.messages.fields import forces_fields, stamp_seconds, state_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.sim_node import SimNode
    from wear_reducer_interfaces.msg import MeshForces, OperatingPoint, ReducerState

    ctx, add = r.ctx, r.add
    w_per_om = scales(ReducerDynamics()).sun_speed_rad_s(1.0)
    states, forces = [], []
    feeder = add(rclpy.create_node("feeder", context=ctx))
    pub = feeder.create_publisher(OperatingPoint, "/reducer/operating_point", qos_profile("latched", 1000))
    sent = [0]
    lock = threading.Lock()

    def feed(now: float) -> None:
        with lock:
            while sent[0] < len(SCHEDULE_T) and SCHEDULE_T[sent[0]] <= now + lookahead_s:
                i = sent[0]
                pub.publish(operating_point_to_msg(SCHEDULE_T[i], SCHEDULE_OM[i] * w_per_om, SCHEDULE_TQ[i],
                                                   last=i == len(SCHEDULE_T) - 1))
                sent[0] += 1

    feeder.create_subscription(Clock, "/clock", lambda m: feed(stamp_seconds(m.clock)), qos_profile("reliable", 10))
    probe = add(rclpy.create_node("probe", context=ctx))
    probe.create_subscription(ReducerState, "/reducer/state", lambda m: states.append(state_fields(m)),
                              qos_profile("reliable", 10000))
    probe.create_subscription(MeshForces, "/reducer/mesh_forces", lambda m: forces.append(forces_fields(m)),
                              qos_profile("reliable", 10000))
    feed(0.0)
    sim = add(SimNode({"operating_point_input": True, "omega_m": 0.25, "publish_rate_hz": 5000.0,
                       "poincare_every": 0, "chunk_periods": 40, "te_amplitude": 0.0}, context=ctx))
    until(lambda: sim.finished.is_set() or sim.error, 120, "sim_node to follow the schedule to its end")
    assert sim.error is None, sim.error
    until(lambda: sum(len(s["time"]) for s in states) >= sim.samples_published, 20, "all state samples")
    until(lambda: sum(len(f["time"]) for f in forces) >= sim.samples_published, 20, "all force samples")
    return states, forces, sim


def test_follows_the_schedule_through_standstill_launch_and_acceleration(ros_domain):
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales
    from sim_core.dynamics.schedule import OperatingSchedule

    states, forces, sim = _run(1e6)
    s = scales(ReducerDynamics())
    w = tuple(om * s.sun_speed_rad_s(1.0) for om in SCHEDULE_OM)
    sch = OperatingSchedule(SCHEDULE_T, w, SCHEDULE_TQ)
    t = np.concatenate([x["time"] for x in states])
    assert np.all(np.diff(t) > 0)  # one time line through standstill and motion
    assert t[-1] == pytest.approx(SCHEDULE_T[-1], abs=0.02)  # ended at the last sample
    assert sim.input_received == len(SCHEDULE_T) and sim.input_buffer.dropped == 0
    # a chunk's messages carry its last period's speed: the schedule's speed at the chunk's end
    # (the messages of one chunk share it; its last message ends where the chunk ends)
    ends = [i for i in range(len(states)) if i + 1 == len(states) or states[i + 1]["motor_speed"]
            != states[i]["motor_speed"]]
    for i in ends:
        x = states[i]
        t1 = x["time"][-1]
        if x["motor_speed"] > 0:  # the last period's mean speed: within the schedule's speeds around it
            length = 2 * np.pi / (x["motor_speed"] / s.sun_speed_rad_s(1.0) * s.omega_d)  # that period's length
            around = sch.motor_speed(np.linspace(t1 - length, t1 + length, 201))  # the last sample is in the period
            assert around.min() * (1 - 1e-9) <= x["motor_speed"] <= around.max() * (1 + 1e-9), t1
        else:  # standstill: no speed, the phase frozen
            assert float(sch.motor_speed(t1)) < 0.01 * max(w)
    assert any(x["motor_speed"] == 0.0 for x in states) and max(x["motor_speed"] for x in states) > 0.3 * max(w)
    assert any(x["motor_speed"] == 0.0 for x in states if 1.45 < x["time"][-1] < 1.55)  # stopped again
    assert states[-1]["motor_speed"] > 0  # and driven off
    # the mesh carries the torque at constant speed and torque (cruise at 0.32, after 1.0 s)
    tf = np.concatenate([f["time"] for f in forces])
    F = np.concatenate([f["sun_planet_force"] for f in forces])[:, 0]
    cruise = F[(tf > 1.0) & (tf < 1.15)]
    assert cruise.mean() == pytest.approx(200.0 / (3 * s.R_s), rel=0.01)
    still = F[tf < 0.12]  # standstill under 120 N m: the static load, settled
    assert still[still.size // 2:].mean() == pytest.approx(120.0 / (3 * s.R_s), rel=0.01)


def test_same_recording_whether_the_samples_come_early_or_just_in_time(ros_domain):
    """Samples all at once against samples 1.0 s ahead of /clock (two spacings and STOP_SEARCH_S; sim_node then
    waits for them): bit for bit the same states."""
    a_states, a_forces, _ = _run(1e6)
    b_states, b_forces, b = _run(1.0)
    assert b.wait_wall_s.get("operating point", 0.0) > 0  # it did wait for samples
    ta = np.concatenate([x["time"] for x in a_states])
    tb = np.concatenate([x["time"] for x in b_states])
    assert np.array_equal(ta, tb)
    xa = np.concatenate([x["sun_planet_displacement"] for x in a_states])
    xb = np.concatenate([x["sun_planet_displacement"] for x in b_states])
    assert np.array_equal(xa, xb)
