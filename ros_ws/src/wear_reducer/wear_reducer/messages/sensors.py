"""Conversions of the observer's messages (issue #15): SensorSamples (reducer/sensors) <->
sim_core's SensorSamples, and sim_core's WearEstimate -> WearEstimate (reducer/wear_estimate;
a recorded one is read by wear_reducer.messages.fields.wear_estimate_fields). Part of the wire
layer (wear_reducer.messages.convert holds the others and its helpers)."""

from __future__ import annotations

from typing import Any

import numpy as np

from wear_reducer.messages.convert import from_float64_field, stamp_from_seconds, to_float64_field
from wear_reducer.messages.fields import MessageLayoutError

__all__ = ["SENSOR_FIELDS", "sensor_samples_to_msg", "sensor_samples_from_msg", "wear_estimate_to_msg"]

#: (message field, sim_core.monitoring.sensors.SensorSamples field)
SENSOR_FIELDS = (("time", "time_s"), ("motor_angle", "motor_angle_rad"), ("motor_speed", "motor_speed_rad_s"),
                 ("wheel_angle", "wheel_angle_rad"), ("wheel_speed", "wheel_speed_rad_s"),
                 ("motor_torque", "motor_torque_nm"))


def sensor_samples_to_msg(s: Any, frame_id: str = "") -> Any:
    """SensorSamples message of a sim_core.monitoring.sensors.SensorSamples (>= 1 sample)."""
    from wear_reducer_interfaces.msg import SensorSamples

    n = len(s)
    if n < 1:
        raise ValueError("sensor samples: allowed at least one sample")
    m = SensorSamples()
    m.header.stamp = stamp_from_seconds(float(s.time_s[-1]))
    m.header.frame_id = frame_id
    for f, a in SENSOR_FIELDS:
        v = np.asarray(getattr(s, a), dtype=float)
        if v.shape != (n,):
            raise MessageLayoutError(f"sensor samples: {a} has shape {v.shape}, allowed ({n},)")
        setattr(m, f, to_float64_field(v))
    h = np.asarray(getattr(s, "housing_n", np.zeros(0)), dtype=float)
    if h.size not in (0, n):
        raise MessageLayoutError(f"sensor samples: housing_n has {h.size} values, allowed 0 or {n}")
    m.housing = to_float64_field(h)
    return m


def sensor_samples_from_msg(msg: Any) -> Any:
    """sim_core.monitoring.sensors.SensorSamples of a SensorSamples message (MessageLayoutError when the
    arrays' lengths differ)."""
    from sim_core.monitoring.sensors import SensorSamples

    cols = {a: from_float64_field(getattr(msg, f)) for f, a in SENSOR_FIELDS}
    n = cols["time_s"].size
    for f, a in SENSOR_FIELDS:
        if cols[a].size != n:
            raise MessageLayoutError(f"SensorSamples.{f}: {cols[a].size} values for {n} times")
    h = from_float64_field(getattr(msg, "housing", []))  # (recordings before the housing channel: none)
    if h.size not in (0, n):
        raise MessageLayoutError(f"SensorSamples.housing: {h.size} values for {n} times (allowed 0 or {n})")
    return SensorSamples(**cols, housing_n=h)


def wear_estimate_to_msg(est: Any, stamp_s: float, window_start_s: float, frame_id: str = "") -> Any:
    """WearEstimate message of a sim_core.monitoring.observer.WearEstimate over [window_start_s, stamp_s]."""
    from wear_reducer_interfaces.msg import WearEstimate

    m = WearEstimate()
    m.header.stamp = stamp_from_seconds(stamp_s)
    m.header.frame_id = frame_id
    m.observable = bool(est.observable)
    m.reason = str(est.reason)
    m.window_start = float(window_start_s)
    m.lost_motion = float(est.lost_motion_rad)
    m.backlash_sum = float(est.backlash_sum_m)
    m.backlash_sum_low, m.backlash_sum_high = (float(x) for x in est.interval_m)
    m.level = float(est.level)
    m.reversals = int(est.reversals)
    m.mean_flank_wear = float(est.mean_flank_wear_m)
    m.compliance = float(est.compliance_rad_per_nm)
    m.samples = int(est.samples)
    m.load_sharing = str(est.load_sharing)
    m.stiffening = float(est.stiffening)
    m.stiffening_p = float(est.stiffening_p)
    m.detectable_stiffening = float(est.detectable_stiffening)
    m.knee_torque_nm = float(est.knee_torque_nm)
    m.advice = str(est.advice)
    return m
