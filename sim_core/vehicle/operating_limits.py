"""What an operating-point sample may say: a vehicle's limits and the source's look-ahead
(issue #24 item 2).

A twin that follows samples from a topic (sim_node's ``operating_point_input``) checks each
sample before it enters the schedule (:class:`sim_core.dynamics.schedule.ScheduleBuffer`), even from
a trusted writer: a source with a bug, or a sample a forger got through, must not drive the
reducer where the car cannot go.  The bounds (per driven wheel, the reducer lossless):

* motor speed 0 <= w_m <= w_max, w_max = i v_top / r_w with v_top the car's top speed on
  level road, where its largest wheel power meets the road load:
  P = (rho C_d A v^2 / 2 + m g C_rr) v                                            (L1)
* |T_m| <= T_adh, the adhesion limit of sim_core.vehicle.drive_cycle (FASTSim states no torque curve);
* |T_m w_m| <= P_max, the larger of the propulsive and regenerative wheel power limits;
* |dw_m/dt| <= i mu g / r_w between consecutive samples: the tyre cannot accelerate or
  brake the car faster than its friction allows                                   (L2)
* a stamp at most ``lookahead_s`` ahead of the simulation time now.  A source publishes
  samples a bounded time ahead of /clock (drive_cycle_node's ``lookahead_s``); sim_node's
  time is never behind the clock the source read, so a genuine sample always passes, at any
  speed of either node, and one stamped far in the future (which would make every later
  genuine sample "too old") does not.

Each bound is widened by ``margin`` (relative): the limits are FASTSim's, enforced on its
1-s steps, while the trace interpolates between them (sim_core.vehicle.drive_cycle, V1-V6); the
widening is measured against every shipped vehicle and cycle in
tests/unit/test_operating_limits.py.  A bound of ``inf`` is no bound (a node run without a
vehicle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim_core.validate import ParameterError

__all__ = ["OperatingLimits", "UNLIMITED", "top_speed_m_s"]

_G_M_S2 = 9.80665


def top_speed_m_s(power_w: float, mass_kg: float, drag_area_m2: float, rolling_coef: float,
                  air_density_kg_m3: float = 1.2) -> float:
    """Level-road top speed where ``power_w`` (all driven wheels) meets the road load (L1):
    the one positive root of a v^3 + b v - P = 0 (a = rho C_d A / 2, b = m g C_rr),
    monotone in v, by Cardano's formula."""
    if not (power_w > 0 and mass_kg > 0 and drag_area_m2 > 0 and rolling_coef >= 0 and air_density_kg_m3 > 0):
        raise ParameterError("top_speed_m_s inputs", (power_w, mass_kg, drag_area_m2, rolling_coef, air_density_kg_m3),
                             "power, mass, drag area and air density > 0, rolling coefficient >= 0")
    a = 0.5 * air_density_kg_m3 * drag_area_m2
    p, q = mass_kg * _G_M_S2 * rolling_coef / a, -power_w / a  # v^3 + p v + q = 0, p >= 0: one real root
    d = math.sqrt(q * q / 4.0 + p ** 3 / 27.0)
    return _cbrt(-q / 2.0 + d) + _cbrt(-q / 2.0 - d)


def _cbrt(x: float) -> float:
    """Real cube root (math.cbrt is Python 3.11+; the package supports 3.10)."""
    return math.copysign(abs(x) ** (1.0 / 3.0), x)


@dataclass(frozen=True)
class OperatingLimits:
    """Bounds on operating-point samples (module docstring).  motor_speed_max_rad_s,
    motor_torque_max_nm, power_max_w [W], motor_accel_max_rad_s2, lookahead_max_s [s]:
    each > 0 or inf (no bound); margin: relative widening of the first four, in [0, 1]."""

    motor_speed_max_rad_s: float = math.inf
    motor_torque_max_nm: float = math.inf
    power_max_w: float = math.inf
    motor_accel_max_rad_s2: float = math.inf
    lookahead_max_s: float = math.inf
    margin: float = 0.05

    def __post_init__(self) -> None:
        for name in ("motor_speed_max_rad_s", "motor_torque_max_nm", "power_max_w", "motor_accel_max_rad_s2",
                     "lookahead_max_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0 and not math.isnan(v)):
                raise ParameterError(name, v, "(0, inf] (inf: no bound)")
        if not (isinstance(self.margin, (int, float)) and 0.0 <= self.margin <= 1.0):
            raise ParameterError("margin", self.margin, "[0, 1]")

    @classmethod
    def of_vehicle(cls, *, ratio: float, wheel_radius_m: float, top_speed_m_s: float, torque_limit_nm: float,
                   power_limit_w: float, friction_coef: float, lookahead_max_s: float = math.inf,
                   margin: float = 0.05) -> OperatingLimits:
        """The limits of one driven wheel's reducer of a car (L1, L2)."""
        for name, v in (("ratio", ratio), ("wheel_radius_m", wheel_radius_m), ("top_speed_m_s", top_speed_m_s),
                        ("friction_coef", friction_coef)):
            if not (v > 0 and math.isfinite(v)):
                raise ParameterError(name, v, "(0, inf)")
        return cls(motor_speed_max_rad_s=ratio * top_speed_m_s / wheel_radius_m, motor_torque_max_nm=torque_limit_nm,
                   power_max_w=power_limit_w, motor_accel_max_rad_s2=ratio * friction_coef * _G_M_S2 / wheel_radius_m,
                   lookahead_max_s=lookahead_max_s, margin=margin)

    def check(self, t_s: float, motor_speed_rad_s: float, motor_torque_nm: float, now_s: float,
              previous: tuple[float, float] | None = None) -> str:
        """'' when the sample (stamp t_s, speed, torque) may enter the schedule at simulation
        time ``now_s``, else the bound it breaks, in words.  ``previous``: (stamp, speed) of
        the last sample taken, for the acceleration bound (L2)."""
        w, tq = motor_speed_rad_s, motor_torque_nm
        if not (math.isfinite(t_s) and math.isfinite(w) and math.isfinite(tq)):
            return "not finite"
        k = 1.0 + self.margin
        if w < 0.0:
            return f"motor speed {w:.6g} rad/s < 0"
        if w > k * self.motor_speed_max_rad_s:
            return f"motor speed {w:.6g} rad/s above the vehicle's {self.motor_speed_max_rad_s:.6g} rad/s"
        if abs(tq) > k * self.motor_torque_max_nm:
            return f"motor torque {tq:.6g} N m beyond the vehicle's +-{self.motor_torque_max_nm:.6g} N m"
        if abs(tq * w) > k * self.power_max_w:
            return f"power {tq * w:.6g} W beyond the vehicle's +-{self.power_max_w:.6g} W"
        if t_s - now_s > self.lookahead_max_s:
            return (f"stamp {t_s:.9g} s is {t_s - now_s:.6g} s ahead of the simulation (t = {now_s:.9g} s): "
                    f"allowed at most {self.lookahead_max_s:g} s")
        if previous is not None and t_s > previous[0]:
            acc = (w - previous[1]) / (t_s - previous[0])
            if abs(acc) > k * self.motor_accel_max_rad_s2:
                return (f"motor acceleration {acc:.6g} rad/s^2 since the sample at {previous[0]:.9g} s beyond the "
                        f"tyre's +-{self.motor_accel_max_rad_s2:.6g} rad/s^2")
        return ""


UNLIMITED = OperatingLimits()
