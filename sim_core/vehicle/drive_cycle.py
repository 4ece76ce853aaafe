"""Drive-cycle source: the operating point of one in-wheel reducer along a vehicle's drive cycle.

NREL's FASTSim (``fastsim==3.1.0``, a declared dependency, imported only inside
:func:`run_drive_cycle` so that sim_core imports without it) simulates a shipped
battery-electric vehicle on a cycle (UDDS, HWFET, or a CSV of the user's own, format
in docs/drive-cycle.md).  Its per-second wheel power P and achieved speed v become the
operating point of ONE wheel-side reducer (docs/drive-cycle.md, "Relations"):

    n      = driven wheels (num_wheels / 2 for FWD/RWD, num_wheels for AWD/4WD)   (V1)
    w_w    = v / r_w                      wheel = carrier speed [rad/s]             (V2)
    w_m    = i w_w,  i = 1 + Z_r / Z_s    motor = sun speed (PlanetarySet.ratio)    (V3)
    T_m,k  = (P_k / n) / w_m_bar,k        motor torque of FASTSim step k [N m]      (V4)
    T_w    = i T_m                        wheel torque, quasi-steady (lossless)     (V5)
    f_m    = Z_r w_w / (2 pi)             mesh frequency [Hz]                       (V6)

FASTSim's step k (t_k-1, t_k] is one of constant acceleration: v is linear in it, and
its wheel power P_k = F_k v_bar,k is the step's mean (the speed terms are built from
v_bar,k = (v_k-1 + v_k) / 2 and m (v_k^2 - v_k-1^2) / 2 dt).  So (V4) with the step's
mean motor speed w_m_bar,k gives the step's constant force as a torque, exactly, and
sum_k T_m,k w_m_bar,k dt_k = sum_k P_k dt_k / n: the trace carries FASTSim's wheel
energy, to rounding.  Standstill (w_m_bar,k = 0: at rest at both ends of the step)
has P_k = F_k v_bar,k = 0 and an undefined P / w: the torque there is set to 0 (the
car is held by its brakes, not by the motor; FASTSim carries no holding force either).
A step that starts or ends at rest has w_m_bar > 0 and keeps its finite torque: the
launch from rest has the torque of its acceleration, not 0 / 0.

Samples (the trace's time axis, 2 per FASTSim step): the step ends t_k carry FASTSim's
speed exactly and the mean of the two adjacent steps' torques; the step midpoints carry
the step's mean speed (FASTSim's speed is linear in a step, so that is its exact value
there) and the step's torque (V4) exactly.  A publisher can send these samples as they
are, and a receiver that interpolates them the same way gets :meth:`DriveCycleTrace.at`.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import ReducerDynamics
from sim_core.dynamics.scaling import scales
from sim_core.dynamics.schedule import OperatingSchedule
from sim_core.mesh.params import PlanetarySet
from sim_core.validate import ParameterError, check_int
from sim_core.vehicle.operating_limits import OperatingLimits, top_speed_m_s

__all__ = [
    "FASTSIM_VERSION",
    "VEHICLES",
    "VEHICLE_ALIASES",
    "SHIPPED_CYCLES",
    "CSV_TIME_COLUMNS",
    "CSV_SPEED_COLUMNS",
    "CSV_GRADE_COLUMNS",
    "CycleSamples",
    "read_cycle_csv",
    "DriveCycleSpec",
    "CycleSample",
    "DriveCycleTrace",
    "run_drive_cycle",
    "driven_wheels",
]

#: The FASTSim release the tables below were read from (pinned in pyproject.toml).
FASTSIM_VERSION = "3.1.0"

#: Battery-electric vehicles shipped with FASTSim 3.1.0: vehicle name -> resource file.
#: (The resource names differ in style: the Zoe's has underscores, the others spaces and
#: " thrml" for their thermal models; the name is what ``veh.name`` reports.)
#: tests/unit/test_vehicle.py checks these against ``fastsim.Vehicle.list_resources()``.
VEHICLES: dict[str, str] = {
    "2022 Renault Zoe ZE50 R135": "2022_Renault_Zoe_ZE50_R135.yaml",
    "2016 Nissan Leaf 30 kWh": "2016 Nissan Leaf 30 kWh thrml.yaml",
    "2020 Chevrolet Bolt EV": "2020 Chevrolet Bolt EV thrml.yaml",
    "2022 Tesla Model 3 RWD": "2022 Tesla Model 3 RWD thrml.yaml",
}

#: Short names accepted for ``DriveCycleSpec.vehicle``.
VEHICLE_ALIASES: dict[str, str] = {
    "zoe": "2022 Renault Zoe ZE50 R135",
    "leaf": "2016 Nissan Leaf 30 kWh",
    "bolt": "2020 Chevrolet Bolt EV",
    "model3": "2022 Tesla Model 3 RWD",
}

#: Cycles shipped with FASTSim 3.1.0: name -> resource file.  (WLTC is not shipped:
#: bring it as a CSV, docs/drive-cycle.md "A cycle of your own".)
SHIPPED_CYCLES: dict[str, str] = {"udds": "udds.csv", "hwfet": "hwfet.csv"}

#: Column names of a user cycle CSV (header row required; the first of each is the
#: project's name, the others FASTSim's own): time [s], speed, optional grade.
CSV_TIME_COLUMNS = ("time_s", "time_seconds")
#: speed column -> factor to m/s (one of them is required).
CSV_SPEED_COLUMNS: dict[str, float] = {"speed_m_s": 1.0, "speed_meters_per_second": 1.0, "speed_km_h": 1.0 / 3.6}
#: grade = rise / run [-] (0.02 is 2 %), optional (0 when absent).
CSV_GRADE_COLUMNS = ("grade",)

_G_M_S2 = 9.80665  # standard gravity, for the adhesion limit
_MIN_OMEGA_M = 0.002  # sim_core.dynamics.schedule.OperatingSchedule's default standstill threshold


def _key(name: str) -> str:
    """Normalised vehicle name: case, spaces/underscores/hyphens, '.yaml' and ' thrml' do not matter."""
    s = name.strip().lower()
    if s.endswith(".yaml"):
        s = s[: -len(".yaml")]
    s = "".join(ch for ch in s if ch.isalnum())
    return s[: -len("thrml")] if s.endswith("thrml") else s


_VEHICLE_KEYS: dict[str, str] = {**{_key(n): n for n in VEHICLES}, **{_key(a): n for a, n in VEHICLE_ALIASES.items()}}


def _allowed_vehicles() -> str:
    return "one of " + ", ".join(VEHICLE_ALIASES) + " or " + ", ".join(repr(n) for n in VEHICLES)


@dataclass(frozen=True, eq=False)
class CycleSamples:
    """A speed trace as FASTSim takes it: time_s [s] from 0, strictly increasing;
    speed_m_s [m/s] >= 0; grade [-] (rise / run)."""

    time_s: np.ndarray
    speed_m_s: np.ndarray
    grade: np.ndarray

    def repeated(self, n: int) -> CycleSamples:
        """The trace driven n times back to back: copy j starts one final step after copy j-1 ends."""
        if n == 1:
            return self
        t, v, g = self.time_s, self.speed_m_s, self.grade
        period = t[-1] + (t[-1] - t[-2])  # the join is one step like the cycle's last one
        return CycleSamples(np.concatenate([t + j * period for j in range(n)]), np.tile(v, n), np.tile(g, n))

    def to_fastsim_csv(self) -> str:
        """The CSV text ``fastsim.Cycle.from_str(text, "csv")`` reads (its own column names)."""
        rows = "\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in zip(self.time_s.tolist(), self.speed_m_s.tolist(),
                                                                self.grade.tolist()))
        return "time_seconds,speed_meters_per_second,grade\n" + rows + "\n"


def read_cycle_csv(path: str | Path, name: str = "cycle") -> CycleSamples:
    """Read a user cycle (format: docs/drive-cycle.md, "A cycle of your own").

    Comma-separated, a header row, lines starting with '#' ignored; columns
    :data:`CSV_TIME_COLUMNS` (one), :data:`CSV_SPEED_COLUMNS` (one), optionally
    :data:`CSV_GRADE_COLUMNS`; other columns are ignored.  Time is shifted to start at 0
    (FASTSim counts from 0).  Raises ParameterError naming `name` and what is allowed."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(name, str(path), f"a readable UTF-8 CSV file ({exc.__class__.__name__})") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ParameterError(name, str(path), "a CSV with a header row and at least 2 rows of data")
    reader = csv.reader(lines)
    header = [h.strip().lower() for h in next(reader)]
    col_t = next((header.index(c) for c in CSV_TIME_COLUMNS if c in header), None)
    col_v = next(((header.index(c), f) for c, f in CSV_SPEED_COLUMNS.items() if c in header), None)
    col_g = next((header.index(c) for c in CSV_GRADE_COLUMNS if c in header), None)
    if col_t is None:
        raise ParameterError(name, str(path), f"a CSV with a time column, one of {list(CSV_TIME_COLUMNS)} [s] "
                             f"(found columns {header})")
    if col_v is None:
        raise ParameterError(name, str(path), f"a CSV with a speed column, one of {list(CSV_SPEED_COLUMNS)} "
                             f"(found columns {header})")
    rows = list(reader)
    try:
        t = np.array([float(r[col_t]) for r in rows])
        v = np.array([float(r[col_v[0]]) for r in rows]) * col_v[1]
        g = np.array([float(r[col_g]) for r in rows]) if col_g is not None else np.zeros(len(rows))
    except (ValueError, IndexError):
        raise ParameterError(name, str(path), "a CSV whose every data row has numbers in the time, speed "
                             "(and grade) columns") from None
    if len(t) < 2:
        raise ParameterError(name, str(path), "a CSV with at least 2 rows of data")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v)) and np.all(np.isfinite(g))):
        raise ParameterError(name, str(path), "a CSV with finite numbers only")
    if np.any(np.diff(t) <= 0.0):
        raise ParameterError(name, str(path), "a CSV whose time column increases strictly")
    if np.any(v < 0.0):
        raise ParameterError(name, str(path), "a CSV with speeds >= 0 (FASTSim drives forward only)")
    if np.any(np.abs(g) > 0.5):
        raise ParameterError(name, str(path), "a CSV with grades in [-0.5, 0.5] (rise / run, not percent)")
    return CycleSamples(t - t[0], v, g)


