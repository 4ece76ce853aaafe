"""Condition indicators on a stream of sensor samples (issue #15 item 5): what the twin's
condition_node runs on ``reducer/sensors``, and what an offline user runs on a recording.

:class:`ConditionMonitor` takes :class:`sim_core.monitoring.sensors.SensorSamples` batch by batch and
returns a :class:`ConditionRecord` for every window of R whole carrier revolutions that the
samples complete (sim_core.monitoring.condition.condition_windows: the TSA, Eq. C2, and the indicators,
C5-C11).  Windows tile the carrier angle from the first revolution boundary of the stream, so
they are the same however the samples are batched, and they are cut in simulation time only.

**The carrier angle is the motor resolver's angle over the ratio**, theta_c = theta_m / i: the
resolver resolves 3.8e-4 rad at the motor, 1.3e-4 rad at the carrier (the TSA's grid of 2048
points per revolution is 3.1e-3 rad), where the ABS-class tone ring gives the wheel angle only
at its 48 edges.  theta_m / i differs from the carrier's angle by the drive line's wind-up and
lost motion over i (micro-radians), which the TSA's linear interpolation does not see.

Signals: ``"housing"``, the ring transducer (SensorSpec.housing; sim_core.monitoring.housing, Eq. H1), and
``"dte"``, theta_m - i theta_w from the sensors (Eq. C1).  With an ABS-class wheel sensor the
DTE is the tone ring's staircase (0.39 rad at the motor per edge, a thousand times the mesh's
micro-radians, and synchronous with the carrier, so the TSA keeps it): it carries no
information on the gear, and the twin computes it only when asked.  NA4's baseline is each
signal's first window of the stream (the run's healthy reference).

Where the carrier does not turn (the resolver's angle not strictly increasing: standstill, a
reversal), the samples up to there are dropped and windows start again at the next revolution
boundary; ``dropped_samples`` counts them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_core.monitoring.condition import (
    ConditionIndicators,
    ConditionSettings,
    condition_windows,
    whole_revolutions,
)
from sim_core.monitoring.sensors import SensorSamples
from sim_core.validate import ParameterError

__all__ = ["ConditionMonitor", "ConditionRecord", "CONDITION_SIGNALS"]

#: signal name -> unit of its RMS and amplitudes
CONDITION_SIGNALS = {"housing": "N", "dte": "rad"}


@dataclass(frozen=True)
class ConditionRecord:
    """One window of one signal: its span [s] in simulation time, the carrier revolutions
    averaged, the indicators (sim_core.monitoring.condition.ConditionIndicators) and the signal's unit."""

    signal: str
    start_s: float
    end_s: float
    revolutions: int
    indicators: ConditionIndicators
    units: str


class ConditionMonitor:
    """settings: sim_core.monitoring.condition.ConditionSettings (mesh order Z_r, R revolutions per
    window, M points per revolution ...); ratio: the reducer's ratio i = motor / carrier speed,
    in (1, 1000]; signals: a non-empty subset of :data:`CONDITION_SIGNALS`."""

    def __init__(self, settings: ConditionSettings | None = None, ratio: float = 3.0,
                 signals: tuple[str, ...] = ("housing",)) -> None:
        self.settings = settings or ConditionSettings()
        if not (isinstance(ratio, (int, float)) and math.isfinite(ratio) and 1.0 < ratio <= 1000.0):
            raise ParameterError("ratio", ratio, "a number in (1, 1000]")
        sig = tuple(signals)
        if not sig or any(s not in CONDITION_SIGNALS for s in sig) or len(set(sig)) != len(sig):
            raise ParameterError("signals", signals, f"distinct names of {', '.join(CONDITION_SIGNALS)}")
        self.ratio = float(ratio)
        self.signals = sig
        self.baseline: dict[str, float | None] = {s: None for s in sig}
        self._t = np.zeros(0)
        self._th = np.zeros(0)
        self._x = {s: np.zeros(0) for s in sig}
        self.windows = 0
        self.dropped_samples = 0

    def feed(self, samples: SensorSamples) -> list[ConditionRecord]:
        """Append a batch (times increasing across calls) and return the windows it completes,
        in order (all signals of a window together)."""
        n = len(samples)
        if n == 0:
            return []
        if "housing" in self.signals and np.asarray(samples.housing_n).size != n:
            raise ParameterError("housing_n", np.asarray(samples.housing_n).size,
                                 f"{n} values: a housing channel (sim_core.monitoring.sensors.SensorSpec.housing)")
        th = np.asarray(samples.motor_angle_rad, dtype=float) / self.ratio
        x = {"housing": lambda: np.asarray(samples.housing_n, dtype=float),
             "dte": lambda: np.asarray(samples.motor_angle_rad, dtype=float)
             - self.ratio * np.asarray(samples.wheel_angle_rad, dtype=float)}
        t = np.concatenate([self._t, np.asarray(samples.time_s, dtype=float)])
        TH = np.concatenate([self._th, th])
        X = {s: np.concatenate([self._x[s], x[s]()]) for s in self.signals}
        bad = np.flatnonzero(np.diff(TH) <= 0)
        if bad.size:  # not turning: start again after the last such sample
            k = int(bad[-1]) + 1
            self.dropped_samples += k
            t, TH = t[k:], TH[k:]
            X = {s: v[k:] for s, v in X.items()}
        out: list[ConditionRecord] = []
        R = self.settings.revolutions_per_window
        if TH.size >= 2:
            th0, count = whole_revolutions(TH)
            if count >= R:
                per_signal = {}
                for s in self.signals:
                    ws = condition_windows(t, X[s], TH, self.settings, self.baseline[s])
                    if self.baseline[s] is None and ws:
                        self.baseline[s] = ws[0].indicators.residual_variance
                    per_signal[s] = ws
                nw = count // R
                for w in range(nw):
                    for s in self.signals:
                        cw = per_signal[s][w]
                        out.append(ConditionRecord(s, cw.start_s, cw.end_s, R, cw.indicators, CONDITION_SIGNALS[s]))
                self.windows += nw
                end = th0 + 2 * math.pi * nw * R
                k = max(int(np.searchsorted(TH, end, side="left")) - 1, 0)  # the last sample before the boundary
                t, TH = t[k:], TH[k:]
                X = {s: v[k:] for s, v in X.items()}
        self._t, self._th, self._x = t, TH, X
        return out
