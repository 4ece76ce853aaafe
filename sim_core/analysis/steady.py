"""Is the operating point (quasi-)steady over an analysis window?

A Poincare section taken once per excitation period is a section of *one* stroboscopic map
only while the map's parameters, the excitation frequency (motor speed) and the load
(motor torque), stay put.  On a drive cycle they change all the time, and a window over
which they change is a section of many maps: its points drift with the operating point,
and a verdict on them would name a class that no single operating point has.  Such a window
is published as ``operating-point-changing`` (class unknown) with the change in the reason,
and only a quasi-steady window is classified.

The criterion, over the window [t_start, t_end] of the schedule sim_node follows (the
monotone cubic, PCHIP, through the operating-point samples, :mod:`sim_core.dynamics.schedule`):

* **speed**: (max - min) / mean of the motor speed <= ``speed_rtol`` (1 %).  The forced
  response near a mode changes over a frequency band of the mode's damping ratio (the
  model's modes have 1 % damping, docs/model.md), so a window whose excitation frequency
  moves by less than that sees one response;
* **torque**: (max - min) of the motor torque <= ``torque_rtol`` (10 %) of
  max(|mean|, ``torque_floor_nm``) (10 N m).  The torque sets the mean mesh load; the floor
  keeps a few N m of the per-second noise of a drive cycle's torque around zero from making
  every light-load window "changing" (on the twin's meshes 10 N m is a mean sun-planet load
  of 60 N against dynamic mesh forces of kN, docs/drive-cycle.md).

PCHIP is monotone between samples, so the extremes of the curve over the window are at its
ends or at the samples inside: the ranges here are exact, and so are the means (the
antiderivative).  Outside the samples the curve holds its end values (as
:meth:`sim_core.vehicle.drive_cycle.DriveCycleTrace.at`).  Only simulation time enters: the samples'
stamps and the window's crossing times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["CHANGING", "SteadyTolerance", "OperatingWindow", "operating_window"]

CHANGING = "operating-point-changing"  #: the verdict label of a window whose operating point changes


@dataclass(frozen=True)
class SteadyTolerance:
    """speed_rtol: allowed (max - min) / mean of the motor speed over a window; torque_rtol:
    allowed (max - min) of the motor torque relative to max(|mean|, torque_floor_nm [N m])."""

    speed_rtol: float = 0.01
    torque_rtol: float = 0.10
    torque_floor_nm: float = 10.0

    def __post_init__(self) -> None:
        for name, lo, hi in (("speed_rtol", 0.0, 10.0), ("torque_rtol", 0.0, 10.0), ("torque_floor_nm", 0.0, 1e6)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo < v <= hi):
                raise ValueError(f"{name} = {v!r} is invalid: allowed a finite number in ({lo:g}, {hi:g}]")


@dataclass(frozen=True)
class OperatingWindow:
    """The operating point over a window: time averages, extremes and relative changes
    (``speed_change`` = range / mean, inf at a mean of 0; ``torque_change`` = range /
    max(|mean|, floor)), ``steady`` by the tolerance, and the ``reason`` in words."""

    t_start_s: float
    t_end_s: float
    motor_speed_mean: float  # rad/s
    motor_speed_min: float
    motor_speed_max: float
    motor_torque_mean: float  # N m
    motor_torque_min: float
    motor_torque_max: float
    speed_change: float  # [1]
    torque_change: float  # [1]
    steady: bool
    reason: str


def _curve(t: np.ndarray, y: np.ndarray) -> Any:
    """The PCHIP through (t, y); None for a single sample (a constant)."""
    from scipy.interpolate import PchipInterpolator

    if t.size == 1:
        return None
    return PchipInterpolator(t, y)


def _mean_and_range(t: np.ndarray, y: np.ndarray, a: float, b: float) -> tuple[float, float, float]:
    """Time average over [a, b] and (min, max) of the PCHIP through (t, y), held constant
    outside [t[0], t[-1]]."""
    c = _curve(t, y)
    if c is None:
        return float(y[0]), float(y[0]), float(y[0])
    lo, hi = t[0], t[-1]

    def at(x: float) -> float:
        return float(c(min(max(x, lo), hi)))

    ends = [at(a), at(b)]
    inside = y[(t > a) & (t < b)]
    vals = np.concatenate([ends, inside])
    if b <= a:
        return ends[0], float(vals.min()), float(vals.max())
    F = c.antiderivative()
    ca, cb = min(max(a, lo), hi), min(max(b, lo), hi)
    integral = float(F(cb) - F(ca)) + (max(lo - a, 0.0) - max(lo - b, 0.0)) * float(y[0]) \
        + (max(b - hi, 0.0) - max(a - hi, 0.0)) * float(y[-1])
    return integral / (b - a), float(vals.min()), float(vals.max())


def operating_window(stamps_s: npt.ArrayLike, motor_speed_rad_s: npt.ArrayLike, motor_torque_nm: npt.ArrayLike,
                     t_start_s: float, t_end_s: float, tolerance: SteadyTolerance | None = None) -> OperatingWindow:
    """The operating point over [t_start_s, t_end_s] of the schedule through the samples
    (increasing ``stamps_s`` [s], motor speed [rad/s], motor torque [N m]) and whether it
    is steady within ``tolerance`` (module docstring)."""
    tol = tolerance or SteadyTolerance()
    t = np.asarray(stamps_s, dtype=float)
    w = np.asarray(motor_speed_rad_s, dtype=float)
    q = np.asarray(motor_torque_nm, dtype=float)
    if t.ndim != 1 or t.size < 1 or w.shape != t.shape or q.shape != t.shape:
        raise ValueError(f"stamps, speeds and torques must be 1-d of one length >= 1: got {t.shape}, {w.shape}, "
                         f"{q.shape}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("stamps_s must be strictly increasing")
    a, b = float(t_start_s), float(t_end_s)
    if not (math.isfinite(a) and math.isfinite(b) and b >= a):
        raise ValueError(f"window [{a!r}, {b!r}] is invalid: allowed finite times with t_end_s >= t_start_s")
    wm, w0, w1 = _mean_and_range(t, w, a, b)
    qm, q0, q1 = _mean_and_range(t, q, a, b)
    dw = (w1 - w0) / wm if wm > 0 else (0.0 if w1 == w0 else math.inf)
    dq = (q1 - q0) / max(abs(qm), tol.torque_floor_nm)
    ok_w, ok_q = dw <= tol.speed_rtol, dq <= tol.torque_rtol
    what = (f"motor speed {w0:.4g} to {w1:.4g} rad/s ({100 * dw:.3g} % of its mean {wm:.4g}; allowed "
            f"{100 * tol.speed_rtol:.3g} %), motor torque {q0:.4g} to {q1:.4g} N m ({100 * dq:.3g} % of "
            f"max(|mean| {abs(qm):.4g}, {tol.torque_floor_nm:.3g}) N m; allowed {100 * tol.torque_rtol:.3g} %) "
            f"over the window {a:.6g} to {b:.6g} s")
    if ok_w and ok_q:
        reason = "operating point steady: " + what
    else:
        changing = " and ".join(n for n, ok in (("speed", ok_w), ("torque", ok_q)) if not ok)
        reason = (f"operating point changing ({changing}): " + what
                  + "; a Poincare section over it is not one map's, so the window is not classified")
    return OperatingWindow(a, b, wm, w0, w1, qm, q0, q1, dw, dq, bool(ok_w and ok_q), reason)
