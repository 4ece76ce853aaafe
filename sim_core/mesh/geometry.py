"""Involute spur-gear geometry: line of action, contact path, contact zones.

Conventions (docs/mesh-physics.md, section "Geometry"):

* Positions on the line of action are distances ``s`` [m] from T1, the point
  where the line of action touches the driver's base circle, counted towards
  the pitch point.  The driver's involute at the contact point has radius of
  curvature rho_1 = s; the driven gear's is rho_2 = a sin(alpha) - s for an
  external mesh and rho_2 = s + a sin(alpha) for an internal one (T2 lies
  behind T1).
* The contact path is the part of the line of action inside the driver's tip
  circle and inside (external) or outside (internal) the driven tip circle.
  It is computed here by intersecting the line with the tip circles in the
  plane; the textbook contact-ratio formula is used only by the tests, as an
  independent check.
* A point of a gear at radius r has pressure angle alpha_r = acos(r_b / r)
  and roll angle tan(alpha_r) = rho / r_b.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, TypedDict, cast

import numpy as np
import numpy.typing as npt

from sim_core.mesh.params import Gear, MeshPair, PlanetarySet
from sim_core.validate import ParameterError

__all__ = [
    "involute",
    "MeshGeometry",
    "mesh_geometry",
    "tooth_half_angle",
    "force_angle",
    "profile_radius_range",
]


def involute(alpha: npt.ArrayLike) -> Any:
    """inv(alpha) = tan(alpha) - alpha."""
    return np.tan(alpha) - alpha


def _line_circle(t0: np.ndarray, u: np.ndarray, centre: np.ndarray, radius: float) -> tuple[float, float] | None:
    """Parameters s where the line t0 + s u meets the circle, or None."""
    d = t0 - centre
    b = float(d @ u)
    c = float(d @ d) - radius * radius
    disc = b * b - c
    if disc < 0:
        return None
    q = math.sqrt(disc)
    return -b - q, -b + q


@dataclass(frozen=True)
class MeshGeometry:
    """Geometry of one mesh along its line of action (all lengths in m).

    s_start, s_end: ends of the contact path (distances from T1);
    s_pitch: the pitch point; t1t2: |T1 T2| = a sin(alpha) with the sign
    convention above; base_pitch p_b; contact_ratio eps = (s_end - s_start)/p_b.
    """

    mesh: MeshPair
    center_distance: float
    pressure_angle: float
    t1t2: float
    s_start: float
    s_end: float
    s_pitch: float
    base_pitch: float

    @property
    def contact_ratio(self) -> float:
        return (self.s_end - self.s_start) / self.base_pitch

    @property
    def path_length(self) -> float:
        return self.s_end - self.s_start

    def rho_driver(self, s: npt.ArrayLike) -> np.ndarray:
        """Radius of curvature of the driver's involute at contact position s [m]."""
        return np.asarray(s, dtype=float)

    def rho_driven(self, s: npt.ArrayLike) -> np.ndarray:
        """Radius of curvature of the driven involute at s [m]."""
        s = np.asarray(s, dtype=float)
        return s + self.t1t2 if self.mesh.internal else self.t1t2 - s

    def radius_driver(self, s: npt.ArrayLike) -> np.ndarray:
        """Radius on the driver of the point that contacts at s [m]."""
        return np.hypot(self.mesh.driver.base_radius, self.rho_driver(s))

    def radius_driven(self, s: npt.ArrayLike) -> np.ndarray:
        return np.hypot(self.mesh.driven.base_radius, self.rho_driven(s))

    def pressure_angle_driver(self, s: npt.ArrayLike) -> np.ndarray:
        """Pressure angle [rad] of the driver's profile point contacting at s."""
        return np.arctan2(self.rho_driver(s), self.mesh.driver.base_radius)

    def pressure_angle_driven(self, s: npt.ArrayLike) -> np.ndarray:
        return np.arctan2(self.rho_driven(s), self.mesh.driven.base_radius)

    def pairs_in_contact(self, s: npt.ArrayLike) -> np.ndarray:
        """Number of tooth pairs in contact while one pair is at position s."""
        s = np.asarray(s, dtype=float)
        pb = self.base_pitch
        n_ahead = np.floor((self.s_end - s) / pb + 1e-12)
        n_behind = np.floor((s - self.s_start) / pb + 1e-12)
        return (1 + n_ahead + n_behind).astype(int)

    def zone_boundaries(self) -> dict[str, dict[str, float]]:
        """Single/double contact boundaries on the path (for 1 < eps < 2).

        Returns the path ends and the single-contact interval
        [s_end - p_b, s_start + p_b] as positions and as pressure angles
        (deg) of the driver and of the driven profile.
        """
        pb = self.base_pitch
        pts = {
            "start": self.s_start,
            "single_start": self.s_end - pb,
            "pitch": self.s_pitch,
            "single_end": self.s_start + pb,
            "end": self.s_end,
        }
        if self.contact_ratio >= 2.0 or self.contact_ratio <= 1.0:
            pts.pop("single_start")
            pts.pop("single_end")
        return {
            k: {
                "s_m": v,
                "driver_pressure_angle_deg": math.degrees(float(self.pressure_angle_driver(v))),
                "driven_pressure_angle_deg": math.degrees(float(self.pressure_angle_driven(v))),
            }
            for k, v in pts.items()
        }


