"""The sensors a car has on an in-wheel reducer (issue #15 item 1): what they make of the true
drive signals (sim_core.dynamics.stream.DriveSignals) -- their sample rate, resolution, noise and latency.

Classes and the values of the defaults (class-typical, each a parameter):

* **Motor position: a resolver read by a resolver-to-digital converter** (RDC; e.g. Analog
  Devices AD2S1210: 10-16 bit per electrical revolution, a type-II tracking loop). The resolver
  has the motor's pole pairs (4 here), so one electrical revolution is a quarter turn; 12 bit
  gives an angle step of 2 pi / (4 4096) = 3.8e-4 rad at the motor, about the reducer's whole
  healthy lost motion (3.5e-4 rad). White noise of 0.5 LSB rms before the quantiser (the
  converter's own, which also dithers it). The speed is the converter's: the quantised angle's
  difference over one sample through a first-order low-pass of 500 Hz (its tracking loop).
  Sampled with the inverter's control loop, 10 kHz; latency one sample (100 us).
* **Wheel speed: an ABS-class sensor** (an active Hall/magnetoresistive sensor on a tone ring
  of 48 teeth, passenger-car rings have 43-48; Bosch, Automotive Handbook): the ECU times each
  tooth edge with a 1 us capture timer; the angle is the edge count x 2 pi / 48 (0.13 rad,
  "about 0.1 rad"), the speed 2 pi / 48 over the last edge interval (0 once no edge came for
  0.2 s), held between edges; reported every 10 ms (the ABS ECU's CAN frame); latency 10 ms.
* **Motor torque: estimated from the phase currents** (field-oriented control,
  T = 3/2 p psi i_q): a gain error of 2 % (the flux linkage's temperature dependence), white
  noise of 0.3 N m rms (current-sensor noise), a first-order low-pass of 1 kHz (the current
  loop), at 10 kHz, latency one sample.

* **Housing vibration: a transducer on the ring** (optional, ``SensorSpec.housing``; a test
  rig's or a condition-monitoring system's, not a car's): the planetary vibration model of
  McFadden and Smith (sim_core.monitoring.housing, Eq. H1) on the planet-ring mesh forces, a weighted force
  [N] at the transducer, through the acquisition's anti-aliasing filter (an order-8
  Butterworth at the sample rate / 2.56 by default, sim_core.monitoring.antialias, Eq. AA1-AA2, run on
  the twin's samples) and then sampled on the common clock (linear interpolation of the
  filtered signal), white noise of ``noise_rms_n`` from the bank's own stream (the ADC's).
  Sample at 2.56 times the highest mesh harmonic of interest.

Every sensor is sampled on the common clock of the batched message (`sample_rate_hz`, the
inverter's 10 kHz): slower sensors hold their last report, as a logger of the inverter's
signals sees them. The true signals are interpolated linearly between the twin's samples
(exact enough where the twin samples at least as fast as the sensors). A
:class:`SensorBank` keeps its state (filters, the tone ring's last edges, the latency's delay
line, its random generator) from one chunk to the next, so the samples do not depend on how a
run is cut into chunks; it is seeded, so a run is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from sim_core.dynamics.stream import DriveSignals
from sim_core.monitoring.antialias import AntiAliasState
from sim_core.monitoring.housing import HousingSensor, housing_signal
from sim_core.validate import ParameterError, check_int, check_range

__all__ = ["ResolverSpec", "WheelSpeedSpec", "TorqueEstimateSpec", "SensorSpec", "SensorSamples", "SensorBank",
           "SENSOR_COLUMNS"]

#: The six drive-line channels of every SensorSamples (the optional housing channel is apart).
SENSOR_COLUMNS = ("time_s", "motor_angle_rad", "motor_speed_rad_s", "wheel_angle_rad", "wheel_speed_rad_s",
                  "motor_torque_nm")


def _check(name: str, v: float, lo: float, hi: float, lo_open: bool = True) -> None:
    check_range(name, v, lo, hi, lo_open=lo_open, hi_open=False)


@dataclass(frozen=True)
class ResolverSpec:
    """Motor position sensor (module docstring). bits: RDC resolution per electrical revolution,
    in [8, 24]; pole_pairs in [1, 32]; noise_lsb: rms noise before the quantiser [LSB], in
    [0, 100]; speed_bandwidth_hz: the speed output's low-pass, in (0, 1e5]; latency_s in [0, 1]."""

    bits: int = 12
    pole_pairs: int = 4
    noise_lsb: float = 0.5
    speed_bandwidth_hz: float = 500.0
    latency_s: float = 1e-4

    def __post_init__(self) -> None:
        check_int("resolver.bits", self.bits, 8, 24)
        check_int("resolver.pole_pairs", self.pole_pairs, 1, 32)
        _check("resolver.noise_lsb", self.noise_lsb, 0.0, 100.0, lo_open=False)
        _check("resolver.speed_bandwidth_hz", self.speed_bandwidth_hz, 0.0, 1e5)
        _check("resolver.latency_s", self.latency_s, 0.0, 1.0, lo_open=False)

    @property
    def lsb_rad(self) -> float:
        """The angle step at the motor [rad]."""
        return 2.0 * math.pi / (2 ** self.bits * self.pole_pairs)


