"""The reference operating points of tests/fixtures/operating_points.json (made by
bench/find_operating_points.py, evidence in docs/operating-points.md) and their dynamics."""

import json
from pathlib import Path

from sim_core.dynamics.coupling import dynamics_at_wear, dynamics_with_means
from sim_core.dynamics.params import ReducerDynamics
from sim_core.mesh.params import PlanetarySet, WearParams
from sim_core.mesh.wear import advance_wear, initial_wear_state

FIXTURE = json.loads((Path(__file__).parents[1] / "fixtures" / "operating_points.json").read_text())
POINTS = {p["name"]: p for p in FIXTURE["points"]}


def _archard(w):
    """The twin's own wear state (wear_node's start state, applied as sim_node does)."""
    pset = PlanetarySet()
    wp = WearParams(**w["wear_params"])
    state = advance_wear(pset, initial_wear_state(pset, wp.n_profile_points), w["archard_cycles"], wp)
    return dynamics_at_wear(ReducerDynamics(), state)


def dynamics_of(point):
    """ReducerDynamics of a point: the defaults, or worn as its "wear" entry says."""
    w = point["wear"]
    if w is None:
        return ReducerDynamics()
    if "archard_cycles" in w:
        return _archard(w)
    return dynamics_with_means(ReducerDynamics(), w["k_sun_planet_n_per_m"], w["k_planet_ring_n_per_m"], w["backlash"])
