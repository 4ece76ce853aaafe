"""Amplitude spectrum of a uniformly sampled coordinate (windowed FFT)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import numpy.typing as npt
from scipy.signal import find_peaks, get_window

from .lyapunov import SeriesError, _check_series

__all__ = ["Spectrum", "spectrum"]


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum.

    frequency: [1/unit of dt] (Hz for dt in s; per dimensionless time unit for the
    dimensionless model, where the mesh frequency is Omega_m / (2 pi));
    amplitude: amplitude of a sinusoid at that frequency (window-gain corrected), in the
    units of the series; window: the scipy window name.
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    dt: float
    window: str

    def peaks(self, n: int = 5, min_rel: float = 1e-3) -> list[tuple[float, float]]:
        """The ``n`` largest local maxima above ``min_rel`` x the largest, as (f, amplitude)."""
        a = self.amplitude.copy()
        a[0] = 0.0  # the mean is not a peak
        idx, _ = find_peaks(a, height=min_rel * a.max())
        idx = idx[np.argsort(a[idx])[::-1][:n]]
        return [(float(self.frequency[i]), float(self.amplitude[i])) for i in idx]


def spectrum(x: npt.ArrayLike, dt: float, window: str = "hann", detrend: bool = True) -> Spectrum:
    """Windowed FFT amplitude spectrum of ``x`` sampled every ``dt``.

    The mean is removed when ``detrend``; the window's coherent gain is divided out so a
    sinusoid of amplitude A at a bin frequency shows amplitude A.
    """
    x = _check_series(x)
    if not dt > 0:
        raise SeriesError(f"dt = {dt!r} is invalid: allowed > 0")
    if x.size < 8:
        raise SeriesError(f"series of {x.size} samples is too short for a spectrum: allowed >= 8")
    if detrend:
        x = cast(np.ndarray, x - x.mean())
    w = get_window(window, x.size, fftbins=True)
    X = np.fft.rfft(x * w)
    amp = 2.0 * np.abs(X) / np.sum(w)
    amp[0] *= 0.5
    return Spectrum(np.fft.rfftfreq(x.size, dt), amp, float(dt), window)
