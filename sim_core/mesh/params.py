"""Frozen parameter sets of the mesh physics, validated once at construction.

All quantities are SI (m, Pa, N, rad) unless the field name says otherwise
(``pressure_angle_deg``).  Every invalid value raises :class:`ParameterError`,
which names the parameter, the value and the allowed range.

The defaults reproduce the paper's gear set (Table 2): Zs/Zp/Zr = 48/24/96,
m = 2.5 mm, 20 deg, b = 25 mm, E = 2.06e11 Pa, nu = 0.3, three planets.
Table 2's "base circle radius" column (98.75, 49.334, 197.335 mm) is *not*
used: it equals 1.75 z m cos(20 deg)/2, as if m were 4.375 mm, and would lie
outside the tip circles of an m = 2.5 mm gear.  We use r_b = z m cos(alpha)/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import cast

from sim_core.validate import ParameterError, check_int, check_range

__all__ = [
    "Material",
    "Gear",
    "MeshPair",
    "PlanetarySet",
    "WearParams",
    "STEEL",
]


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic gear material.

    youngs_modulus_pa: Young's modulus E [Pa], > 0.
    poisson_ratio: Poisson's ratio nu [-], in (0, 0.5).
    """

    youngs_modulus_pa: float = 2.06e11
    poisson_ratio: float = 0.3

    def __post_init__(self) -> None:
        check_range("youngs_modulus_pa", self.youngs_modulus_pa, 0.0, None)
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.5)

    @property
    def shear_modulus_pa(self) -> float:
        """G = E / (2 (1 + nu)) [Pa] (paper Eq. 29)."""
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))


STEEL = Material()


@dataclass(frozen=True)
class Gear:
    """A standard (unshifted) involute spur gear, external or internal.

    teeth: tooth count z [-].  External gears need z >= 2 h_a*/sin^2(alpha)
        (the conventional undercut limit, 17 at 20 deg); internal gears z >= 20.
    module_m: module m [m], > 0.
    face_width_m: face width L [m], > 0.
    pressure_angle_deg: standard pressure angle alpha_0 [deg], in [10, 35].
    internal: True for an internal (ring) gear.
    bore_radius_m: external gear: radius of the shaft hole (bore) r_int [m],
        which sets Sainsot's fillet-foundation ratio h = r_f / r_int; internal
        gear: outer radius of the ring rim [m].  ``None`` takes the documented
        default of :meth:`default_bore_radius` (see docs/mesh-physics.md).
    addendum_coef, dedendum_coef: h_a* = 1 and h_f* = 1.25 (ISO 53 profile).
    material: the gear's :class:`Material`.
    """

    teeth: int
    module_m: float = 2.5e-3
    face_width_m: float = 25e-3
    pressure_angle_deg: float = 20.0
    internal: bool = False
    bore_radius_m: float | None = None
    addendum_coef: float = 1.0
    dedendum_coef: float = 1.25
    material: Material = field(default_factory=Material)

    def __post_init__(self) -> None:
        check_range("module_m", self.module_m, 0.0, 0.1)
        check_range("face_width_m", self.face_width_m, 0.0, 2.0)
        check_range("pressure_angle_deg", self.pressure_angle_deg, 10.0, 35.0, False, False)
        check_range("addendum_coef", self.addendum_coef, 0.0, 2.0)
        check_range("dedendum_coef", self.dedendum_coef, self.addendum_coef, 3.0)
        if self.internal:
            check_int("teeth", self.teeth, 20)
        else:
            zmin = int(2 * self.addendum_coef / math.sin(math.radians(self.pressure_angle_deg)) ** 2)
            check_int("teeth", self.teeth, zmin)
        object.__setattr__(self, "teeth", int(self.teeth))
        if not isinstance(self.material, Material):
            raise ParameterError("material", self.material, "a sim_core.mesh.params.Material")
        if self.bore_radius_m is None:
            object.__setattr__(self, "bore_radius_m", self.default_bore_radius())
        rf = self.root_radius
        if self.internal:
            check_range("bore_radius_m (ring rim outer radius)", self.bore_radius_m, rf, 10 * rf)
            if self.tip_radius <= self.base_radius:
                raise ParameterError("teeth", self.teeth,
                                     "enough teeth that the internal tip circle lies outside the base circle")
        else:
            check_range("bore_radius_m", self.bore_radius_m, 0.0, rf)

    def default_bore_radius(self) -> float:
        """Documented default body radius [m].

        External gears: r_int = r_f / 2 (Sainsot's h = 2, a gear on a shaft
        or on a planet pin bearing).  Internal gears: a rim of 3.5 modules
        outside the root circle, r_rim = r_f + 3.5 m.
        """
        if self.internal:
            return self.root_radius + 3.5 * self.module_m
        return 0.5 * self.root_radius

    # -- derived radii (m) -------------------------------------------------
    @property
    def pressure_angle(self) -> float:
        """alpha_0 [rad]."""
        return math.radians(self.pressure_angle_deg)

    @property
    def pitch_radius(self) -> float:
        """r = z m / 2 [m]."""
        return 0.5 * self.teeth * self.module_m

    @property
    def base_radius(self) -> float:
        """r_b = r cos(alpha_0) [m]."""
        return self.pitch_radius * math.cos(self.pressure_angle)

    @property
    def tip_radius(self) -> float:
        """r_a = r + h_a* m (external), r - h_a* m (internal) [m]."""
        s = -1.0 if self.internal else 1.0
        return self.pitch_radius + s * self.addendum_coef * self.module_m

    @property
    def root_radius(self) -> float:
        """r_f = r - h_f* m (external), r + h_f* m (internal) [m]."""
        s = 1.0 if self.internal else -1.0
        return self.pitch_radius + s * self.dedendum_coef * self.module_m

    @property
    def base_pitch(self) -> float:
        """p_b = pi m cos(alpha_0) [m]."""
        return math.pi * self.module_m * math.cos(self.pressure_angle)

    @property
    def inertia_kg_m2(self) -> float:
        """Polar moment of inertia of the gear blank [kg m^2].

        Steel (7850 kg/m^3) annulus between the bore and the pitch circle for
        external gears, between pitch circle and rim for the ring.  A
        geometry-derived value for the dynamic model, which the paper omits.
        """
        rho = 7850.0
        # bore_radius_m is never None after __post_init__ (it takes default_bore_radius()).
        r_in, r_out = sorted((self.pitch_radius, cast(float, self.bore_radius_m)))
        return 0.5 * rho * math.pi * self.face_width_m * (r_out**4 - r_in**4)