def mesh_geometry(mesh: MeshPair) -> MeshGeometry:
    """Line of action and contact path of a mesh, from tip-circle intersections.

    Raises ParameterError when the contact path reaches below a base circle
    (involute interference) or has a contact ratio below 1.
    """
    g1, g2 = mesh.driver, mesh.driven
    alpha = g1.pressure_angle
    a = mesh.center_distance
    r1 = g1.pitch_radius
    o1 = np.zeros(2)
    # Pitch point P on O1O2; internal ring centre lies behind O1 as seen from P.
    o2 = np.array([0.0, -a]) if mesh.internal else np.array([0.0, a])
    p = np.array([0.0, r1])
    u = np.array([math.cos(alpha), math.sin(alpha)])
    t1 = p - r1 * math.sin(alpha) * u  # foot of the perpendicular from O1
    s_t2 = float((o2 - t1) @ u)  # position of T2
    s_pitch = r1 * math.sin(alpha)

    # The line of action passes through the pitch point, inside the driver's tip circle: it always crosses it.
    hit1 = cast("tuple[float, float]", _line_circle(t1, u, o1, g1.tip_radius))
    hit2 = _line_circle(t1, u, o2, g2.tip_radius)
    s_end = hit1[1]
    if mesh.internal:
        # Contact lies outside the internal tip circle, on the pitch point's side.
        if hit2 is None or not hit2[1] < s_pitch:
            raise ParameterError("driven.teeth", g2.teeth, "an internal tip circle that leaves the pitch point outside it")
        s_start = hit2[1]
    else:
        s_start = cast("tuple[float, float]", hit2)[0]  # external: the pitch point lies inside the driven tip circle
    if s_start <= 0.0:
        raise ParameterError(
            "driven.teeth", g2.teeth,
            f"a tip circle that keeps contact above the driver's base circle (interference with driver teeth = {g1.teeth})",
        )
    if not mesh.internal and s_end >= s_t2:
        raise ParameterError(
            "driver.teeth", g1.teeth,
            f"a tip circle that keeps contact above the driven base circle (interference with driven teeth = {g2.teeth})",
        )
    geom = MeshGeometry(
        mesh=mesh,
        center_distance=a,
        pressure_angle=alpha,
        t1t2=abs(s_t2),
        s_start=float(s_start),
        s_end=float(s_end),
        s_pitch=s_pitch,
        base_pitch=g1.base_pitch,
    )
    if geom.contact_ratio <= 1.0:
        raise ParameterError("contact_ratio", round(geom.contact_ratio, 4), "> 1 (continuous contact)")
    return geom


# -- tooth profile in the tooth's own frame ----------------------------------

