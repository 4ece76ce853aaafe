"""Analyses of a recorded time series on windows: uniform resampling and a sliding-window MLE.

A recorded coordinate (a twin recording's sun-planet displacement, say) is sampled at
the times its messages carry, which need not be uniform; :func:`uniform_series` puts it
on a uniform grid, and :func:`sliding_window_mle` follows the largest Lyapunov exponent
(Rosenstein's method) and the motion class over the run on sliding windows.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from sim_core.analysis.live import WindowSettings, published_exponent, window_verdict
from sim_core.analysis.lyapunov import SeriesError, rosenstein

__all__ = ["uniform_series", "sliding_window_mle"]


def uniform_series(t: np.ndarray, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(dt, x, t) on a uniform grid (x interpolated when the sampling is not uniform).

    dt is the median step of ``t``; the grid is ``t`` itself when every step is within
    1e-3 dt of it, else ``arange(t[0], t[-1], dt)``.  Raises ValueError when time does not
    increase.
    """
    d = np.diff(t)
    dt = float(np.median(d))
    if dt <= 0:
        raise ValueError("time does not increase")
    if np.max(np.abs(d - dt)) > 1e-3 * dt:
        tg = np.arange(t[0], t[-1], dt)
        return dt, np.interp(tg, t, x), tg
    return dt, x, t


