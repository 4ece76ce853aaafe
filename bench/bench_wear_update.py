"""The wear node's cost per update, every variant side by side in one run (issue #13,
"Performance": a full wear update fits in half a core at the default cadence and a
real-time factor of 10).

    source scripts/ros-env.sh && .venv/bin/python bench/bench_wear_update.py [--updates 20]

One update = WearNode.update: the Archard block(s) at the block's load and the WearState
message (worn TVMS harmonics of both meshes, backlash, and with flank_series the per-flank
stiffness and profile-error harmonics of both meshes and flanks).  Variants: flank_series
off / on x load_model mean / phase (the phase loads of a 300-period chunk at Omega_m = 0.25,
where back-flank impacts make the load vary most).  Printed: CPU seconds per update (process
time, median over the updates, the state advancing 1e11 cycles per update as in the
wear-story scenario) and the cores it takes at one update per simulated second (the
scenarios' wear_update_s) and RTF 10, interleaved so that the ratios share the machine's load.
Each variant also runs with the healthy tooth outline recomputed at every call
(``sim_core.mesh.stiffness.TOOTH_OUTLINES.max_bytes = 0``): what an update cost before the outline
was kept (issue #20, item 8).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--updates", type=int, default=20)
    a = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy

    import sim_core.mesh.stiffness as stiffness
    from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics
    from sim_core.dynamics.stepper import Stepper
    from sim_core.mesh.phase_load import FlankLoadBlock
    from wear_reducer.wear_node import WearNode

    st = Stepper(ReducerDynamics(), OperatingPoint(0.25), IntegrationSettings())
    st.advance_periods(300)
    c = st.advance_periods(300)
    block = FlankLoadBlock()
    block.add(c.sun_planet_flank_load_sum_n, c.planet_ring_flank_load_sum_n, c.flank_load_count)
    fl = block.means()
    mean = c.mean_sun_planet_force_n
    rclpy.init()
    variants = [(fs, lm, kept) for fs in (False, True) for lm in ("mean", "phase") for kept in (True, False)]
    nodes = {v: WearNode({"flank_series": v[0], "load_model": v[1], "wear_acceleration": 1e11 / 1000.0},
                         node_name=f"bench_wear_{i}") for i, v in enumerate(variants)}
    kept = stiffness.TOOTH_OUTLINES.max_bytes
    times: dict = {v: [] for v in variants}
    try:
        for n in nodes.values():  # warm-up (numba, caches)
            n.update(0, 1000.0, mean, 0.1, fl)
        for k in range(1, a.updates + 1):
            for v, n in nodes.items():
                stiffness.TOOTH_OUTLINES.max_bytes = kept if v[2] else 0  # 0: read nothing kept
                t0 = time.process_time()
                n.update(k, 1000.0, mean, 0.1 * (k + 1), fl)
                times[v].append(time.process_time() - t0)
    finally:
        stiffness.TOOTH_OUTLINES.max_bytes = kept
        for n in nodes.values():
            n.destroy_node()
        rclpy.shutdown()
    base = float(np.median(times[(False, "mean", True)]))
    print(f"{'flank_series':>12} {'load_model':>10} {'outline':>10} {'CPU s/update':>13} {'vs base':>8} "
          f"{'kept/recomputed':>16} {'cores at RTF 10':>16}")
    for v in variants:
        t = float(np.median(times[v]))
        gain = float(np.median(times[(*v[:2], False)])) / t if v[2] else 1.0
        print(f"{str(v[0]):>12} {v[1]:>10} {'kept' if v[2] else 'recomputed':>10} {t:13.4f} {t / base:8.2f} "
              f"{gain:16.2f} {10 * t:16.2f}")
    w = nodes[(True, "phase", True)].state
    print(f"state after {a.updates + 1} updates: {w.mesh_cycles:.3g} cycles (goal: <= 0.5 cores at RTF 10)")


if __name__ == "__main__":
    main()
