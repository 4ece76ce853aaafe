"""Frozen, validated parameter sets of the torsional reducer model (Sec. 2, Table 3).

Every invalid value raises :class:`sim_core.validate.ParameterError`, naming the
parameter and its allowed range.  Units are in the field names: ``_kg_m2``,
``_nm_per_rad`` (N m/rad), ``_nms_per_rad`` (N m s/rad), ``_nm`` (N m),
``_n_per_m`` (N/m), ``_m``.  Dimensionless fields say so.

Paper defaults (Table 3 and docs/paper-guide.md): Tm = 1000/3 N m on the sun,
Tw = 1000 N m on the wheel, k_ms = 2e7 N m/rad, c_ms = 150 N m s/rad,
k_cw = 8e7 N m/rad, c_cw = 210 N m s/rad, mesh damping ratio xi = 0.05,
transmission error E/b_d = 1.5, b_d = 5 um, dimensionless backlash 1, mean
mesh stiffness 3.824e8 (sun-planet) and 7.922e8 N/m (planet-ring).

Documented choices (the paper omits them; docs/model.md, "Inertias"):
motor rotor 0.03 kg m^2, carrier 0.03 kg m^2, wheel with tyre 1.2 kg m^2; sun
and planet inertias and the planet mass from the gear blanks
(:attr:`sim_core.mesh.params.Gear.inertia_kg_m2`); the TVMS shape of the potential
energy method scaled to the given means; transmission-error phases 0.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from sim_core.mesh.excitation import planetary_excitation
from sim_core.mesh.fourier import cosine_series
from sim_core.mesh.geometry import planet_mesh_phases
from sim_core.mesh.params import PlanetarySet
from sim_core.paper import K_PLANET_RING_N_PER_M, K_SUN_PLANET_N_PER_M
from sim_core.validate import ParameterError, check_int, check_range

__all__ = [
    "Inertias",
    "Shafts",
    "OperatingPoint",
    "TransmissionError",
    "Backlash",
    "StiffnessSeries",
    "ProfileErrorSeries",
    "MeshFlanks",
    "Flanks",
    "PlanetMesh",
    "IntegrationSettings",
    "STEPS_PER_PERIOD",
    "ReducerDynamics",
    "PAPER_K_SUN_PLANET",
    "PAPER_K_PLANET_RING",
]

PAPER_K_SUN_PLANET = K_SUN_PLANET_N_PER_M  #: Table 3, mean sun-planet stiffness [N/m] (sim_core.paper)
PAPER_K_PLANET_RING = K_PLANET_RING_N_PER_M  #: Table 3, mean planet-ring stiffness [N/m] (sim_core.paper)


def _opt_range(name: str, value: float | None, lo: float | None, hi: float | None, lo_open: bool = True) -> None:
    if value is not None:
        check_range(name, value, lo, hi, lo_open=lo_open)


@dataclass(frozen=True)
class Inertias:
    """Moments of inertia [kg m^2] and the planet mass [kg].

    motor_kg_m2: motor rotor, in (0, 100].  Default 0.03 (a ~35 kW in-wheel
        motor rotor; documented choice).
    carrier_kg_m2: carrier alone, without planets, in (0, 100].  Default 0.03
        (two steel plates of radius ~110 mm; documented choice).
    wheel_kg_m2: wheel hub, rim and tyre, in (0, 1000].  Default 1.2
        (documented choice; the vehicle's translational inertia is not
        included: the wheel load is the torque Tw).
    sun_kg_m2, planet_kg_m2, planet_mass_kg: ``None`` derives them from the
        gear blanks of the :class:`PlanetarySet`; otherwise in (0, 100].
    """

    motor_kg_m2: float = 0.03
    carrier_kg_m2: float = 0.03
    wheel_kg_m2: float = 1.2
    sun_kg_m2: float | None = None
    planet_kg_m2: float | None = None
    planet_mass_kg: float | None = None

    def __post_init__(self) -> None:
        check_range("motor_kg_m2", self.motor_kg_m2, 0.0, 100.0, hi_open=False)
        check_range("carrier_kg_m2", self.carrier_kg_m2, 0.0, 100.0, hi_open=False)
        check_range("wheel_kg_m2", self.wheel_kg_m2, 0.0, 1000.0, hi_open=False)
        _opt_range("sun_kg_m2", self.sun_kg_m2, 0.0, 100.0)
        _opt_range("planet_kg_m2", self.planet_kg_m2, 0.0, 100.0)
        _opt_range("planet_mass_kg", self.planet_mass_kg, 0.0, 1000.0)

    def resolved(self, pset: PlanetarySet) -> dict[str, float]:
        """All inertias [kg m^2] and the planet mass [kg], gear ones from geometry.

        Planet mass of the blank annulus (r_in, r_out): I = m (r_in^2 + r_out^2)/2,
        so m = 2 I / (r_in^2 + r_out^2), the same blank as Gear.inertia_kg_m2.
        """
        p = pset.planet
        i_p = p.inertia_kg_m2 if self.planet_kg_m2 is None else self.planet_kg_m2
        if self.planet_mass_kg is None:
            # bore_radius_m is set by Gear.__post_init__ (never None afterwards).
            m_p = 2.0 * p.inertia_kg_m2 / (p.pitch_radius**2 + cast(float, p.bore_radius_m)**2)
        else:
            m_p = self.planet_mass_kg
        return {
            "motor_kg_m2": self.motor_kg_m2,
            "sun_kg_m2": pset.sun.inertia_kg_m2 if self.sun_kg_m2 is None else self.sun_kg_m2,
            "planet_kg_m2": i_p,
            "planet_mass_kg": m_p,
            "carrier_kg_m2": self.carrier_kg_m2,
            "wheel_kg_m2": self.wheel_kg_m2,
        }


@dataclass(frozen=True)
class Shafts:
    """Motor-sun and carrier-wheel torsional shafts (Table 3; k_as, c_as = motor-sun).

    k_ms_nm_per_rad, k_cw_nm_per_rad: stiffness [N m/rad], in (0, 1e12).
    c_ms_nms_per_rad, c_cw_nms_per_rad: viscous damping [N m s/rad], in [0, 1e9).
    """

    k_ms_nm_per_rad: float = 2e7
    c_ms_nms_per_rad: float = 150.0
    k_cw_nm_per_rad: float = 8e7
    c_cw_nms_per_rad: float = 210.0

    def __post_init__(self) -> None:
        check_range("k_ms_nm_per_rad", self.k_ms_nm_per_rad, 0.0, 1e12)
        check_range("k_cw_nm_per_rad", self.k_cw_nm_per_rad, 0.0, 1e12)
        check_range("c_ms_nms_per_rad", self.c_ms_nms_per_rad, 0.0, 1e9, lo_open=False)
        check_range("c_cw_nms_per_rad", self.c_cw_nms_per_rad, 0.0, 1e9, lo_open=False)


@dataclass(frozen=True)
class OperatingPoint:
    """Speed and load.

    omega_m: dimensionless mesh frequency Omega_m = w_m / w_d (Eq. 44), in (0, 20].
    motor_torque_nm: torque on the sun from the motor Tm [N m], in [-1e6, 1e6]
        (the paper's 1000/3 is the total sun torque).
    wheel_torque_nm: load torque on the wheel Tw [N m], in [-1e6, 1e6].  With
        Tw != (1 + Zr/Zs) Tm the whole drive accelerates; the relative
        coordinates stay valid, the speed (hence Omega_m) is then nominal.
    """

    omega_m: float = 0.251
    motor_torque_nm: float = 1000.0 / 3.0
    wheel_torque_nm: float = 1000.0

    def __post_init__(self) -> None:
        check_range("omega_m", self.omega_m, 0.0, 20.0, hi_open=False)
        check_range("motor_torque_nm", self.motor_torque_nm, -1e6, 1e6, False, False)
        check_range("wheel_torque_nm", self.wheel_torque_nm, -1e6, 1e6, False, False)


@dataclass(frozen=True)
class TransmissionError:
    """Sinusoidal transmission error e = E sin(Omega_m t + phi) of each mesh (Eq. 48).

    amplitude: E / b_d [-] (dimensionless, Table 3: 1.5), in [0, 100].
    phase_sun_rad, phase_ring_rad: phi of the sun-planet and planet-ring
        errors [rad], finite (documented choice: 0 for both).
    """

    amplitude: float = 1.5
    phase_sun_rad: float = 0.0
    phase_ring_rad: float = 0.0

    def __post_init__(self) -> None:
        check_range("amplitude", self.amplitude, 0.0, 100.0, lo_open=False, hi_open=False)
        check_range("phase_sun_rad", self.phase_sun_rad)
        check_range("phase_ring_rad", self.phase_ring_rad)


@dataclass(frozen=True)
class Backlash:
    """Dimensionless half-clearances b_bar = (b + h) / b_d of the two meshes (Eq. 44, 49).

    sun_planet, planet_ring: in [0, 1000] (Table 5: 1, 1.1, 1.2, 2).
    """

    sun_planet: float = 1.0
    planet_ring: float = 1.0

    def __post_init__(self) -> None:
        check_range("sun_planet", self.sun_planet, 0.0, 1000.0, lo_open=False, hi_open=False)
        check_range("planet_ring", self.planet_ring, 0.0, 1000.0, lo_open=False, hi_open=False)


@dataclass(frozen=True, eq=False)
class StiffnessSeries:
    """Mesh stiffness as a Fourier series (Eq. 47), tau in mesh cycles:

    k(tau) = mean_n_per_m + sum_u amplitudes_n_per_m[u-1] cos(2 pi u tau + phases_rad[u-1]).

    mean_n_per_m in (0, 1e11); amplitudes >= 0, at most 200 harmonics; k(tau)
    must stay > 0 over the cycle (checked on 2048 phases).
    Build with :meth:`constant`, :meth:`rectangular`, :meth:`from_excitation`
    (the potential-energy TVMS of sim_core.mesh.excitation, optionally rescaled
    to a given mean, as Tables 3/4 prescribe the means) or :meth:`scaled`.
    """

    mean_n_per_m: float
    amplitudes_n_per_m: tuple = ()
    phases_rad: tuple = ()

    def __post_init__(self) -> None:
        check_range("mean_n_per_m", self.mean_n_per_m, 0.0, 1e11)
        a = np.atleast_1d(np.asarray(self.amplitudes_n_per_m, dtype=float))
        p = np.atleast_1d(np.asarray(self.phases_rad, dtype=float))
        if a.size == 0 and p.size == 0:
            a = p = np.zeros(0)
        if a.ndim != 1 or a.shape != p.shape or a.size > 200:
            raise ParameterError("amplitudes_n_per_m/phases_rad", (a.shape, p.shape),
                                 "two 1-D sequences of equal length <= 200")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(p))) or np.any(a < 0):
            raise ParameterError("amplitudes_n_per_m", a.tolist(), "finite values >= 0 (with finite phases)")
        object.__setattr__(self, "amplitudes_n_per_m", tuple(float(v) for v in a))
        object.__setattr__(self, "phases_rad", tuple(float(v) for v in p))
        kmin = float(self.evaluate(np.arange(2048) / 2048.0).min())
        if kmin <= 0:
            raise ParameterError("amplitudes_n_per_m", a.tolist(),
                                 f"small enough that k(tau) > 0 (min is {kmin:.3e} N/m)")

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, StiffnessSeries) and self.mean_n_per_m == other.mean_n_per_m
                and self.amplitudes_n_per_m == other.amplitudes_n_per_m and self.phases_rad == other.phases_rad)

    def __hash__(self) -> int:
        return hash((self.mean_n_per_m, self.amplitudes_n_per_m, self.phases_rad))

    @property
    def n_harmonics(self) -> int:
        return len(self.amplitudes_n_per_m)

    def evaluate(self, tau: npt.ArrayLike) -> np.ndarray:
        """k(tau) [N/m]; tau in mesh cycles (any shape)."""
        return cosine_series(self.mean_n_per_m, self.amplitudes_n_per_m, self.phases_rad, tau)

    @classmethod
    def constant(cls, mean_n_per_m: float) -> "StiffnessSeries":
        """A time-invariant mesh of stiffness mean_n_per_m [N/m]."""
        return cls(mean_n_per_m)

    @classmethod
    def rectangular(cls, mean_n_per_m: float, contact_ratio: float = 1.6,
                    double_to_single: float = 1.5, n_harmonics: int = 10) -> "StiffnessSeries":
        """The rectangular wave of Sec. 4.1.1 with the given mean [N/m].

        Over one mesh cycle (tau in [0, 1), 0 = a pair enters contact) the
        double-pair zone lasts eps - 1 (contact ratio eps in (1, 2)) with
        stiffness double_to_single (> 1) times the single-pair value; the
        series is truncated at n_harmonics (in [1, 200]).
        """
        check_range("contact_ratio", contact_ratio, 1.0, 2.0)
        check_range("double_to_single", double_to_single, 1.0, 10.0, lo_open=False)
        check_int("n_harmonics", n_harmonics, 1)
        if n_harmonics > 200:
            raise ParameterError("n_harmonics", n_harmonics, "an integer in [1, 200]")
        d = contact_ratio - 1.0  # duty of the double zone, centred on tau = d/2
        k1 = mean_n_per_m / (1.0 + (double_to_single - 1.0) * d)
        dk = (double_to_single - 1.0) * k1
        u = np.arange(1, n_harmonics + 1)
        # square pulse of height dk on [0, d): c_u = dk sin(pi u d)/(pi u), centred at d/2
        amp = 2.0 * dk * np.sin(np.pi * u * d) / (np.pi * u)
        ph = -np.pi * u * d
        neg = amp < 0
        amp = np.abs(amp)
        ph = np.where(neg, ph + np.pi, ph)
        return cls(mean_n_per_m, tuple(amp), tuple(np.angle(np.exp(1j * ph))))

    @classmethod
    def from_excitation(cls, exc: Any, mean_n_per_m: float | None = None,
                        n_harmonics: int | None = None) -> "StiffnessSeries":
        """From a :class:`sim_core.mesh.excitation.MeshExcitation`; with mean_n_per_m,
        the whole series is scaled so that its mean is that value (the TVMS
        shape kept, as the paper's Tables 3/4 give the means)."""
        amp = np.asarray(exc.amplitudes_n_per_m, dtype=float)
        ph = np.asarray(exc.phases_rad, dtype=float)
        if n_harmonics is not None:
            amp, ph = amp[:n_harmonics], ph[:n_harmonics]
        s = 1.0 if mean_n_per_m is None else float(mean_n_per_m) / float(exc.mean_n_per_m)
        return cls(float(exc.mean_n_per_m) * s, tuple(amp * s), tuple(ph))

    def scaled(self, mean_n_per_m: float) -> "StiffnessSeries":
        """The same shape with a new mean [N/m]."""
        s = float(mean_n_per_m) / self.mean_n_per_m
        return StiffnessSeries(self.mean_n_per_m * s, tuple(np.asarray(self.amplitudes_n_per_m) * s), self.phases_rad)

    def shifted(self, cycles: float) -> "StiffnessSeries":
        """k(tau - cycles): the same mesh lagging by `cycles` mesh cycles."""
        u = np.arange(1, self.n_harmonics + 1)
        ph = np.angle(np.exp(1j * (np.asarray(self.phases_rad) - 2 * np.pi * u * cycles)))
        return StiffnessSeries(self.mean_n_per_m, self.amplitudes_n_per_m, tuple(ph))


@dataclass(frozen=True, eq=False)
class ProfileErrorSeries:
    """A flank's unloaded profile error (the worn gap along the line of action) as a
    Fourier series, tau in mesh cycles from the same reference as the mesh's stiffness:

    e(tau) = mean_m + sum_u amplitudes_m[u-1] cos(2 pi u tau + phases_rad[u-1])  [m],

    e > 0 is material removed (the flank meets later).  mean_m in [-1e-3, 1e-3] m,
    amplitudes in [0, 1e-3] m, at most 200 harmonics (sim_core.mesh.transmission_error)."""

    mean_m: float = 0.0
    amplitudes_m: tuple = ()
    phases_rad: tuple = ()

    def __post_init__(self) -> None:
        check_range("mean_m", self.mean_m, -1e-3, 1e-3, lo_open=False, hi_open=False)
        a = np.atleast_1d(np.asarray(self.amplitudes_m, dtype=float))
        p = np.atleast_1d(np.asarray(self.phases_rad, dtype=float))
        if a.size == 0 and p.size == 0:
            a = p = np.zeros(0)
        if a.ndim != 1 or a.shape != p.shape or a.size > 200:
            raise ParameterError("amplitudes_m/phases_rad", (a.shape, p.shape), "two 1-D sequences of equal length <= 200")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(p))) or np.any(a < 0) or np.any(a > 1e-3):
            raise ParameterError("amplitudes_m", a.tolist(), "finite values in [0, 1e-3] m (with finite phases)")
        object.__setattr__(self, "amplitudes_m", tuple(float(v) for v in a))
        object.__setattr__(self, "phases_rad", tuple(float(v) for v in p))

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, ProfileErrorSeries) and self.mean_m == other.mean_m
                and self.amplitudes_m == other.amplitudes_m and self.phases_rad == other.phases_rad)

    def __hash__(self) -> int:
        return hash((self.mean_m, self.amplitudes_m, self.phases_rad))

    @property
    def is_zero(self) -> bool:
        return self.mean_m == 0.0 and not any(self.amplitudes_m)

    def evaluate(self, tau: npt.ArrayLike) -> np.ndarray:
        """e(tau) [m]; tau in mesh cycles (any shape)."""
        return cosine_series(self.mean_m, self.amplitudes_m, self.phases_rad, tau)

    def shifted(self, cycles: float) -> "ProfileErrorSeries":
        """e(tau - cycles)."""
        u = np.arange(1, len(self.amplitudes_m) + 1)
        ph = np.angle(np.exp(1j * (np.asarray(self.phases_rad) - 2 * np.pi * u * cycles)))
        return ProfileErrorSeries(self.mean_m, self.amplitudes_m, tuple(ph))


