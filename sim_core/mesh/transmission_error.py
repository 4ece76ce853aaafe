"""Transmission error of the worn meshes, per mesh and per flank (issue #13, item 1).

Wear removes material from the flanks; the removed depth, seen along the line of action,
is a profile error that the mesh passes through once per mesh cycle: a static
transmission error (Ding & Kahraman, J. Sound Vib. 307 (2007); Bajpai, Kahraman &
Anderson, J. Tribology 126 (2004)).  The equations, with the measured numbers, are in
docs/mesh-physics.md ("Transmission error of the worn mesh").  In short:

* **Flanks.**  ``drive``: the flanks that carry the sun torque and wear (the ones of
  :meth:`sim_core.mesh.wear.WearState.stiffness_wear`).  ``coast``: the opposite flanks, met
  when the mesh force reverses.  A gear's coast flank in one mesh is its unworn back flank,
  except for the planet: its coast flank in the sun mesh is the flank that the ring mesh
  wears, and vice versa.  The coast wear of each gear is its drive wear with the loaded and
  the opposite flank swapped (:func:`mesh_flank_wear`).
* **Pair error.**  Tooth pair i in contact at line-of-action position s_i(tau):
  e_i(tau) = [h_1(r_1(s_i)) + h_2(r_2(s_i))] cos(0), with h_g the wear depth of the loaded
  flank of gear g at the radius r_g of its contact point.  The wear depth is normal to the
  profile, and the profile normal at an involute contact point *is* the line of action, so
  the projection factor is cos(0) = 1.  e_i > 0 is material removed: the driven gear lags.
* **Unloaded composite error** (the stiffness-weighted mean over the pairs in contact):
  e(tau) = sum_i k_i(tau) e_i(tau) / sum_i k_i(tau), k_i the pair stiffness of
  :func:`sim_core.mesh.stiffness.pair_stiffness` with the worn (thinned) teeth of that flank.
  It is the error that a linear mesh force sum_i k_i (x - e_i) = k(tau) (x - e(tau)) sees
  while every geometric pair is loaded.
* **Loaded static transmission error** at a mesh load F > 0: the approach delta along the
  line of action that solves F = sum_i k_i max(0, delta - e_i) (pairs touch only once the
  approach beyond the first contact, delta - min e, exceeds their gap e_i - min e);
  STE(tau) = delta(tau).  While every pair is loaded STE = e(tau) + F / k(tau): the
  unloaded error plus the load's deflection.  ``equivalent_error`` = STE - F/k(tau) is the
  error a linear k(tau) model must see to reproduce the loaded STE at this F; it differs
  from e(tau) where wear has separated a pair from the load, which makes it load
  dependent.  The loaded STE itself must *not* be fed as the error of a model that already
  has the mesh force k(tau) x: its F/k(tau) part is the deflection that k(tau) x produces
  again, so the stiffness would be counted twice.
* **Phase tau** in mesh cycles, in the sense of rotation (the same for both flanks): on the
  drive flank the reference pair sits at s = s_start + tau p_b (it enters at the driver's
  root), on the coast flank at s = s_end - tau p_b (it enters at the driver's tip).
  Harmonics are counted from the flank's own pitch-point passage, as in
  :meth:`sim_core.mesh.stiffness.MeshStiffness.harmonics`; the offset between the drive and the
  coast pitch passages (about 1/2 mesh cycle for standard teeth and small backlash) is not
  applied here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numba import njit

from sim_core.mesh.fourier import fourier_coefficients
from sim_core.mesh.geometry import MeshGeometry, mesh_geometry
from sim_core.mesh.params import PlanetarySet
from sim_core.mesh.stiffness import FlankWear, pair_stiffness
from sim_core.mesh.wear import WearState, nominal_mesh_load

__all__ = [
    "FLANKS",
    "MESHES",
    "MeshFlankWear",
    "TransmissionError",
    "LoadedTransmissionError",
    "Harmonics",
    "mesh_flank_wear",
    "transmission_error",
    "planetary_transmission_errors",
    "solve_approach",
    "transmission_error_report",
]

FLANKS = ("drive", "coast")
MESHES = ("sun_planet", "planet_ring")


def _check_choice(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} = {value!r} is invalid: allowed {', '.join(map(repr, allowed))}")


@dataclass(frozen=True)
class MeshFlankWear:
    """Wear [m] of the four flanks that matter for one flank of one mesh.

    driver_loaded / driven_loaded: the flanks in contact (their depths make the pair error);
    driver_other / driven_other: the back flanks, which only thin the teeth (stiffness).
    ``None`` is an unworn flank.
    """

    driver_loaded: FlankWear | None = None
    driver_other: FlankWear | None = None
    driven_loaded: FlankWear | None = None
    driven_other: FlankWear | None = None

    @property
    def stiffness_wear(self) -> tuple[tuple[FlankWear | None, FlankWear | None], tuple[FlankWear | None, FlankWear | None]]:
        """(driver_wear, driven_wear) as :func:`sim_core.mesh.stiffness.pair_stiffness` takes them."""
        return (self.driver_loaded, self.driver_other), (self.driven_loaded, self.driven_other)

    def swapped(self) -> "MeshFlankWear":
        """The other flank of the same mesh: loaded and back flank exchanged on both gears."""
        return MeshFlankWear(self.driver_other, self.driver_loaded, self.driven_other, self.driven_loaded)

    def pair_error(self, geom: MeshGeometry, s: np.ndarray) -> np.ndarray:
        """e_i [m] of a pair contacting at s: h_1(r_1(s)) + h_2(r_2(s)), projected on the
        line of action with cos(0) = 1 (the involute's profile normal is the line of action)."""
        s = np.asarray(s, dtype=float)
        e = np.zeros(s.shape)
        if self.driver_loaded is not None:
            e = e + self.driver_loaded.at(geom.radius_driver(s))
        if self.driven_loaded is not None:
            e = e + self.driven_loaded.at(geom.radius_driven(s))
        return e


def mesh_flank_wear(pset: PlanetarySet, state: WearState | None, mesh: str, flank: str) -> MeshFlankWear:
    """The flank wear of ``mesh`` ("sun_planet" or "planet_ring") on ``flank`` ("drive" or
    "coast") at a wear state (``None``: unworn).  Drive: the tuples of
    :meth:`WearState.stiffness_wear`; coast: the same with loaded and back flanks swapped."""
    _check_choice("mesh", mesh, MESHES)
    _check_choice("flank", flank, FLANKS)
    if state is None:
        return MeshFlankWear()
    (d_l, d_o), (n_l, n_o) = state.stiffness_wear(pset)[mesh]
    drive = MeshFlankWear(d_l, d_o, n_l, n_o)
    return drive if flank == "drive" else drive.swapped()


@dataclass(frozen=True)
class Harmonics:
    """x(tau) = mean + sum_u amplitudes[u-1] cos(2 pi u tau + phases[u-1]), tau from the
    pitch-point passage; peak_to_peak is that of the sampled cycle (not of the series)."""

    mean: float
    amplitudes: np.ndarray
    phases_rad: np.ndarray
    peak_to_peak: float

    @staticmethod
    def of(samples: np.ndarray, n: int, shift: float) -> "Harmonics":
        mean, amp, ph = fourier_coefficients(samples, n, shift)
        return Harmonics(mean, amp, ph, float(np.ptp(samples)))

    def as_dict(self, unit: str) -> dict[str, Any]:
        return {f"mean_{unit}": self.mean, f"amplitude_{unit}": self.amplitudes,
                "phase_rad": self.phases_rad, f"peak_to_peak_{unit}": self.peak_to_peak}


@njit(cache=True)
def _approach(k: np.ndarray, e: np.ndarray, load: float, delta: np.ndarray, force: np.ndarray) -> None:
    """Row by row: delta solving load = sum_j k_j max(0, delta - e_j) over pairs with k_j > 0
    (exact: add pairs in increasing gap until the next gap exceeds the approach)."""
    n, m = k.shape
    for i in range(n):
        order = np.argsort(e[i])
        ck = 0.0
        cke = 0.0
        d = math.nan
        for jj in range(m):
            j = order[jj]
            if k[i, j] <= 0.0:
                continue
            ck += k[i, j]
            cke += k[i, j] * e[i, j]
            d = (load + cke) / ck
            nxt = math.inf
            for ll in range(jj + 1, m):
                if k[i, order[ll]] > 0.0:
                    nxt = e[i, order[ll]]
                    break
            if d <= nxt:
                break
        delta[i] = d
        for j in range(m):
            force[i, j] = k[i, j] * max(0.0, d - e[i, j]) if k[i, j] > 0.0 else 0.0


def solve_approach(k_pair: np.ndarray, e_pair: np.ndarray, load_n: float) -> tuple[np.ndarray, np.ndarray]:
    """(delta [m] per row, pair forces [N]) of F = sum_i k_i max(0, delta - e_i).

    k_pair, e_pair: (phases, pairs) arrays; a pair with k = 0 is out of contact.  Every row
    needs one pair in contact; load_n > 0."""
    k = np.ascontiguousarray(k_pair, dtype=float)
    e = np.ascontiguousarray(e_pair, dtype=float)
    if k.ndim != 2 or k.shape != e.shape:
        raise ValueError(f"k_pair {k.shape} and e_pair {e.shape} are invalid: allowed equal (phases, pairs) shapes")
    if not (load_n > 0 and math.isfinite(load_n)):
        raise ValueError(f"load_n = {load_n!r} is invalid: allowed (0, inf) N")
    if np.any(k < 0) or not np.all(np.any(k > 0, axis=1)) or not np.all(np.isfinite(e)):
        raise ValueError("k_pair / e_pair are invalid: allowed k >= 0 with one pair in contact per phase, finite e")
    delta = np.empty(k.shape[0])
    force = np.empty_like(k)
    _approach(k, e, float(load_n), delta, force)
    return delta, force


@dataclass(frozen=True)
class LoadedTransmissionError:
    """Loaded static transmission error of one mesh flank at mesh load ``load_n`` [N].

    ste: STE(tau) = delta(tau) [m]; pair_force: the load of each pair [N] (sums to load_n);
    equivalent_error: STE - load_n / k(tau) [m], the error of a linear k(tau) model that
    reproduces the STE at this load (= the unloaded error while all pairs are loaded)."""

    source: "TransmissionError"
    load_n: float
    ste: np.ndarray
    pair_force: np.ndarray

    @property
    def loaded_pairs(self) -> np.ndarray:
        return np.sum(self.pair_force > 0, axis=1)

    @property
    def equivalent_error(self) -> np.ndarray:
        return self.ste - self.load_n / self.source.k

    def harmonics(self, n: int = 10) -> Harmonics:
        return Harmonics.of(self.ste, n, self.source.pitch_phase)

    def equivalent_harmonics(self, n: int = 10) -> Harmonics:
        return Harmonics.of(self.equivalent_error, n, self.source.pitch_phase)


@dataclass(frozen=True)
class TransmissionError:
    """Pair errors and pair stiffnesses of one mesh flank over one mesh cycle.

    phase: tau in [0, 1) from the reference pair's entry into contact, in the sense of
    rotation; s: (phases, pairs) line-of-action positions of the pairs (NaN out of
    contact); k_pair [N/m] (0 out of contact) and e_pair [m] (0 out of contact)."""

    geometry: MeshGeometry
    flank: str
    phase: np.ndarray
    s: np.ndarray
    k_pair: np.ndarray
    e_pair: np.ndarray

    def __post_init__(self) -> None:
        _check_choice("flank", self.flank, FLANKS)

    @property
    def k(self) -> np.ndarray:
        """Mesh stiffness k(tau) = sum_i k_i [N/m]."""
        return cast(np.ndarray, np.sum(self.k_pair, axis=1))

    @property
    def unloaded(self) -> np.ndarray:
        """e(tau) = sum_i k_i e_i / sum_i k_i [m]."""
        return cast(np.ndarray, np.sum(self.k_pair * self.e_pair, axis=1) / self.k)

    @property
    def pitch_phase(self) -> float:
        """tau at which the reference pair passes the pitch point."""
        g = self.geometry
        d = g.s_pitch - g.s_start if self.flank == "drive" else g.s_end - g.s_pitch
        return (d / g.base_pitch) % 1.0

    def loaded(self, load_n: float) -> LoadedTransmissionError:
        """The loaded STE at mesh load ``load_n`` [N] (> 0)."""
        delta, force = solve_approach(self.k_pair, self.e_pair, load_n)
        return LoadedTransmissionError(self, float(load_n), delta, force)

    def harmonics(self, n: int = 10) -> Harmonics:
        """Harmonics of the unloaded error e(tau) [m]."""
        return Harmonics.of(self.unloaded, n, self.pitch_phase)

    def stiffness_harmonics(self, n: int = 10) -> Harmonics:
        """Harmonics of this flank's mesh stiffness k(tau) [N/m]."""
        return Harmonics.of(self.k, n, self.pitch_phase)


def transmission_error(geom: MeshGeometry, wear: MeshFlankWear = MeshFlankWear(), flank: str = "drive",
                       n_points: int = 400, n_gauss: int = 32) -> TransmissionError:
    """Pair errors and pair stiffnesses of one mesh flank at ``n_points`` phases.

    The pair stiffness is :func:`sim_core.mesh.stiffness.pair_stiffness` with ``wear``'s thinned
    teeth; on the coast flank the pairs run from s_end towards s_start."""
    _check_choice("flank", flank, FLANKS)
    if int(n_points) != n_points or n_points < 16:
        raise ValueError(f"n_points = {n_points!r} is invalid: allowed an integer >= 16")
    phase = np.arange(int(n_points)) / n_points
    pb = geom.base_pitch
    n_max = int(math.ceil(geom.contact_ratio)) + 1
    steps = (phase[:, None] + np.arange(n_max)[None, :]) * pb
    if flank == "drive":
        s = geom.s_start + steps
        inside = s <= geom.s_end + 1e-15
    else:
        s = geom.s_end - steps
        inside = s >= geom.s_start - 1e-15
    kp = np.zeros_like(s)
    ep = np.zeros_like(s)
    kp[inside] = pair_stiffness(geom, s[inside], *wear.stiffness_wear, n_gauss=n_gauss)
    ep[inside] = wear.pair_error(geom, s[inside])
    return TransmissionError(geom, flank, phase, np.where(inside, s, np.nan), kp, ep)


def planetary_transmission_errors(pset: PlanetarySet, state: WearState | None = None, n_points: int = 400,
                                  n_gauss: int = 32) -> dict[str, dict[str, TransmissionError]]:
    """TransmissionError of both meshes and both flanks at a wear state (``None``: healthy)."""
    out: dict[str, dict[str, TransmissionError]] = {}
    for name, mesh in (("sun_planet", pset.sun_planet), ("planet_ring", pset.planet_ring)):
        geom = mesh_geometry(mesh)
        out[name] = {fl: transmission_error(geom, mesh_flank_wear(pset, state, name, fl), fl, n_points, n_gauss)
                     for fl in FLANKS}
    return out


def transmission_error_report(pset: PlanetarySet, state: WearState | None, sun_torque_nm: float,
                              n_harmonics: int = 5, n_points: int = 400) -> dict[str, Any]:
    """The ``transmission_error`` block of ``wear-reducer mesh --json``.

    Per mesh and flank: harmonics [m] of the unloaded error and of the loaded STE at the
    nominal mesh load W = T_s / (N r_b,s), the flank's stiffness harmonics [N/m], and, when
    worn, the healthy loaded STE and stiffness for comparison."""
    load = nominal_mesh_load(pset, sun_torque_nm)
    worn = planetary_transmission_errors(pset, state, n_points)
    healthy = planetary_transmission_errors(pset, None, n_points) if state is not None else None
    out: dict[str, Any] = {
        "load_n": load,
        "load": "nominal mesh load W = T_s / (N r_b,s)",
        "reference": "tau from the flank's pitch-point passage, in the sense of rotation",
        "projection": "wear depth normal to the involute = along the line of action (factor 1)",
    }
    for name in MESHES:
        out[name] = {}
        for fl in FLANKS:
            te = worn[name][fl]
            ld = te.loaded(load)
            d: dict[str, Any] = {
                "unloaded": te.harmonics(n_harmonics).as_dict("m"),
                "loaded": ld.harmonics(n_harmonics).as_dict("m"),
                "loaded_equivalent_error": ld.equivalent_harmonics(n_harmonics).as_dict("m"),
                "stiffness": te.stiffness_harmonics(n_harmonics).as_dict("n_per_m"),
                "min_loaded_pairs": int(ld.loaded_pairs.min()),
                "pitch_phase": te.pitch_phase,
            }
            if healthy is not None:
                h = healthy[name][fl]
                d["healthy_loaded"] = h.loaded(load).harmonics(n_harmonics).as_dict("m")
                d["healthy_stiffness"] = h.stiffness_harmonics(n_harmonics).as_dict("n_per_m")
            out[name][fl] = d
    return out
