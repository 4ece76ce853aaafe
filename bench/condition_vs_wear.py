"""Condition indicators against wear (issue #15 item 5; docs/condition.md, "Against wear").

The general model (N = 3 planets) at a steady operating point, at the twin's Archard wear
states (healthy, 2e10, 2e11, 2e12 mesh cycles; wear_node's parameters), with the planets
meshing in phase (the gear set's own phasing: Z_s / N and Z_r / N integer) and with a
sequentially phased variant (planet j lags j / N mesh cycles), and in phase with only planet 0
worn ("one-worn"); the wear enters by either coupling of sim_core.dynamics.coupling ("symmetric": the
paper's stiffness and backlash; "flanks": per-flank stiffness and the worn profile's error).  For each case: a transient,
then W windows of R carrier revolutions; the housing transducer's signal (sim_core.monitoring.housing)
and the DTE motor-vs-wheel (sim_core.monitoring.condition) through the TSA and the indicators; NA4 is
normalized by the healthy run's first window (the trend's baseline).  Prints, per indicator,
the healthy mean over windows and, per wear state, the ratio of its mean to the healthy
mean with the spread over windows (std / healthy mean).

    PYTHONPATH=. .venv/bin/python bench/condition_vs_wear.py [--omega-m 0.16 0.21 0.48] [--windows 8]
        [--phasing in-phase sequential one-worn] [--coupling symmetric flanks] [--noise 0]

About 45 s on a 2-core machine for the defaults (3 speeds x 5 cases x 4 wear states).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from sim_core.dynamics.coupling import dynamics_at_wear
from sim_core.dynamics.params import IntegrationSettings, OperatingPoint, PlanetMesh, ReducerDynamics
from sim_core.dynamics.stepper import Stepper
from sim_core.mesh.params import PlanetarySet, WearParams
from sim_core.mesh.wear import simulate_wear
from sim_core.monitoring.condition import (
    INDICATOR_NAMES,
    ConditionSettings,
    condition_windows,
    dynamic_transmission_error,
)
from sim_core.monitoring.housing import HousingSensor, housing_signal

CYCLES = (2e10, 2e11, 2e12)


def wear_states(pset: PlanetarySet) -> list:
    wp = WearParams(coefficient_m2_per_n=1.3e-21, sun_torque_nm=1000.0 / 3.0, n_blocks=1)  # wear_node's
    return [None, *simulate_wear(pset, CYCLES, wp)]


def run_case(dyn: ReducerDynamics, omega_m: float, revs: int, transient: int, decimation: int,
             sensor: HousingSensor) -> dict[str, np.ndarray]:
    """The general model's signals over ``revs`` carrier revolutions after ``transient`` periods."""
    zr = dyn.pset.ring.teeth
    st = Stepper(dyn, OperatingPoint(omega_m=omega_m), IntegrationSettings(), model="general")
    # to a period before a revolution boundary (the first sample is a step after the start), so
    # that the revs whole revolutions from the boundary all lie in the chunk
    st.advance_periods(max(-(-transient // zr), 1) * zr - 1, decimation=decimation)
    c = st.advance_periods(revs * zr + 1, decimation=decimation)
    assert c.signals is not None
    ratio = 1.0 + zr / dyn.pset.sun.teeth
    pc = c.poincare.planet_ring_m[:, 0]
    return {"t": c.signals.t_s, "theta": c.signals.wheel_angle_rad,
            "poincare_extent_m": np.array(float(pc.max() - pc.min())),
            "mean_force_n": np.array(float(c.planet_ring_force_n.mean())),
            "housing": housing_signal(c.planet_ring_force_n, c.signals.wheel_angle_rad, sensor),
            "dte": dynamic_transmission_error(c.signals, ratio)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--omega-m", type=float, nargs="+", default=[0.16, 0.21, 0.48])
    ap.add_argument("--windows", type=int, default=8, help="windows per case")
    ap.add_argument("--revs-per-window", type=int, default=4)
    ap.add_argument("--transient", type=int, default=800,
                    help="periods dropped first (rounded up to whole carrier revolutions)")
    ap.add_argument("--decimation", type=int, default=4)
    ap.add_argument("--half-width", type=float, default=math.pi / 2, help="sensor window half-width [rad]")
    ap.add_argument("--noise", type=float, default=0.0, help="housing noise RMS [N]")
    ap.add_argument("--coupling", nargs="+", default=["symmetric", "flanks"], choices=["symmetric", "flanks"],
                    help="how the wear state enters (sim_core.dynamics.coupling)")
    cases_all = ["in-phase", "sequential", "one-worn"]
    ap.add_argument("--phasing", nargs="+", default=cases_all, choices=cases_all,
                    help="one-worn: in phase, only planet 0 worn (symmetric coupling only)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    pset = PlanetarySet()
    n = pset.n_planets
    states = wear_states(pset)
    labels = ["healthy"] + [f"{c:.0e}" for c in CYCLES]
    cs = ConditionSettings(samples_per_revolution=2048, revolutions_per_window=a.revs_per_window,
                           mesh_order=pset.ring.teeth, mesh_harmonics=3, sideband_orders=n, shaft_orders=1)
    sensor = HousingSensor(position_rad=0.0, window_half_width_rad=a.half_width, noise_rms_n=a.noise, seed=1)
    print(f"general model, N = {n}, Z_r = {pset.ring.teeth}; {a.windows} windows x {a.revs_per_window} carrier "
          f"revolutions after {a.transient} periods; TSA M = {cs.samples_per_revolution}, mesh harmonics "
          f"{cs.mesh_harmonics}, sidebands +-1..{cs.sideband_orders}; sensor half-width {a.half_width:.3f} rad, "
          f"noise {a.noise} N")
    print("cells: healthy mean (spread over windows, std) | per wear state: mean / healthy mean (std / healthy mean); "
          "'= v (s)': the value itself where the healthy one is ~0")
    cases = [(om, ph, cp) for om in a.omega_m for cp in a.coupling for ph in a.phasing]
    for om, phasing, coupling in cases:
        if phasing == "one-worn" and coupling != "symmetric":
            continue  # PlanetMesh carries a planet's stiffness and backlash, not its flanks
        planets = tuple(PlanetMesh(phase_cycles=j / n) for j in range(n)) if phasing == "sequential" else ()
        base = replace(ReducerDynamics(), planets=planets)
        res: dict[str, list[dict[str, np.ndarray]]] = {"housing": [], "dte": []}
        baseline: dict[str, float | None] = {"housing": None, "dte": None}
        motion = []
        for i, st in enumerate(states):
            dyn = base if st is None else dynamics_at_wear(base, st, coupling=coupling)
            if phasing == "one-worn" and st is not None:  # planet 0 worn, the others healthy
                p0 = PlanetMesh(sun_planet=dyn.sun_planet, planet_ring=dyn.planet_ring,
                                backlash_sun=dyn.backlash.sun_planet, backlash_ring=dyn.backlash.planet_ring)
                dyn = replace(base, planets=(p0,) + tuple(PlanetMesh() for _ in range(n - 1)),
                              reference_stiffness_n_per_m=base.k_ref)
            sig = run_case(dyn, om, a.windows * a.revs_per_window, a.transient, a.decimation,
                           replace(sensor, seed=sensor.seed + i))
            motion.append(f"{sig['poincare_extent_m'] * 1e6:.3g} um")
            for name in res:
                ws = condition_windows(sig["t"], sig[name], sig["theta"], cs, baseline[name])
                if baseline[name] is None:
                    baseline[name] = ws[0].indicators.residual_variance
                res[name].append({k: np.array([w.indicators.as_dict()[k] for w in ws]) for k in INDICATOR_NAMES})
        print(f"\nOmega_m = {om}, {phasing}, coupling {coupling}; Poincare extent of X_rp,0 over the run: "
              + ", ".join(f"{lb} {m}" for lb, m in zip(labels, motion)))
        print(f"| signal | indicator | healthy | {' | '.join(labels[1:])} |")
        print("| --- | --- | --- |" + " --- |" * (len(labels) - 1))
        for name in res:
            for k in INDICATOR_NAMES:
                h = res[name][0][k]
                hm = float(np.mean(h))
                cells = [f"{hm:.4g} ({np.std(h):.2g})"]
                for r in res[name][1:]:
                    if k != "rms" and abs(hm) < 1e-6:  # nothing there when healthy: the value itself
                        cells.append(f"= {np.mean(r[k]):.3g} ({np.std(r[k]):.2g})")
                    else:
                        cells.append(f"{np.mean(r[k]) / hm:.3f} ({np.std(r[k]) / abs(hm):.2g})")
                print(f"| {name} | {k} | " + " | ".join(cells) + " |")
    print(f"\n{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