@dataclass(frozen=True)
class MeshFlanks:
    """What each flank of one mesh brings to the force law beyond the paper's (issue #13;
    docs/model.md, "Flanks"): F = k_d (x - b - e_d) beyond the drive clearance b + e_d,
    F = k_c (x + b + e_c) beyond the coast clearance b + e_c, 0 in between.

    coast_stiffness: k_c(tau) (None: the drive series, the paper's one k(t) for both flanks).
    drive_error, coast_error: e_d(tau), e_c(tau) (:class:`ProfileErrorSeries`, default 0).
    All series on the drive series' clock (the coast pitch passage already applied)."""

    coast_stiffness: StiffnessSeries | None = None
    drive_error: ProfileErrorSeries = field(default_factory=ProfileErrorSeries)
    coast_error: ProfileErrorSeries = field(default_factory=ProfileErrorSeries)

    def __post_init__(self) -> None:
        if self.coast_stiffness is not None and not isinstance(self.coast_stiffness, StiffnessSeries):
            raise ParameterError("coast_stiffness", self.coast_stiffness, "a StiffnessSeries or None")
        for n in ("drive_error", "coast_error"):
            if not isinstance(getattr(self, n), ProfileErrorSeries):
                raise ParameterError(n, getattr(self, n), "a ProfileErrorSeries")


