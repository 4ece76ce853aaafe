"""Who may write the twin's inputs, and what even a trusted writer may say (issue #24 items
1-3): the seal on the bytes (wear_reducer.messages.seal), the WearState checks (wear_reducer.
wear_checks), sim_node's operating-point bounds and its stall bound, in-process.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_node_helpers import InProcessRos, until


def _state_msg(n=100):
    from wear_reducer.messages.convert import reducer_state_to_msg

    t = np.arange(n) * 1e-4
    a = np.random.default_rng(0).random((n, 3))
    return reducer_state_to_msg(t, a, a, a, a, a[:, :2].repeat(2, axis=1), a[:, :2].repeat(2, axis=1),
                                ["motor", "sun", "carrier", "wheel"], 10.0, 100.0)


def test_a_seal_binds_content_topic_and_key(ros_domain):
    from wear_reducer.messages.convert import operating_point_to_msg
    from wear_reducer.messages.seal import Seal, new_key

    s, other = Seal(new_key()), Seal(new_key())
    for msg, topic in ((_state_msg(), "/reducer/state"), (operating_point_to_msg(1.0, 2.0, 3.0), "/reducer/operating_point")):
        b = s.seal(msg, topic)
        assert s.check_raw(b, topic) == ""
        assert s.check_raw(b + b"\0\0\0", topic) == ""  # the middleware's zero padding (85 bytes sent, 88 taken)
        assert s.check_raw(b, "/reducer/poincare") == "wrong seal"  # not movable to another topic
        assert other.check_raw(b, topic) == "wrong seal"  # another run's key
        for i in (0, 10, 60, len(b) - 1):  # any byte changed, the stamp and the tag's own included
            t = bytearray(b)
            t[i] ^= 0x01
            assert s.check_raw(bytes(t), topic) != "", i
    from rclpy.serialization import serialize_message

    assert s.check_raw(serialize_message(operating_point_to_msg(1.0, 2.0, 3.0)), "/reducer/operating_point") == \
        "not sealed"
    open_ = Seal(None)  # a node without a key passes everything
    assert not open_.enforced and open_.check_raw(b"junk", "/reducer/state") == ""
    with pytest.raises(ValueError, match="WEAR_REDUCER_RUN_KEY"):
        Seal("short")


def test_a_lifecycle_token_is_bound_to_node_transition_and_order():
    from wear_reducer.messages.seal import Seal, new_key

    s = Seal(new_key())
    tok = s.token("sim_node", 3, 100)
    assert s.check_token(tok, "sim_node", 3, 99) == ("", 100)
    assert s.check_token(tok, "sim_node", 3, 100)[0] == "a replayed request"
    assert s.check_token(tok, "wear_node", 3, 0)[0] == "wrong seal"
    assert s.check_token(tok, "sim_node", 4, 0)[0] == "wrong seal"
    assert s.check_token("", "sim_node", 3, 0)[0] == "not sealed"


def _wear(block, cycles=1e9, depth=1e-6, k=3e8, backlash=6e-6):
    w = {"driver_wear_mean": depth / 2, "driver_wear_max": depth, "driven_wear_mean": depth / 2,
         "driven_wear_max": depth, "coast_driver_wear_mean": 0.0, "coast_driver_wear_max": 0.0,
         "coast_driven_wear_mean": 0.0, "coast_driven_wear_max": 0.0, "gap_mean": depth, "backlash": backlash,
         "mean_stiffness": k, "harmonic_amplitude": np.array([1e7, 5e6]), "harmonic_phase": np.array([0.1, 0.2]),
         "flanks": None}
    return {"block_index": block, "mesh_cycles": cycles, "wear_acceleration": 1e6,
            "meshes": {("sun_planet", -1): dict(w), ("planet_ring", -1): dict(w)}}


def test_wear_states_are_checked_against_the_wear_nodes_sequence():
    from wear_reducer.sim.wear_checks import wear_state_problem

    kw = dict(module_m=2.5e-3, healthy_means={"sun_planet": 3.2e8, "planet_ring": 3.5e8})
    last = _wear(1, cycles=1e9, depth=1e-6)

    def why(d, **over):
        return wear_state_problem(d, **{"blocks_published": 5, "held": {}, "applied_through": 0, "last": last,
                                        **kw, **over})

    assert why(_wear(2, cycles=2e9, depth=2e-6)) == ""
    assert "no WearLoad" in why(_wear(100000))
    assert "a second WearState for block 2" == why(_wear(2), held={2: _wear(2)})
    assert "a second WearState for block 0" == why(_wear(0))  # applied already: a replay
    assert "mesh_cycles" in why(_wear(2, cycles=1e8, depth=2e-6))
    assert "wear does not heal" in why(_wear(2, cycles=2e9, depth=5e-7))
    assert "backlash" in why(_wear(2, cycles=2e9, depth=2e-6, backlash=1.0))  # the 1 m
    assert "mean_stiffness" in why(_wear(2, cycles=2e9, depth=2e-6, k=math.nan))  # the NaN
    assert "mean_stiffness" in why(_wear(2, cycles=2e9, depth=2e-6, k=1e12))
    bad = _wear(2, cycles=2e9, depth=2e-6)
    bad["meshes"][("sun_planet", -1)]["gap_mean"] = 1e-3
    assert "gap_mean" in why(bad)
    assert "block_index = -5" in why(_wear(-5))


def test_sim_node_takes_only_samples_within_its_bounds_and_never_waits_for_ever(ros_domain):
    """Open sim_node (no run key): the content checks alone.  Good samples to 0.6 s, then a
    speed far above the car's, a stamp 1e6 s ahead, a speed jump no tyre allows and a stale
    stamp, all rejected and counted; the run follows the good ones; with nothing more coming
    it ends "stalled" after stall_timeout_s of wall time, at ERROR, naming what it waited for."""
    import rclpy

    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales
    from wear_reducer.messages.convert import operating_point_to_msg
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.sim_node import SimNode
    from wear_reducer_interfaces.msg import OperatingPoint

    w1 = 0.25 * scales(ReducerDynamics()).sun_speed_rad_s(1.0)
    r = InProcessRos()
    try:
        feeder = r.add(rclpy.create_node("feeder", context=r.ctx))
        pub = feeder.create_publisher(OperatingPoint, "/reducer/operating_point", qos_profile("latched", 1000))
        good = [(t, w1, 150.0) for t in (0.0, 0.2, 0.4, 0.6)]
        bad = [(0.7, 1e9, 150.0), (1e6, w1, 150.0), (0.65, 1.8 * w1, 150.0), (0.5, w1, 150.0)]
        for t, w, q in good + bad:
            pub.publish(operating_point_to_msg(t, w, q))
        sim = r.add(SimNode({"operating_point_input": True, "omega_m": 0.25, "publish_rate_hz": 5000.0,
                             "poincare_every": 0, "chunk_periods": 40, "te_amplitude": 0.0, "stall_timeout_s": 2.0,
                             "operating_point_max_speed_rad_s": 2 * w1, "operating_point_max_accel_rad_s2": 1e3,
                             "operating_point_max_lookahead_s": 10.0}, context=r.ctx))
        until(lambda: sim.status == "stalled", 120, "sim_node to stall waiting for samples")
        level, msg, vals = sim.diagnostics_values()
        assert int.from_bytes(level, "little") if isinstance(level, bytes) else int(level) == 2
        assert "stalled: waiting for operating point samples" in msg and "stall_timeout_s = 2 s" in msg, msg
        assert sim.input_received == len(good)
        assert {x["writer"] for x in sim.rejected.as_list()} == {"/feeder"}  # named from the graph
        reasons = [x["reason"] for x in sim.rejected.as_list()]
        assert len(reasons) == len(bad) and sim.rejected.total == len(bad), reasons
        assert any(x.startswith("motor speed 1e+09") for x in reasons)
        assert any("ahead of the simulation" in x for x in reasons)
        assert any("motor acceleration" in x for x in reasons)
        assert any("not after the last sample" in x for x in reasons)
        assert 0.1 < sim.stepper.time_s <= 0.6  # followed the good samples as far as they are final
        assert vals["rejected"] == str(len(bad))
    finally:
        r.close()


def test_the_wear_nodes_own_states_pass_from_healthy_to_fully_worn():
    """The checks accept what wear_node really publishes (per-flank series included), in
    sequence, from healthy to the wear story's 2e12 cycles."""
    from sim_core.mesh.excitation import planetary_excitation
    from sim_core.mesh.wear import WearParams, advance_wear, initial_wear_state
    from wear_reducer.framework.gear_set import gear_set
    from wear_reducer.messages.convert import wear_state_to_msg
    from wear_reducer.messages.fields import wear_state_fields
    from wear_reducer.sim.wear_checks import wear_state_problem
    from wear_reducer.wear_node import mesh_wear_fields

    pset = gear_set()
    healthy = planetary_excitation(pset, None, 10)
    means = {k: healthy[k].mean_n_per_m for k in ("sun_planet", "planet_ring")}
    state, last = initial_wear_state(pset, 60), None
    for b, cycles in enumerate((1e10, 1e12 - 1e10, 1e12)):
        state = advance_wear(pset, state, cycles, WearParams())
        d = wear_state_fields(wear_state_to_msg(float(b), state.mesh_cycles, mesh_wear_fields(pset, state),
                                                  block_index=b))
        assert wear_state_problem(d, blocks_published=b + 1, held={}, applied_through=b - 1, last=last,
                                  module_m=pset.sun.module_m, healthy_means=means) == "", b
        # before sim_node's stream starts (no sequence yet) a running wear node's state is taken
        # for its content alone, whatever its block; after the start the sequence counts
        assert wear_state_problem(d, blocks_published=None, held={}, applied_through=-1, last=None,
                                  module_m=pset.sun.module_m, healthy_means=means) == "", b
        assert "no WearLoad" in wear_state_problem(d, blocks_published=b, held={}, applied_through=b - 1,
                                                   last=last, module_m=pset.sun.module_m, healthy_means=means)
        last = d
