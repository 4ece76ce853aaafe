"""sim_node's services against the node process itself (wear_reducer.framework.runtime: a
SingleThreadedExecutor spun with spin_once in the main thread), under a namespace, with
wear_node as a process too: ~/step across wear blocks (the handshake between the two
processes inside a step), ~/pause, ~/reset, and a clean SIGINT afterwards."""

from __future__ import annotations

import threading
import time

import pytest
from sim_node_helpers import rate_for, start_node, stop_node

NS = "/svc_ns"


def test_services_of_the_sim_node_process(ros_env):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import SetBool, Trigger

    from wear_reducer.messages.topics import namespace_args
    from wear_reducer_interfaces.srv import Step

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("svc_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    done = threading.Event()

    def loop():
        while not done.is_set():
            ex.spin_once(timeout_sec=0.05)

    th = threading.Thread(target=loop, daemon=True)
    th.start()
    procs = {}

    def call(cli, req, timeout=60.0):
        assert cli.wait_for_service(timeout_sec=30), f"{cli.srv_name} not offered"
        fut = cli.call_async(req)
        t0 = time.monotonic()
        while not fut.done():
            assert time.monotonic() - t0 < timeout, f"no answer from {cli.srv_name}"
            assert all(p.poll() is None for p in procs.values()), "a node process exited"
            time.sleep(0.02)
        return fut.result()

    try:
        ns = namespace_args(NS)
        procs["wear"] = start_node("wear_node", {"wear_acceleration": 1e8}, ros_env, ns)
        procs["sim"] = start_node("sim_node", {"omega_m": 0.9, "publish_rate_hz": repr(rate_for(0.9, 20)), "paused": "true",
                                               "chunk_periods": 16, "wear_block_periods": 50, "wear_lag_blocks": 0,
                                               "wait_for": "wear_node"}, ros_env, ns)
        step = node.create_client(Step, f"{NS}/sim_node/step")
        pause = node.create_client(SetBool, f"{NS}/sim_node/pause")
        reset = node.create_client(Trigger, f"{NS}/sim_node/reset")
        r = call(step, Step.Request(periods=120), timeout=90)
        assert r.success, r.message
        assert r.period_index == 120 and r.state.num_samples == 1
        assert r.state.time[0] == pytest.approx(r.sim_time, abs=1e-9)
        t = r.sim_time
        r = call(reset, Trigger.Request())
        assert r.success and "static equilibrium" in r.message and "period 120" in r.message, r.message
        r = call(step, Step.Request(periods=3))
        assert r.success and r.period_index == 123 and r.sim_time > t
        assert call(pause, SetBool.Request(data=False)).success
        r = call(step, Step.Request(periods=1))
        assert not r.success and "only while paused" in r.message
        assert call(pause, SetBool.Request(data=True)).success
    finally:
        outs = {k: stop_node(p) for k, p in procs.items()}
        done.set()
        th.join(timeout=5)
        ex.shutdown(timeout_sec=2)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    for k, (rc, out) in outs.items():
        assert rc == 0, f"{k}: exit {rc}\n{out[-3000:]}"
        assert "Traceback" not in out and "never retrieved" not in out, f"{k}:\n{out[-3000:]}"
