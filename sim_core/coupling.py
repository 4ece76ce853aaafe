"""How a wear state enters the dynamic model: worn stiffness series and backlash.

The dynamic model's stiffness series are calibrated to given means (the paper's
Table 3 values by default).  A wear state changes them by the *relative* change
the potential energy method computes for the worn teeth: the worn TVMS shape is
scaled so that its mean is k_model x (k_worn / k_healthy).  The dimensionless
backlash grows by the mean gap h_1 + h_2 of each mesh over b_d (Eq. 40, 44).

Both functions pin the reference stiffness k_es of the time scale w_d = sqrt(k_es/M_d)
to the unworn configuration's, so that worn and healthy cases share one Omega_m axis
(one physical speed per Omega_m) and the stiffness loss shows in the dimensionless
stiffness; otherwise k_es would follow the worn mean and hide it.

Not carried into the model (docs/reproduction.md, "Wear in the dynamics"): the
within-cycle variation of the gap h_1 + h_2, which acts as a static transmission error
(6 um peak to peak on the sun-planet mesh at 2e12 cycles), and the asymmetry of the
worn clearance (only drive flanks wear; Eq. 40's symmetric dead zone is kept).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING, Mapping

from .backlash import worn_backlash
from .dynamics_params import Backlash, ReducerDynamics, StiffnessSeries
from .excitation import planetary_excitation

if TYPE_CHECKING:
    from .wear import WearState

__all__ = ["MESHES", "dynamics_at_wear", "apply_mesh_wear", "dynamics_with_means"]

MESHES = ("sun_planet", "planet_ring")


def dynamics_at_wear(dyn: ReducerDynamics, state: WearState, n_harmonics: int | None = None,
                     statistic: str = "mean") -> ReducerDynamics:
    """``dyn`` with stiffness and backlash of the planetary set after wear ``state``."""
    pset = dyn.pset
    nh = n_harmonics or max(dyn.sun_planet.n_harmonics, 1)
    healthy = planetary_excitation(pset, None, nh)
    worn = planetary_excitation(pset, state, nh)
    gap = worn_backlash(0.0, state, statistic)
    return apply_mesh_wear(dyn, worn, gap, {"sun_planet": healthy["sun_planet"].mean_n_per_m,
                                               "planet_ring": healthy["planet_ring"].mean_n_per_m})


def apply_mesh_wear(dyn: ReducerDynamics, worn: Mapping[str, object], gap_m: Mapping[str, float],
                    healthy_mean_n_per_m: Mapping[str, float]) -> ReducerDynamics:
    """The one coupling of wear into the model, shared by :func:`dynamics_at_wear` and the
    twin (which receives the same numbers in a WearState message).

    worn[mesh]: the worn TVMS series of the potential energy method (an object with
    ``mean_n_per_m``, ``amplitudes_n_per_m``, ``phases_rad``, as
    :func:`sim_core.excitation.planetary_excitation` returns); gap_m[mesh]: the mesh's
    wear gap h_1 + h_2 [m] (Eq. 40, 44); healthy_mean_n_per_m[mesh]: the unworn mean of
    the same method.  A mesh missing from ``worn`` (or with a non-finite mean) keeps its
    series and backlash.  The worn shape is scaled to k_model x k_worn / k_healthy and the
    reference stiffness is pinned to ``dyn``'s (module docstring)."""
    series = {}
    gaps = {}
    for key in MESHES:
        cur = getattr(dyn, key)
        w = worn.get(key)
        mean = getattr(w, "mean_n_per_m", float("nan")) if w is not None else float("nan")
        if not math.isfinite(mean):
            series[key], gaps[key] = cur, 0.0
            continue
        ratio = mean / healthy_mean_n_per_m[key]
        series[key] = StiffnessSeries.from_excitation(w, mean_n_per_m=cur.mean_n_per_m * ratio)
        g = float(gap_m.get(key, 0.0))
        gaps[key] = g if math.isfinite(g) else 0.0
    b_d = dyn.displacement_scale_m
    bl = Backlash(dyn.backlash.sun_planet + gaps["sun_planet"] / b_d,
                  dyn.backlash.planet_ring + gaps["planet_ring"] / b_d)
    return replace(dyn, sun_planet=series["sun_planet"], planet_ring=series["planet_ring"], backlash=bl,
                   reference_stiffness_n_per_m=dyn.k_ref)


def dynamics_with_means(dyn: ReducerDynamics, k_sun_planet_n_per_m: float | None = None,
                        k_planet_ring_n_per_m: float | None = None, backlash: float | None = None) -> ReducerDynamics:
    """``dyn`` with its stiffness shapes rescaled to given means [N/m] and, optionally, one
    dimensionless backlash for both meshes (the paper's Table 4 and 5 cases)."""
    out = replace(dyn, reference_stiffness_n_per_m=dyn.k_ref)
    if k_sun_planet_n_per_m is not None:
        out = replace(out, sun_planet=out.sun_planet.scaled(k_sun_planet_n_per_m))
    if k_planet_ring_n_per_m is not None:
        out = replace(out, planet_ring=out.planet_ring.scaled(k_planet_ring_n_per_m))
    if backlash is not None:
        out = replace(out, backlash=Backlash(backlash, backlash))
    return out
