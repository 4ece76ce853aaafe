"""Mesh-physics timings: one TVMS curve (400 phases), healthy and worn, and one wear update.

Run:  .venv/bin/python bench/bench_mesh.py
Prints the time per call (best of several repeats, after a warm-up) measured in this run.
"""

from __future__ import annotations

import time
import warnings

from sim_core.mesh.excitation import planetary_excitation
from sim_core.mesh.params import PlanetarySet, WearParams
from sim_core.mesh.stiffness import mesh_stiffness
from sim_core.mesh.wear import advance_wear, initial_wear_state, wear_rates


def best_of(fn, repeat=7, number=5):
    fn()
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t) / number)
    return best


def main() -> None:
    warnings.filterwarnings("ignore", message="Sainsot")
    pset = PlanetarySet()
    params = WearParams()
    worn = advance_wear(pset, initial_wear_state(pset), 2e12, params)
    sw = worn.stiffness_wear(pset)
    rows = [
        ("TVMS curve, 400 phases, sun-planet, healthy", lambda: mesh_stiffness(pset.sun_planet, 400)),
        ("TVMS curve, 400 phases, sun-planet, worn", lambda: mesh_stiffness(pset.sun_planet, 400, *sw["sun_planet"])),
        ("TVMS curve, 400 phases, planet-ring, worn", lambda: mesh_stiffness(pset.planet_ring, 400, *sw["planet_ring"])),
        ("TVMS curve, 400 phases, sun-planet, n_gauss=16", lambda: mesh_stiffness(pset.sun_planet, 400, n_gauss=16)),
        ("wear rates, both meshes (one Eq. 11 block)", lambda: wear_rates(pset, worn, params)),
        ("full wear update: one block + both worn excitations",
         lambda: planetary_excitation(pset, advance_wear(pset, worn, 1e9, params, n_blocks=1))),
    ]
    print(f"{'operation':58s} {'ms/call':>9s} {'calls/s':>9s}")
    for name, fn in rows:
        t = best_of(fn)
        print(f"{name:58s} {t * 1e3:9.2f} {1 / t:9.1f}")


if __name__ == "__main__":
    main()