@dataclass(frozen=True)
class DriveCycleSpec:
    """Which vehicle drives which cycle, how often, with which reducer.

    vehicle: a FASTSim 3.1.0 battery-electric vehicle, by alias (zoe, leaf, bolt,
        model3) or name ("2022 Renault Zoe ZE50 R135", ...: :data:`VEHICLES`); case,
        spaces/underscores, '.yaml' and ' thrml' do not matter.  Default "zoe".
    cycle: "udds" or "hwfet" (shipped with FASTSim), or the path of a CSV of the user's
        own (:func:`read_cycle_csv`; checked here).  Default "udds".
    repeat: the cycle driven this many times back to back, an integer in [1, 1000]; a
        CSV cycle repeated must end at the speed it starts with.  Default 1.
    pset: the reducer; its ratio 1 + Z_r/Z_s (3 for the paper's 48/24/96) turns wheel
        into motor speed, Z_r the carrier speed into the mesh frequency.
    """

    vehicle: str = "zoe"
    cycle: str = "udds"
    repeat: int = 1
    pset: PlanetarySet = field(default_factory=PlanetarySet)

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, str) or _key(self.vehicle) not in _VEHICLE_KEYS:
            raise ParameterError("vehicle", self.vehicle, _allowed_vehicles())
        if not isinstance(self.cycle, (str, Path)) or not str(self.cycle).strip():
            raise ParameterError("cycle", self.cycle, "'udds', 'hwfet' or the path of a CSV file")
        object.__setattr__(self, "cycle", str(self.cycle))
        check_int("repeat", self.repeat, 1, 1000)
        object.__setattr__(self, "repeat", int(self.repeat))
        if not isinstance(self.pset, PlanetarySet):
            raise ParameterError("pset", self.pset, "a PlanetarySet")
        if not self.is_shipped_cycle:
            p = Path(self.cycle)
            if not p.is_file():
                raise ParameterError("cycle", self.cycle, f"one of {list(SHIPPED_CYCLES)} or the path of an "
                                     "existing CSV file (time_s, speed_m_s or speed_km_h, optional grade)")
            c = read_cycle_csv(p)  # validates the file now, not after FASTSim starts
            if self.repeat > 1 and abs(c.speed_m_s[-1] - c.speed_m_s[0]) > 0.1:
                raise ParameterError("repeat", self.repeat, "1 for a cycle that does not end at the speed it starts "
                                     f"with ({c.speed_m_s[0]:g} -> {c.speed_m_s[-1]:g} m/s)")

    @property
    def vehicle_name(self) -> str:
        """The vehicle's full FASTSim name."""
        return _VEHICLE_KEYS[_key(self.vehicle)]

    @property
    def vehicle_resource(self) -> str:
        """FASTSim's resource file of the vehicle."""
        return VEHICLES[self.vehicle_name]

    @property
    def is_shipped_cycle(self) -> bool:
        return _cycle_key(self.cycle) in SHIPPED_CYCLES

    @property
    def cycle_name(self) -> str:
        """'udds' / 'hwfet', or the CSV file's stem."""
        return _cycle_key(self.cycle) if self.is_shipped_cycle else Path(self.cycle).stem