def sliding_window_mle(t: npt.ArrayLike, x: npt.ArrayLike, mesh_frequency: float,
                       poincare: tuple[np.ndarray, np.ndarray] | None = None, max_windows: int = 30,
                       window_periods: float = 500, tol: float = 0.01, signal: str = "x",
                       scale: npt.ArrayLike | None = None,
                       ends_s: npt.ArrayLike | None = None,
                       dxdt: npt.ArrayLike | None = None) -> dict[str, Any] | None:
    """The analysis node's estimate (:func:`sim_core.analysis.live.window_verdict`: both
    model-free exponents and the verdict) of a recorded series on sliding windows.

    t, x: sample times [s] and values of the series (``x`` resampled on a uniform grid by
    :func:`uniform_series`, and thinned to about 20 samples per mesh period when finer);
    mesh_frequency: [Hz] (the excitation period is 1 / mesh_frequency; <= 0 or nan when
    unknown); poincare: (times, points) of recorded Poincare points, one row per point, or
    None.  The windows span ``window_periods`` excitation periods (400 to 12000 samples),
    at most ``max_windows`` of them, with the analysis node's default settings
    (:class:`sim_core.analysis.live.WindowSettings`, ``tol`` its chaos threshold per period)
    and the attractor's extent ``scale`` per Poincare coordinate (None: the points' RMS).
    Without Poincare points (or mesh frequency) the class is from the exponent alone.
    signal: the series' name, as given back in the result.  ``ends_s``: the windows' end
    times [s] (the live node's windows, from its recorded estimates: the report then judges
    exactly the windows the live node judged, with the same function; None: ``max_windows``
    windows spread over the series).  The windows are judged by the live node's function on
    the recorded samples, thinned as above; the live rule for a window that spans a model
    change (judged only after it) is not applied: the recording's changes are not read here.
    ``dxdt``: the time derivative of ``x`` at the same samples (the recorded velocity), made
    uniform and thinned alike: the windows are then resampled with it, as the live node does
    (:func:`sim_core.analysis.live.phase_locked`).

    Returns None for fewer than 400 samples, else {"signal", "dt", "stride", "window_samples",
    "step_samples", "window_duration", "window_periods", "windows": [{"t_start", "t_end",
    "t_mid", "per_s", "per_period", "low_per_period", "high_per_period", "kantz_per_period", "agree",
    "r2", "label", "motion", "reason", "class_from"}], "errors": {reason: count}}
    (a window without an exponent has nan values and its reason counted in errors).
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    dv = None if dxdt is None else np.asarray(dxdt, dtype=float)
    if dv is not None and dv.shape != x.shape:
        raise ValueError(f"dxdt must have the shape of x {x.shape}: got {dv.shape}")
    if t.size < 400:
        return None
    if dv is not None:
        dv = uniform_series(t, dv)[1]
    dt, x, tg = uniform_series(t, x)
    fm = mesh_frequency
    per_period = 1.0 / (fm * dt) if fm > 0 else None
    stride = 1
    if per_period and per_period > 40:  # finely sampled: keep >= 20 samples per mesh period
        stride = int(per_period // 20)
        x, tg, dt = x[::stride], tg[::stride], dt * stride
        dv = None if dv is None else dv[::stride]
        per_period /= stride
    n = x.size
    w = int(min(max(400, window_periods * per_period if per_period else 2000), 12000))
    if w > n:
        w = n if n < 800 else n // 2
    step = max(w // 2, (n - w) // max(1, max_windows - 1)) if n > w else w
    starts = list(range(0, n - w + 1, step))
    if ends_s is not None:  # the windows ending at the live windows' ends (last sample at or before each)
        b = np.searchsorted(tg, np.asarray(ends_s, dtype=float) + 0.5 * dt, side="right")
        starts = [int(e) - w for e in b if int(e) - w >= 0]
    pm = poincare
    rows: list[dict[str, Any]] = []
    errors: dict[str, int] = {}
    for a in starts:
        seg = x[a:a + w]
        nan = float("nan")
        row: dict[str, Any] = {"t_start": float(tg[a]), "t_end": float(tg[a + w - 1]), "t_mid": float(tg[a + w // 2]),
                               "per_s": nan, "per_period": nan, "low_per_period": nan, "high_per_period": nan,
                               "kantz_per_period": nan, "agree": False, "r2": nan, "label": "unknown",
                               "motion": "unknown", "reason": "", "class_from": ""}
        pts, pt = np.zeros((0, 1)), np.zeros(0)
        if pm is not None:
            sel = (pm[0] >= row["t_start"]) & (pm[0] <= row["t_end"] + 0.5 * dt)
            pts, pt = pm[1][sel], pm[0][sel]
        try:
            if not np.all(np.isfinite(seg)):
                raise SeriesError("non-finite values (the motion diverged)")
            if fm > 0 and pts.shape[0] >= 34:
                r = window_verdict(tg[a:a + w], seg, 1.0 / fm, pts, pt, scale, settings=WindowSettings(
                    chaos_threshold=tol), dxdt=None if dv is None else dv[a:a + w])
                v, T = r.verdict, 1.0 / fm
                row.update(label=v.label, motion=v.motion, reason=v.reason, class_from="poincare")
                pub = published_exponent(r, T)  # what the live node publishes for this window
                row.update(per_s=pub.value, per_period=pub.value * T, low_per_period=pub.low * T,
                           high_per_period=pub.high * T)
                if r.mle is None:
                    if v.motion != "periodic":  # a periodic window needs no exponent (its value: the contraction)
                        raise SeriesError(r.error or "no exponent")
                else:
                    row.update(kantz_per_period=r.mle.kantz * T, agree=r.mle.agree, r2=r.mle.r2[0])
            else:
                rr = rosenstein(seg, dt=dt, dimension=5)
                row["per_s"], row["r2"] = rr.per_time, rr.r2
                if fm > 0:
                    lam = rr.per_time / fm
                    row["per_period"] = lam
                    row["label"] = "chaotic" if lam > tol else ("converging" if lam < -tol else "quasi-periodic")
                    row["motion"] = {"converging": "periodic", "quasi-periodic": "quasi_periodic"}.get(
                        row["label"], row["label"])
                    row["class_from"] = "exponent"
        except (SeriesError, ValueError, FloatingPointError) as exc:
            key = str(exc).split(":")[0][:80]
            errors[key] = errors.get(key, 0) + 1
        rows.append(row)
    return {"signal": signal, "dt": dt, "stride": stride, "window_samples": w,
            "step_samples": step, "window_duration": w * dt, "window_periods": (w / per_period) if per_period
            else float("nan"), "windows": rows, "errors": errors}