@dataclass(frozen=True)
class WheelSpeedSpec:
    """ABS-class wheel-speed sensor (module docstring). teeth in [8, 512]; timer_s: the edge
    capture's resolution, in (0, 1e-2]; report_s: the reporting period, in [0, 1] (0: every
    sample); latency_s in [0, 1]; timeout_s: no edge for this long reads speed 0, in (0, 10];
    ring_offset: where the ring's edges sit against the wheel's zero angle, as a fraction of the
    pitch in [0, 1) (default 0.5: the run's start is mid-tooth, not on an edge, where a wheel
    held at rest by the tyre would chatter between two counts)."""

    teeth: int = 48
    timer_s: float = 1e-6
    report_s: float = 0.01
    latency_s: float = 0.01
    timeout_s: float = 0.2
    ring_offset: float = 0.5

    def __post_init__(self) -> None:
        check_int("wheel.teeth", self.teeth, 8, 512)
        _check("wheel.timer_s", self.timer_s, 0.0, 1e-2)
        _check("wheel.report_s", self.report_s, 0.0, 1.0, lo_open=False)
        _check("wheel.latency_s", self.latency_s, 0.0, 1.0, lo_open=False)
        _check("wheel.timeout_s", self.timeout_s, 0.0, 10.0)
        if not (math.isfinite(self.ring_offset) and 0.0 <= self.ring_offset < 1.0):
            raise ParameterError("wheel.ring_offset", self.ring_offset, "a fraction of the pitch in [0, 1)")

    @property
    def pitch_rad(self) -> float:
        return 2.0 * math.pi / self.teeth


@dataclass(frozen=True)
class TorqueEstimateSpec:
    """Motor torque from the phase currents (module docstring). gain_error: relative, in
    [-0.5, 0.5]; noise_nm: rms [N m], in [0, 1e3]; bandwidth_hz in (0, 1e5]; latency_s in [0, 1]."""

    gain_error: float = 0.02
    noise_nm: float = 0.3
    bandwidth_hz: float = 1000.0
    latency_s: float = 1e-4

    def __post_init__(self) -> None:
        _check("torque.gain_error", self.gain_error, -0.5, 0.5, lo_open=False)
        _check("torque.noise_nm", self.noise_nm, 0.0, 1e3, lo_open=False)
        _check("torque.bandwidth_hz", self.bandwidth_hz, 0.0, 1e5)
        _check("torque.latency_s", self.latency_s, 0.0, 1.0, lo_open=False)


@dataclass(frozen=True)
class SensorSpec:
    """All sensors: the common sample rate [Hz] in (0, 1e6] (default 10 kHz), the three specs,
    and the random generator's seed (an integer >= 0)."""

    sample_rate_hz: float = 10000.0
    resolver: ResolverSpec = field(default_factory=ResolverSpec)
    wheel: WheelSpeedSpec = field(default_factory=WheelSpeedSpec)
    torque: TorqueEstimateSpec = field(default_factory=TorqueEstimateSpec)
    seed: int = 0
    housing: HousingSensor | None = None  # the ring's transducer (sim_core.monitoring.housing); None: none

    def __post_init__(self) -> None:
        _check("sample_rate_hz", self.sample_rate_hz, 0.0, 1e6)
        if self.housing is not None and not isinstance(self.housing, HousingSensor):
            raise ParameterError("housing", self.housing, "a sim_core.monitoring.housing.HousingSensor or None")
        if self.housing is not None:
            self.housing.anti_alias(self.sample_rate_hz)  # its cutoff against this rate
        check_int("seed", self.seed, 0)


