"""Benchmark of sim_node: real-time factor, delivered message rate, latency to analysis_node.

    .venv/bin/python bench/bench_sim_node.py [--sim-seconds 10]

1. Real-time factor of sim_node in this process (default operating point Omega_m = 0.251,
   RK4 at T_ex/200), publishing the state and forces at 1 kHz and at 10 kHz of simulated
   time, with the Poincare samples off and on (one message per excitation period).
2. sim_node as its own process (1 sample per message, so messages = samples) and a
   subscriber in this process: messages per second delivered and lost (sample times
   checked for gaps).
3. Latency sim_node -> analysis_node: an AnalysisNode in this process, and a probe
   subscription on the same executor reading DDS's source and receive timestamps of every
   /reducer/state message (median and 99th percentile).

Uses the environment of scripts/ros-env.sh (taken like tests/ros/conftest.py does).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _env():
    from wear_reducer.framework.ros_env import ros_environment  # the environment of scripts/ros-env.sh

    env = ros_environment(ROOT)
    env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 50)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["BENCH_SIM_NODE_CHILD"] = "1"
    return env


def rtf_in_process(rate, poincare, sim_s):
    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    from wear_reducer.sim_node import SimNode

    n = SimNode({"publish_rate_hz": rate, "poincare_every": 1 if poincare else 0, "duration_s": 0.05})
    ex = MultiThreadedExecutor(2)
    ex.add_node(n)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    while not n.finished.is_set():  # warm-up (numba load) outside the measurement
        time.sleep(0.01)
    n.set_parameters([rclpy.parameter.Parameter("duration_s", value=0.05 + sim_s)])
    t0, s0 = time.perf_counter(), n.stepper.time_s
    n.finished.clear()
    while not n.finished.is_set():
        time.sleep(0.005)
    wall = time.perf_counter() - t0
    sim = n.stepper.time_s - s0
    msgs = n.published["/reducer/state"]
    n.close()
    ex.shutdown()
    n.destroy_node()
    return sim / wall, msgs


def delivery_and_latency(env, rate, sim_s, per_msg, rtf):
    import numpy as np
    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    from wear_reducer.analysis_node import AnalysisNode
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import ReducerState

    probe = rclpy.create_node("bench_probe")
    times, lat = [], []

    def cb(msg, info):
        times.append(np.frombuffer(msg.time, dtype=np.float64).copy())
        lat.append((info["received_timestamp"] - info["source_timestamp"]) * 1e-9)

    probe.create_subscription(ReducerState, "/reducer/state", cb, qos_profile("reliable", 1000))
    an = AnalysisNode({"window_periods": 100, "estimate_every_periods": 500})
    ex = MultiThreadedExecutor(2)
    ex.add_node(probe)
    ex.add_node(an)
    threading.Thread(target=ex.spin, daemon=True).start()
    time.sleep(1.0)
    p = subprocess.Popen([sys.executable, "-m", "wear_reducer.sim_node", "--ros-args", "-p", f"publish_rate_hz:={rate!r}",
                          "-p", f"samples_per_message:={per_msg}", "-p", "poincare_every:=0",
                          "-p", f"real_time_factor:={rtf!r}",
                          "-p", f"duration_s:={sim_s!r}"], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True)
    # the node exits when duration_s of simulated time is done
    out = p.communicate(timeout=600)[0]
    time.sleep(1.0)
    t = np.concatenate(times) if times else np.zeros(0)
    gaps = int(np.sum(np.diff(t) > 1.5 * np.median(np.diff(t)))) if t.size > 2 else -1
    span_wall = None
    an.close()
    ex.shutdown()
    for n in (probe, an):
        n.destroy_node()
    lat = np.array(lat)
    del span_wall, out
    return {"messages": len(times), "samples": int(t.size), "gaps": gaps,
            "lat_median_ms": float(np.median(lat) * 1e3) if lat.size else float("nan"),
            "lat_p99_ms": float(np.percentile(lat, 99) * 1e3) if lat.size else float("nan"),
            "analysis_estimates": an.estimates}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sim-seconds", type=float, default=10.0)
    a = ap.parse_args()
    if os.environ.get("BENCH_SIM_NODE_CHILD") != "1":
        env = _env()
        os.execve(sys.executable, [sys.executable, *sys.argv], env)
    import rclpy

    rclpy.init()
    print(f"sim_node benchmark (Omega_m = 0.251, T_ex/200, {os.cpu_count()} CPUs)")
    for rate in (1000.0, 10000.0):
        for pc in (False, True):
            sim = a.sim_seconds if not pc else a.sim_seconds / 5
            rtf, msgs = rtf_in_process(rate, pc, sim)
            print(f"  real-time factor, state+forces at {rate:7.0f} Hz, Poincare {'on ' if pc else 'off'}: "
                  f"{rtf:6.2f}x  ({msgs} state messages)")
    env = dict(os.environ)
    for rate, per_msg, rtf in ((1000.0, 1, 1.0), (1000.0, 1, 2.0), (1000.0, 1, 5.0), (10000.0, 100, 10.0)):
        sim_s = 2.0 * rtf
        r = delivery_and_latency(env, rate, sim_s, per_msg, rtf)
        print(f"  other process, {rate:.0f} Hz x RTF {rtf:g}, {per_msg} sample(s)/message: {r['messages']} messages "
              f"({rate * rtf / per_msg:.0f} msg/s offered), samples {r['samples']} of {int(rate * sim_s)}, "
              f"gaps {r['gaps']}, "
              f"latency sim_node -> analysis_node median {r['lat_median_ms']:.3f} ms, p99 {r['lat_p99_ms']:.3f} ms")
    rclpy.shutdown()


if __name__ == "__main__":
    main()
