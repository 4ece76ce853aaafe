"""The truncated cosine series of the mesh excitations (Eq. 47) and its coefficients.

x(tau) = mean + sum_{u=1..n} a_u cos(2 pi u tau + phi_u), tau in mesh cycles.  Every
evaluation of a stiffness series (the sampled TVMS's harmonics, the dynamic model's
tables, the recordings' curves) goes through :func:`cosine_series`, so that they agree to
the last bit; :func:`fourier_coefficients` is its inverse on a uniformly sampled cycle.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["cosine_series", "fourier_coefficients"]


def cosine_series(mean: float, amplitudes: npt.ArrayLike, phases_rad: npt.ArrayLike,
                  tau: npt.ArrayLike) -> np.ndarray:
    """mean + sum_u a_u cos(2 pi u tau + phi_u) at ``tau`` (any shape; result of that shape)."""
    tau = np.asarray(tau, dtype=float)
    a = np.asarray(amplitudes, dtype=float)
    if a.size == 0:
        return np.full(tau.shape, float(mean))
    u = np.arange(1, a.size + 1)
    return mean + np.sum(a * np.cos(2 * np.pi * u * tau[..., None] + np.asarray(phases_rad, dtype=float)), axis=-1)


def fourier_coefficients(samples: npt.ArrayLike, n_harmonics: int,
                         shift: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
    """(mean, a[1..n], phi[1..n]) of a periodic signal sampled uniformly on [0, 1), such
    that x(tau) = mean + sum_u a_u cos(2 pi u tau + phi_u) with tau counted from ``shift``
    (a fraction of the period): the inverse of :func:`cosine_series`."""
    x = np.asarray(samples, dtype=float)
    N = x.size
    if n_harmonics >= N // 2:
        raise ValueError(f"n_harmonics = {n_harmonics} must be < samples/2 = {N // 2}")
    X = np.fft.rfft(x) / N
    u = np.arange(1, n_harmonics + 1)
    c = X[1 : n_harmonics + 1] * np.exp(2j * np.pi * u * shift)
    return float(X[0].real), 2.0 * np.abs(c), np.angle(c)
