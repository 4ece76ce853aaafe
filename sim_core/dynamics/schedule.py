"""A time-varying operating point (issue #14, item 1; docs/model.md, "A varying operating
point"): motor speed and motor torque given against simulated time, the wheel load from
the rigid-body balance, and the per-period excitation the integrator follows.

**Rigid-body balance.**  With every relative coordinate at rest (X'' = 0, no transmission
error) the line accelerations of sim_core.dynamics.equations are a_m = a_s = 2A and a_p = a_c = a_w = A
(the sun's pitch line moves twice as fast as the planet centres, the ring fixed).  The five
force balances then give, in the model's line units,

    T_w,bar = 2 T_m,bar - A (4 (M_m + M_s) + N M_p + M_c + M_w) / M_d,

that is, in SI with T_m on the sun radius R_s and T_w on the carrier radius R_c,

    T_w = i T_m - J_eq alpha_w,   i = 2 R_c / R_s,   J_eq = R_c^2 (4 (M_m + M_s) + N M_p + M_c + M_w),

alpha_w the wheel's angular acceleration: the wheel load that makes the model's rigid-body
motion follow a prescribed speed trace (:func:`rigid_body_balance`).  i is the reducer
ratio (3 for the paper's set: tested against :class:`sim_core.dynamics.scaling.Scales`).

**Speed and phase.**  The mesh phase is the integral of the mesh frequency (exactly: the
monotone cubic's antiderivative), so excitation period j ends where it has grown by j + 1
cycles (:meth:`OperatingSchedule.plan`); the
integrator takes each period at its mean speed, with its n RK4 steps of h = T_period / n,
and the torques at its middle.  The phase is therefore continuous (a period always starts
where the last ended, and the phase reached at any time is the schedule's) and the step
follows the speed.  The speed is piecewise
constant per mesh cycle: at 8 %/s of acceleration (a car's 2 m/s^2 at 25 m/s) the step
between periods is 7e-5 of the speed at 1.2 kHz.  At low speed a period's n steps would
exceed the RK4 stability bound, so the Stepper doubles them as often as needed
(:attr:`sim_core.dynamics.stepper.Stepper.STEP_BOUND`); below ``min_omega_m`` (default 0.002, about
1 km/h on the paper's reducer in a 0.31 m wheel, a mesh cycle of 80 ms) the schedule reports
standstill: the phase frozen, time stepped (:meth:`sim_core.dynamics.stepper.Stepper.advance_standstill`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import ReducerDynamics
from sim_core.dynamics.scaling import Scales, scales
from sim_core.validate import ParameterError

__all__ = ["RigidBody", "rigid_body_balance", "OperatingSchedule", "PeriodPlan", "ScheduleBuffer"]


@dataclass(frozen=True)
class RigidBody:
    """The reducer as one rigid body seen from the wheel: ratio i [-] (motor speed / wheel
    speed) and the equivalent inertia J_eq [kg m^2] referred to the wheel."""

    ratio: float
    inertia_kg_m2: float

    def wheel_torque_nm(self, motor_torque_nm: npt.ArrayLike, wheel_accel_rad_s2: npt.ArrayLike) -> np.ndarray:
        """T_w = i T_m - J_eq alpha_w [N m]."""
        return np.asarray(self.ratio * np.asarray(motor_torque_nm) - self.inertia_kg_m2 * np.asarray(wheel_accel_rad_s2))


def rigid_body_balance(dyn: ReducerDynamics | None = None) -> RigidBody:
    """i = 2 R_c / R_s and J_eq = R_c^2 (4 (M_m + M_s) + N M_p + M_c + M_w) (module docstring)."""
    d = dyn or ReducerDynamics()
    s = scales(d)
    m_eq = 4.0 * (s.M_m + s.M_s) + d.pset.n_planets * s.M_p + s.M_c + s.M_w
    return RigidBody(2.0 * s.R_c / s.R_s, s.R_c**2 * m_eq)


@dataclass(frozen=True)
class PeriodPlan:
    """The next excitation periods of a schedule: per period its dimensionless speed
    Omega_m, motor and wheel torque [N m], start time and length [s]."""

    omega_m: np.ndarray
    motor_torque_nm: np.ndarray
    wheel_torque_nm: np.ndarray
    start_s: np.ndarray
    length_s: np.ndarray


@dataclass(frozen=True)
class OperatingSchedule:
    """Motor speed [rad/s] and motor torque [N m] against simulated time [s], interpolated
    by monotone cubics (scipy's PCHIP: C1, no overshoot between samples, so a 1 Hz trace
    does not ring the 1 %-damped lowest mode as a zero-order hold would), held constant
    outside the samples.  ``min_omega_m``: below this dimensionless speed the time is
    standstill (module docstring), in (0, 1); default 0.002.

    time_s increasing (>= 2 samples, finite); motor_speed_rad_s >= 0; motor_torque_nm
    finite (negative: regeneration)."""

    time_s: tuple
    motor_speed_rad_s: tuple
    motor_torque_nm: tuple
    min_omega_m: float = 0.002
    _interp: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.time_s, dtype=float)
        w = np.asarray(self.motor_speed_rad_s, dtype=float)
        tq = np.asarray(self.motor_torque_nm, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ParameterError("time_s", f"{t.size} values", "an increasing 1-D sequence of >= 2 finite times")
        if w.shape != t.shape or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError("motor_speed_rad_s", f"{w.size} values", f"{t.size} finite speeds >= 0 rad/s")
        if tq.shape != t.shape or not np.all(np.isfinite(tq)):
            raise ParameterError("motor_torque_nm", f"{tq.size} values", f"{t.size} finite torques")
        if not 0 < self.min_omega_m < 1:
            raise ParameterError("min_omega_m", self.min_omega_m, "a value in (0, 1)")
        from scipy.interpolate import PchipInterpolator

        for name, v in (("time_s", t), ("motor_speed_rad_s", w), ("motor_torque_nm", tq)):
            object.__setattr__(self, name, tuple(float(x) for x in v))
        pw = PchipInterpolator(t, w, extrapolate=False)
        pt = PchipInterpolator(t, tq, extrapolate=False)
        # speed, torque, motor angle, acceleration, torque rate
        object.__setattr__(self, "_interp", (pw, pt, pw.antiderivative(), pw.derivative(), pt.derivative()))

    def _clip(self, t: npt.ArrayLike) -> np.ndarray:
        return np.clip(np.asarray(t, dtype=float), self.time_s[0], self.time_s[-1])

    def motor_speed(self, t: npt.ArrayLike) -> np.ndarray:
        """Motor speed [rad/s] at t (the first / last sample outside the trace)."""
        return np.maximum(np.asarray(self._interp[0](self._clip(t))), 0.0)

    def motor_acceleration(self, t: npt.ArrayLike) -> np.ndarray:
        """d(motor speed)/dt [rad/s^2] (0 outside the trace)."""
        return self._rate(3, t)

    def motor_torque(self, t: npt.ArrayLike) -> np.ndarray:
        return np.asarray(self._interp[1](self._clip(t)))

    def motor_torque_rate(self, t: npt.ArrayLike) -> np.ndarray:
        """d(motor torque)/dt [N m/s] (0 outside the trace)."""
        return self._rate(4, t)

    def _rate(self, which: int, t: npt.ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        a = np.asarray(self._interp[which](self._clip(t)))
        return np.where((t < self.time_s[0]) | (t > self.time_s[-1]), 0.0, a)

    def omega_m(self, s: Scales, t: npt.ArrayLike) -> np.ndarray:
        """The dimensionless mesh speed Omega_m = w_mesh / w_d at t (w_mesh = w_s Z_r / i)."""
        return np.asarray(self.motor_speed(t)) / s.sun_speed_rad_s(1.0)

    def is_standstill(self, dyn: ReducerDynamics, t_s: float) -> bool:
        """The speed at t_s is below min_omega_m."""
        return float(self.omega_m(scales(dyn), t_s)) < self.min_omega_m

    def motor_angle(self, t: npt.ArrayLike) -> np.ndarray:
        """The integral of the motor speed from the first sample [rad] (exact: the PCHIP's
        antiderivative; the speed held constant outside the trace).  Nondecreasing."""
        t = np.asarray(t, dtype=float)
        t0, t1 = self.time_s[0], self.time_s[-1]
        inside = np.asarray(self._interp[2](np.clip(t, t0, t1)))
        return inside + self.motor_speed_rad_s[-1] * np.maximum(t - t1, 0.0) + \
            self.motor_speed_rad_s[0] * np.minimum(t - t0, 0.0)

    def _time_of_angle(self, angle: np.ndarray) -> np.ndarray:
        """The first t with motor_angle(t) = angle (the angle is nondecreasing): inside the
        trace by 12 halvings of the one sample interval that holds the root and 4 Newton steps
        (to rounding, and from that interval's curve alone: the same answer whatever lies
        beyond), outside it from the held speed."""
        T = np.asarray(self.time_s)
        A = self.motor_angle(T)
        k = np.searchsorted(A, angle, side="left")
        out = np.empty(angle.shape)
        w0, w1 = self.motor_speed_rad_s[0], self.motor_speed_rad_s[-1]
        before, after = k == 0, k >= T.size
        with np.errstate(divide="ignore", invalid="ignore"):
            out[before] = T[0] + (angle[before] - A[0]) / w0 if w0 > 0 else T[0]
            out[after] = T[-1] + (angle[after] - A[-1]) / w1 if w1 > 0 else math.inf
        inside = ~(before | after)
        a, b = T[k[inside] - 1], T[k[inside]]
        y = angle[inside]
        for _ in range(12):  # bisection to 1/4096 of the interval, then Newton (speed = d angle / dt)
            m = 0.5 * (a + b)
            below = self.motor_angle(m) < y
            a = np.where(below, m, a)
            b = np.where(below, b, m)
        x = 0.5 * (a + b)
        for _ in range(4):
            w = self.motor_speed(x)
            step = np.where(w > 0, (y - self.motor_angle(x)) / np.where(w > 0, w, 1.0), 0.0)
            x = np.clip(x + step, a, b)
        out[inside] = x
        return out

    def plan(self, dyn: ReducerDynamics, start_s: float, periods: int, until_s: float = math.inf) -> PeriodPlan | None:
        """The next excitation periods from ``start_s`` (at most ``periods``): the mesh phase
        is the motor angle times Z_r / i / 2 pi (:meth:`motor_angle`, exact), so period j ends
        where the phase has grown by j + 1 cycles (solved to the last bit); each period then
        runs at its mean speed Omega_j = 2 pi / (T_j w_d) with the torques at its middle.
        Nothing after ``until_s`` is read (where a buffer's curve is still to be final: the
        plan is then the same whatever arrives later).  Fewer periods when the speed falls
        below min_omega_m (at a period's middle) or until_s comes first; None when not one
        period completes (at standstill, or before until_s)."""
        s = scales(dyn)
        rb = rigid_body_balance(dyn)
        cycles_per_rad = 1.0 / (2.0 * math.pi * s.sun_speed_rad_s(1.0) / s.omega_d)  # mesh cycles per motor rad
        om0 = float(self.omega_m(s, start_s))
        if om0 < self.min_omega_m or until_s <= start_s:
            return None
        a0 = float(self.motor_angle(start_s))
        ends = self._time_of_angle(a0 + np.arange(1, periods + 1, dtype=float) / cycles_per_rad)
        ends = ends[np.isfinite(ends) & (ends <= until_s)]
        if ends.size == 0:
            return None
        starts = np.concatenate([[start_s], ends[:-1]])
        length = ends - starts
        mid = starts + 0.5 * length
        om_j = 2.0 * math.pi / (length * s.omega_d)
        moving = np.nonzero(self.omega_m(s, mid) < self.min_omega_m)[0]
        k = int(moving[0]) if moving.size else om_j.size
        if k < 1:
            return None
        mid, length, starts, om_j = mid[:k], length[:k], starts[:k], om_j[:k]
        tm = self.motor_torque(mid)
        tw = rb.wheel_torque_nm(tm, self.motor_acceleration(mid) / rb.ratio)
        return PeriodPlan(om_j, tm, tw, starts, length)

    def next_stop(self, dyn: ReducerDynamics, start_s: float, until_s: float, dt_s: float = 1e-3) -> float | None:
        """The first time in (start_s, until_s] (to dt_s) at which the speed is below
        min_omega_m; None when it stays above.  A period that would end after it cannot be
        integrated whole: the integrator then holds the phase (a car rolling to a stop
        turns less than one more mesh cycle)."""
        if until_s <= start_s:
            return None
        grid = np.append(np.arange(start_s + dt_s, until_s, dt_s), until_s)
        slow = np.nonzero(self.omega_m(scales(dyn), grid) < self.min_omega_m)[0]
        return float(grid[slow[0]]) if slow.size else None

    def standstill_until(self, dyn: ReducerDynamics, start_s: float, dt_s: float,
                         horizon_s: float = math.inf) -> float:
        """The end of the standstill that holds at ``start_s``, to a resolution of dt_s, at
        most ``horizon_s`` (and the trace's end) when it lasts longer."""
        s = scales(dyn)
        stop = min(horizon_s, self.time_s[-1])
        if stop <= start_s:
            return start_s
        grid = np.append(np.arange(start_s, stop, dt_s), stop)
        moving = np.nonzero(self.omega_m(s, grid) >= self.min_omega_m)[0]
        return float(grid[moving[0]]) if moving.size else float(stop)


class ScheduleBuffer:
    """Operating-point samples as they arrive (a topic, a file), turned into the
    :class:`OperatingSchedule` the integrator follows, deterministically.  A monotone
    cubic's curve on a segment [t_k, t_k+1] depends on the slopes at its two knots, and
    PCHIP's slope at an interior knot only on that knot's two neighbours, so the curve up to
    the last-but-one sample is final: :meth:`final_until`.  Integrating no further than it
    makes a run independent of when the samples arrive; :meth:`discard_before` drops the
    samples the integrator has left behind (keeping three before, so that the curve it
    still needs keeps its interior slopes).

    Samples must come in increasing stamp order; a stamp at or before the last one is
    dropped and counted (``dropped``)."""

    def __init__(self, min_omega_m: float = 0.002) -> None:
        self.min_omega_m = min_omega_m
        self._t: list[float] = []
        self._w: list[float] = []
        self._tq: list[float] = []
        self.dropped = 0
        self.ended = False  # no samples will follow: the curve is final up to the last one
        self._cache: OperatingSchedule | None = None
        self.builds = 0  # schedules built (each a PCHIP set: the cost of a changing buffer)

    def add(self, t_s: float, motor_speed_rad_s: float, motor_torque_nm: float) -> bool:
        """Append a sample; False (and counted) when its stamp is not after the last one."""
        if self._t and t_s <= self._t[-1]:
            self.dropped += 1
            return False
        if not (math.isfinite(t_s) and math.isfinite(motor_speed_rad_s) and motor_speed_rad_s >= 0
                and math.isfinite(motor_torque_nm)):
            raise ParameterError("operating point sample", (t_s, motor_speed_rad_s, motor_torque_nm),
                                 "a finite stamp, a finite speed >= 0 rad/s and a finite torque")
        self._t.append(float(t_s))
        self._w.append(float(motor_speed_rad_s))
        self._tq.append(float(motor_torque_nm))
        self._cache = None
        return True

    def __len__(self) -> int:
        return len(self._t)

    def last(self) -> tuple[float, float] | None:
        """(stamp [s], motor speed [rad/s]) of the newest sample held, None when empty."""
        return (self._t[-1], self._w[-1]) if self._t else None

    def discard_before(self, t_s: float) -> None:
        """Forget the samples more than three knots before ``t_s``."""
        k = int(np.searchsorted(np.asarray(self._t), t_s, side="right")) - 4
        if k > 0:
            del self._t[:k], self._w[:k], self._tq[:k]
            self._cache = None

    def final_until(self) -> float:
        """The time up to which the schedule will not change any more (-inf: not yet)."""
        n = len(self._t)
        if self.ended:
            return self._t[-1] if n else -math.inf
        return self._t[-2] if n >= 3 else -math.inf

    def schedule(self) -> OperatingSchedule | None:
        """The schedule of the samples held (None with fewer than 2)."""
        if len(self._t) < 2:
            return None
        if self._cache is None:
            self._cache = OperatingSchedule(tuple(self._t), tuple(self._w), tuple(self._tq), self.min_omega_m)
            self.builds += 1
        return self._cache
