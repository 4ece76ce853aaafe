"""The one gear set of the twin: sim_node's dynamics and wear_node's Archard state are built
on it, so that the meshes whose wear is accumulated are the meshes that are integrated.

It is the paper's reducer (sim_core.params.PlanetarySet's defaults, Tables 1-3); a twin of
another reducer changes it here and nowhere else.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

__all__ = ["gear_set", "base_dynamics"]


@lru_cache(maxsize=1)
def gear_set() -> Any:
    """The twin's sim_core.params.PlanetarySet (validated once, shared)."""
    from sim_core.params import PlanetarySet

    return PlanetarySet()


def base_dynamics(cfg: dict) -> Any:
    """The healthy sim_core ReducerDynamics of the twin's gear set with sim_node's
    parameters ``cfg`` (damping_ratio, te_amplitude, backlash_sun_planet, backlash_planet_ring)."""
    from sim_core.dynamics_params import Backlash, ReducerDynamics, TransmissionError

    return ReducerDynamics(pset=gear_set(), damping_ratio=cfg["damping_ratio"],
                           transmission_error=TransmissionError(amplitude=cfg["te_amplitude"]),
                           backlash=Backlash(cfg["backlash_sun_planet"], cfg["backlash_planet_ring"]))