@dataclass(frozen=True)
class Flanks:
    """Per-flank data of both meshes (:class:`MeshFlanks`); the same for every planet,
    each on its own mesh phase.  ``ReducerDynamics.flanks = None`` is the paper's model."""

    sun_planet: MeshFlanks = field(default_factory=MeshFlanks)
    planet_ring: MeshFlanks = field(default_factory=MeshFlanks)

    def __post_init__(self) -> None:
        for n in ("sun_planet", "planet_ring"):
            if not isinstance(getattr(self, n), MeshFlanks):
                raise ParameterError(n, getattr(self, n), "a MeshFlanks")


@functools.lru_cache(maxsize=4)
def _paper_tvms(pset: PlanetarySet, n_harmonics: int = 10) -> tuple[StiffnessSeries, StiffnessSeries]:
    ex = planetary_excitation(pset, None, n_harmonics)
    return (StiffnessSeries.from_excitation(ex["sun_planet"], PAPER_K_SUN_PLANET),
            StiffnessSeries.from_excitation(ex["planet_ring"], PAPER_K_PLANET_RING))


def paper_stiffness(pset: PlanetarySet | None = None, n_harmonics: int = 10) -> tuple[StiffnessSeries, StiffnessSeries]:
    """(sun-planet, planet-ring) StiffnessSeries: the potential-energy TVMS
    shapes of `pset` (ring phase folded in) scaled to Table 3's means."""
    return _paper_tvms(pset if pset is not None else PlanetarySet(), n_harmonics)


