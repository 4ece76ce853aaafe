"""Backlash: the piecewise-linear dead zone of a mesh and its growth with wear.

Eq. 40/49: a mesh of half-clearance b transmits force only beyond it,

    f(x, b) = x - b   for x >  b
              0       for |x| <= b
              x + b   for x < -b,

and wear of the two flanks in contact opens the clearance to b + h_1 + h_2.
The dimensionless form (Eq. 44) divides x and b by the displacement scale b_d.
"""

from __future__ import annotations

from typing import Any, Callable, cast

import numpy as np
import numpy.typing as npt
from numba import njit

from sim_core.mesh.wear import WearState

__all__ = ["dead_zone", "dead_zone_slope", "dead_zone_array", "flank_force", "flank_force_slope", "worn_backlash"]


@njit(cache=True, inline="always")
def dead_zone(x: float, b: float) -> float:
    """f(x, b) of Eq. 40, written branch-free so that batched loops vectorise:
    f = x - b for x > b, x + b for x < -b, 0 in between."""
    return max(x - b, 0.0) + min(x + b, 0.0)


@njit(cache=True, inline="always")
def dead_zone_slope(x: float, b: float) -> float:
    """df/dx: 1 outside the clearance, 0 inside (the Jacobian of the dead zone)."""
    return 1.0 if abs(x) > b else 0.0


@njit(cache=True, inline="always")
def flank_force(x: float, k_drive: float, k_coast: float, gap_drive: float, gap_coast: float) -> float:
    """The mesh's elastic force with a clearance and a stiffness per flank (docs/model.md,
    "Flanks"): k_d (x - g_d) for x > g_d, k_c (x + g_c) for x < -g_c, 0 in between, with
    g_d = b + e_d(tau) and g_c = b + e_c(tau).  With k_d = k_c = k and g_d = g_c = b it is
    k f(x, b) of Eq. 40 to the last bit (the same two branch-free terms, one of them 0)."""
    return k_drive * max(x - gap_drive, 0.0) + k_coast * min(x + gap_coast, 0.0)


@njit(cache=True, inline="always")
def flank_force_slope(x: float, k_drive: float, k_coast: float, gap_drive: float, gap_coast: float) -> float:
    """d(flank_force)/dx: k_d on the drive flank, k_c on the coast flank, 0 in the clearance
    (both where wear-free flanks overlap, g_d + g_c < 0: a preloaded mesh)."""
    return (k_drive if x > gap_drive else 0.0) + (k_coast if x < -gap_coast else 0.0)


def dead_zone_array(x: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """Vectorised f(x, b) for numpy arrays (same formula as :func:`dead_zone`)."""
    x = np.asarray(x, dtype=float)
    return np.maximum(x - b, 0.0) + np.minimum(x + b, 0.0)


def worn_backlash(b_m: float, state: WearState, statistic: str = "mean") -> dict[str, float]:
    """Half-clearance [m] of both meshes after wear: b + h_1 + h_2 (Eq. 40).

    h_1 + h_2 is the sum of the wear depths of the two flanks that meet at
    each contact position; ``statistic`` reduces it over the contact path
    ("mean": the clearance averaged over a mesh cycle, the default; "max":
    the largest clearance the mesh passes through).
    """
    if b_m < 0:
        raise ValueError(f"b_m = {b_m!r} is invalid: allowed [0, inf)")
    red = cast("Callable[..., Any] | None", {"mean": np.mean, "max": np.max}.get(statistic))
    if red is None:
        raise ValueError(f"statistic = {statistic!r} is invalid: allowed 'mean' or 'max'")
    return {
        "sun_planet": b_m + float(red(state.sun_planet.total)),
        "planet_ring": b_m + float(red(state.planet_ring.total)),
    }