def _cycle_key(cycle: str) -> str:
    s = cycle.strip().lower()
    return s[: -len(".csv")] if s.endswith(".csv") and s[: -len(".csv")] in SHIPPED_CYCLES else s


def driven_wheels(drive_type: str, num_wheels: int) -> int:
    """Driven wheels of a FASTSim chassis (V1): half the wheels for FWD / RWD, all for AWD / 4WD."""
    dt = str(drive_type).upper()
    if dt in ("FWD", "RWD"):
        return max(1, int(num_wheels) // 2)
    if dt in ("AWD", "4WD"):
        return int(num_wheels)
    raise ParameterError("drive_type", drive_type, "one of FWD, RWD, AWD, 4WD (FASTSim's DriveTypes)")


@dataclass(frozen=True)
class CycleSample:
    """The operating point of one reducer at simulated time(s) t (scalars or arrays like t).

    motor_speed_rad_s, motor_torque_nm: w_m (V3) and T_m (V4), interpolated;
    motor_accel_rad_s2 = dw_m/dt and motor_torque_rate_nm_per_s = dT_m/dt, the
    interpolant's exact derivatives (continuous: the interpolant is C1)."""

    motor_speed_rad_s: Any
    motor_torque_nm: Any
    motor_accel_rad_s2: Any
    motor_torque_rate_nm_per_s: Any


@dataclass(frozen=True, eq=False)
class DriveCycleTrace:
    """One reducer's operating point along a FASTSim run (module docstring, V1-V6).

    Samples (the arrays of length 2 K - 1 for K FASTSim steps, at the step ends and
    midpoints, module docstring): time_s [s]; vehicle_speed_m_s (achieved);
    wheel_speed_rad_s (V2); motor_speed_rad_s (V3); motor_torque_nm (V4, signed: < 0
    under regeneration); wheel_torque_nm (V5); wheel_power_w = T_m w_m, per wheel;
    distance_m (the integral of the speed from the start).

    FASTSim's own histories, per second (length K): fastsim_time_s,
    fastsim_speed_m_s (achieved), fastsim_cycle_speed_m_s (demanded),
    fastsim_wheel_power_w (all driven wheels together: the transmission's output).

    Constants: wheel_radius_m, ratio (1 + Z_r/Z_s), z_ring, n_wheels, n_driven_wheels,
    drive_type, vehicle_mass_kg; the limits, per driven wheel (FASTSim's one motor shared
    over the driven wheels, as one in-wheel motor each: the paper gives none):
    motor_power_limit_w (the motor's rated mechanical power / n); wheel_power_limit_w and
    regen_power_limit_w (the largest propulsive and regenerative power FASTSim allowed at
    the wheels during the run, after its drive-line efficiency, / n: the bounds on
    T_m w_m here, the reducer being lossless); and motor_torque_limit_nm, the adhesion
    limit mu m g f_axle r_w / (n i) at the static axle load (FASTSim 3.1.0 models its motor
    by power only: it has no torque curve, so the tyre is the only torque bound it states).
    :meth:`torque_limit_nm` combines them into the limit curve T_max(w_m).
    top_speed_m_s: the level-road speed where the wheel power limit of all driven wheels
    meets FASTSim's road load (sim_core.vehicle.operating_limits, L1); friction_coef: the tyre's
    mu.  :meth:`operating_limits` turns them into the bounds a streamed sample must keep.
    """

    vehicle_name: str
    cycle_name: str
    repeat: int
    time_s: np.ndarray
    vehicle_speed_m_s: np.ndarray
    wheel_speed_rad_s: np.ndarray
    motor_speed_rad_s: np.ndarray
    motor_torque_nm: np.ndarray
    wheel_torque_nm: np.ndarray
    wheel_power_w: np.ndarray
    distance_m: np.ndarray
    fastsim_time_s: np.ndarray
    fastsim_speed_m_s: np.ndarray
    fastsim_cycle_speed_m_s: np.ndarray
    fastsim_wheel_power_w: np.ndarray
    wheel_radius_m: float
    ratio: float
    z_ring: int
    n_wheels: int
    n_driven_wheels: int
    drive_type: str
    vehicle_mass_kg: float
    motor_power_limit_w: float
    regen_power_limit_w: float
    wheel_power_limit_w: float
    motor_torque_limit_nm: float
    top_speed_m_s: float = math.inf
    friction_coef: float = math.nan
    _schedule: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # PCHIP (Fritsch-Carlson): C1, so dw_m/dt (which enters the wheel load
        # T_w = i T_m - J_eq dw/dt) and T_m have no jumps at the samples; local, so a sample
        # moves only its neighbouring intervals; and monotone between samples, so it never
        # overshoots: no torque sign change (a spurious backlash crossing) between two samples
        # of one sign, and no speed below 0.  A zero-order hold would step T_m every 0.5 s and
        # ring the 1 %-damped lowest mode (~1.3 kHz) after each step; a C2 cubic spline would
        # overshoot and ring between samples instead.
        # The interpolation is sim_core.dynamics.schedule.OperatingSchedule's (what the Stepper follows).
        for v in vars(self).values():  # frozen means the samples too
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
        object.__setattr__(self, "_schedule", self._make_schedule(_MIN_OMEGA_M))

    def operating_limits(self, lookahead_max_s: float = math.inf, margin: float = 0.05) -> Any:
        """The bounds on this car's operating-point samples (sim_core.vehicle.operating_limits.OperatingLimits)."""

        return OperatingLimits.of_vehicle(ratio=self.ratio, wheel_radius_m=self.wheel_radius_m,
                                          top_speed_m_s=self.top_speed_m_s, torque_limit_nm=self.motor_torque_limit_nm,
                                          power_limit_w=max(self.wheel_power_limit_w, self.regen_power_limit_w),
                                          friction_coef=self.friction_coef, lookahead_max_s=lookahead_max_s,
                                          margin=margin)

    # -- the schedule ------------------------------------------------------------
    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def at(self, t: npt.ArrayLike) -> CycleSample:
        """Motor speed, torque and their time derivatives at simulated time t [s] (scalar or array).

        Inside [time_s[0], time_s[-1]] the PCHIP interpolants of the samples (it reproduces
        them exactly); outside, the end values with zero derivatives (the schedule holds
        still before it starts and after it ends)."""
        tt = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(tt)):
            raise ParameterError("t", t, "finite times [s]")
        sch = self._schedule
        w, tq = sch.motor_speed(tt), sch.motor_torque(tt)
        dw, dtq = sch.motor_acceleration(tt), sch.motor_torque_rate(tt)
        if tt.ndim == 0:
            return CycleSample(float(w), float(tq), float(dw), float(dtq))
        return CycleSample(w, tq, dw, dtq)

    def schedule(self, min_omega_m: float = 0.002) -> Any:  # default: _MIN_OMEGA_M
        """The samples as a :class:`sim_core.dynamics.schedule.OperatingSchedule` (issue 14 item 1), the
        input the Stepper follows: the same PCHIP on the same samples, so its motor speed,
        acceleration and torque are :meth:`at`'s; the wheel load there comes from the
        reducer's rigid-body balance T_w = i T_m - J_eq dw_w/dt (not V5's quasi-steady i T_m)."""
        return self._schedule if min_omega_m == _MIN_OMEGA_M else self._make_schedule(min_omega_m)

    def _make_schedule(self, min_omega_m: float) -> Any:
        return OperatingSchedule(tuple(self.time_s.tolist()), tuple(self.motor_speed_rad_s.tolist()),
                                 tuple(self.motor_torque_nm.tolist()), min_omega_m)

    # -- derived -------------------------------------------------------------------
    def torque_limit_nm(self, motor_speed_rad_s: npt.ArrayLike, regen: bool = False) -> np.ndarray:
        """Largest motor torque magnitude [N m] at motor speed w_m [rad/s]: min(T_adh, P_lim / w_m).

        P_lim is wheel_power_limit_w (drive) or regen_power_limit_w (regen), T_adh
        motor_torque_limit_nm.  The power bound alone is undefined at standstill (P / 0):
        below the base speed P_lim / T_adh the adhesion limit caps it, as a motor's
        constant-torque region would (FASTSim states no motor torque curve)."""
        w = np.abs(np.asarray(motor_speed_rad_s, dtype=float))
        p_lim = self.regen_power_limit_w if regen else self.wheel_power_limit_w
        with np.errstate(divide="ignore"):
            by_power = np.where(w > 0.0, p_lim / np.where(w > 0.0, w, 1.0), np.inf)
        return np.minimum(self.motor_torque_limit_nm, by_power)

    @property
    def base_speed_rad_s(self) -> float:
        """Motor speed where the power limit meets the adhesion limit (drive): P_lim / T_adh."""
        return self.wheel_power_limit_w / self.motor_torque_limit_nm

    @property
    def mesh_frequency_hz(self) -> np.ndarray:
        """f_m = Z_r w_w / (2 pi) at the samples (V6: ring fixed, carrier on the wheel)."""
        return self.z_ring * self.wheel_speed_rad_s / (2.0 * math.pi)

    def omega_m(self, dyn: Any = None) -> np.ndarray:
        """Omega_m = w_mesh / w_d of the torsional model `dyn` (default ReducerDynamics(pset)) at the samples."""

        s = scales(dyn if dyn is not None else ReducerDynamics())
        return self.motor_speed_rad_s / s.ratio * s.z_ring / s.omega_d

    def step_energies_j(self) -> dict[str, float]:
        """FASTSim's wheel energy of ONE wheel [J]: net, drive (P > 0) and regeneration (P < 0, negative)."""
        dt = np.diff(self.fastsim_time_s)
        p = self.fastsim_wheel_power_w[1:] / self.n_driven_wheels
        return {"net": float(np.sum(p * dt)), "drive": float(np.sum(np.clip(p, 0.0, None) * dt)),
                "regen": float(np.sum(np.clip(p, None, 0.0) * dt))}

    def summary(self, dyn: Any = None) -> dict[str, Any]:
        """Figures of the run (docs/drive-cycle.md, "Numbers"), per wheel, SI plus km/h and rpm."""
        dt = np.diff(self.fastsim_time_s)
        p_step = self.fastsim_wheel_power_w[1:]
        e = self.step_energies_j()
        v_top = float(np.max(self.fastsim_speed_m_s))
        om = self.omega_m(dyn)
        regen_t = float(np.sum(dt[p_step < 0.0]))
        w, tq = self.motor_speed_rad_s, self.motor_torque_nm
        lim = np.where(tq < 0.0, self.torque_limit_nm(w, regen=True), self.torque_limit_nm(w))
        moving_t = float(np.sum(dt[(self.fastsim_speed_m_s[1:] + self.fastsim_speed_m_s[:-1]) > 0.0]))
        return {
            "vehicle": self.vehicle_name, "cycle": self.cycle_name, "repeat": self.repeat,
            "duration_s": self.duration_s, "distance_km": float(self.distance_m[-1]) / 1e3,
            "drive_type": self.drive_type, "n_driven_wheels": self.n_driven_wheels,
            "wheel_radius_m": self.wheel_radius_m, "ratio": self.ratio, "vehicle_mass_kg": self.vehicle_mass_kg,
            "top_speed_km_h": 3.6 * v_top,
            "peak_motor_speed_rad_s": float(np.max(self.motor_speed_rad_s)),
            "peak_motor_speed_rpm": float(np.max(self.motor_speed_rad_s)) * 30.0 / math.pi,
            "peak_drive_motor_torque_nm": float(np.max(self.motor_torque_nm)),
            "peak_regen_motor_torque_nm": float(np.min(self.motor_torque_nm)),
            "peak_drive_wheel_power_w": float(np.max(p_step)) / self.n_driven_wheels,
            "peak_regen_wheel_power_w": float(np.min(p_step)) / self.n_driven_wheels,
            "wheel_energy_net_j": e["net"], "wheel_energy_drive_j": e["drive"], "wheel_energy_regen_j": e["regen"],
            "regen_share_of_time": regen_t / self.duration_s,
            "regen_share_of_moving_time": regen_t / moving_t if moving_t > 0 else 0.0,
            "regen_share_of_energy": -e["regen"] / e["drive"] if e["drive"] > 0 else 0.0,
            "mesh_frequency_max_hz": float(np.max(self.mesh_frequency_hz)),
            "omega_m_max": float(np.max(om)),
            "motor_power_limit_w": self.motor_power_limit_w, "regen_power_limit_w": self.regen_power_limit_w,
            "wheel_power_limit_w": self.wheel_power_limit_w, "motor_torque_limit_nm": self.motor_torque_limit_nm,
            "base_speed_rad_s": self.base_speed_rad_s,
            "base_speed_km_h": 3.6 * self.base_speed_rad_s * self.wheel_radius_m / self.ratio,
            "peak_share_of_torque_limit": float(np.max(np.abs(self.motor_torque_nm) / lim)),
        }