@dataclass(frozen=True)
class PlanetMesh:
    """Per-planet overrides for the general N-planet model; ``None`` inherits.

    sun_planet, planet_ring: the planet's own StiffnessSeries (e.g. worn).
    backlash_sun, backlash_ring: its dimensionless half-clearances, in [0, 1000].
    phase_cycles: its mesh lag behind planet 0 in mesh cycles, in [0, 1)
        (None: from the geometry, Z_s psi_j / 2 pi mod 1).  Applied to the
        stiffness and the transmission error of both of its meshes.
    """

    sun_planet: StiffnessSeries | None = None
    planet_ring: StiffnessSeries | None = None
    backlash_sun: float | None = None
    backlash_ring: float | None = None
    phase_cycles: float | None = None

    def __post_init__(self) -> None:
        for n in ("sun_planet", "planet_ring"):
            v = getattr(self, n)
            if v is not None and not isinstance(v, StiffnessSeries):
                raise ParameterError(n, v, "a StiffnessSeries or None")
        _opt_range("backlash_sun", self.backlash_sun, 0.0, 1000.0, lo_open=False)
        _opt_range("backlash_ring", self.backlash_ring, 0.0, 1000.0, lo_open=False)
        if self.phase_cycles is not None:
            check_range("phase_cycles", self.phase_cycles, 0.0, 1.0, lo_open=False)


