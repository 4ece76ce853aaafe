"""Condition indicators of gear diagnostics on the twin's sensors (issue #15 item 5).

The time-synchronous average (TSA) over carrier revolutions, its regular, residual and
difference signals, and the indicators of Lebold, McClintic, Campbell, Byington and Maynard,
"Review of vibration analysis methods for gearbox diagnostics and prognostics", 54th MFPT
(2000), also reviewed by Samuel and Pines, J. Sound Vib. 282 (2005): RMS, crest factor,
kurtosis, FM0, FM4, NA4, energy ratio and the sideband level about the mesh harmonics.
Equations C1-C11 are in docs/condition.md.

Signals: the housing transducer (sim_core.monitoring.housing, Eq. H1) and the dynamic transmission error
of the motor against the wheel, DTE(t) = theta_m(t) - i theta_w(t) (Eq. C1).  Angles are
carrier (wheel) angles; orders are per carrier revolution, so the planet-ring mesh is order
Z_r (mesh cycles per carrier revolution) and the planet-pass sidebands sit N orders apart.
A window is R whole carrier revolutions; windows tile the series from the first revolution
boundary (the carrier angle a multiple of 2 pi), so every window's TSA has the same angular
origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.analysis.spectrum import spectrum
from sim_core.validate import ParameterError, check_int

if TYPE_CHECKING:
    from sim_core.dynamics.stream import DriveSignals

__all__ = ["ConditionSettings", "SynchronousAverage", "ConditionIndicators", "ConditionWindow",
           "dynamic_transmission_error", "whole_revolutions", "synchronous_average", "order_amplitudes", "signal_parts",
           "kurtosis", "indicators", "condition_windows", "INDICATOR_NAMES"]

INDICATOR_NAMES = ("rms", "crest_factor", "kurtosis", "fm0", "fm4", "na4", "energy_ratio", "sideband_ratio")


@dataclass(frozen=True)
class ConditionSettings:
    """How the indicators are taken.

    samples_per_revolution: M, points of the TSA's angle grid per carrier revolution, in
        [64, 65536]; its Nyquist order M/2 must exceed the highest component listed below.
    revolutions_per_window: R, carrier revolutions averaged per window, in [1, 100000].
    mesh_order: the mesh frequency in carrier orders, Z_r (mesh cycles per carrier
        revolution: the planet-ring mesh, fixed ring), in [1, 10000].
    mesh_harmonics: n_h, harmonics m Z_r, m = 1..n_h, taken as the gear's mesh components, in
        [1, 100].
    sideband_orders: K, the sidebands m Z_r +- 1..K counted as regular (Lebold's first-order
        sidebands: K = 1; K = N takes the first planet-pass sidebands), in [0, 1000].
    shaft_orders: S, the carrier orders 1..S removed as shaft components from the residual
        and difference signals, in [0, 1000].
    """

    samples_per_revolution: int = 2048
    revolutions_per_window: int = 4
    mesh_order: int = 96
    mesh_harmonics: int = 3
    sideband_orders: int = 1
    shaft_orders: int = 1

    def __post_init__(self) -> None:
        check_int("samples_per_revolution", self.samples_per_revolution, 64, 65536)
        check_int("revolutions_per_window", self.revolutions_per_window, 1, 100000)
        check_int("mesh_order", self.mesh_order, 1, 10000)
        check_int("mesh_harmonics", self.mesh_harmonics, 1, 100)
        check_int("sideband_orders", self.sideband_orders, 0, 1000)
        check_int("shaft_orders", self.shaft_orders, 0, 1000)
        top = max(self.mesh_harmonics * self.mesh_order + self.sideband_orders, self.shaft_orders)
        if top >= self.samples_per_revolution // 2:
            raise ParameterError("samples_per_revolution", self.samples_per_revolution,
                                 f"> 2 x the highest order taken, {top} (mesh_harmonics x mesh_order + "
                                 "sideband_orders)")
        if self.shaft_orders >= self.mesh_order - self.sideband_orders:
            raise ParameterError("shaft_orders", self.shaft_orders,
                                 f"< mesh_order - sideband_orders = {self.mesh_order - self.sideband_orders}")


@dataclass(frozen=True)
class SynchronousAverage:
    """A TSA (Eq. C2): angle_rad (M,) the grid from the first revolution boundary, average
    (M,), revolutions R averaged, start_s / end_s the time span they cover."""

    angle_rad: np.ndarray
    average: np.ndarray
    revolutions: int
    start_s: float
    end_s: float


@dataclass(frozen=True)
class ConditionIndicators:
    """The indicators of one TSA (docs/condition.md, Eqs. C5-C11); residual_variance: the
    variance of its residual signal (what a later window's NA4 is normalized by when this is
    the baseline); mesh_amplitudes: the amplitudes of the orders m Z_r, m = 1..n_h."""

    rms: float
    crest_factor: float
    kurtosis: float
    fm0: float
    fm4: float
    na4: float
    energy_ratio: float
    sideband_ratio: float
    residual_variance: float
    mesh_amplitudes: tuple[float, ...]

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in INDICATOR_NAMES}


@dataclass(frozen=True)
class ConditionWindow:
    """One window of :func:`condition_windows`: its span [s], the TSA and its indicators."""

    start_s: float
    end_s: float
    tsa: SynchronousAverage
    indicators: ConditionIndicators


def dynamic_transmission_error(signals: DriveSignals, ratio: float) -> np.ndarray:
    """Eq. C1: DTE(t) = theta_m(t) - i theta_w(t) [rad at the motor], i the reduction ratio
    (1 + Z_r / Z_s for a fixed ring), from the DriveSignals."""
    if not (math.isfinite(ratio) and ratio > 0):
        raise ParameterError("ratio", ratio, "a finite value > 0")
    return np.asarray(signals.motor_angle_rad, dtype=float) - ratio * np.asarray(signals.wheel_angle_rad, dtype=float)


def _check_pair(x: npt.ArrayLike, carrier_angle_rad: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    x, th = np.asarray(x, dtype=float), np.asarray(carrier_angle_rad, dtype=float)
    if x.ndim != 1 or th.shape != x.shape or x.size < 2:
        raise ParameterError("x/carrier_angle_rad", (x.shape, th.shape), "two 1-D arrays of one length >= 2")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(th))):
        raise ParameterError("x/carrier_angle_rad", "non-finite values", "finite values")
    if not np.all(np.diff(th) > 0):
        raise ParameterError("carrier_angle_rad", "not increasing", "strictly increasing (a turning carrier)")
    return x, th


def whole_revolutions(carrier_angle_rad: npt.ArrayLike) -> tuple[float, int]:
    """(theta_0, count): the first revolution boundary (a multiple of 2 pi) at or after the
    first angle and the whole revolutions that follow it within the series."""
    th = np.asarray(carrier_angle_rad, dtype=float)
    th0 = 2 * math.pi * math.ceil(th[0] / (2 * math.pi) - 1e-12)
    return th0, max(0, int(math.floor((th[-1] - th0) / (2 * math.pi) + 1e-9)))


def synchronous_average(x: npt.ArrayLike, carrier_angle_rad: npt.ArrayLike, samples_per_revolution: int = 2048,
                        revolutions: int | None = None, first_revolution: int = 0,
                        t_s: npt.ArrayLike | None = None) -> SynchronousAverage:
    """Eq. C2: the time-synchronous average over carrier revolutions,
    y(phi_i) = (1/R) sum_{r=0}^{R-1} x(theta_0 + 2 pi (r0 + r) + phi_i), phi_i = 2 pi i / M,
    x resampled on the angle grid by linear interpolation in the carrier angle theta_c (a
    component not synchronous with the carrier falls as 1/R in amplitude, noise as 1/sqrt(R)
    in RMS).  theta_0: the first revolution boundary (:func:`whole_revolutions`); r0 =
    ``first_revolution``; R = ``revolutions`` (None: all whole ones after r0)."""
    x, th = _check_pair(x, carrier_angle_rad)
    check_int("samples_per_revolution", samples_per_revolution, 8, 1 << 20)
    th0, count = whole_revolutions(th)
    check_int("first_revolution", first_revolution, 0, max(count - 1, 0))
    avail = count - first_revolution
    if avail < 1:
        raise ParameterError("carrier_angle_rad", f"{count} whole revolutions", ">= 1 whole carrier revolution")
    R = avail if revolutions is None else revolutions
    check_int("revolutions", R, 1, avail)
    M = int(samples_per_revolution)
    phi = 2 * np.pi * np.arange(M) / M
    grid = th0 + 2 * np.pi * (first_revolution + np.arange(R))[:, None] + phi[None, :]
    y = np.interp(grid.ravel(), th, x).reshape(R, M).mean(axis=0)
    if t_s is None:
        t0 = t1 = float("nan")
    else:
        t = np.asarray(t_s, dtype=float)
        t0, t1 = (float(v) for v in np.interp([grid[0, 0], grid[-1, 0] + 2 * np.pi], th, t))
    return SynchronousAverage(phi, y, int(R), t0, t1)


def order_amplitudes(tsa: npt.ArrayLike) -> np.ndarray:
    """Amplitude of each carrier order 0..M/2 of a TSA (one revolution, periodic: a
    rectangular window, sim_core.analysis.spectrum with dt = 1/M revolution)."""
    y = np.asarray(tsa, dtype=float)
    return spectrum(y, 1.0 / y.size, window="boxcar").amplitude


def _orders(settings: ConditionSettings) -> tuple[list[int], list[int], list[int]]:
    s = settings
    mesh = [m * s.mesh_order for m in range(1, s.mesh_harmonics + 1)]
    side = [q + k for q in mesh for k in range(-s.sideband_orders, s.sideband_orders + 1) if k != 0]
    shaft = list(range(1, s.shaft_orders + 1))
    return mesh, side, shaft


def _keep(Y: np.ndarray, orders: list[int], M: int) -> np.ndarray:
    Z = np.zeros_like(Y)
    idx = np.asarray(orders, dtype=int)
    Z[idx] = Y[idx]
    return np.fft.irfft(Z, M)


def signal_parts(tsa: npt.ArrayLike, settings: ConditionSettings) -> dict[str, np.ndarray]:
    """Eqs. C3-C4 (Lebold et al. 2000, Sec. 3): of a TSA y (M,) with its mean removed,
    "regular" = the shaft orders 1..S, the mesh harmonics m Z_r and their sidebands
    m Z_r +- 1..K; "difference" d = y - regular; "residual" r = y - shaft orders - mesh
    harmonics (the sidebands kept); "mesh" = the mesh harmonics alone."""
    y = np.asarray(tsa, dtype=float)
    M = y.size
    if M != settings.samples_per_revolution:
        raise ParameterError("tsa", M, f"{settings.samples_per_revolution} samples (samples_per_revolution)")
    Y = np.fft.rfft(y - y.mean())
    mesh, side, shaft = _orders(settings)
    reg = _keep(Y, shaft + mesh + side, M)
    y0 = y - y.mean()
    return {"regular": reg, "difference": y0 - reg, "residual": y0 - _keep(Y, shaft + mesh, M),
            "mesh": _keep(Y, mesh, M)}


def kurtosis(x: npt.ArrayLike) -> float:
    """Eq. C7: the normalized fourth moment K = n sum (x - xbar)^4 / (sum (x - xbar)^2)^2
    (3 for Gaussian samples, 1.5 for a sinusoid); nan for a constant series."""
    x = np.asarray(x, dtype=float)
    d = x - x.mean()
    m2 = float(np.mean(d * d))
    return float(np.mean(d ** 4) / m2 ** 2) if m2 > 0 else float("nan")


def indicators(tsa: npt.ArrayLike, settings: ConditionSettings,
               baseline_residual_variance: float | None = None) -> ConditionIndicators:
    """The indicators of one TSA y (docs/condition.md):

    * rms (C5) of y - mean [the signal's unit]; crest_factor (C6) = max |y - mean| / rms;
      kurtosis (C7) of y;
    * fm0 (C8) = (max y - min y) / sum_m P_m, P_m the amplitude of order m Z_r;
    * fm4 (C9) = kurtosis of the difference signal d;
    * na4 (C10) = mean (r - rbar)^4 / v_b^2, r the residual and v_b the baseline's residual
      variance (``baseline_residual_variance``; None: this TSA's own, so NA4 is its
      residual's kurtosis);
    * energy_ratio (C11a) = rms(d) / rms(regular); sideband_ratio (C11b) = sum of the
      sideband amplitudes m Z_r +- 1..K over sum_m P_m (the sideband level about the mesh
      harmonics; 0 with K = 0).
    """
    y = np.asarray(tsa, dtype=float)
    parts = signal_parts(y, settings)
    amp = order_amplitudes(y)
    mesh, side, _ = _orders(settings)
    pm = amp[np.asarray(mesh)]
    psum = float(pm.sum())
    d, r = parts["difference"], parts["residual"]
    y0 = y - y.mean()
    rms = float(np.sqrt(np.mean(y0 * y0)))
    var_r = float(np.mean((r - r.mean()) ** 2))
    vb = var_r if baseline_residual_variance is None else float(baseline_residual_variance)
    if not (math.isfinite(vb) and vb >= 0):
        raise ParameterError("baseline_residual_variance", baseline_residual_variance, "None or a finite value >= 0")
    reg_rms = float(np.sqrt(np.mean(parts["regular"] ** 2)))
    return ConditionIndicators(
        rms=rms,
        crest_factor=float(np.max(np.abs(y0)) / rms) if rms > 0 else float("nan"),
        kurtosis=kurtosis(y),
        fm0=float((y.max() - y.min()) / psum) if psum > 0 else float("nan"),
        fm4=kurtosis(d),
        na4=float(np.mean((r - r.mean()) ** 4) / vb ** 2) if vb > 0 else float("nan"),
        energy_ratio=float(np.sqrt(np.mean(d * d)) / reg_rms) if reg_rms > 0 else float("nan"),
        sideband_ratio=float(amp[np.asarray(side, dtype=int)].sum() / psum) if psum > 0 and side else 0.0,
        residual_variance=var_r,
        mesh_amplitudes=tuple(float(v) for v in pm),
    )


def condition_windows(t_s: npt.ArrayLike, x: npt.ArrayLike, carrier_angle_rad: npt.ArrayLike,
                      settings: ConditionSettings | None = None,
                      baseline_residual_variance: float | None = None) -> list[ConditionWindow]:
    """Windows of R whole carrier revolutions tiling the series from its first revolution
    boundary (an incomplete last window is dropped), each with its TSA (Eq. C2) and
    :func:`indicators`.  NA4's baseline: ``baseline_residual_variance`` when given (a run's
    first window's ``indicators.residual_variance``, kept by the caller), else the first
    window of this call."""
    s = settings or ConditionSettings()
    x, th = _check_pair(x, carrier_angle_rad)
    t = np.asarray(t_s, dtype=float)
    if t.shape != x.shape:
        raise ParameterError("t_s", t.shape, f"the shape of x, {x.shape}")
    _, count = whole_revolutions(th)
    R = s.revolutions_per_window
    out: list[ConditionWindow] = []
    vb = baseline_residual_variance
    for w in range(count // R):
        tsa = synchronous_average(x, th, s.samples_per_revolution, R, w * R, t)
        ind = indicators(tsa.average, s, vb)
        if vb is None:  # this first window is the baseline (its NA4 is its residual's kurtosis)
            vb = ind.residual_variance
        out.append(ConditionWindow(tsa.start_s, tsa.end_s, tsa, ind))
    return out