def _history(d: dict[str, Any], suffix: str) -> np.ndarray:
    keys = [k for k in d if k.endswith(suffix)]
    if len(keys) != 1:
        raise ValueError(f"FASTSim output has {len(keys)} entries ending in {suffix!r} (expected 1: a BEV)")
    return np.asarray(d[keys[0]], dtype=float)


def _scalar(d: dict[str, Any], suffix: str) -> float:
    keys = [k for k in d if k.endswith(suffix)]
    if len(keys) != 1:
        raise ValueError(f"FASTSim output has {len(keys)} entries ending in {suffix!r} (expected 1)")
    return float(d[keys[0]])


def _cycle_samples(spec: DriveCycleSpec, fastsim: Any) -> CycleSamples:
    if spec.is_shipped_cycle:
        c = fastsim.Cycle.from_resource(SHIPPED_CYCLES[_cycle_key(spec.cycle)]).to_dict()
        samples = CycleSamples(np.asarray(c["time_seconds"], dtype=float), np.asarray(c["speed_meters_per_second"],
                               dtype=float), np.asarray(c["grade"], dtype=float))
    else:
        samples = read_cycle_csv(spec.cycle)
    return samples.repeated(spec.repeat)


def run_drive_cycle(spec: DriveCycleSpec) -> DriveCycleTrace:
    """Run FASTSim for `spec` and return one in-wheel reducer's operating point (V1-V6).

    ``fastsim.SimDrive(veh, cyc).run()`` (3.1.0's name for ``walk()``, which is deprecated
    there and warns) with the vehicle's save interval 1 (every second kept).  Raises
    ImportError with the install line where FASTSim is missing, ValueError where FASTSim
    cannot drive the cycle (e.g. a CSV cycle faster than the vehicle can follow)."""
    if not isinstance(spec, DriveCycleSpec):
        raise ParameterError("spec", spec, "a DriveCycleSpec")
    try:
        import fastsim
    except ImportError as exc:  # sim_core works without it; this function does not
        raise ImportError("run_drive_cycle needs FASTSim: pip install fastsim==3.1.0 (scripts/setup.sh installs "
                          f"it) ({exc})") from exc

    samples = _cycle_samples(spec, fastsim)
    veh = fastsim.Vehicle.from_resource(spec.vehicle_resource)
    veh.set_save_interval(1)
    cyc = fastsim.Cycle.from_str(samples.to_fastsim_csv(), "csv")
    sd = fastsim.SimDrive(veh, cyc)
    try:
        sd.run()
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"FASTSim could not drive cycle {spec.cycle_name!r} with {spec.vehicle_name!r}: {first}") from exc
    d = sd.to_dict(flatten=True)

    t = _history(d, "veh.history.time_seconds")
    v = _history(d, "veh.history.speed_ach_meters_per_second")
    v_cyc = np.asarray(d["cyc.speed_meters_per_second"], dtype=float)
    # The transmission's output is the power at the wheels that the drive line delivers or
    # takes back (FASTSim's pwr_tractive less the friction brakes): the reducer of an
    # in-wheel motor carries that, the friction brake acts on the hub outboard of it.
    p_wheels = _history(d, "transmission.history.pwr_out_watts")
    r_w = float(d["veh.chassis.wheel_radius_meters"])
    n_wheels = int(d["veh.chassis.num_wheels"])
    drive_type = str(d["veh.chassis.drive_type"])
    n = driven_wheels(drive_type, n_wheels)
    mass = float(d["veh.mass_kilograms"])
    i = spec.pset.ratio

    # (V2), (V3) at the step ends; the step means (exact: v is linear within a step).
    w_m = i * v / r_w
    w_bar = 0.5 * (w_m[1:] + w_m[:-1])
    p_step = p_wheels[1:] / n  # P_k of step (t_k-1, t_k], one wheel
    moving = w_bar > 0.0
    # (V4); at rest (w_bar = 0, where FASTSim's P = F v_bar is 0) the torque is 0 (docstring).
    tq_step = np.where(moving, p_step / np.where(moving, w_bar, 1.0), 0.0)
    tq_end = np.empty_like(w_m)
    tq_end[1:-1] = 0.5 * (tq_step[1:] + tq_step[:-1])
    tq_end[0], tq_end[-1] = tq_step[0], tq_step[-1]

    k = len(t)
    ts = np.empty(2 * k - 1)
    ts[0::2], ts[1::2] = t, 0.5 * (t[1:] + t[:-1])
    ws = np.empty_like(ts)
    ws[0::2], ws[1::2] = w_m, w_bar
    tqs = np.empty_like(ts)
    tqs[0::2], tqs[1::2] = tq_end, tq_step
    # Distance: the integral of the speed the trace follows (linear in each step): sum of
    # v_bar dt at the step ends, d_k-1 + dt (3 v_k-1 + v_k) / 8 at the midpoints.  (FASTSim's
    # own dist_meters sums v_k dt: it differs within a cycle by up to dt |v_k - v_k-1| / 2 and
    # agrees at the end of a cycle that starts and ends at rest.)
    dt_step = np.diff(t)
    d_end = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt_step)))
    ds = np.empty_like(ts)
    ds[0::2], ds[1::2] = d_end, d_end[:-1] + dt_step * (3.0 * v[:-1] + v[1:]) / 8.0
    vs = ws * r_w / i

    em_p = _scalar(d, "em.pwr_out_max_watts")
    regen_max = float(np.max(_history(d, "transmission.history.pwr_out_regen_max_watts")))
    wheel_max = float(np.max(_history(d, "transmission.history.pwr_out_fwd_max_watts")))
    mu = float(d["veh.chassis.wheel_fric_coef"])
    f_axle = float(d["veh.chassis.drive_axle_weight_frac"])
    if drive_type.upper() in ("AWD", "4WD"):
        f_axle = 1.0  # all the weight rests on driven wheels
    t_lim = mu * mass * _G_M_S2 * f_axle * r_w / (n * i)

    v_top = top_speed_m_s(wheel_max, mass, float(d["veh.chassis.drag_coef"]) *
                          float(d["veh.chassis.frontal_area_square_meters"]), float(d["veh.chassis.wheel_rr_coef"]),
                          float(d.get("veh.state.air_density_kilograms_per_cubic_meter", 1.2)))

    return DriveCycleTrace(
        vehicle_name=str(d.get("veh.name", spec.vehicle_name)), cycle_name=spec.cycle_name, repeat=spec.repeat,
        time_s=ts, vehicle_speed_m_s=vs, wheel_speed_rad_s=ws / i, motor_speed_rad_s=ws, motor_torque_nm=tqs,
        wheel_torque_nm=i * tqs, wheel_power_w=tqs * ws, distance_m=ds,
        fastsim_time_s=t, fastsim_speed_m_s=v, fastsim_cycle_speed_m_s=v_cyc, fastsim_wheel_power_w=p_wheels,
        wheel_radius_m=r_w, ratio=i, z_ring=spec.pset.ring.teeth, n_wheels=n_wheels, n_driven_wheels=n,
        drive_type=drive_type, vehicle_mass_kg=mass, motor_power_limit_w=em_p / n, regen_power_limit_w=regen_max / n,
        wheel_power_limit_w=wheel_max / n, motor_torque_limit_nm=t_lim, top_speed_m_s=v_top, friction_coef=mu,
    )
