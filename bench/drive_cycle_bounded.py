"""Does the reducer stay bounded on a whole drive cycle, with the paper's boundaries and with the
drive line (issue #14 item 4)?  One in-wheel reducer of a FASTSim vehicle, followed at full
physics (T_ex/200, the imposed transmission error E = 1.5 b_d of the twin) by the Stepper as
sim_node follows it (sim_core.vehicle.schedule_run), without ROS.

Run:  python bench/drive_cycle_bounded.py [--vehicle zoe] [--cycles udds,hwfet] [--models paper,vehicle]
                                          [--until S] [--json logs/drive_cycle_bounded.json]

Per run: the largest mesh deflection |X_sp|, |X_rp| over every RK4 step, as a multiple of the
static sun-planet deflection beyond the clearance under the paper's nominal load (sim_node's
``deflection_limit`` unit), where and at what speed it happened, the largest chunk-mean mesh
force against its quasi-static value, and the wall time and real-time factor of the
integration alone.  docs/drive-cycle.md ("Bounded") quotes the output.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from sim_core.dynamics.driveline_equations import DriveLine
from sim_core.dynamics.models import DriveLineModel
from sim_core.dynamics.models.equilibrium import static_equilibrium
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, ReducerDynamics, TransmissionError
from sim_core.dynamics.stepper import Stepper
from sim_core.vehicle.drive_cycle import DriveCycleSpec, run_drive_cycle
from sim_core.vehicle.schedule_run import run_schedule


def one(trace, model, dyn: ReducerDynamics, until: float | None) -> dict:
    sch = trace.schedule()
    y = static_equilibrium(dyn, OperatingPoint(0.25, 1000.0 / 3.0, 1000.0))
    b = dyn.backlash.sun_planet
    unit_m = (y[2] - b) * dyn.displacement_scale_m
    st = Stepper(dyn, OperatingPoint(0.01, float(sch.motor_torque(0.0)), 0.0), IntegrationSettings(), model=model)
    worst = {"peak_m": 0.0}
    rows = []

    def on_chunk(c) -> None:
        if c.peak_mesh_deflection_m > worst["peak_m"]:
            worst.update(peak_m=c.peak_mesh_deflection_m, t_s=c.start_s, motor_rad_s=c.motor_speed_rad_s)
        rows.append((c.start_s, c.end_s, c.mean_sun_planet_force_n, c.motor_speed_rad_s))

    t0 = time.perf_counter()
    status = "finished"
    try:
        run_schedule(st, sch, until, on_chunk=on_chunk)
    except Exception as exc:  # noqa: BLE001 - a divergence is a result here
        status = f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    R = np.array(rows)
    mid = 0.5 * (R[:, 0] + R[:, 1])
    s = st.scales
    qs = sch.motor_torque(mid) / (dyn.pset.n_planets * s.R_s)  # quasi-static sun-planet force (no inertia)
    kmh = worst.get("motor_rad_s", 0.0) / trace.ratio * trace.wheel_radius_m * 3.6
    return {"status": status, "simulated_s": st.time_s, "wall_s": wall, "rtf": st.time_s / wall,
            "peak_deflection_um": worst["peak_m"] * 1e6,
            "peak_over_static": (worst["peak_m"] - b * dyn.displacement_scale_m) / unit_m,
            "peak_t_s": worst.get("t_s"), "peak_speed_kmh": kmh,
            "static_unit_um": unit_m * 1e6, "clearance_um": b * dyn.displacement_scale_m * 1e6,
            "max_chunk_force_n": float(np.max(np.abs(R[:, 2]))), "max_quasi_static_force_n": float(np.max(np.abs(qs))),
            "chunks": int(R.shape[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vehicle", default="zoe")
    ap.add_argument("--cycles", default="udds,hwfet")
    ap.add_argument("--models", default="paper,vehicle")
    ap.add_argument("--until", type=float, default=None, help="simulated seconds of each cycle (default: all)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    dyn = ReducerDynamics(transmission_error=TransmissionError(amplitude=1.5))
    out = {}
    for cyc in a.cycles.split(","):
        trace = run_drive_cycle(DriveCycleSpec(vehicle=a.vehicle, cycle=cyc))
        for m in a.models.split(","):
            model = "symmetric" if m == "paper" else DriveLineModel(replace(DriveLine(), rolling_radius_m=trace.wheel_radius_m))
            r = one(trace, model, dyn, a.until)
            out[f"{cyc}/{m}"] = r
            print(f"{cyc:6s} {m:8s} {r['status'][:60]:20s} {r['simulated_s']:7.1f} s sim in {r['wall_s']:6.1f} s "
                  f"(RTF {r['rtf']:5.1f}); peak |X| {r['peak_deflection_um']:8.2f} um = clearance + "
                  f"{r['peak_over_static']:6.2f} x static at {r['peak_t_s']:.1f} s, {r['peak_speed_kmh']:.1f} km/h; "
                  f"largest chunk-mean F_sp {r['max_chunk_force_n']:.0f} N (quasi-static {r['max_quasi_static_force_n']:.0f} N)",
                  flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
