"""A forger on the twin's ROS domain (issue #24): an outside node that publishes forged
operating points, wear states, wear loads, reader progress and diagnostics, and calls the
twin's services, during a short drive-cycle run.

Before the run key (wear_reducer.messages.seal) one forged OperatingPoint drove the reducer at
160 rad/s where the cycle was at 97, a future-stamped one hung the run, a forged WearState
with a 1 m backlash ended it "diverged" and one with NaN stiffness silently fell back to
healthy meshes.  Now: the recording's physics is bit-equal to a clean run of the same
scenario, every forgery is counted in summary.json's ``rejected`` by the node it was aimed
at, every service call is refused, and the run ends on time.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import pytest

pytest.importorskip("fastsim")

# HWFET moves from its first seconds (UDDS stands still for 20 s); a wear block a second.  The
# forged run is throttled to real time, which gives the forger a few seconds of wall time; the
# throttle does not change the physics (test_twin_time), so the clean run goes at full speed
ARGS = ["--scenario", "drive-cycle", "--cycle", "hwfet", "--sim-duration", "5.0", "--no-progress", "--no-report"]


class Forger:
    """The outside node: its own rclpy context on the test's domain."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("forger", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.sent: dict[str, int] = {}
        self.answers: dict[str, tuple[bool, str]] = {}
        self.genuine_op = []  # stamps of the genuine operating points seen
        self.genuine_wear = []
        from rosgraph_msgs.msg import Clock

        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import OperatingPoint, WearState

        self.clock = 0.0
        self.node.create_subscription(Clock, "/clock", self._on_clock, qos_profile("reliable", 10))
        self.node.create_subscription(OperatingPoint, "reducer/operating_point",
                                      lambda m: self.genuine_op.append(m), qos_profile("latched", 1000))
        self.node.create_subscription(WearState, "reducer/wear_state", lambda m: self.genuine_wear.append(m),
                                      qos_profile("latched", 16))

    def _on_clock(self, msg):
        self.clock = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def spin(self, seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)
            if until is not None and until():
                return True
        return until is None

    def publish(self, kind, topic: str, qos, msgs, readers: int):
        """Publish ``msgs`` on ``topic`` once ``readers`` subscriptions match (so each is delivered)."""
        pub = self.node.create_publisher(kind, topic.lstrip("/") if topic != "/diagnostics" else topic, qos)
        assert self.spin(20.0, lambda: pub.get_subscription_count() >= readers), f"{topic}: readers not matched"
        for m in msgs:
            pub.publish(m)
            self.sent[topic] = self.sent.get(topic, 0) + 1
        self.spin(0.2)

    def call(self, name: str, kind, req):
        cli = self.node.create_client(kind, name)
        assert self.spin(20.0, cli.service_is_ready), f"{name}: no service"
        fut = cli.call_async(req)
        assert self.spin(20.0, fut.done), f"{name}: no answer"
        return fut.result()

    def close(self):
        self.node.destroy_node()
        self.ctx.try_shutdown()


