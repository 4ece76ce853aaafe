"""Amplitude spectrum of a uniformly sampled coordinate (windowed FFT), and the mesh harmonics
and sidebands of a recorded series (:func:`sideband_spectra`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from scipy.ndimage import binary_dilation, median_filter
from scipy.signal import find_peaks, get_window

from sim_core.analysis.lyapunov import SeriesError, check_series
from sim_core.analysis.windows import uniform_series
from sim_core.mesh.params import PlanetarySet

__all__ = ["Spectrum", "spectrum", "carrier_frequency", "sideband_spectra"]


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

    def broadband_share(self, contrast: float = 100.0, half_width: int = 32, pad: int = 3) -> float:
        """The share of the variance (mean removed) that is not in spectral lines.

        A line is a bin whose power A^2 exceeds ``contrast`` x the running median of the
        power over +-``half_width`` bins (the local continuous level), widened by ``pad``
        bins on each side (the Hann window's main lobe is +-2 bins).  A periodic or
        quasi-periodic signal has a pure line spectrum -- however many combination lines
        a nonlinearity adds, each stands far above the window's leakage -- so its share is
        that of the measurement noise (sigma^2 / variance: 0.0025 at 5 % noise); a chaotic
        one has a continuous part (0.1-0.25 for Roessler and Ueda, 1 for Lorenz and maps;
        docs/analysis.md, "The verdict from a series")."""
        for name, v, lo in (("contrast", contrast, 1.0), ("half_width", half_width, 1), ("pad", pad, 0)):
            if not (math.isfinite(v) and v >= lo) or (name != "contrast" and int(v) != v):
                raise ValueError(f"{name} = {v!r} is invalid: allowed " + ("a finite value >= 1" if name == "contrast"
                                                                            else f"an integer >= {lo}"))
        p = self.amplitude[1:] ** 2  # the mean (bin 0) is not part of the variance
        total = float(p.sum())
        if p.size < 4 or total <= 0:
            return float("nan")
        level = median_filter(p, size=2 * int(half_width) + 1, mode="mirror")
        line = p > contrast * level
        if pad:
            line = binary_dilation(line, iterations=int(pad))
        return float(p[~line].sum() / total)


def spectrum(x: npt.ArrayLike, dt: float, window: str = "hann", detrend: bool = True) -> Spectrum:
    """Windowed FFT amplitude spectrum of ``x`` sampled every ``dt``.

    The mean is removed when ``detrend``; the window's coherent gain is divided out so a
    sinusoid of amplitude A at a bin frequency shows amplitude A.
    """
    x = check_series(x)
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


def carrier_frequency(mesh_frequency: float, motor_speed: float) -> tuple[float, str]:
    """(f_c [Hz], how) of the carrier rotation, f_m / Z_r, with the teeth of sim_core's planetary set
    when they agree with the recorded motor speed (f_m / f_sun = Z_s Z_r / (Z_s + Z_r) within 1 %);
    (nan, reason) otherwise.

    mesh_frequency: f_m [Hz]; motor_speed: the sun's speed [rad/s] (nan when unknown).
    """
    ps = PlanetarySet()
    zs, zr = ps.sun.teeth, ps.ring.teeth
    f_sun = motor_speed / (2 * np.pi) if motor_speed and math.isfinite(motor_speed) else float("nan")
    if not (mesh_frequency > 0 and f_sun > 0):
        return float("nan"), "no motor speed and mesh frequency in the messages"
    ratio = mesh_frequency / f_sun
    want = zs * zr / (zs + zr)
    if abs(ratio / want - 1) > 0.01:
        return float("nan"), (f"f_m / f_sun = {ratio:.4g} does not match the gear set's Z_s Z_r / (Z_s + Z_r) = "
                              f"{want:.4g}")
    return mesh_frequency / zr, f"carrier rotation frequency f_m / Z_r (Z_s = {zs}, Z_r = {zr})"


def _amp_near(sp: Spectrum, f: float, df: float) -> float:
    m = (sp.frequency >= f - df) & (sp.frequency <= f + df)
    return float(sp.amplitude[m].max()) if m.any() else float("nan")


def sideband_spectra(t: npt.ArrayLike, x: npt.ArrayLike, mesh_frequency: float,
                     motor_speed: float) -> dict[str, Any] | None:
    """Spectra of the start and the end of a recorded series with mesh harmonics and sidebands.

    t, x: sample times [s] and values (resampled on a uniform grid by
    :func:`sim_core.analysis.windows.uniform_series`); the spectra are of the first and
    the last quarter of the run (of the whole run, as "start" only, below 1024 samples).
    mesh_frequency: f_m [Hz], or <= 0 / nan when unknown (then the largest peak of the
    start is taken); motor_speed: [rad/s], for the sideband spacing (the carrier rotation
    frequency, :func:`carrier_frequency`).  For the first three harmonics of f_m the
    amplitude within 2.5 bins, and the sidebands of orders +-1..3 (or, without a
    resolvable spacing, the four largest local maxima within half a mesh frequency).

    Returns None for fewer than 64 samples, else {"dt", "segment_samples",
    "segment_duration", "mesh_frequency", "mesh_frequency_source", "sideband_spacing",
    "sideband_source", "parts": {"start" | "end": {"spectrum": Spectrum, "peaks",
    "harmonics": [{"harmonic", "frequency", "amplitude", "sidebands": [{"order",
    "frequency", "amplitude"}]}], "rms"}}}.
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.size < 64:
        return None
    dt, x, _ = uniform_series(t, x)
    n = x.size
    seg = n // 4 if n >= 1024 else n
    parts = {"start": x[:seg]} if seg == n else {"start": x[:seg], "end": x[n - seg:]}
    out: dict[str, Any] = {"dt": dt, "segment_samples": seg, "segment_duration": seg * dt, "parts": {}}
    fm = mesh_frequency
    first = spectrum(parts["start"], dt)
    if not fm > 0:
        pk = first.peaks(1)
        fm = pk[0][0] if pk else float("nan")
        out["mesh_frequency_source"] = "largest spectral peak (no mesh_frequency in the messages)"
    else:
        out["mesh_frequency_source"] = "ReducerState.mesh_frequency"
    out["mesh_frequency"] = fm
    # Sideband spacing: the carrier rotation frequency (ReducerState's shafts are twists, not speeds).
    fmod, src = carrier_frequency(fm, motor_speed)
    out["sideband_spacing"], out["sideband_source"] = fmod, src
    for name, seg_x in parts.items():
        sp = first if name == "start" else spectrum(seg_x, dt)
        df = 2.5 * (sp.frequency[1] - sp.frequency[0]) if sp.frequency.size > 1 else 0.0
        harm: list[dict[str, Any]] = []
        if fm > 0:
            for h in range(1, 4):
                fh = h * fm
                if fh > sp.frequency[-1]:
                    break
                entry: dict[str, Any] = {"harmonic": h, "frequency": fh, "amplitude": _amp_near(sp, fh, df),
                                         "sidebands": []}
                if fmod > 0 and fmod > df:  # resolvable: more than 2.5 bins from the line
                    dsb = min(df, 0.4 * fmod)
                    for k in (-3, -2, -1, 1, 2, 3):
                        f = fh + k * fmod
                        if 0 < f < sp.frequency[-1]:
                            entry["sidebands"].append({"order": k, "frequency": f, "amplitude": _amp_near(sp, f, dsb)})
                else:  # no spacing known: the largest local maxima within half a mesh frequency
                    ipk, _ = find_peaks(sp.amplitude)
                    ipk = ipk[(np.abs(sp.frequency[ipk] - fh) > 2 * df) & (np.abs(sp.frequency[ipk] - fh) < 0.5 * fm)]
                    ipk = ipk[np.argsort(sp.amplitude[ipk])[::-1][:4]]
                    entry["sidebands"] = [{"order": None, "frequency": float(sp.frequency[i]),
                                           "amplitude": float(sp.amplitude[i])} for i in sorted(ipk)]
                harm.append(entry)
        out["parts"][name] = {"spectrum": sp, "peaks": sp.peaks(6), "harmonics": harm,
                              "rms": float(np.sqrt(np.mean((seg_x - seg_x.mean()) ** 2)))}
    return out
