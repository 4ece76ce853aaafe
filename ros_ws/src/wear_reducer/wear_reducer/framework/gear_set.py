"""The one gear set of the twin: sim_node's dynamics and wear_node's Archard state are built
on it, so that the meshes whose wear is accumulated are the meshes that are integrated.

It is the paper's reducer (sim_core.mesh.params.PlanetarySet's defaults, Tables 1-3); a twin of
another reducer changes it here and nowhere else.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

__all__ = ["gear_set", "base_dynamics", "dynamics_from_wear_message", "reducer_model", "deflection_limit_m"]


@lru_cache(maxsize=1)
def gear_set() -> Any:
    """The twin's sim_core.mesh.params.PlanetarySet (validated once, shared)."""
    from sim_core.mesh.params import PlanetarySet

    return PlanetarySet()


def base_dynamics(cfg: dict) -> Any:
    """The healthy sim_core ReducerDynamics of the twin's gear set with sim_node's
    parameters ``cfg`` (damping_ratio, te_amplitude, backlash_sun_planet, backlash_planet_ring)."""
    from sim_core.dynamics.params import Backlash, ReducerDynamics, TransmissionError

    return ReducerDynamics(pset=gear_set(), damping_ratio=cfg["damping_ratio"],
                           transmission_error=TransmissionError(amplitude=cfg["te_amplitude"]),
                           backlash=Backlash(cfg["backlash_sun_planet"], cfg["backlash_planet_ring"]))


def reducer_model(cfg: dict) -> Any:
    """The model sim_node integrates: "symmetric" (drive_line paper, the constant torques) or
    the reducer in its drive line (drive_line vehicle: sim_core.dynamics.models.DriveLineModel with the
    node's motor_control and tyre_rolling_radius_m, the other drive-line values the documented
    defaults of sim_core.dynamics.driveline_equations.DriveLine)."""
    if cfg.get("drive_line", "paper") == "paper":
        return "symmetric"
    from sim_core.dynamics.driveline_equations import DriveLine
    from sim_core.dynamics.models import DriveLineModel

    return DriveLineModel(DriveLine(rolling_radius_m=cfg["tyre_rolling_radius_m"], motor_control=cfg["motor_control"]))


def deflection_limit_m(cfg: dict, base: Any) -> float:
    """The largest mesh deflection |X| [m] sim_node lets a run reach (``deflection_limit``; inf
    without): the clearance plus deflection_limit times the static sun-planet deflection
    beyond it under the paper's nominal load (T_m = 1000/3 N m, T_w = 1000 N m)."""
    import math

    if not cfg.get("deflection_limit", 0.0):
        return math.inf
    from sim_core.dynamics.models.equilibrium import static_equilibrium
    from sim_core.dynamics.params import OperatingPoint

    y = static_equilibrium(base, OperatingPoint(0.25, 1000.0 / 3.0, 1000.0))
    b = base.backlash.sun_planet
    b_d = base.displacement_scale_m
    return (b + cfg["deflection_limit"] * (y[2] - b)) * b_d


def dynamics_from_wear_message(base: Any, wear: Mapping[str, Any], healthy_means: Mapping[str, float],
                               coupling: str = "symmetric") -> Any:
    """``base`` with the wear of a WearState (``messages.fields.wear_state_fields`` dict):
    :func:`sim_core.dynamics.coupling.apply_mesh_wear`, the coupling ``dynamics_at_wear`` uses, in
    its ``coupling`` ("symmetric" or "flanks"; the latter needs the message's per-flank
    series, wear_node's ``flank_series``: ValueError without them)."""
    from types import SimpleNamespace

    from sim_core.dynamics.coupling import MESHES, FlankSeries, apply_mesh_wear

    worn, gaps, flanks = {}, {}, {}
    for key in MESHES:
        w = wear["meshes"].get((key, -1))
        if w is None:
            continue
        worn[key] = SimpleNamespace(mean_n_per_m=w["mean_stiffness"], amplitudes_n_per_m=w["harmonic_amplitude"],
                                    phases_rad=w["harmonic_phase"])
        gaps[key] = w["gap_mean"]
        if coupling == "flanks":
            f = w.get("flanks")
            if f is None:
                raise ValueError(f"wear_coupling = 'flanks' needs the per-flank series of the {key} mesh in the "
                                 "WearState: allowed only with wear_node's flank_series true")
            flanks[key] = FlankSeries(**f)
    return apply_mesh_wear(base, worn, gaps, healthy_means, flanks if coupling == "flanks" else None)