def forge(f: Forger) -> None:
    from copy import deepcopy

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import SetBool, Trigger

    from wear_reducer.messages.convert import operating_point_to_msg, reader_progress_to_msg, wear_load_to_msg
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import OperatingPoint, ReaderProgress, WearLoad, WearState

    # the run is under way (the wear node's starting state is in; HWFET's launch has begun)
    assert f.spin(120.0, lambda: f.genuine_wear and f.genuine_op and f.clock > 0.8), "the run did not get going"
    newest = max(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in f.genuine_op)
    ops = [operating_point_to_msg(newest + 1e-3, 160.0, 50.0),  # applied silently before
           operating_point_to_msg(newest + 1e6, 50.0, 10.0),  # hung the run before
           operating_point_to_msg(newest + 2e-3, 1e9, 10.0)]
    # sim_node, analysis_node and the recorder read operating points
    f.publish(OperatingPoint, "/reducer/operating_point", qos_profile("latched", 1000), ops, readers=4)
    genuine = f.genuine_wear[-1]
    big = deepcopy(genuine)
    for w in big.meshes:
        w.backlash, w.gap_mean = 1.0, 0.5
    nan = deepcopy(genuine)
    nan.block_index = 0
    for w in nan.meshes:
        w.mean_stiffness = math.nan
    far = deepcopy(genuine)
    far.block_index = 100000
    far.mesh_cycles = 9e15
    # sim_node, the twin's monitor, the recorder (and the forger's own reader)
    f.publish(WearState, "/reducer/wear_state", qos_profile("latched", 16), [big, nan, far], readers=4)
    # wear_node and the recorder
    f.publish(WearLoad, "/reducer/wear_load", qos_profile("reliable", 1000),
              [wear_load_to_msg(0, 0.0, 99.0, 1e9, 1e7, 1e7)], readers=2)
    # sim_node's flow gate: "analysis_node has taken everything" would let it run ahead
    f.publish(ReaderProgress, "/twin/reader_progress", qos_profile("reliable", 50),
              [reader_progress_to_msg("/analysis_node", 1, True, {"/reducer/state": 10**9}, time.time_ns())],
              readers=1)
    # an ERROR "from sim_node" used to end the run
    err = DiagnosticArray(status=[DiagnosticStatus(level=DiagnosticStatus.ERROR, name="sim_node: integrator",
                                                   message="forged", hardware_id="/sim_node")])
    f.publish(DiagnosticArray, "/diagnostics", qos_profile("latched", 1), [err], readers=2)

    f.answers["pause"] = f.call("/sim_node/pause", SetBool, SetBool.Request(data=True))
    f.answers["reset"] = f.call("/sim_node/reset", Trigger, Trigger.Request())
    p = Parameter(name="omega_m", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5))
    f.answers["set_parameters"] = f.call("/sim_node/set_parameters", SetParameters, SetParameters.Request(parameters=[p]))
    w = Parameter(name="wear_acceleration", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1e12))
    f.answers["wear_set_parameters"] = f.call("/wear_node/set_parameters", SetParameters,
                                              SetParameters.Request(parameters=[w]))
    req = ChangeState.Request()
    req.transition.id = Transition.TRANSITION_DEACTIVATE
    f.answers["change_state"] = f.call("/sim_node/change_state", ChangeState, req)


def test_a_forger_changes_nothing_and_every_forgery_is_counted(tmp_path, ros_env):
    from sim_node_helpers import run_twin
    from test_twin_time import assert_same, load, physics

    clean = run_twin(tmp_path, "clean", ARGS, ros_env)
    env = dict(ros_env)
    env["WEAR_REDUCER_TWIN_ENV"] = "1"
    t0 = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "wear_reducer.twin", "--logs", str(tmp_path), "--run-name", "forged",
                          *ARGS, "--real-time-factor", "1.0"], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    f = Forger()
    try:
        forge(f)
        out = p.communicate(timeout=240)[0]
    finally:
        f.close()
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, out[-3000:]
    assert time.monotonic() - t0 < 200, "the forged run took far too long"

    # every call refused
    a = f.answers
    assert not a["pause"].success and "run key" in a["pause"].message
    assert not a["reset"].success and not a["change_state"].success
    assert not a["set_parameters"].results[0].successful and "run key" in a["set_parameters"].results[0].reason
    assert not a["wear_set_parameters"].results[0].successful

    d_clean, s_clean = load(clean)
    d_forged, s_forged = load(tmp_path / "forged")
    assert s_forged["sim_node"]["status"] == "finished" == s_clean["sim_node"]["status"]
    assert_same(physics(d_clean), physics(d_forged), "forged run")
    assert d_forged.counts.get("/reducer/operating_point") == d_clean.counts.get("/reducer/operating_point")

    by: dict[tuple[str, str], int] = {}
    for r in s_forged["rejected"]:
        key = (r["node"].rsplit("/", 1)[-1], r["topic"])
        by[key] = by.get(key, 0) + r["count"]
    assert s_clean["rejected"] == [], s_clean["rejected"]
    assert by[("sim_node", "/reducer/operating_point")] == f.sent["/reducer/operating_point"] == 3
    assert by[("sim_node", "/reducer/wear_state")] == f.sent["/reducer/wear_state"] == 3
    assert by[("sim_node", "/twin/reader_progress")] == 1
    assert by[("twin_monitor", "/reducer/wear_state")] == 3 and by[("twin_monitor", "/diagnostics")] == 1
    assert by[("wear_node", "/reducer/wear_load")] == 1
    for service in ("~/pause", "~/reset", "~/set_parameters", "~/change_state"):
        assert by[("sim_node", service)] == 1, service
    assert by[("wear_node", "~/set_parameters")] == 1
    # the writer is named from the graph
    assert any(r["writer"] == "/forger" for r in s_forged["rejected"] if r["topic"] == "/reducer/operating_point")