def tooth_half_angle(gear: Gear, r: npt.ArrayLike) -> np.ndarray:
    """Half angular tooth thickness psi(r) [rad] at radius r.

    External: psi = pi/(2z) + inv(alpha_0) - inv(alpha_r); below the base
    circle the tooth is continued with the base-circle thickness (the usual
    assumption of the potential energy method), psi = asin(y_b / r).
    Internal: the ring tooth fills the space of a mating external tooth,
    psi = pi/(2z) - inv(alpha_0) + inv(alpha_r).
    """
    r = np.asarray(r, dtype=float)
    rb = gear.base_radius
    z = gear.teeth
    inv0 = float(involute(gear.pressure_angle))
    alpha_r = np.arccos(np.clip(rb / r, -1.0, 1.0))
    if gear.internal:
        return math.pi / (2 * z) - inv0 + involute(alpha_r)
    psi = math.pi / (2 * z) + inv0 - involute(alpha_r)
    yb = rb * math.sin(math.pi / (2 * z) + inv0)
    return np.where(r >= rb, psi, np.arcsin(np.clip(yb / r, -1.0, 1.0)))


def force_angle(gear: Gear, r: npt.ArrayLike) -> np.ndarray:
    """Angle alpha_m [rad] between the contact force at radius r and the
    perpendicular to the tooth centreline: alpha_r - psi (external),
    alpha_r + psi (internal)."""
    r = np.asarray(r, dtype=float)
    alpha_r = np.arccos(np.clip(gear.base_radius / r, -1.0, 1.0))
    psi = tooth_half_angle(gear, r)
    return alpha_r + psi if gear.internal else alpha_r - psi


def profile_radius_range(geom: MeshGeometry, which: str) -> tuple[float, float]:
    """(min, max) radius of the active profile of the driver or driven gear."""
    f = geom.radius_driver if which == "driver" else geom.radius_driven
    r = f(np.array([geom.s_start, geom.s_end]))
    return float(r.min()), float(r.max())


class MeshPhases(TypedDict):
    """Mesh phasing of a planetary set (:func:`planet_mesh_phases`), in mesh cycles."""

    gamma_s: list[float]  # sun-planet mesh of planet j behind planet 0's
    gamma_r: list[float]  # planet-ring mesh of planet j behind planet 0's
    gamma_rs: float  # planet-ring mesh behind the same planet's sun-planet mesh
    in_phase: bool  # all planets mesh in phase


def planet_mesh_phases(pset: PlanetarySet) -> MeshPhases:
    """Mesh phasing of a planetary set, in fractions of a mesh cycle.

    Planet j sits at psi_j = 2 pi j / N.  Its sun-planet mesh lags planet 0's
    by gamma_s,j = Z_s psi_j / (2 pi) mod 1 and its planet-ring mesh by
    gamma_r,j = -Z_r psi_j / (2 pi) mod 1 (Parker & Lin 2004); with (Z_s + Z_r)/N
    integer both are equal, and with Z_s/N integer all planets mesh in phase.

    gamma_rs is the phase of the planet-ring mesh relative to the sun-planet
    mesh of the same planet, each counted from a tooth pair passing its pitch
    point.  The two pitch points are diametrically opposite on the planet
    and are met by opposite flanks: when a flank meets the sun-side pitch
    point, the nearest opposite flank is (Z_p/2 - 1/2) pitches away from the
    ring-side one, so gamma_rs = 0 for odd Z_p and 1/2 for even Z_p
    (docs/mesh-physics.md, "Mesh phasing").
    """
    n = pset.n_planets
    zs, zp, zr = pset.sun.teeth, pset.planet.teeth, pset.ring.teeth
    gs = [(zs * j / n) % 1.0 for j in range(n)]
    gr = [(-zr * j / n) % 1.0 for j in range(n)]
    return {"gamma_s": gs, "gamma_r": gr, "gamma_rs": 0.5 * float(zp % 2 == 0), "in_phase": all(g == 0 for g in gs)}
