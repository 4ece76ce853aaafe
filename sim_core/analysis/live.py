"""The verdict of one analysis window, as the live analysis node takes it.

A window is the last W excitation periods of a run: a scalar signal sampled uniformly
(the exponent's series) and the Poincare points of those periods (the verdict's
sequence), with the attractor's extent per coordinate.  :func:`window_verdict` is the
whole estimate of a window: both model-free exponents with their interval
(:func:`sim_core.analysis.lyapunov_estimate.estimate_mle`) and the verdict
(:func:`sim_core.analysis.verdict.assess_motion`).  If the model's parameters changed
inside the window (a wear update), only what follows the change is used, from where the
Poincare sequence has settled (:func:`sim_core.analysis.verdict.settled_from`); with too
little left the answer is "transient".  The node adds the hysteresis
(:class:`sim_core.analysis.verdict.VerdictFilter`) and ROS; the tests run this same
function on the model integrated without ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from .lyapunov import SeriesError
from .lyapunov_estimate import MLEEstimate, estimate_mle
from .verdict import ExponentEvidence, MotionVerdict, assess_motion, settled_from

__all__ = ["WindowSettings", "WindowVerdict", "window_verdict", "changing_verdict", "PublishedExponent",
           "published_exponent", "samples_per_period_error", "phase_locked"]


@dataclass(frozen=True)
class WindowSettings:
    """How a window is estimated.

    dimension: delay-embedding dimension; delay, theiler, horizon: in samples of the
    decimated series (None: the estimators' defaults); samples_per_period: the exponent's
    series is resampled to this many samples per excitation period, at the same phases in
    every period (0: as given; the estimators' cost grows with the length); chaos_threshold: per excitation period;
    period_rtol: repetition tolerance relative to the attractor's size; min_points: fewer
    Poincare points than this (after a model change) give "transient"; kantz_references:
    reference points of Kantz's estimator (1000: its value moves by < 0.01 per period
    from 2000 on the reference points, at 60 % of the cost, docs/analysis.md)."""

    dimension: int = 5
    delay: int | None = None
    theiler: int | None = None
    horizon: int | None = None
    samples_per_period: float = 8.0
    chaos_threshold: float = 0.01
    period_rtol: float = 1e-3
    min_points: int = 40
    kantz_references: int = 1000

    def __post_init__(self) -> None:
        if int(self.dimension) != self.dimension or not 1 <= self.dimension <= 50:
            raise ValueError(f"dimension = {self.dimension!r} is invalid: allowed an integer in [1, 50]")
        if not (self.samples_per_period == 0 or 2.0 <= self.samples_per_period <= 1000.0):
            raise ValueError(f"samples_per_period = {self.samples_per_period!r} is invalid: allowed 0 or [2, 1000]")
        if not (0.0 < self.chaos_threshold < 10.0):
            raise ValueError(f"chaos_threshold = {self.chaos_threshold!r} is invalid: allowed (0, 10) per period")
        if not (0.0 < self.period_rtol < 0.5):
            raise ValueError(f"period_rtol = {self.period_rtol!r} is invalid: allowed (0, 0.5)")
        if int(self.min_points) != self.min_points or self.min_points < 34:
            raise ValueError(f"min_points = {self.min_points!r} is invalid: allowed an integer >= 34")
        if int(self.kantz_references) != self.kantz_references or self.kantz_references < 100:
            raise ValueError(f"kantz_references = {self.kantz_references!r} is invalid: allowed an integer >= 100")


@dataclass(frozen=True)
class WindowVerdict:
    """verdict: the window's MotionVerdict (label, motion, evidence); mle: the exponent
    estimate [1/s] (None when the series could not be estimated, with ``error``);
    samples: samples the exponent used and their spacing dt_s [s]; points: Poincare
    points used; first_point: index in the window's points of the first one used."""

    verdict: MotionVerdict
    mle: MLEEstimate | None
    samples: int
    dt_s: float
    points: int
    first_point: int
    error: str | None


def phase_locked(t: np.ndarray, x: np.ndarray, T: float, t_phase0: float,
                  samples_per_period: float, crossings: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """``x`` resampled (cubic spline) at exactly ``samples_per_period`` instants per
    excitation period, at the same excitation phases in every period (one on the
    section's phase, ``t_phase0``), and its spacing [s].

    Why: the reducer is periodically forced, so its state space includes the excitation
    phase.  With samples at the same phases in every period, delay vectors that are
    neighbours are at the same phase, as true neighbours of the extended state space
    are; with a publish rate incommensurate with the mesh period (25 kHz against
    1392 Hz) the estimators pair states at different phases and read a chaotic
    exponent at a fraction of its value (0.05-0.2 instead of 0.25 per period at
    Omega_m = 0.371, docs/analysis.md).

    ``crossings``: the section's crossing times of consecutive periods (increasing), for an
    excitation whose period varies (a drive cycle: each period runs at its own mean speed,
    so the phase is linear within a period): the instants are then at the same fractions
    of each period between its crossings, and the spacing returned is the mean one."""
    if not samples_per_period:
        return x, float(np.median(np.diff(t)))
    n = int(round(samples_per_period))
    if crossings is not None and crossings.size >= 2:
        c = crossings
        grid = (c[:-1, None] + np.arange(n)[None, :] / n * np.diff(c)[:, None]).ravel()
        grid = np.append(grid, c[-1])
        grid = grid[(grid >= t[0]) & (grid <= t[-1])]
        return CubicSpline(t, x)(grid), float((c[-1] - c[0]) / ((c.size - 1) * n))
    h = T / n
    k0 = math.ceil((t[0] - t_phase0) / h - 1e-9)
    k1 = math.floor((t[-1] - t_phase0) / h + 1e-9)
    grid = t_phase0 + np.arange(k0, k1 + 1) * h
    grid = grid[(grid >= t[0]) & (grid <= t[-1])]
    return CubicSpline(t, x)(grid), h


def window_verdict(t_s: npt.ArrayLike, x: npt.ArrayLike, excitation_period_s: float, points: npt.ArrayLike,
                   point_times_s: npt.ArrayLike, scale: npt.ArrayLike | None = None, changed: bool = False,
                   settings: WindowSettings | None = None,
                   crossing_times_s: npt.ArrayLike | None = None) -> WindowVerdict:
    """The verdict of a window: samples ``x`` at times ``t_s`` [s], Poincare
    ``points`` (rows, oldest first) at ``point_times_s`` [s], the attractor's extent
    ``scale`` per coordinate; ``changed``: the model changed at the first point (the
    points before it are already left out by the caller).  ``excitation_period_s``: the
    (mean) excitation period; ``crossing_times_s``: the section's crossing times of the
    window's consecutive periods where the period varies (a quasi-steady window of a drive
    cycle, :mod:`sim_core.analysis.steady`): the resampling then follows them (None: one
    period, uniform samples)."""
    cfg = settings or WindowSettings()
    t = np.asarray(t_s, dtype=float)
    xv = np.asarray(x, dtype=float)
    P = np.asarray(points, dtype=float)
    pt = np.asarray(point_times_s, dtype=float)
    T = float(excitation_period_s)
    if t.size != xv.size or t.size < 2:
        raise ValueError(f"t_s and x must be of one length >= 2: got {t.size} and {xv.size}")
    if P.ndim != 2 or P.shape[0] != pt.size:
        raise ValueError(f"points must be (n, coordinates) with one time each: got {P.shape} and {pt.size} times")
    if not (T > 0 and math.isfinite(T)):
        raise ValueError(f"excitation_period_s = {T!r} is invalid: allowed a finite value > 0")
    dt = float(np.median(np.diff(t)))
    first = 0
    if changed and P.shape[0] > 2:
        k = settled_from(P, scale, rtol=cfg.period_rtol)
        first = max(k, 0)
        P, pt = P[first:], pt[first:]
        if pt.size:
            keep = t > pt[0] - 0.5 * dt
            t, xv = t[keep], xv[keep]
    cross = None if crossing_times_s is None else np.asarray(crossing_times_s, dtype=float)
    xs, dts = phase_locked(t, xv, T, pt[0] if pt.size else t[0], cfg.samples_per_period, cross)
    mle, ev, error = None, None, None
    try:
        mle = estimate_mle(xs, dts, cfg.dimension, cfg.delay, cfg.theiler, cfg.horizon, period=T,
                           threshold_per_period=cfg.chaos_threshold, references=cfg.kantz_references)
        ev = ExponentEvidence(mle.value * T, min(mle.ci[0], mle.value) * T, max(mle.ci[1], mle.value) * T,
                              bool(mle.agree))
    except SeriesError as exc:  # e.g. a constant series (a static equilibrium), or too short
        error = str(exc)
    v = assess_motion(P, ev, scale=scale, rtol=cfg.period_rtol, chaos_threshold=cfg.chaos_threshold,
                      min_points=cfg.min_points)  # too few points (none included): "unknown"
    if changed and v.label == "unknown" and v.points < cfg.min_points:
        why = f"the model changed {v.points} Poincare point(s) before the window's end: too few since"
        v = replace(v, label="transient", motion="transient", reason=why)
    return WindowVerdict(v, mle, int(xs.size), dts, int(v.points), first, error)


def changing_verdict(reason: str) -> MotionVerdict:
    """The verdict of a window whose operating point changes (:mod:`sim_core.analysis.steady`):
    label ``operating-point-changing``, class unknown, no evidence computed."""
    from .steady import CHANGING

    nan = math.nan
    return MotionVerdict(CHANGING, "unknown", 0, nan, nan, nan, nan, nan, None, 0, reason)


@dataclass(frozen=True)
class PublishedExponent:
    """The exponent a window publishes [1/s]: value with its interval (low, high), and
    ``note``: why the value is not the model-free estimate (empty when it is)."""

    value: float
    low: float
    high: float
    note: str


def published_exponent(r: WindowVerdict, excitation_period_s: float,
                       published_motion: str | None = None) -> PublishedExponent:
    """What the evidence of window ``r`` supports as its exponent [1/s] (issue #20, item 7).

    ``published_motion``: the class published with it (the hysteresis' class,
    :class:`sim_core.analysis.verdict.VerdictFilter`; None: the window's own).  The value never
    contradicts either: where the window or the published class is periodic, the periodic rule
    below holds (at a transition into chaos the hysteresis keeps "periodic" for a window: that
    window publishes no value rather than chaos's exponent under a periodic class).
    Chaotic, quasi-periodic, unknown: the model-free estimate and its interval.  Periodic:
    never a positive value.  On a settled orbit nothing diverges or converges in the data, and
    the estimators read noise and their small-scale bias, up to some +300 1/s on the main
    job's period-1 orbit where the tangent space gives -136 to -374.  So a periodic window
    publishes the contraction rate of its Poincare returns where it is measured (finite and
    negative, the orbit still being approached: the largest Floquet exponent's estimate,
    ln|mu| / T) with no interval, otherwise no value (NaN), with the reason in ``note``."""
    v, est = r.verdict, r.mle
    nan = math.nan
    if v.motion != "periodic" and published_motion != "periodic":
        if est is None:
            return PublishedExponent(nan, nan, nan, "no estimate" + (f": {r.error}" if r.error else ""))
        return PublishedExponent(est.value, min(est.ci[0], est.value), max(est.ci[1], est.value), "")
    model_free = "" if est is None else f" (model-free {est.value:+.4g} 1/s, not published)"
    if v.motion != "periodic":  # the hysteresis still publishes periodic
        return PublishedExponent(nan, nan, nan, f"published class periodic (hysteresis), this window alone "
                                                f"{v.label}: no value{model_free}")
    rate = v.contraction_per_period
    if math.isfinite(rate) and rate < 0:
        return PublishedExponent(rate / excitation_period_s, nan, nan,
                                 f"periodic: the Poincare returns' contraction rate{model_free}")
    return PublishedExponent(nan, nan, nan, f"periodic, settled: no rate measurable in the data{model_free}")


def samples_per_period_error(samples_per_period: float, minimum: float, where: str = "") -> str | None:
    """The analysis's refusal of a series with fewer than ``minimum`` samples per excitation
    period (its exponent would be meaningless), or None; ``where`` names the series (the
    analysis node's sentence, which the twin also gives when it refuses a run at bring-up)."""
    if samples_per_period >= minimum:
        return None
    return (f"{samples_per_period:.3g} samples per excitation period{where}: allowed at least "
            f"min_samples_per_period = {minimum:g} (raise sim_node's min_samples_per_period or publish_rate_hz)")