@dataclass(frozen=True)
class MeshPair:
    """One gear mesh: the driver (external) drives the driven gear.

    Both gears must share module and pressure angle; the driven gear may be
    internal.  The effective face width is the smaller of the two.
    """

    driver: Gear
    driven: Gear
    name: str = "mesh"

    def __post_init__(self) -> None:
        if self.driver.internal:
            raise ParameterError("driver.internal", True, "False (the driver must be an external gear)")
        if not math.isclose(self.driver.module_m, self.driven.module_m, rel_tol=1e-12):
            raise ParameterError("driven.module_m", self.driven.module_m, f"equal to driver.module_m = {self.driver.module_m}")
        if not math.isclose(self.driver.pressure_angle_deg, self.driven.pressure_angle_deg, rel_tol=1e-12):
            raise ParameterError(
                "driven.pressure_angle_deg", self.driven.pressure_angle_deg,
                f"equal to driver.pressure_angle_deg = {self.driver.pressure_angle_deg}",
            )
        if self.driven.internal and self.driven.teeth - self.driver.teeth < 10:
            raise ParameterError("driven.teeth", self.driven.teeth,
                                 f">= driver.teeth + 10 = {self.driver.teeth + 10} for an internal mesh")

    @property
    def internal(self) -> bool:
        return self.driven.internal

    @property
    def center_distance(self) -> float:
        """a = r_1 + r_2 (external) or r_2 - r_1 (internal) [m], standard centre distance."""
        r1, r2 = self.driver.pitch_radius, self.driven.pitch_radius
        return r2 - r1 if self.internal else r1 + r2

    @property
    def face_width(self) -> float:
        return min(self.driver.face_width_m, self.driven.face_width_m)


