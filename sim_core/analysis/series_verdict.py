"""The motion verdict of a bare time series: chaotic, not chaotic, or unknown.

``wear-reducer lyapunov --series`` has no model, no excitation phase and no Poincare
section, only samples x_i every dt.  Its verdict uses the evidence a series has, with
the classifier the live analysis uses (:func:`sim_core.analysis.verdict.assess_motion`):

1. **Both exponents** (:func:`sim_core.analysis.lyapunov_estimate.estimate_mle`):
   Rosenstein's and Kantz's, their interval and whether they agree, per mean period
   T = 1 / (power-weighted mean frequency) (the threshold is 0.01 per period, as live).
2. **A section of the series** for the period test and the 0-1 test: the series taken
   every s = max(1, round(T / (4 dt))) samples (Gottwald & Melbourne 2009, Sec. 5: an
   oversampled flow reads as regular to the 0-1 test; a map, T < 6 samples, is its own
   section).  Where the spectrum is a line spectrum the series is also resampled once
   per period of its strongest line (:func:`sim_core.analysis.live.phase_locked`, a
   stroboscopic section), so that a periodic signal is reported as period-n.
3. **The spectrum** (:meth:`sim_core.analysis.spectrum.Spectrum.broadband_share`): the
   share of the variance outside spectral lines.  A periodic or quasi-periodic signal
   has a pure line spectrum whatever nonlinearity it went through; chaos, being mixing,
   has a continuous part.

Rule: "chaotic" needs all of: the classifier's "chaotic" (0-1 test K >= 0.5 and the
exponent interval above the threshold with the estimators agreeing), both estimators
finding exponential divergence, and a broadband share >= ``broadband_min`` (0.03).
"not chaotic" is the classifier's periodic or quasi-periodic verdict, its regular band
K <= k_regular widened from 0.2 to 0.4 when the spectrum is lines (share <= ``line_max``,
0.01: the spectrum corroborates a regular motion; measurement noise lifts a torus's K to
0.2-0.3); also a regular 0-1 test against a positive exponent when the spectrum is
lines: a torus's delay vectors separate a little over a few periods and
the estimators read that as an exponent (0.15 per unit time on a saturated
two-frequency signal), which neither the line spectrum nor the 0-1 test confirms.
Everything else is "unknown", with the reason.  The shares measured on tori, chaotic
references and periodic signals are in docs/analysis.md, "The verdict from a series".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.analysis.live import phase_locked
from sim_core.analysis.lyapunov import SeriesError, check_series, mean_period
from sim_core.analysis.lyapunov_estimate import MLEEstimate, estimate_mle
from sim_core.analysis.spectrum import Spectrum, spectrum
from sim_core.analysis.verdict import ExponentEvidence, MotionVerdict, assess_motion
from sim_core.analysis.zero_one import zero_one_k

__all__ = ["SeriesVerdict", "series_verdict", "zero_one_series", "VERDICTS"]

VERDICTS = ("chaotic", "not chaotic", "unknown")

# A series whose mean period is shorter than this many samples is taken as a map's iterates.
_MAP_PERIOD = 6.0


@dataclass(frozen=True)
class SeriesVerdict:
    """verdict: "chaotic", "not chaotic" or "unknown"; reason: why; motion: the classifier's
    verdict on the section (label "period-n", "quasi-periodic", "chaotic", ...); mle: both
    exponents [1/unit of dt] (None when the series could not be estimated, with
    ``mle_error``); broadband: the variance share outside spectral lines; period: the
    mean period [unit of dt]; section: how the section was taken; stride: its step
    [samples] (0: the stroboscopic section at the strongest line)."""

    verdict: str
    reason: str
    motion: MotionVerdict
    mle: MLEEstimate | None
    mle_error: str | None
    broadband: float
    period: float
    section: str
    stride: int

    def as_dict(self) -> dict[str, Any]:
        m = self.motion
        ev = m.exponent
        return {"verdict": self.verdict, "reason": self.reason, "motion": m.motion, "label": m.label,
                "period_n": m.period, "zero_one_k": m.zero_one_k, "broadband_share": self.broadband,
                "mean_period": self.period, "section": self.section, "section_points": m.points,
                "exponent_per_period": None if ev is None else [ev.value, ev.low, ev.high],
                "estimators": None if self.mle is None else self.mle.as_dict(), "estimators_error": self.mle_error,
                "motion_reason": m.reason}


def _check(name: str, v: float, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and lo <= v <= hi):
        raise SeriesError(f"{name} = {v!r} is invalid: allowed a finite value in [{lo:g}, {hi:g}]")
    return float(v)


def _strongest_line(sp: Spectrum, x: np.ndarray) -> float:
    """Frequency of the largest spectral peak of ``x``: a parabola through the log amplitudes of
    its bin and the two beside it (the Hann window's main lobe is near Gaussian), then twice
    the phase advance of that component between the two halves of the record over their
    time offset (a line drifts by less than 1e-6 of a period per period, so that a periodic
    signal's stroboscopic section repeats)."""
    a = sp.amplitude.copy()
    a[0] = 0.0
    i = int(np.argmax(a))
    d = 0.0
    if 1 <= i < a.size - 1 and np.all(a[i - 1:i + 2] > 0):
        lo, c, hi = np.log(a[i - 1:i + 2])
        den = lo - 2 * c + hi
        d = float(0.5 * (lo - hi) / den) if den < 0 else 0.0
    f = float((i + d) * (sp.frequency[1] - sp.frequency[0]))
    half = x.size // 2
    t = np.arange(half) * sp.dt
    w = np.hanning(half)
    for _ in range(2):
        # on the record's time axis, the second half's phase runs ahead by 2 pi (f_true - f) half dt
        z = [np.sum(w * (h - h.mean()) * np.exp(-2j * np.pi * f * (t + t0)))
             for h, t0 in ((x[:half], 0.0), (x[half:2 * half], half * sp.dt))]
        if abs(z[0]) == 0 or abs(z[1]) == 0:
            break
        f += float(np.angle(z[1] / z[0])) / (2 * np.pi * half * sp.dt)
    return f


def zero_one_series(x: np.ndarray, mean_period_samples: float) -> tuple[float, tuple[int, ...]]:
    """K of the 0-1 test of a bare series: the median of
    :func:`sim_core.analysis.zero_one.zero_one_k` over the series taken every s samples,
    s = max(1, round(f T)) for f = 1/2, 3/4, 1, 3/2, 2 of the mean period T [samples] (the
    steps that leave >= 100 values; the shortest if none).  An oversampled flow reads as
    regular to the test (Gottwald & Melbourne 2009, Sec. 5); on one step a quasi-periodic
    signal can resonate with the test's frequencies c and give K ~ 0.5, rarely on most."""
    steps = sorted({max(1, int(round(f * mean_period_samples))) for f in (0.5, 0.75, 1.0, 1.5, 2.0)})
    ok = tuple(s for s in steps if x.size // s >= 100) or (steps[0],)
    return float(np.median([zero_one_k(x[::s], n_c=50) for s in ok])), ok


def series_verdict(x: npt.ArrayLike, dt: float = 1.0, dimension: int = 5, delay: int | None = None,
                   theiler: int | None = None, horizon: int | None = None, chaos_threshold: float = 0.01,
                   broadband_min: float = 0.03, line_max: float = 0.01, rtol: float = 1e-2,
                   references: int = 2000) -> SeriesVerdict:
    """The verdict on the series ``x`` sampled every ``dt`` (module docstring).

    dimension, delay, theiler, horizon: the estimators' embedding (samples);
    chaos_threshold: per mean period (0.01); broadband_min, line_max: the broadband
    share above which the spectrum counts as continuous (0.03) and below which as lines
    (0.01); rtol: repetition tolerance of the period test relative to the section's
    size (1e-2: a sampled signal repeats only to its interpolation error);
    references: Kantz's reference points."""
    x = check_series(x)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (math.isfinite(dt) and dt > 0):
        raise SeriesError(f"dt = {dt!r} is invalid: allowed a finite sampling interval > 0 s")
    _check("chaos_threshold", chaos_threshold, 1e-9, 10.0)
    _check("line_max", line_max, 0.0, 1.0)
    _check("broadband_min", broadband_min, line_max, 1.0)
    _check("rtol", rtol, 1e-9, 0.5)
    if x.size < 400:
        raise SeriesError(f"x of {x.size} samples is too short for a verdict: allowed >= 400 samples")
    mp = mean_period(x)
    mle: MLEEstimate | None = None
    ev: ExponentEvidence | None = None
    error: str | None = None
    try:
        mle = estimate_mle(x, dt, dimension, delay, theiler, horizon, threshold_per_period=chaos_threshold,
                           references=references)
        T = mle.period
        ev = ExponentEvidence(mle.value * T, min(mle.ci[0], mle.value) * T, max(mle.ci[1], mle.value) * T,
                              bool(mle.agree))
    except SeriesError as exc:  # e.g. too few neighbours (a clipped signal's flat parts)
        error = str(exc)
    sp = spectrum(x, dt)
    bb = sp.broadband_share()
    lines = bb <= line_max
    spec_txt = f"broadband share {bb:.3g} ({'lines' if lines else 'continuous' if bb >= broadband_min else 'mixed'})"

    stride = max(1, int(round(mp / 4))) if mp >= _MAP_PERIOD else 1
    section = "the samples (a map)" if mp < _MAP_PERIOD else f"every {stride} samples"
    k, steps = zero_one_series(x, mp)
    scale = 0.5 * float(np.ptp(x))
    kw: dict[str, Any] = dict(scale=scale, rtol=rtol, chaos_threshold=chaos_threshold, zero_one=k)
    # a line spectrum corroborates a regular 0-1 test: below k_chaotic it is not chaos
    kw["k_regular"] = 0.4 if lines else 0.2
    v = assess_motion(x[::stride], ev, **kw)
    if lines and v.motion != "periodic":
        # a periodic signal is sampled at phases that drift: its period shows on a
        # stroboscopic section at its strongest line

        f0 = _strongest_line(sp, x)
        if f0 > 0 and x.size * dt * f0 >= 40:
            s, _ = phase_locked(np.arange(x.size) * dt, x, 1.0 / f0, 0.0, 1.0)
            vs = assess_motion(s, ev, **kw)
            if vs.label.startswith("period-"):
                v, stride, section = vs, 0, f"once per period of the strongest line ({1 / f0:.6g})"
    section += f"; 0-1 test: median over steps {', '.join(map(str, steps))} samples"
    if v.motion == "periodic" or v.motion == "quasi_periodic":
        return SeriesVerdict("not chaotic", f"{v.label}: {v.reason}; {spec_txt}", v, mle, error, bb, mp * dt,
                             section, stride)
    if v.motion == "chaotic":
        if mle is None:
            why = f"but no exponent could be estimated ({error})"
        elif not mle.exponential:
            why = "but the estimators find no region of exponential divergence"
        elif bb < broadband_min:
            why = f"but the spectrum is not continuous ({spec_txt} < {broadband_min:g})"
        else:
            return SeriesVerdict("chaotic", f"{v.reason}; exponential divergence; {spec_txt}", v, mle, error, bb,
                                 mp * dt, section, stride)
        return SeriesVerdict("unknown", f"{v.reason} {why}", v, mle, error, bb, mp * dt, section, stride)
    if v.label == "unknown" and lines and ev is not None and v.zero_one_k <= kw["k_regular"] and ev.low > chaos_threshold:
        # the exponent alone says chaos: a line spectrum and a regular 0-1 test say it was read on a torus
        v2 = assess_motion(x[::stride], None, **kw)
        if v2.motion in ("periodic", "quasi_periodic"):
            why = (f"{v2.label}: aperiodic, 0-1 test K = {v.zero_one_k:.2f} <= {kw['k_regular']:g}, {spec_txt}: the "
                   f"exponent {ev.value:+.3g} [{ev.low:+.3g}, {ev.high:+.3g}] per period is the slow separation of "
                   "a torus's delay vectors, not chaos")
            return SeriesVerdict("not chaotic", why, replace(v2, exponent=ev), mle, error, bb, mp * dt, section, stride)
    no_exp = f"; no exponent ({error})" if error else ""
    return SeriesVerdict("unknown", f"{v.label}: {v.reason}; {spec_txt}{no_exp}", v, mle, error, bb, mp * dt,
                         section, stride)
