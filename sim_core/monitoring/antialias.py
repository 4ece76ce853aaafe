"""The anti-aliasing filter in front of a vibration channel's sampler: an analog Butterworth
low-pass, integrated exactly on the simulation's own (non-uniform) sample grid.

Why: the housing transducer's signal (sim_core.monitoring.housing, Eq. H1) is known at the chunk's
samples, tens of kHz, and read on the sensors' clock (10 kHz by default).  Read without a
filter, everything above half that rate (the 4th mesh harmonic of the wear story, the
broadband impacts of chaotic motion) folds into the band the condition indicators analyse.
A real acquisition chain filters before it samples; this is that filter.

The filter (Eq. AA1): H(s) = w_c^n / prod_k (s - p_k), the n poles of the Butterworth
low-pass p_k = w_c exp(i pi (2k + n + 1) / (2n)), k = 0..n-1, w_c = 2 pi f_c.  In partial
fractions H(s) = sum_k r_k / (s - p_k) with r_k = w_c^n / prod_{j != k} (p_k - p_j), so the
output is the sum of n first-order modal states, y = Re sum_k z_k, z_k' = p_k z_k + r_k u.

Between two samples the input is taken linear (the same first-order hold the sensors use to
read the signal at their clock), and each modal state is advanced exactly over the step h
(Eq. AA2), with e = exp(p_k h) and s = (u_1 - u_0) / h::

    z_k(t + h) = e z_k(t) + r_k [u_0 (e - 1) / p_k + s (e - 1 - p_k h) / p_k^2]

(a conjugate pair advanced once, the coefficients of a step reused while the step repeats
within 1e-7), so the output does not depend on the step (a test checks the steady-state gain and phase
against H(i w)), and because the recursion runs sample after sample with its state kept,
splitting the samples into chunks changes nothing (to the last bit).  The state starts at
the steady state of the first sample's value (z_k = -r_k u_0 / p_k), as a filter that has
been on long before the run.

The default cutoff is the sample rate / 2.56, the acquisition convention (a bandwidth of
fs / 2.56): with order 8 the first frequency that folds into the passband, fs - f_c = 1.56
f_c, is attenuated 31 dB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sim_core.validate import ParameterError, check_int

__all__ = ["AntiAlias", "AntiAliasState", "butterworth_modes", "gain", "DAQ_RATIO"]

DAQ_RATIO = 2.56  # sample rate / bandwidth of an acquisition chain (the default cutoff)


@dataclass(frozen=True)
class AntiAlias:
    """The filter of Eq. AA1.  order: the Butterworth order, an integer in [0, 12] (0: none,
    the signal is read as it is); cutoff_hz: its -3 dB frequency [Hz], finite and > 0."""

    cutoff_hz: float
    order: int = 8

    def __post_init__(self) -> None:
        check_int("anti_alias_order", self.order, 0, 12)
        if not (math.isfinite(self.cutoff_hz) and self.cutoff_hz > 0.0):
            raise ParameterError("anti_alias_hz", self.cutoff_hz, "a finite cutoff > 0 Hz")


def butterworth_modes(order: int, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The poles p_k [1/s] and residues r_k of Eq. AA1 (complex, (order,) each)."""
    wc = 2.0 * math.pi * cutoff_hz
    k = np.arange(order)
    p = wc * np.exp(1j * np.pi * (2 * k + order + 1) / (2 * order))
    r = np.array([wc ** order / np.prod([p[i] - p[j] for j in range(order) if j != i]) for i in range(order)])
    return p, r


def gain(f_hz: np.ndarray | float, order: int, cutoff_hz: float) -> np.ndarray:
    """H(i 2 pi f) of Eq. AA1 (complex), from the partial fractions."""
    p, r = butterworth_modes(order, cutoff_hz)
    s = 2j * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float))
    return np.asarray(np.sum(r[None, :] / (s[:, None] - p[None, :]), axis=1))


@njit(cache=True)
def _foh_run(t: np.ndarray, u: np.ndarray, p: np.ndarray, r: np.ndarray, w: np.ndarray, z: np.ndarray,
             co: np.ndarray, h_co: np.ndarray, last: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Eq. AA2 over the samples (t, u) from the state z at the sample last = (t0, u0); z and
    last are updated in place.  Modes of a conjugate pair are advanced once (weight w = 2:
    the pair's sum is twice the real part).  co (3, m) holds Eq. AA2's coefficients of the
    step h_co[0], reused while the step stays within 1e-7 of it plus 4 ulp of the time (the
    twin's grid is uniform to rounding, and the rounding of t grows with t): kept between
    calls, so the chunking still changes nothing."""
    n = t.size
    y = np.empty(n)
    tp, up = last[0], last[1]
    for i in range(n):
        h = t[i] - tp
        if h > 0.0:
            if abs(h - h_co[0]) > 1e-7 * h + 1e-15 * abs(t[i]):
                for k in range(p.size):
                    e = np.exp(p[k] * h)
                    co[0, k] = e
                    co[1, k] = r[k] * (e - 1.0) / p[k]
                    co[2, k] = r[k] * (e - 1.0 - p[k] * h) / (p[k] * p[k] * h)
                h_co[0] = h
            du = u[i] - up
            for k in range(p.size):
                z[k] = co[0, k] * z[k] + co[1, k] * up + co[2, k] * du
            tp, up = t[i], u[i]
        acc = 0.0
        for k in range(p.size):
            acc += w[k] * z[k].real
        y[i] = acc
    last[0], last[1] = tp, up
    return y


class AntiAliasState:
    """The filter of one channel over a run: :meth:`apply` takes each chunk's samples (times
    increasing across calls; a sample at the previous one's time is not a step)."""

    def __init__(self, spec: AntiAlias) -> None:
        self.spec = spec
        p, r = butterworth_modes(spec.order, spec.cutoff_hz) if spec.order > 0 else \
            (np.zeros(0, complex), np.zeros(0, complex))
        keep = p.imag >= -1e-9 * abs(p)  # one of each conjugate pair, and the real pole
        self._p, self._r = p[keep], r[keep]
        self._w = np.where(np.abs(self._p.imag) > 1e-9 * np.abs(self._p), 2.0, 1.0)
        self._co = np.zeros((3, self._p.size), complex)
        self._h_co = np.array([-1.0])
        self._z: np.ndarray | None = None
        self._last = np.zeros(2)  # (time, value) of the last sample the state has taken

    def apply(self, t_s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The filtered signal at the samples (t_s [s], u): times finite and non-decreasing,
        also from the previous call's last; values finite."""
        t = np.ascontiguousarray(t_s, dtype=float)
        x = np.ascontiguousarray(u, dtype=float)
        if t.shape != x.shape or t.ndim != 1:
            raise ParameterError("t_s/u", (t.shape, x.shape), "two 1-d arrays of the same length")
        if self.spec.order == 0 or t.size == 0:
            return x
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise ParameterError("t_s/u", "non-finite values", "finite times and values")
        if np.any(np.diff(t) < 0) or (self._z is not None and t[0] < self._last[0]):
            raise ParameterError("t_s", float(t[0]), "non-decreasing times, also from the previous call's "
                                 f"last ({self._last[0]:.17g} s)")
        if self._z is None:  # the steady state of the first value
            self._z = -self._r * x[0] / self._p
            self._last[:] = t[0], x[0]
        return _foh_run(t, x, self._p, self._r, self._w, self._z, self._co, self._h_co, self._last)
