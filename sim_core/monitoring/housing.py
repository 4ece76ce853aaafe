"""A vibration transducer fixed on the ring (housing): the planetary vibration model of
McFadden and Smith (1985), with planet-pass modulation.

McFadden, P. D., Smith, J. D., "An explanation for the asymmetry of the modulation
sidebands about the tooth meshing frequency in epicyclic gear vibration", Proc. IMechE
199(C1), 1985.  Each planet's planet-ring mesh force reaches a transducer at angle phi_s on
the ring through a transfer path whose weight depends on the planet's angular distance from
it; the transducer sees the weighted sum (docs/condition.md, Eq. H1)::

    a(t) = sum_j w(psi_j(t) - phi_s) F_rp,j(t) + noise,    psi_j(t) = theta_c(t) + 2 pi j / N

with theta_c the carrier angle (the wheel's, DriveSignals.wheel_angle_rad) and w a window of
the wrapped angular distance.  The window is a Hann (raised-cosine) bump of half-width beta
(Eq. H2), McFadden and Smith's Hanning window with its width a parameter::

    w(d) = 0.5 (1 + cos(pi d / beta))  for |d| < beta,   0 otherwise    (d wrapped to (-pi, pi])

Sideband structure (Eq. H3, derived in docs/condition.md): with w(d) = sum_k c_k e^{i k d}
and planet j's mesh force at harmonic m a sinusoid A_m cos(m Z_r theta_c - 2 pi m g_j + a_m)
(g_j its mesh lag behind planet 0 in mesh cycles), the housing signal holds the carrier
orders m Z_r + k with complex amplitude A_m c_k e^{i(a_m - k phi_s)} S_k,

    S_k = sum_j exp(i 2 pi (k j / N - m g_j)),

so for identical planets meshing in phase (g_j = 0) only k = 0 mod N survives (the mesh
harmonic with planet-pass sidebands at multiples of N f_c), and for sequential phasing
g_j = s j / N only k = m s mod N (the mesh harmonic cancels, the strongest line is off it:
McFadden and Smith's asymmetry); |S_k| = N where it survives.  :func:`housing_line_amplitudes`
gives these amplitudes; the tests check the simulated signal against them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.monitoring.antialias import DAQ_RATIO, AntiAlias
from sim_core.validate import ParameterError, check_int

if TYPE_CHECKING:
    from sim_core.monitoring.antialias import AntiAlias

__all__ = ["HousingSensor", "transfer_window", "window_coefficient", "housing_signal", "housing_line_amplitudes",
           "planet_angles_rad"]


@dataclass(frozen=True)
class HousingSensor:
    """The transducer on the ring.

    position_rad: its angle phi_s on the ring, from where planet 0 is at carrier angle 0,
        in [-2 pi, 2 pi].
    window_half_width_rad: beta of the Hann window (Eq. H2), in (0, pi]; pi: the weight
        falls off over the whole circumference (w = 0.5 (1 + cos d)), smaller: only the
        planets near the transducer are heard.
    noise_rms_n: standard deviation of white Gaussian measurement noise [N], >= 0 (0: none).
    seed: seed of the noise generator (numpy default_rng), an integer >= 0.
    anti_alias_order: the order of the Butterworth anti-aliasing filter in front of the
        sampler (sim_core.monitoring.antialias, Eq. AA1), an integer in [0, 12]; 0: none (the signal is
        read at the sample times as it is, and folds).  Used where the signal is sampled
        (sim_core.monitoring.sensors); housing_signal is the transducer's output before it.
    anti_alias_hz: the filter's cutoff [Hz], >= 0 and below half the sample rate; 0: the
        sample rate / 2.56 (the acquisition convention).
    """

    position_rad: float = 0.0
    window_half_width_rad: float = 0.5 * math.pi
    noise_rms_n: float = 0.0
    seed: int = 0
    anti_alias_order: int = 8
    anti_alias_hz: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.position_rad) and abs(self.position_rad) <= 2 * math.pi):
            raise ParameterError("position_rad", self.position_rad, "a finite angle in [-2 pi, 2 pi] rad")
        if not (math.isfinite(self.window_half_width_rad) and 0.0 < self.window_half_width_rad <= math.pi):
            raise ParameterError("window_half_width_rad", self.window_half_width_rad, "in (0, pi] rad")
        if not (math.isfinite(self.noise_rms_n) and self.noise_rms_n >= 0.0):
            raise ParameterError("noise_rms_n", self.noise_rms_n, "a finite value >= 0 N")
        check_int("seed", self.seed, 0)
        check_int("anti_alias_order", self.anti_alias_order, 0, 12)
        if not (math.isfinite(self.anti_alias_hz) and self.anti_alias_hz >= 0.0):
            raise ParameterError("anti_alias_hz", self.anti_alias_hz, "a finite cutoff >= 0 Hz (0: sample rate / 2.56)")

    def anti_alias(self, sample_rate_hz: float) -> "AntiAlias":
        """The anti-aliasing filter at this sample rate (sim_core.monitoring.antialias.AntiAlias); its
        cutoff must lie below half the rate."""

        fc = self.anti_alias_hz or sample_rate_hz / DAQ_RATIO
        if self.anti_alias_order > 0 and fc >= 0.5 * sample_rate_hz:
            raise ParameterError("anti_alias_hz", fc, f"below half the sample rate, {0.5 * sample_rate_hz:g} Hz")
        return AntiAlias(cutoff_hz=fc, order=self.anti_alias_order)


def transfer_window(distance_rad: npt.ArrayLike, half_width_rad: float) -> np.ndarray:
    """Eq. H2: the Hann transfer-path weight of a planet at angular distance ``distance_rad``
    from the transducer (wrapped to (-pi, pi]), 1 at the transducer, 0 beyond the half-width."""
    d = np.angle(np.exp(1j * np.asarray(distance_rad, dtype=float)))
    return np.where(np.abs(d) < half_width_rad, 0.5 * (1.0 + np.cos(np.pi * d / half_width_rad)), 0.0)


def window_coefficient(k: int, half_width_rad: float) -> float:
    """c_k = (1/2 pi) int w(d) e^{-i k d} dd of the Hann window of Eq. H2 (real: w is even),
    in closed form: with b = beta, q = pi / b,
    c_k = (1/2 pi) [sin(k b)/k + (1/2)(sin((k+q) b)/(k+q) + sin((k-q) b)/(k-q))], limits at 0."""
    b = float(half_width_rad)
    q = math.pi / b

    def si(x: float) -> float:  # int_{-b}^{b} cos(x d) dd / 2 = sin(x b)/x
        return b if abs(x) < 1e-12 else math.sin(x * b) / x

    return (si(k) + 0.5 * (si(k + q) + si(k - q))) / (2 * math.pi)


def planet_angles_rad(carrier_angle_rad: npt.ArrayLike, n_planets: int) -> np.ndarray:
    """psi_j(t) = theta_c(t) + 2 pi j / N, (n, N)."""
    th = np.asarray(carrier_angle_rad, dtype=float)
    return th[:, None] + 2 * np.pi * np.arange(n_planets)[None, :] / n_planets


def housing_signal(planet_ring_force_n: npt.ArrayLike, carrier_angle_rad: npt.ArrayLike,
                   sensor: HousingSensor | None = None) -> np.ndarray:
    """Eq. H1: the transducer's signal a(t) [N at the transducer: the transfer path's gain is
    the window, so a(t) is a weighted force] from the planet-ring mesh forces (n, N) at the
    samples and the carrier angle theta_c (n,) [rad] (DriveSignals.wheel_angle_rad), plus
    the sensor's seeded noise."""
    sensor = sensor or HousingSensor()
    F = np.asarray(planet_ring_force_n, dtype=float)
    th = np.asarray(carrier_angle_rad, dtype=float)
    if F.ndim != 2 or th.ndim != 1 or F.shape[0] != th.size or F.shape[1] < 1:
        raise ParameterError("planet_ring_force_n/carrier_angle_rad", (F.shape, th.shape),
                             "(n, N) forces and (n,) angles with the same n, N >= 1")
    if not (np.all(np.isfinite(F)) and np.all(np.isfinite(th))):
        raise ParameterError("planet_ring_force_n/carrier_angle_rad", "non-finite values", "finite values")
    w = transfer_window(planet_angles_rad(th, F.shape[1]) - sensor.position_rad, sensor.window_half_width_rad)
    a = np.sum(w * F, axis=1)
    if sensor.noise_rms_n > 0:
        a = a + np.random.default_rng(sensor.seed).normal(0.0, sensor.noise_rms_n, a.size)
    return a


def housing_line_amplitudes(harmonic: int, ring_teeth: int, lags_cycles: npt.ArrayLike, amplitude: float,
                            half_width_rad: float, orders: range | None = None) -> dict[int, float]:
    """Eq. H3: amplitude of each carrier order q = m Z_r + k of the housing signal when every
    planet's mesh force is A cos(m Z_r theta_c - 2 pi m g_j + a) (harmonic m, lags g_j in mesh
    cycles): |A c_k S_k|.  ``orders``: the k to list (default -2N..2N)."""
    g = np.asarray(lags_cycles, dtype=float)
    n = g.size
    ks = orders if orders is not None else range(-2 * n, 2 * n + 1)
    j = np.arange(n)
    out = {}
    for k in ks:
        s = np.sum(np.exp(1j * 2 * np.pi * (k * j / n - harmonic * g)))
        out[harmonic * ring_teeth + k] = abs(amplitude * window_coefficient(k, half_width_rad) * s)
    return out
