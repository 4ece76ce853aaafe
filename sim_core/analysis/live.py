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
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from sim_core.analysis.lyapunov import SeriesError
from sim_core.analysis.lyapunov_estimate import MLEEstimate, estimate_mle
from sim_core.analysis.steady import CHANGING
from sim_core.analysis.verdict import ExponentEvidence, MotionVerdict, assess_motion, settled_from

__all__ = ["WindowSettings", "WindowVerdict", "window_verdict", "changing_verdict", "PublishedExponent",
           "ExponentCalibration", "CALIBRATION", "published_exponent", "samples_per_period_error", "phase_locked"]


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
    from 2000 on the reference points, at 60 % of the cost, docs/analysis.md);
    slope_window_periods: the local-slope window of both estimators' linear region
    (:func:`sim_core.analysis.lyapunov.linear_region`) in whole excitation periods (2: the
    divergence rate is modulated with the forcing, and at 0.371, near a period-2 orbit, with
    twice its period -- over one Theiler window Kantz's steepest slope read +29 % there;
    0: one Theiler window, as before issue #20 item 7)."""

    dimension: int = 5
    delay: int | None = None
    theiler: int | None = None
    horizon: int | None = None
    samples_per_period: float = 8.0
    chaos_threshold: float = 0.01
    period_rtol: float = 1e-3
    min_points: int = 40
    kantz_references: int = 1000
    slope_window_periods: int = 2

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
        if int(self.slope_window_periods) != self.slope_window_periods or not 0 <= self.slope_window_periods <= 20:
            raise ValueError(f"slope_window_periods = {self.slope_window_periods!r} is invalid: allowed an integer "
                             f"in [0, 20]")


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
                  samples_per_period: float, crossings: np.ndarray | None = None,
                  dxdt: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """``x`` resampled at exactly ``samples_per_period`` instants per excitation period, at
    the same excitation phases in every period (one on the section's phase, ``t_phase0``),
    and its spacing [s].  Interpolant: the cubic Hermite spline of ``x`` and its measured
    derivative ``dxdt`` where given (de Boor, "A Practical Guide to Splines", 2001, ch. IV),
    else the not-a-knot cubic spline of ``x`` alone.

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
    of each period between its crossings, and the spacing returned is the mean one.

    Why the derivative: the interpolation error is noise to the estimators.  At the twin's
    ~18 samples per period (25 kHz) the cubic spline of the mesh displacement is off by
    0.4 % of its standard deviation at Omega_m = 0.371 and 1.4 % at the worn point 0.21
    (the stiffness steps make the signal only C^1), as large as the nearest neighbours'
    distances; those then start from the interpolation error instead of the dynamics, and
    the exponent read 20-25 % low.  With the velocity, which /reducer/state carries next to
    the displacement, the error is 3.5-4.5 times smaller (docs/analysis.md, "The bias of the
    model-free exponent in chaos")."""
    if not samples_per_period:
        return x, float(np.median(np.diff(t)))
    if dxdt is not None and np.shape(dxdt) != np.shape(x):
        raise ValueError(f"dxdt must have the shape of x {np.shape(x)}: got {np.shape(dxdt)}")
    interp = CubicSpline(t, x) if dxdt is None else CubicHermiteSpline(t, x, dxdt)
    n = int(round(samples_per_period))
    if crossings is not None and crossings.size >= 2:
        c = crossings
        grid = (c[:-1, None] + np.arange(n)[None, :] / n * np.diff(c)[:, None]).ravel()
        grid = np.append(grid, c[-1])
        grid = grid[(grid >= t[0]) & (grid <= t[-1])]
        return interp(grid), float((c[-1] - c[0]) / ((c.size - 1) * n))
    h = T / n
    k0 = math.ceil((t[0] - t_phase0) / h - 1e-9)
    k1 = math.floor((t[-1] - t_phase0) / h + 1e-9)
    grid = t_phase0 + np.arange(k0, k1 + 1) * h
    grid = grid[(grid >= t[0]) & (grid <= t[-1])]
    return interp(grid), h


def window_verdict(t_s: npt.ArrayLike, x: npt.ArrayLike, excitation_period_s: float, points: npt.ArrayLike,
                   point_times_s: npt.ArrayLike, scale: npt.ArrayLike | None = None, changed: bool = False,
                   settings: WindowSettings | None = None,
                   crossing_times_s: npt.ArrayLike | None = None,
                   dxdt: npt.ArrayLike | None = None) -> WindowVerdict:
    """The verdict of a window: samples ``x`` at times ``t_s`` [s], Poincare
    ``points`` (rows, oldest first) at ``point_times_s`` [s], the attractor's extent
    ``scale`` per coordinate; ``changed``: the model changed at the first point (the
    points before it are already left out by the caller).  ``excitation_period_s``: the
    (mean) excitation period; ``crossing_times_s``: the section's crossing times of the
    window's consecutive periods where the period varies (a quasi-steady window of a drive
    cycle, :mod:`sim_core.analysis.steady`): the resampling then follows them (None: one
    period, uniform samples).  ``dxdt``: the time derivative of ``x`` at the same samples
    [unit of x / s] where the stream carries it (the velocity of a displacement): the
    resampling then interpolates with it (:func:`phase_locked`)."""
    cfg = settings or WindowSettings()
    t = np.asarray(t_s, dtype=float)
    xv = np.asarray(x, dtype=float)
    dv = None if dxdt is None else np.asarray(dxdt, dtype=float)
    if dv is not None and dv.shape != xv.shape:
        raise ValueError(f"dxdt must have the shape of x {xv.shape}: got {dv.shape}")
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
            dv = None if dv is None else dv[keep]
    cross = None if crossing_times_s is None else np.asarray(crossing_times_s, dtype=float)
    xs, dts = phase_locked(t, xv, T, pt[0] if pt.size else t[0], cfg.samples_per_period, cross, dv)
    mle, ev, error = None, None, None
    try:
        sw = int(round(cfg.slope_window_periods * T / dts)) if cfg.slope_window_periods else None
        mle = estimate_mle(xs, dts, cfg.dimension, cfg.delay, cfg.theiler, cfg.horizon, period=T,
                           threshold_per_period=cfg.chaos_threshold, references=cfg.kantz_references,
                           slope_window=sw)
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


@dataclass(frozen=True)
class ExponentCalibration:
    """The finite-size correction of a chaotic window's model-free exponent lambda^ and the
    range of the truth about it, from windows whose truth is known:

        ln(truth / lambda^) = ln(factor) + z x w,    w = (high - low) / (2 lambda^),

    with [low, high] the estimators' own interval (:func:`estimate_mle`, relative half-width
    w): ``factor`` = exp(median of ln(truth / lambda^)), and [``z_low``, ``z_high``] the
    (1 -/+ ``level``) / 2 quantiles of z -- the calibrated interval is
    factor x lambda^ x exp(z x w) for z in [z_low, z_high], wider where the window's own
    interval is (a studentised prediction interval).

    Why: the nearest neighbours of a 500-period window lie at a few per cent of a worn
    attractor's size, where the divergence grows more slowly than the infinitesimal
    (tangent-space) exponent -- the finite-size Lyapunov exponent of Aurell, Boffetta,
    Crisanti, Paladin & Vulpiani (1997, J. Phys. A 30, 1) is below lambda at that scale -- so
    the estimate stays 15-30 % low at the worn points even without interpolation error, and
    the data of one window cannot reach smaller scales.  The figures come from chaotic
    operating points apart from the evaluation (bench/calibrate_mle.py; provenance in
    docs/analysis.md, "The bias of the model-free exponent in chaos"); a constant fitted to
    the tests' points would be no calibration."""

    factor: float = 1.0
    z_low: float = 0.0
    z_high: float = 0.0
    level: float = 0.99
    source: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.factor, (int, float)) and math.isfinite(self.factor) and 0.1 <= self.factor <= 10.0):
            raise ValueError(f"factor = {self.factor!r} is invalid: allowed a finite ratio in [0.1, 10]")
        for name in ("z_low", "z_high"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and -20.0 <= v <= 20.0):
                raise ValueError(f"{name} = {v!r} is invalid: allowed a finite value in [-20, 20]")
        if not self.z_low <= self.z_high:
            raise ValueError(f"z_low, z_high = {self.z_low!r}, {self.z_high!r} are invalid: allowed z_low <= z_high")
        if not 0.5 <= self.level < 1.0:
            raise ValueError(f"level = {self.level!r} is invalid: allowed [0.5, 1)")

    def interval(self, value: float, low: float, high: float) -> tuple[float, float, float]:
        """(corrected value, low, high) of an estimate ``value`` > 0 with interval [low, high]:
        the calibrated range, widened to hold [low, high] itself (where the neighbours are
        close enough for no finite-size bias, as at Omega_m = 0.371, that is where the truth
        lies)."""
        if not (math.isfinite(value) and value > 0 and low <= value <= high):
            raise ValueError(f"value, low, high = {value!r}, {low!r}, {high!r} are invalid: allowed a finite value > 0 "
                             f"with low <= value <= high")
        w = (high - low) / (2.0 * value)
        c = value * self.factor
        return c, min(low, c * math.exp(self.z_low * w)), max(high, c * math.exp(self.z_high * w))


