"""Deterministic twin messages for the ROS tests, and a publisher process that sends them.

    python tests/ros/twin_samples.py --count 50 --start 0 [--topics state,forces,...] [--samples 20]

Message i of a topic carries header.frame_id = "<kind>:<i>" and values that are a known
function of i (see ``expected_*``), so a reader can check every decoded value.  The
publisher waits until every topic has a subscriber, publishes, waits until every message
is acknowledged, prints one JSON line {"published": {topic: n}} and exits.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

N_PLANETS = 3
DT = 1e-4

KINDS = {
    "state": ("/reducer/state", "reliable"),
    "forces": ("/reducer/mesh_forces", "reliable"),
    "wear": ("/reducer/wear_state", "latched"),
    "lyapunov": ("/reducer/lyapunov", "reliable"),
    "poincare": ("/reducer/poincare", "reliable"),
}


def state_arrays(i: int, samples: int) -> dict:
    k = np.arange(samples)[:, None]
    p = np.arange(N_PLANETS)[None, :]
    base = 1e-6 * (i + 0.01 * k + 0.1 * p)
    return {
        "time": (i * samples + np.arange(samples)) * DT,
        "sun_planet_displacement": base,
        "sun_planet_velocity": base * 1e3 + 1.0,
        "planet_ring_displacement": -base,
        "planet_ring_velocity": -base * 1e3 - 1.0,
        "shaft_displacement": np.hstack([1e-3 * (i + k), -2e-3 * (i + k)]),
        "shaft_velocity": np.hstack([np.full((samples, 1), 0.5 * i), np.full((samples, 1), -0.25 * i)]),
    }


def make_message(kind: str, i: int, samples: int):
    from wear_reducer.messages import convert as mc

    if kind == "state":
        a = state_arrays(i, samples)
        m = mc.reducer_state_to_msg(a["time"], a["sun_planet_displacement"], a["sun_planet_velocity"],
                                    a["planet_ring_displacement"], a["planet_ring_velocity"],
                                    a["shaft_displacement"], a["shaft_velocity"], ["input", "output"],
                                    motor_speed=100.0 + i, mesh_frequency=500.0)
    elif kind == "forces":
        a = state_arrays(i, samples)
        m = mc.mesh_forces_to_msg(a["time"], 1e3 + a["sun_planet_displacement"] * 1e9,
                                  2e3 + a["planet_ring_displacement"] * 1e9)
    elif kind == "wear":
        m = mc.wear_state_to_msg(
            i * 1.0, mesh_cycles=1e10 * i, wear_acceleration=1e8,
            contacts={"sun": 0.0625 * 1e10 * i, "planet_sun_flank": 1e10 * i / 24,
                      "planet_ring_flank": 1e10 * i / 24, "ring": 1e10 * i / 32},
            meshes=[dict(mesh="sun_planet", driver_wear_mean=1e-9 * i, driver_wear_max=2e-9 * i,
                         driven_wear_mean=3e-9 * i, driven_wear_max=4e-9 * i, gap_mean=4e-9 * i,
                         mean_stiffness=5e8 - 1e3 * i, backlash=1e-5 + 4e-9 * i,
                         harmonic_amplitude=[1e7, 2e6, 3e5], harmonic_phase=[0.1, 0.2, 0.3 + i]),
                    dict(mesh="planet_ring", mean_stiffness=6e8 - 1e3 * i, backlash=1e-5 + 1e-9 * i)])
    elif kind == "lyapunov":
        m = mc.lyapunov_to_msg(i * 0.5, 0.01 * i - 0.2, motion_class="chaotic" if i % 2 else "periodic",
                               window_duration=2.0, window_samples=4000, signal="sun_planet_displacement[0]",
                               embedding_dimension=6, embedding_delay=1e-3, fit_quality=0.9, period=i % 2)
    elif kind == "poincare":  # format 2: PoincareBatch (here one point per message)
        from types import SimpleNamespace

        a = state_arrays(i, 1)
        pts = SimpleNamespace(t_s=np.array([i * 2e-3]), sun_planet_m=a["sun_planet_displacement"],
                              sun_planet_m_s=a["sun_planet_velocity"], planet_ring_m=a["planet_ring_displacement"],
                              planet_ring_m_s=a["planet_ring_velocity"], shaft_rad=a["shaft_displacement"],
                              shaft_rad_s=a["shaft_velocity"])
        m = mc.poincare_batch_to_msg(pts, i, 1, 2e-3, 0.0, ["input", "output"], 100.0 + i, 500.0)
    else:
        raise ValueError(kind)
    if kind == "poincare":
        m.states.header.frame_id = f"{kind}:{i}"
    m.header.frame_id = f"{kind}:{i}"
    return m


def main(argv=None) -> int:
    import rclpy
    from rclpy.duration import Duration

    from wear_reducer.messages.topics import qos_profile

    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, required=True)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--samples", type=int, default=10)
    ap.add_argument("--topics", default=",".join(KINDS))
    ap.add_argument("--wait", type=float, default=30.0, help="max seconds to wait for subscribers")
    ap.add_argument("--rate", type=float, default=0.0, help="messages/s per topic (0: as fast as possible)")
    args = ap.parse_args(argv)
    kinds = [k for k in args.topics.split(",") if k]
    rclpy.init()
    node = rclpy.create_node("twin_samples_publisher")
    pubs = {}
    for k in kinds:
        topic, q = KINDS[k]
        cls = type(make_message(k, 0, 1))
        # Depth >= count: a reliable writer never drops an unacknowledged sample.
        pubs[k] = node.create_publisher(cls, topic, qos_profile(q, depth=args.count + 10))
    deadline = time.monotonic() + args.wait
    while any(p.get_subscription_count() < 1 for p in pubs.values()):
        if time.monotonic() > deadline:
            print(json.dumps({"error": "no subscriber", "published": {}}), flush=True)
            return 3
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.3)  # let the matched readers finish their handshake
    msgs = {k: [make_message(k, args.start + j, args.samples) for j in range(args.count)] for k in kinds}
    published = {KINDS[k][0]: 0 for k in kinds}
    t0 = time.perf_counter()
    for j in range(args.count):
        for k in kinds:
            pubs[k].publish(msgs[k][j])
            published[KINDS[k][0]] += 1
        if args.rate > 0:
            sleep = t0 + (j + 1) / args.rate - time.perf_counter()
            if sleep > 0:
                time.sleep(sleep)
    acked = all(p.wait_for_all_acked(Duration(seconds=30)) for p in pubs.values())
    print(json.dumps({"published": published, "acked": acked}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
