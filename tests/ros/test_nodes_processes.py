"""The three nodes as their own processes (console-script modules), watched by a plain
subscriber in this process: declared types, sample rate, and a killed node that rejoins."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from sim_node_helpers import rate_for


def until(pred, timeout, what, procs=()):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    for p in procs:
        p.kill()
    out = "\n".join((p.communicate()[0] or "")[-2000:] for p in procs)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}\n{out}")


def start(name, params, env):
    args = [sys.executable, "-m", f"wear_reducer.{name}", "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_processes_topics_types_rates_and_restart(ros_env):
    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    from wear_reducer.messages.fields import state_fields
    from wear_reducer.messages.topics import TWIN_TOPICS, qos_profile
    from wear_reducer_interfaces.msg import LyapunovEstimate, MeshForces, ReducerState, WearState

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("plain_subscriber", context=ctx)
    got = {"state": [], "forces": 0, "wear": [], "lyap": []}
    node.create_subscription(ReducerState, "/reducer/state", lambda m: got["state"].append(state_fields(m)),
                             qos_profile("reliable", 1000))
    node.create_subscription(MeshForces, "/reducer/mesh_forces",
                             lambda m: got.__setitem__("forces", got["forces"] + 1), qos_profile("reliable", 1000))
    node.create_subscription(WearState, "/reducer/wear_state", lambda m: got["wear"].append(m.mesh_cycles),
                             qos_profile("latched", 10))
    node.create_subscription(LyapunovEstimate, "/reducer/lyapunov", lambda m: got["lyap"].append(m),
                             qos_profile("reliable", 10))
    ex = MultiThreadedExecutor(num_threads=2, context=ctx)
    ex.add_node(node)
    threading.Thread(target=ex.spin, daemon=True).start()
    omega = 0.3731
    rate = rate_for(omega, 200 / 13)
    procs = {}
    try:
        procs["wear"] = start("wear_node", {"wear_acceleration": 1e6}, ros_env)
        procs["analysis"] = start("analysis_node", {"window_periods": 200, "estimate_every_periods": 500}, ros_env)
        procs["sim"] = start("sim_node", {"omega_m": omega, "publish_rate_hz": repr(rate), "real_time_factor": 0.5,
                                          "wear_block_periods": 400, "wait_for": "wear_node,analysis_node"},
                             ros_env)
        allp = list(procs.values())
        until(lambda: len(got["state"]) > 20 and got["forces"] > 20 and len(got["wear"]) > 2 and got["lyap"], 90,
              "state, forces, wear and Lyapunov messages", allp)
        types = dict(node.get_topic_names_and_types())
        for topic in ("/reducer/state", "/reducer/mesh_forces", "/reducer/wear_state", "/reducer/lyapunov",
                      "/reducer/poincare", "/clock", "/diagnostics"):
            assert types.get(topic) == [TWIN_TOPICS[topic]], (topic, types.get(topic))
        # sample rate of the state stream in simulation time: the requested one (decimation 13)
        t = np.concatenate([s["time"] for s in got["state"]])
        assert np.median(np.diff(t)) == pytest.approx(1.0 / rate, rel=1e-6)
        assert np.all(np.diff(t) > 0)
        assert got["lyap"][-1].method == "rosenstein+kantz" and got["lyap"][-1].units == "1/s"
        # kill the analysis node: the others keep running; a new one rejoins and publishes
        procs["analysis"].kill()
        procs["analysis"].wait()
        n_state, n_lyap = len(got["state"]), len(got["lyap"])
        until(lambda: len(got["state"]) > n_state + 20, 30, "state after the kill", allp)
        assert procs["sim"].poll() is None and procs["wear"].poll() is None
        procs["analysis"] = start("analysis_node", {"window_periods": 200, "estimate_every_periods": 500}, ros_env)
        until(lambda: len(got["lyap"]) > n_lyap + 1, 60, "Lyapunov estimates from the restarted analysis_node",
              list(procs.values()))
        cyc = list(got["wear"])
        assert all(b >= a for a, b in zip(cyc, cyc[1:])) and cyc[-1] > 0
    finally:
        for p in procs.values():
            stop(p)
        ex.shutdown(timeout_sec=2)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert procs["sim"].returncode == 0 and procs["wear"].returncode == 0