@dataclass(frozen=True)
class PlanetarySet:
    """A 2K-H planetary set: sun (input), N planets, fixed ring, carrier output.

    Validated: Z_s + 2 Z_p = Z_r (coaxiality of standard gears), equal planet
    spacing ((Z_s + Z_r)/N integer), and neighbouring planets whose tip
    circles do not overlap.
    """

    sun: Gear = field(default_factory=lambda: Gear(48))
    planet: Gear = field(default_factory=lambda: Gear(24))
    ring: Gear = field(default_factory=lambda: Gear(96, internal=True))
    n_planets: int = 3

    def __post_init__(self) -> None:
        if self.sun.internal:
            raise ParameterError("sun.internal", True, "False")
        if self.planet.internal:
            raise ParameterError("planet.internal", True, "False")
        if not self.ring.internal:
            raise ParameterError("ring.internal", False, "True")
        check_int("n_planets", self.n_planets, 1)
        zs, zp, zr = self.sun.teeth, self.planet.teeth, self.ring.teeth
        if zs + 2 * zp != zr:
            raise ParameterError("ring.teeth", zr, f"Z_s + 2 Z_p = {zs + 2 * zp} (coaxial standard gears)")
        n = int(self.n_planets)
        object.__setattr__(self, "n_planets", n)
        if (zs + zr) % n != 0:
            raise ParameterError("n_planets", n, f"a divisor of Z_s + Z_r = {zs + zr} (equal spacing)")
        a = self.sun.pitch_radius + self.planet.pitch_radius
        if n > 1 and 2 * a * math.sin(math.pi / n) <= 2 * self.planet.tip_radius:
            nmax = max(k for k in range(1, 64) if k == 1 or 2 * a * math.sin(math.pi / k) > 2 * self.planet.tip_radius)
            raise ParameterError("n_planets", n, f"<= {nmax} (neighbouring planet tips would overlap)")
        # Constructing the meshes validates module and pressure-angle equality.
        self.sun_planet, self.planet_ring  # noqa: B018

    @property
    def sun_planet(self) -> MeshPair:
        """Sun drives planet (external mesh)."""
        return MeshPair(self.sun, self.planet, "sun-planet")

    @property
    def planet_ring(self) -> MeshPair:
        """Planet drives ring (internal mesh)."""
        return MeshPair(self.planet, self.ring, "planet-ring")

    @property
    def carrier_radius(self) -> float:
        """R_c = r_s + r_p [m], the planet-centre radius."""
        return self.sun.pitch_radius + self.planet.pitch_radius

    @property
    def ratio(self) -> float:
        """Speed ratio sun/carrier with the ring fixed: 1 + Z_r / Z_s."""
        return 1.0 + self.ring.teeth / self.sun.teeth

    def contacts_per_mesh_cycle(self) -> dict[str, float]:
        """Contacts seen by one tooth of each gear per mesh cycle of one planet mesh.

        A mesh cycle is one tooth-pair engagement of one sun-planet (equally
        planet-ring) mesh; both meshes run at f_m = Z_r f_c.  Over Z_r mesh
        cycles (one carrier revolution) a sun tooth meets N planets (Z_r/Z_s)
        times, a planet tooth meets the sun Z_r/Z_p times on one flank and the
        ring as often on the other flank, and a ring tooth meets N planets once.
        """
        n, zs, zp, zr = self.n_planets, self.sun.teeth, self.planet.teeth, self.ring.teeth
        return {
            "sun": n / zs,
            "planet_sun_flank": 1.0 / zp,
            "planet_ring_flank": 1.0 / zp,
            "ring": n / zr,
        }


@dataclass(frozen=True)
class WearParams:
    """Archard wear settings (Eq. 11).

    coefficient_m2_per_n: dimensional wear coefficient k = K/H [m^2/N]
        (Archard's K over hardness), >= 0.  The default is calibrated so that
        the mean sun+planet wear depth on the sun-planet mesh after 2e12 mesh
        cycles equals 5 um, the backlash growth of the paper's Table 5
        (b_bar 1 -> 2 with b_d = 5 um); see docs/mesh-physics.md.
    sun_torque_nm: torque on the sun [N m] that sets the nominal mesh load,
        > 0 (Tm = 1000/3 N m in the paper's Table 3).
    n_profile_points: points of the contact path on which wear is tracked, >= 21.
    n_blocks: Eq. 11 is applied in this many equal blocks of cycles, >= 1;
        load sharing and pressure are recomputed from the worn profile at
        the start of every block.
    """

    coefficient_m2_per_n: float = 1.3e-21
    sun_torque_nm: float = 1000.0 / 3.0
    n_profile_points: int = 201
    n_blocks: int = 20

    def __post_init__(self) -> None:
        check_range("coefficient_m2_per_n", self.coefficient_m2_per_n, 0.0, 1e-12, lo_open=False)
        check_range("sun_torque_nm", self.sun_torque_nm, 0.0, 1e6)
        check_int("n_profile_points", self.n_profile_points, 21)
        check_int("n_blocks", self.n_blocks, 1)
        object.__setattr__(self, "n_profile_points", int(self.n_profile_points))
        object.__setattr__(self, "n_blocks", int(self.n_blocks))