#: The allowed RK4 steps per excitation period, [min, max] (IntegrationSettings, the linear system's tables).
STEPS_PER_PERIOD = (8, 100000)


@dataclass(frozen=True)
class IntegrationSettings:
    """Fixed-step RK4 settings (Sec. 5).

    steps_per_period: RK4 steps per excitation (mesh) period T_ex, an integer
        in [8, 100000]; the paper's T_ex/200.  docs/model.md ("Step
        adequacy") gives the error measured against Omega_m.
    transient_periods: periods dropped before recording, >= 0 (paper 800).
    record_periods: periods recorded, >= 1.
    decimation: keep every decimation-th step in time series, >= 1; must divide steps_per_period.
    divergence_bound: |dimensionless displacement| beyond which a trajectory
        counts as divergent, in (1, 1e12) (1e4: 50 mm at b_d = 5 um).
    """

    steps_per_period: int = 200
    transient_periods: int = 800
    record_periods: int = 200
    decimation: int = 1
    divergence_bound: float = 1e4

    def __post_init__(self) -> None:
        lo, hi = STEPS_PER_PERIOD
        check_int("steps_per_period", self.steps_per_period, lo)
        if self.steps_per_period > hi:
            raise ParameterError("steps_per_period", self.steps_per_period, f"an integer in [{lo}, {hi}]")
        check_int("transient_periods", self.transient_periods, 0)
        check_int("record_periods", self.record_periods, 1)
        check_int("decimation", self.decimation, 1)
        if self.steps_per_period % self.decimation:
            raise ParameterError("decimation", self.decimation, f"a divisor of steps_per_period = {self.steps_per_period}")
        check_range("divergence_bound", self.divergence_bound, 1.0, 1e12)


