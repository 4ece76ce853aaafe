"""The nodes as managed (lifecycle) nodes (wear_reducer.framework.managed, docs/twin.md "Managed nodes").

sim_node as a process with autostart:=false, driven over DDS from a client node through the
standard lifecycle services (lifecycle_msgs ~/change_state, ~/get_state): unconfigured it
has no publisher and publishes nothing; configured it has its publishers and still
publishes nothing; active it integrates; deactivated its simulated time holds (its
diagnostics say so) and activated again it goes on with no gap in the /reducer/state
times.  An invalid parameter fails the configure with a message naming it (the node stays
unconfigured, a corrected value then configures).  wear_node (in process): its latched
state is published on activation, not before, and WearLoads that arrive while it is
inactive are answered at the next activation.  The twin in both layouts reports a failed
configure with the node's reason and exits 2.  Every wait is for a condition on the data,
with a deadline only to fail instead of hang.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest
from lifecycle_helpers import Client
from sim_node_helpers import InProcessRos, rate_for, start_node, stop_node, until


@pytest.fixture
def client(ros_env):
    c = Client()
    yield c
    c.close()


def test_sim_node_driven_through_the_lifecycle_services(ros_env, client):
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock

    from wear_reducer.messages.fields import state_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import ReducerState

    states, clocks, diags = [], [], []
    with client._lock:
        n = client.node
        n.create_subscription(ReducerState, "/reducer/state", lambda m: states.append(state_fields(m)["time"]),
                              qos_profile("reliable", 1000))
        n.create_subscription(Clock, "/clock", clocks.append, qos_profile("reliable", 1000))
        n.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diags.append(
            {kv.key: kv.value for s in m.status for kv in s.values}), qos_profile("latched", 10))
    sim = start_node("sim_node", {"autostart": "false", "omega_m": 0.9, "publish_rate_hz": repr(rate_for(0.9, 20)),
                              "poincare_every": 0, "publish_forces": "false", "chunk_periods": 64,
                              "real_time_factor": 1.0, "diagnostics_period_s": 0.1}, ros_env)
    try:
        assert client.state("sim_node", sim) == "unconfigured"
        time.sleep(1.0)  # discovery has had time to match anything the node offered
        assert n.count_publishers("/reducer/state") == 0 and n.count_publishers("/clock") == 0
        assert states == [] and clocks == [] and diags == []

        assert client.change("sim_node", "configure", sim)
        assert client.state("sim_node", sim) == "inactive"
        until(lambda: n.count_publishers("/reducer/state") == 1, 20, "sim_node's state publisher once configured")
        until(lambda: diags and diags[-1].get("status") == "inactive", 20, "an 'inactive' diagnostic")
        assert states == [] and clocks == []  # configured, not active: nothing integrated or published

        assert client.change("sim_node", "activate", sim)
        until(lambda: len(states) >= 5, 30, "state messages once active")
        assert client.change("sim_node", "deactivate", sim)
        assert client.state("sim_node", sim) == "inactive"
        until(lambda: diags and diags[-1].get("status") == "inactive", 20, "an 'inactive' diagnostic")
        held = float(diags[-1]["sim_time_s"])
        time.sleep(0.6)  # several diagnostics periods; what was published before the hold has arrived
        k = len(states)
        assert diags[-1].get("status") == "inactive"
        assert float(diags[-1]["sim_time_s"]) == held, "simulated time moved while inactive"
        assert np.asarray(states[-1])[-1] <= held * (1 + 1e-8)  # nothing integrated past the hold (9 digits)
        time.sleep(0.4)
        assert len(states) == k  # nothing published while inactive

        assert client.change("sim_node", "activate", sim)
        until(lambda: len(states) >= k + 5, 30, "state messages after the re-activation")
        t = np.concatenate([np.asarray(s) for s in states])
        dt = np.diff(t)
        assert np.all(dt > 0) and t[0] < 2 * dt[0]  # from simulated time 0, increasing
        assert np.max(np.abs(dt - dt[0])) < 1e-6 * dt[0], "a gap in the recorded state times"
        assert t[-1] > held
        assert client.change("sim_node", "shutdown", sim)  # from active: the process ends by itself
        sim.wait(timeout=20)
    finally:
        rc, out = stop_node(sim)
    assert rc == 0, out
    assert "Traceback" not in out


def test_invalid_parameter_fails_configure_with_its_name(ros_env, client):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    # started alone with autostart (the default): exit 2 with the reason, as before
    p = subprocess.run([sys.executable, "-m", "wear_reducer.sim_node", "--ros-args", "-p", "omega_m:=25.0"],
                       env=ros_env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "omega_m" in p.stderr and "allowed a finite number in [0.001, 20]" in p.stderr, p.stderr

    sim = start_node("sim_node", {"autostart": "false", "omega_m": 25.0}, ros_env)
    try:
        assert not client.change("sim_node", "configure", sim)  # FAILURE, not a crash
        assert client.state("sim_node", sim) == "unconfigured"
        # unconfigured, the parameter can still be corrected; then the configure succeeds
        req = SetParameters.Request(parameters=[Parameter(name="omega_m", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=0.5))])
        assert client.call(SetParameters, "/sim_node/set_parameters", req, proc=sim).results[0].successful
        assert client.change("sim_node", "configure", sim)
        assert client.state("sim_node", sim) == "inactive"
    finally:
        rc, out = stop_node(sim)
    assert rc == 0, out
    line = next(x for x in out.splitlines() if "configure failed: " in x)
    assert "omega_m" in line and "allowed a finite number in [0.001, 20]" in line, out


@pytest.fixture
def ros(ros_domain):
    r = InProcessRos(threads=2)
    yield r.ctx, r.add
    r.close()


def test_wear_node_publishes_on_activation_and_holds_loads_while_inactive(ros):
    import rclpy
    from rclpy.lifecycle import TransitionCallbackReturn

    from wear_reducer.framework.managed import lifecycle_state
    from wear_reducer.messages.convert import wear_load_to_msg
    from wear_reducer.messages.fields import wear_state_fields
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer.wear_node import WearNode
    from wear_reducer_interfaces.msg import WearLoad, WearState

    ctx, add = ros
    got = []
    probe = add(rclpy.create_node("wear_probe", context=ctx))
    probe.create_subscription(WearState, "/reducer/wear_state", lambda m: got.append(wear_state_fields(m)),
                              qos_profile("latched", 16))  # latched: it would get a state published before
    loads = probe.create_publisher(WearLoad, "/reducer/wear_load", qos_profile("reliable", 1000))
    wear = add(WearNode({"autostart": False, "wear_acceleration": 1e8, "ready_subscribers": 0}, context=ctx))
    assert lifecycle_state(wear) == "unconfigured"
    assert wear.trigger_configure() == TransitionCallbackReturn.SUCCESS
    until(lambda: loads.get_subscription_count() == 1, 20, "wear_node's WearLoad subscription")
    until(lambda: probe.count_publishers("/reducer/wear_state") == 1, 20, "wear_node's state publisher")
    time.sleep(0.5)
    assert got == []  # configured: the latched state is not out yet
    assert wear.trigger_activate() == TransitionCallbackReturn.SUCCESS
    until(lambda: got, 20, "the initial state on activation")
    assert got[0]["block_index"] == -1 and got[0]["mesh_cycles"] == 0.0

    assert wear.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    loads.publish(wear_load_to_msg(0, 0.0, 0.5, 1000.0, 2000.0, 2000.0))
    until(lambda: wear._held, 20, "the WearLoad held while inactive")
    assert len(got) == 1 and wear.counts["/reducer/wear_load"] == 0  # not answered, not counted as taken
    assert wear.trigger_activate() == TransitionCallbackReturn.SUCCESS
    until(lambda: len(got) == 2, 20, "the held WearLoad answered on re-activation")
    assert got[1]["block_index"] == 0 and got[1]["mesh_cycles"] == pytest.approx(1000.0 * 1e8)
    assert wear.counts["/reducer/wear_load"] == 1
    time.sleep(0.3)
    assert len(got) == 2  # the initial state is not repeated by a re-activation


def test_twin_stops_when_a_node_is_cleaned_up_from_outside(ros_env, client, tmp_path):
    """The twin's manager follows its nodes' transition events: sim_node deactivated from
    outside holds the run, cleaned up (unconfigured) it ends the run, named (exit 1).  The
    twin's nodes take only requests sealed with the run key (wear_reducer.messages.seal): one without
    is refused and changes nothing; this test holds the key, as an operator's tool would."""
    from wear_reducer.messages.seal import ENV_KEY, Seal, new_key

    e = dict(ros_env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    e[ENV_KEY] = new_key()
    seal = Seal(e[ENV_KEY])
    p = subprocess.Popen([sys.executable, "-m", "wear_reducer.twin", "--scenario", "steady", "--sim-duration", "60",
                          "--real-time-factor", "1.0", "--no-progress", "--no-report", "--no-record", "--logs",
                          str(tmp_path), "--run-name", "r"], env=e, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        t_end = time.monotonic() + 90
        while client.state("sim_node", p) != "active":
            assert time.monotonic() < t_end, "the twin's sim_node never became active"
            time.sleep(0.1)
        assert not client.change("sim_node", "deactivate", p)  # no seal: refused
        assert client.state("sim_node", p) == "active"
        assert client.change("sim_node", "deactivate", p, seal=seal)
        time.sleep(0.5)
        assert p.poll() is None  # held, not ended
        assert client.change("sim_node", "cleanup", p, seal=seal)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == 1, out[-2000:] + err[-2000:]
    assert "twin: sim_node went unconfigured" in err, err
    assert "Traceback" not in out + err


@pytest.mark.parametrize("layout", ["processes", "single"])
def test_twin_reports_a_failed_configure_with_the_reason(ros_env, tmp_path, layout):
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--scenario", "steady", "--sim-duration", "1",
                        "--no-progress", "--no-report", "--layout", layout, "--logs", str(tmp_path), "--run-name", "r",
                        "--set", "sim_node.publish_rate_hz=9000000.0"],
                       env=ros_env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "twin: sim_node: configure failed: publish_rate_hz = 9e+06 is invalid: allowed at most the RK4 step " \
           "rate" in p.stderr, p.stderr
    assert "Traceback" not in p.stdout + p.stderr


def test_recorder_deactivated_holds_and_loses_nothing(ros_env, client, tmp_path):
    """The recorder (autostart:=false) configured and activated over its lifecycle services;
    what arrives while it is deactivated is held, not written (its diagnostics' count stays),
    and written at the re-activation: the file holds every message, in order."""
    from diagnostic_msgs.msg import DiagnosticArray
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from std_msgs.msg import String

    from wear_reducer.messages.topics import qos_profile

    diags = []
    with client._lock:
        n = client.node
        pub = n.create_publisher(String, "/probe/data", qos_profile("reliable", 100))
        n.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diags.append(
            {kv.key: kv.value for s in m.status for kv in s.values}), qos_profile("latched", 10))
    out_dir = tmp_path / "rec"
    rec = subprocess.Popen([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(out_dir), "--no-twin",
                            "/probe/data:std_msgs/msg/String", "--diagnostics-period", "0.1",
                            "--ros-args", "-p", "autostart:=false"],
                           env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def written():
        return int(diags[-1]["messages_written"]) if diags else -1

    try:
        assert client.state("recorder", rec) == "unconfigured"
        assert pub.get_subscription_count() == 0  # nothing subscribed before activation
        assert client.change("recorder", "configure", rec)
        assert client.change("recorder", "activate", rec)
        until(lambda: pub.get_subscription_count() == 1, 30, "the recorder's subscription")
        for i in range(10):
            pub.publish(String(data=f"m{i}"))
        until(lambda: written() == 10, 30, "10 messages written")
        assert client.change("recorder", "deactivate", rec)
        for i in range(10, 25):
            pub.publish(String(data=f"m{i}"))
        time.sleep(0.6)  # several diagnostics periods: the messages have arrived, held
        assert written() == 10
        assert client.change("recorder", "activate", rec)
        until(lambda: written() == 25, 30, "the held messages written at the re-activation")
    finally:
        rc, out = stop_node(rec)
    assert rc == 0, out
    got = []
    for f in sorted(out_dir.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _, channel, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                if channel.topic == "/probe/data":
                    got.append(msg.data)
    assert got == [f"m{i}" for i in range(25)]