#: bench/calibrate_mle.py --trajectories 8 (docs/analysis.md: points, windows, spread)
CALIBRATION = ExponentCalibration(1.318, -1.537, 1.353, 0.99, "bench/calibrate_mle.py, 448 windows of 7 chaotic points")


def published_exponent(r: WindowVerdict, excitation_period_s: float,
                       published_motion: str | None = None,
                       calibration: ExponentCalibration | None = CALIBRATION) -> PublishedExponent:
    """What the evidence of window ``r`` supports as its exponent [1/s] (issue #20, item 7).

    ``published_motion``: the class published with it (the hysteresis' class,
    :class:`sim_core.analysis.verdict.VerdictFilter`; None: the window's own).  The value never
    contradicts either: where the window or the published class is periodic, the periodic rule
    below holds (at a transition into chaos the hysteresis keeps "periodic" for a window: that
    window publishes no value rather than chaos's exponent under a periodic class).
    Chaotic (the published class, or the window's where none is given), with a positive
    estimate: the estimate times ``calibration.factor``, and the calibrated interval widened to
    hold the estimators' own (:meth:`ExponentCalibration.interval`; None: no calibration).
    Quasi-periodic, unknown: the model-free estimate and its interval.  Periodic:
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
        lo, hi = min(est.ci[0], est.value), max(est.ci[1], est.value)
        chaotic = (published_motion or v.motion) == "chaotic"
        if calibration is None or not chaotic or not (est.value > 0 and math.isfinite(lo) and math.isfinite(hi)):
            return PublishedExponent(est.value, lo, hi, "")
        c = calibration
        return PublishedExponent(*c.interval(est.value, lo, hi),
                                 f"chaos: model-free {est.value:+.4g} 1/s [{lo:+.4g}, {hi:+.4g}] x {c.factor:.3f} "
                                 f"(finite-size calibration, {100 * c.level:g} % range: {c.source})")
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
