#!/usr/bin/env python3
"""Recorder throughput: messages/s and MB/s that recorder_node writes to MCAP without loss.

    .venv/bin/python bench/bench_recorder.py [--count N] [--samples 1,100,1000] [--compression zstd]

For each message size: a recorder_node process subscribes to /reducer/state, then a
publisher process sends N ReducerState messages (pre-serialized, reliable QoS with a
history deep enough that nothing is dropped: the recorder's pace sets the rate) as fast
as it can, waits until all are acknowledged, and the recorder is stopped with SIGINT.
The figures: messages and serialized payload bytes read back from the MCAP, over the
recorder's own first-to-last write time (which it prints on close), and the count is
checked against what was published (loss = published - recorded); "recv s" is the span
of the DDS receive timestamps, for comparison.  Needs the workspace built
(scripts/build-ros.sh); the ROS environment is taken from scripts/ros-env.sh.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def ros_env(domain: int) -> dict:
    cmd = f'VENV="{sys.prefix}" source "{ROOT}/scripts/ros-env.sh" >/dev/null && env -0'
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, check=True).stdout
    env = dict(x.split("=", 1) for x in out.decode().split("\0") if "=" in x)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    return env


def publisher(count: int, samples: int, rate: float = 0.0) -> int:
    import numpy as np
    import rclpy
    from rclpy.duration import Duration
    from rclpy.serialization import serialize_message

    from wear_reducer.messages.convert import reducer_state_to_msg
    from wear_reducer.messages.topics import qos_profile
    from wear_reducer_interfaces.msg import ReducerState

    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pub = node.create_publisher(ReducerState, "/reducer/state", qos_profile("reliable", depth=count + 10))
    rng = np.random.default_rng(0)
    datas = []
    for i in range(count):  # every message distinct: a noisy multi-harmonic time series
        t = (i * samples + np.arange(samples))[:, None] * 1e-4
        x = 1e-6 * (np.sin(2 * np.pi * 500 * t + np.arange(3)) + 0.3 * np.sin(2 * np.pi * 1500 * t)
                    + 0.01 * rng.standard_normal((samples, 3)))
        m = reducer_state_to_msg(t[:, 0], x, x * 3e3, -x, -x * 3e3,
                                 x[:, :2] * 10, x[:, :2] * 3e4, ["input", "output"], 100.0, 500.0)
        datas.append(serialize_message(m))
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            print(json.dumps({"error": "no subscriber"}), flush=True)
            return 3
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    t0 = time.perf_counter()
    for i in range(count):
        pub.publish(datas[i])
        if rate > 0 and i % 10 == 9:  # paced in bursts of 10
            lag = t0 + (i + 1) / rate - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
    t_pub = time.perf_counter() - t0
    acked = pub.wait_for_all_acked(Duration(seconds=120))
    t_ack = time.perf_counter() - t0
    print(json.dumps({"published": count, "bytes": len(datas[0]), "publish_s": t_pub, "acked_s": t_ack,
                      "acked": acked}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def run_case(count: int, samples: int, compression: str, env: dict, rate: float = 0.0) -> dict:
    from mcap.reader import make_reader

    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        out = Path(tmp) / "run"
        rec = subprocess.Popen([sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(out), "--no-twin",
                                "/reducer/state:wear_reducer_interfaces/msg/ReducerState",
                                "--compression", compression, "--qos-depth", "10000"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines = []
        for line in rec.stdout:
            lines.append(line)
            if line.startswith("recorder: subscribed /reducer/state"):
                break
        else:
            raise RuntimeError("recorder did not start:\n" + "".join(lines))
        pub = subprocess.run([sys.executable, __file__, "--role", "publisher", "--count", str(count),
                              "--samples", str(samples), "--rate", str(rate)],
                             env=env, capture_output=True, text=True, timeout=600)
        if pub.returncode != 0:
            rec.kill()
            raise RuntimeError(pub.stdout + pub.stderr)
        p = json.loads(pub.stdout.strip().splitlines()[-1])
        rec.send_signal(signal.SIGINT)
        rest, _ = rec.communicate(timeout=120)
        files = sorted(out.glob("*.mcap"))
        n = payload = 0
        t_first = t_last = None
        for f in files:
            with open(f, "rb") as fh:
                for _, _, m in make_reader(fh).iter_messages(log_time_order=False):
                    n += 1
                    payload += len(m.data)
                    t_first = m.log_time if t_first is None else min(t_first, m.log_time)
                    t_last = m.log_time if t_last is None else max(t_last, m.log_time)
        closed = [x for x in rest.splitlines() if x.startswith("recorder: closed")]
        m = re.search(r"first to last write ([0-9.]+) s", closed[-1] if closed else "")
        if not m:
            raise RuntimeError("recorder did not report its close:\n" + rest)
        span = max(float(m.group(1)), 1e-9)  # the recorder's own first-to-last write time
        recv_span = max((t_last - t_first) * 1e-9, 1e-9) if n > 1 else float("nan")
        disk = sum(f.stat().st_size for f in files)
        return {"samples": samples, "msg_bytes": p["bytes"], "published": p["published"], "recorded": n,
                "lost": p["published"] - n, "span_s": span, "recv_span_s": recv_span, "msgs_per_s": (n - 1) / span,
                "MB_per_s": payload / span / 1e6, "disk_MB": disk / 1e6, "ratio": payload / max(disk, 1),
                "publish_s": p["publish_s"], "acked_s": p["acked_s"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--role", default="bench", choices=["bench", "publisher"])
    ap.add_argument("--count", type=int, default=0, help="messages per case (default: by size)")
    ap.add_argument("--samples", default="1,100,1000", help="samples per ReducerState message, comma-separated")
    ap.add_argument("--compression", default="zstd", choices=["zstd", "lz4", "none"])
    ap.add_argument("--rate", type=float, default=0.0, help="publisher pace [msg/s], 0 = as fast as it can")
    args = ap.parse_args(argv)
    if args.role == "publisher":
        return publisher(args.count, int(args.samples), args.rate)
    env = ros_env(20 + random.SystemRandom().randrange(200))
    print(f"recorder_node throughput (reliable QoS, one publisher process, compression {args.compression}, "
          f"{os.cpu_count()} CPUs)")
    print(f"{'samples':>7} {'msg B':>8} {'published':>9} {'recorded':>8} {'lost':>4} {'msg/s':>9} {'MB/s':>7} "
          f"{'disk MB':>8} {'ratio':>5} {'write s':>7} {'recv s':>6}")
    worst_loss = 0
    for s in [int(x) for x in args.samples.split(",") if x]:
        count = args.count or (20000 if s <= 10 else 5000 if s <= 200 else 1000)
        r = run_case(count, s, args.compression, env)
        worst_loss = max(worst_loss, r["lost"])
        print(f"{r['samples']:>7} {r['msg_bytes']:>8} {r['published']:>9} {r['recorded']:>8} {r['lost']:>4} "
              f"{r['msgs_per_s']:>9.0f} {r['MB_per_s']:>7.1f} {r['disk_MB']:>8.2f} {r['ratio']:>5.2f} "
              f"{r['span_s']:>7.2f} {r['recv_span_s']:>6.2f}", flush=True)
    print("msg/s, MB/s: messages and serialized payload written per second (recorder's first to last write); "
          "ratio: payload / bytes on disk")
    return 1 if worst_loss else 0


if __name__ == "__main__":
    sys.exit(main())
