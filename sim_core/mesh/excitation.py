"""Mesh excitations handed to the dynamic model: TVMS Fourier series (Eq. 47).

k_l(tau) = k_mean,l + sum_u k_u,l cos(2 pi u tau + phi_u,l), tau the time in
mesh cycles (Omega_m t / 2 pi in the dimensionless model), counted from the
instant a sun-planet tooth pair of planet 0 passes its pitch point.  The
planet-ring series already contains the relative phase gamma_rs of
:func:`sim_core.mesh.geometry.planet_mesh_phases`, so the model needs no further
phasing for the symmetric set.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, TypedDict

import numpy as np
import numpy.typing as npt

from sim_core.mesh.fourier import cosine_series
from sim_core.mesh.geometry import planet_mesh_phases
from sim_core.mesh.params import PlanetarySet
from sim_core.mesh.stiffness import MeshStiffness, mesh_stiffness

if TYPE_CHECKING:
    from sim_core.mesh.wear import WearState

__all__ = ["MeshExcitation", "PlanetaryExcitation", "planetary_excitation"]


@dataclass(frozen=True)
class MeshExcitation:
    """Fourier series of one mesh's stiffness.

    mean_n_per_m: k_mean [N/m]; amplitudes_n_per_m: k_u [N/m], u = 1..n;
    phases_rad: phi_u [rad]; stiffness: the sampled cycle it came from.
    """

    mean_n_per_m: float
    amplitudes_n_per_m: np.ndarray
    phases_rad: np.ndarray
    stiffness: MeshStiffness

    def evaluate(self, tau: npt.ArrayLike) -> np.ndarray:
        """k(tau) [N/m] from the truncated series."""
        return cosine_series(self.mean_n_per_m, self.amplitudes_n_per_m, self.phases_rad, tau)


class PlanetaryExcitation(TypedDict):
    """The two meshes' excitations of a planetary set (:func:`planetary_excitation`)."""

    sun_planet: MeshExcitation
    planet_ring: MeshExcitation  # counted from the sun-planet mesh's pitch passage
    gamma_rs: float  # planet-ring phase behind the sun-planet mesh [mesh cycles]


def planetary_excitation(pset: PlanetarySet, wear_state: WearState | None = None, n_harmonics: int = 10,
                         n_points: int = 400) -> PlanetaryExcitation:
    """Sun-planet and planet-ring MeshExcitation, healthy or at a WearState."""
    if wear_state is None:
        sp = mesh_stiffness(pset.sun_planet, n_points)
        rp = mesh_stiffness(pset.planet_ring, n_points)
    else:
        sw = wear_state.stiffness_wear(pset)
        sp = mesh_stiffness(pset.sun_planet, n_points, *sw["sun_planet"])
        rp = mesh_stiffness(pset.planet_ring, n_points, *sw["planet_ring"])
    gamma = planet_mesh_phases(pset)["gamma_rs"]
    m_sp, a_sp, p_sp = sp.harmonics(n_harmonics)
    # Ring mesh counted from its own pitch passage, which happens gamma_rs later.
    m_rp, a_rp, p_rp = rp.harmonics(n_harmonics)
    u = np.arange(1, n_harmonics + 1)
    p_rp = np.angle(np.exp(1j * (p_rp - 2 * np.pi * u * gamma)))
    return {
        "sun_planet": MeshExcitation(m_sp, a_sp, p_sp, sp),
        "planet_ring": MeshExcitation(m_rp, a_rp, p_rp, rp),
        "gamma_rs": gamma,
    }