@dataclass(frozen=True)
class SensorSamples:
    """Sensor readings on the common clock (SI): time [s], motor angle [rad] and speed [rad/s],
    wheel angle [rad] and speed [rad/s], motor torque [N m] (the message reducer/sensors); and
    the housing transducer's signal [N] where there is one (else empty)."""

    time_s: np.ndarray
    motor_angle_rad: np.ndarray
    motor_speed_rad_s: np.ndarray
    wheel_angle_rad: np.ndarray
    wheel_speed_rad_s: np.ndarray
    motor_torque_nm: np.ndarray
    housing_n: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return int(self.time_s.size)


def _lowpass(x: np.ndarray, y0: float, a: float) -> np.ndarray:
    """y[k] = y[k-1] + a (x[k] - y[k-1]) from y0 (a first-order low-pass, a = 1 - exp(-2 pi f dt))."""
    from scipy.signal import lfilter

    if x.size == 0:
        return x
    y, _ = lfilter([a], [1.0, -(1.0 - a)], x, zi=[(1.0 - a) * y0])
    return np.asarray(y)


class SensorBank:
    """The sensors of one run (module docstring): :meth:`measure` turns each chunk's true
    signals into the readings on the common clock, keeping state between chunks."""

    def __init__(self, spec: SensorSpec | None = None) -> None:
        self.spec = spec or SensorSpec()
        # one stream per sensor, so that the draws do not depend on how the samples are chunked
        # (children by index: the housing's third stream leaves the first two as they were)
        ss = np.random.SeedSequence(self.spec.seed).spawn(3)
        self._rng_angle, self._rng_torque = np.random.default_rng(ss[0]), np.random.default_rng(ss[1])
        self._rng_housing = np.random.default_rng(ss[2])
        h = self.spec.housing
        self._aaf = AntiAliasState(h.anti_alias(self.spec.sample_rate_hz)) if h is not None else None
        if self._aaf is not None:  # load its compiled step now, not in the run's first chunk
            AntiAliasState(self._aaf.spec).apply(np.array([0.0, 1e-5]), np.zeros(2))
        self._hist: dict[str, np.ndarray] = {}  # the true signals' recent past (latency, interpolation)
        self._next = 0  # index of the next sample on the common clock
        self._speed_f: float | None = None
        self._torque_f: float | None = None
        self._last_q: float | None = None
        self._edges: list[float] = []  # the last two edge times [s]
        self._edge_count: int | None = None
        self._wheel_report = (0.0, 0.0, -math.inf)  # (angle, speed, time of the report)

    def _truth(self, t: np.ndarray, key: str) -> np.ndarray:
        h = self._hist
        return np.interp(t, h["t"], h[key])

    def measure(self, signals: DriveSignals, planet_ring_force_n: np.ndarray | None = None) -> SensorSamples:
        """The readings of the sample times that fall in this chunk (``signals`` a
        sim_core.dynamics.stream.DriveSignals; the times must increase across calls);
        ``planet_ring_force_n`` (n, N) at the same samples (Chunk.planet_ring_force_n) feeds
        the housing transducer, required when the spec has one."""
        sp = self.spec
        s = signals
        t = np.asarray(s.t_s, dtype=float)
        cols = {"t": t, "ma": s.motor_angle_rad, "ws": s.wheel_speed_rad_s, "wa": s.wheel_angle_rad,
                "mt": s.motor_torque_nm}
        if sp.housing is not None:
            if planet_ring_force_n is None:
                raise ParameterError("planet_ring_force_n", None, "the chunk's (n, N) planet-ring forces: the "
                                     "spec has a housing sensor")
            hs = housing_signal(planet_ring_force_n, s.wheel_angle_rad, replace(sp.housing, noise_rms_n=0.0))
            assert self._aaf is not None
            cols["hs"] = self._aaf.apply(t, hs)  # filtered on the chunk's grid, then read at the clock
        if t.size == 0:
            return self._empty()
        keep = max(sp.resolver.latency_s, sp.wheel.latency_s, sp.torque.latency_s) + 2.0 / sp.sample_rate_hz
        if self._hist:
            old = self._hist["t"] >= t[0] - keep
            self._hist = {k: np.concatenate([v[old], np.asarray(cols[k], dtype=float)]) for k, v in self._hist.items()}
        else:
            self._hist = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
        dt = 1.0 / sp.sample_rate_hz
        k1 = int(math.floor(t[-1] / dt + 1e-9))
        ks = np.arange(self._next, k1 + 1, dtype=np.int64)
        ts = ks * dt
        t0 = float(self._hist["t"][0])
        ts = ts[ts >= t0 - 1e-12]
        self._next = k1 + 1
        if ts.size == 0:
            return self._empty()
        return SensorSamples(ts, *self._motor(ts, dt), *self._wheel(ts), self._torque(ts, dt), self._housing(ts))

    def _empty(self) -> SensorSamples:
        z = np.zeros(0)
        return SensorSamples(z, z, z, z, z, z, z)

    def _housing(self, ts: np.ndarray) -> np.ndarray:
        h = self.spec.housing
        if h is None:
            return np.zeros(0)
        a = self._truth(ts, "hs")
        return a + h.noise_rms_n * self._rng_housing.standard_normal(ts.size) if h.noise_rms_n > 0 else a

    def _motor(self, ts: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r = self.spec.resolver
        lsb = r.lsb_rad
        true = self._truth(ts - r.latency_s, "ma")
        q = lsb * np.floor((true + r.noise_lsb * lsb * self._rng_angle.standard_normal(ts.size)) / lsb + 0.5)
        prev = q[0] if self._last_q is None else self._last_q
        raw = np.diff(q, prepend=prev) / dt
        self._last_q = float(q[-1])
        a = 1.0 - math.exp(-2.0 * math.pi * r.speed_bandwidth_hz * dt)
        y0 = float(raw[0]) if self._speed_f is None else self._speed_f
        w = _lowpass(raw, y0, a)
        self._speed_f = float(w[-1])
        return q, w

    def _wheel(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Edges where the true wheel angle crosses a multiple of the pitch (the capture time
        rounded to the timer), the count and the last interval's speed reported every report_s."""
        w = self.spec.wheel
        lat = w.latency_s
        h = self._hist
        th = h["wa"] + w.ring_offset * w.pitch_rad  # the angle on the ring's own scale
        counts = np.floor(th / w.pitch_rad).astype(np.int64)
        if self._edge_count is None:
            self._edge_count = int(counts[0])
        ang, spd = np.empty(ts.size), np.empty(ts.size)
        # edge instants in the history, by linear interpolation of the angle between samples
        j = np.nonzero(np.diff(counts) != 0)[0]
        edges: list[tuple[float, int]] = []
        for i in j:
            for c in range(int(min(counts[i], counts[i + 1])) + 1, int(max(counts[i], counts[i + 1])) + 1):
                a0, a1 = th[i], th[i + 1]
                f = (c * w.pitch_rad - a0) / (a1 - a0) if a1 != a0 else 0.0
                te = h["t"][i] + f * (h["t"][i + 1] - h["t"][i])
                edges.append((round(te / w.timer_s) * w.timer_s, c if a1 > a0 else c - 1))
        edges = [e for e in edges if not self._edges or e[0] > self._edges[-1]]
        ei = 0
        for n, tk in enumerate(ts):
            tm = tk - lat
            while ei < len(edges) and edges[ei][0] <= tm:
                self._edges = (self._edges + [edges[ei][0]])[-2:]
                self._edge_count = edges[ei][1]
                ei += 1
            if tk - self._wheel_report[2] >= w.report_s - 1e-12:
                if len(self._edges) == 2 and tm - self._edges[-1] < w.timeout_s:
                    v = w.pitch_rad / (self._edges[1] - self._edges[0])
                else:
                    v = 0.0
                self._wheel_report = ((self._edge_count - w.ring_offset) * w.pitch_rad, v, tk)
            ang[n], spd[n] = self._wheel_report[0], self._wheel_report[1]
        return ang, spd

    def _torque(self, ts: np.ndarray, dt: float) -> np.ndarray:
        c = self.spec.torque
        true = self._truth(ts - c.latency_s, "mt") * (1.0 + c.gain_error)
        a = 1.0 - math.exp(-2.0 * math.pi * c.bandwidth_hz * dt)
        y0 = float(true[0]) if self._torque_f is None else self._torque_f
        y = _lowpass(true, y0, a)
        self._torque_f = float(y[-1])
        return y + c.noise_nm * self._rng_torque.standard_normal(ts.size)