def _default_sp() -> StiffnessSeries:
    return paper_stiffness()[0]


def _default_rp() -> StiffnessSeries:
    return paper_stiffness()[1]


@dataclass(frozen=True)
class ReducerDynamics:
    """Everything the torsional model needs besides the operating point.

    pset: the gear set (radii, tooth numbers, planets, blank inertias).
    inertias, shafts: see :class:`Inertias`, :class:`Shafts`.
    sun_planet, planet_ring: mesh stiffness series of every planet (defaults:
        potential-energy TVMS scaled to Table 3's means, 10 harmonics).
    damping_ratio: mesh damping ratio xi [-], in [0, 1] (0.05); the mesh
        damping is c = 2 xi sqrt(k_mean / (1/M_1 + 1/M_2)) (Sec. 2), with
        1/M_ring = 0 (ring fixed).
    transmission_error, backlash: see :class:`TransmissionError`, :class:`Backlash`.
    displacement_scale_m: b_d [m], in (0, 1e-2) (5e-6).
    reference_stiffness_n_per_m: k_es of w_d = sqrt(k_es / M_d) (Eq. 43), in
        (0, 1e11); None takes the sun-planet mean of this configuration.  Pass
        the healthy value to compare worn cases on one Omega_m axis.
    planets: () or one :class:`PlanetMesh` per planet (general model only).
    flanks: None (the paper: one stiffness and a symmetric clearance per mesh) or the
        per-flank stiffness and profile errors of :class:`Flanks` (both models).
    """

    pset: PlanetarySet = field(default_factory=PlanetarySet)
    inertias: Inertias = field(default_factory=Inertias)
    shafts: Shafts = field(default_factory=Shafts)
    sun_planet: StiffnessSeries = field(default_factory=_default_sp)
    planet_ring: StiffnessSeries = field(default_factory=_default_rp)
    damping_ratio: float = 0.05
    transmission_error: TransmissionError = field(default_factory=TransmissionError)
    backlash: Backlash = field(default_factory=Backlash)
    displacement_scale_m: float = 5e-6
    reference_stiffness_n_per_m: float | None = None
    planets: tuple = ()
    flanks: Flanks | None = None

    def __post_init__(self) -> None:
        for name, typ in (("pset", PlanetarySet), ("inertias", Inertias), ("shafts", Shafts),
                          ("sun_planet", StiffnessSeries), ("planet_ring", StiffnessSeries),
                          ("transmission_error", TransmissionError), ("backlash", Backlash)):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(name, getattr(self, name), f"a {typ.__name__}")
        check_range("damping_ratio", self.damping_ratio, 0.0, 1.0, lo_open=False, hi_open=False)
        check_range("displacement_scale_m", self.displacement_scale_m, 0.0, 1e-2)
        _opt_range("reference_stiffness_n_per_m", self.reference_stiffness_n_per_m, 0.0, 1e11)
        pl = tuple(self.planets)
        if pl and (len(pl) != self.pset.n_planets or not all(isinstance(p, PlanetMesh) for p in pl)):
            raise ParameterError("planets", self.planets,
                                 f"() or {self.pset.n_planets} PlanetMesh (one per planet)")
        object.__setattr__(self, "planets", pl)
        if self.flanks is not None and not isinstance(self.flanks, Flanks):
            raise ParameterError("flanks", self.flanks, "None or a Flanks")

    @property
    def k_ref(self) -> float:
        """k_es [N/m] of the time scale w_d."""
        r = self.reference_stiffness_n_per_m
        return self.sun_planet.mean_n_per_m if r is None else float(r)

    def planet_meshes(self) -> list[dict[str, Any]]:
        """Per planet j: dict(sun_planet, planet_ring, backlash_sun, backlash_ring, phase_cycles), resolved."""

        n = self.pset.n_planets
        gam = planet_mesh_phases(self.pset)["gamma_s"]
        out = []
        for j in range(n):
            o = self.planets[j] if self.planets else PlanetMesh()
            out.append({
                "sun_planet": o.sun_planet if o.sun_planet is not None else self.sun_planet,
                "planet_ring": o.planet_ring if o.planet_ring is not None else self.planet_ring,
                "backlash_sun": self.backlash.sun_planet if o.backlash_sun is None else o.backlash_sun,
                "backlash_ring": self.backlash.planet_ring if o.backlash_ring is None else o.backlash_ring,
                "phase_cycles": float(gam[j]) if o.phase_cycles is None else float(o.phase_cycles),
            })
        return out

    def is_symmetric(self) -> bool:
        """True when all planets are identical and mesh in phase (the 8-state model applies)."""
        pm = self.planet_meshes()
        p0 = pm[0]
        return all(
            p["sun_planet"] == p0["sun_planet"] and p["planet_ring"] == p0["planet_ring"]
            and p["backlash_sun"] == p0["backlash_sun"] and p["backlash_ring"] == p0["backlash_ring"]
            and math.isclose(p["phase_cycles"], p0["phase_cycles"], abs_tol=1e-15)
            for p in pm
        )
