"""Fields of the twin's messages as dicts of floats and numpy arrays.

Duck-typed: the functions read any object with the message's attributes, so they work on
mcap_ros2 decoded messages, on rclpy messages and on the numpy views of
:mod:`wear_reducer.recording.decode`.  No ROS import here.
"""

from __future__ import annotations

import numpy as np

from sim_core.fourier import cosine_series

__all__ = [
    "T_STATE",
    "T_FORCES",
    "T_WEAR",
    "T_LYAP",
    "T_POINCARE",
    "T_POINCARE_BATCH",
    "T_LOAD",
    "TWIN_TYPES",
    "MESHES",
    "MOTION_NAMES",
    "verdict_fields",
    "WEAR_FLOATS",
    "stamp_seconds",
    "state_fields",
    "forces_fields",
    "wear_fields",
    "lyapunov_fields",
    "poincare_fields",
    "poincare_batch_fields",
    "wear_load_fields",
    "tvms_curve",
]

# Twin message types (short name -> full ROS type), as in topics.py (kept here so the
# analysis does not import ROS).
T_STATE = "wear_reducer_interfaces/msg/ReducerState"
T_FORCES = "wear_reducer_interfaces/msg/MeshForces"
T_WEAR = "wear_reducer_interfaces/msg/WearState"
T_LYAP = "wear_reducer_interfaces/msg/LyapunovEstimate"
T_POINCARE = "wear_reducer_interfaces/msg/PoincareSample"  # format 1: one message per period
T_POINCARE_BATCH = "wear_reducer_interfaces/msg/PoincareBatch"  # format 2: one message per chunk
T_LOAD = "wear_reducer_interfaces/msg/WearLoad"
TWIN_TYPES = (T_STATE, T_FORCES, T_WEAR, T_LYAP, T_POINCARE, T_POINCARE_BATCH, T_LOAD)
MESHES = ("sun_planet", "planet_ring")
MOTION_NAMES = {0: "unknown", 1: "periodic", 2: "quasi_periodic", 3: "chaotic", 4: "diverged", 5: "transient"}
_NAN = float("nan")


# ======================================================================================
# Field extraction (duck-typed: works on mcap_ros2 decoded messages and rclpy messages)
# ======================================================================================
def _arr(values) -> np.ndarray:
    if values is None:
        return np.zeros(0)
    try:
        return np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        return np.asarray(list(values), dtype=np.float64).ravel()


def stamp_seconds(stamp) -> float:
    """Seconds of a builtin_interfaces/Time (any object with sec and nanosec)."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def _rows(msg, name: str, n_s: int, n_c: int, allow_empty: bool = False) -> np.ndarray:
    a = _arr(getattr(msg, name))
    if allow_empty and a.size == 0:
        return np.zeros((0, n_c))
    if a.size != n_s * n_c:
        raise ValueError(f"{name}: {a.size} values, expected num_samples * columns = {n_s} * {n_c}")
    return a.reshape(n_s, n_c)


def state_fields(msg) -> dict:
    """Arrays of a ReducerState: time (S,), mesh arrays (S, planets), shaft arrays (S, shafts)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    names = [str(s) for s in msg.shaft_names]
    t = _arr(msg.time)
    if t.size != n_s:
        raise ValueError(f"time: {t.size} values, expected num_samples = {n_s}")
    return {
        "time": t,
        "sun_planet_displacement": _rows(msg, "sun_planet_displacement", n_s, n_p),
        "sun_planet_velocity": _rows(msg, "sun_planet_velocity", n_s, n_p),
        "planet_ring_displacement": _rows(msg, "planet_ring_displacement", n_s, n_p),
        "planet_ring_velocity": _rows(msg, "planet_ring_velocity", n_s, n_p),
        "shaft_names": names,
        "shaft_displacement": _rows(msg, "shaft_displacement", n_s, len(names)),
        "shaft_velocity": _rows(msg, "shaft_velocity", n_s, len(names)),
        "motor_speed": float(msg.motor_speed),
        "mesh_frequency": float(msg.mesh_frequency),
        "stamp": stamp_seconds(msg.header.stamp),
    }


def forces_fields(msg) -> dict:
    """Arrays of a MeshForces: time (S,), forces (S, planets), stiffness (S, planets) or (0, planets)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    t = _arr(msg.time)
    if t.size != n_s:
        raise ValueError(f"time: {t.size} values, expected num_samples = {n_s}")
    return {
        "time": t,
        "sun_planet_force": _rows(msg, "sun_planet_force", n_s, n_p),
        "planet_ring_force": _rows(msg, "planet_ring_force", n_s, n_p),
        "sun_planet_stiffness": _rows(msg, "sun_planet_stiffness", n_s, n_p, True),
        "planet_ring_stiffness": _rows(msg, "planet_ring_stiffness", n_s, n_p, True),
        "stamp": stamp_seconds(msg.header.stamp),
    }


WEAR_FLOATS = ("driver_wear_mean", "driver_wear_max", "driven_wear_mean", "driven_wear_max",
                "gap_mean", "mean_stiffness", "backlash")


def wear_fields(msg) -> dict:
    """A WearState: stamp, mesh_cycles, wear_acceleration, meshes {(mesh, planet_index): {...}}."""
    meshes = {}
    for w in msg.meshes:
        d = {k: float(getattr(w, k)) for k in WEAR_FLOATS}
        d["harmonic_amplitude"] = _arr(w.stiffness_harmonic_amplitude)
        d["harmonic_phase"] = _arr(w.stiffness_harmonic_phase)
        if d["harmonic_amplitude"].size != d["harmonic_phase"].size:
            raise ValueError("stiffness_harmonic_amplitude and stiffness_harmonic_phase differ in length")
        meshes[(str(w.mesh), int(w.planet_index))] = d
    return {"stamp": stamp_seconds(msg.header.stamp), "mesh_cycles": float(msg.mesh_cycles),
            "wear_acceleration": float(msg.wear_acceleration), "meshes": meshes}


def lyapunov_fields(msg) -> dict:
    return {"stamp": stamp_seconds(msg.header.stamp), "value": float(msg.value), "units": str(msg.units),
            "method": str(msg.method), "signal": str(msg.signal), "fit_quality": float(msg.fit_quality),
            "window_duration": float(msg.window_duration),
            "motion_class": MOTION_NAMES.get(int(msg.motion_class), "unknown"), "period": int(msg.period),
            **verdict_fields(msg)}


def verdict_fields(msg) -> dict:
    """The verdict's evidence of a LyapunovEstimate (format 3); the defaults for an older
    recording, whose estimates carry the class alone."""
    g = getattr
    return {"value_low": float(g(msg, "value_low", _NAN)), "value_high": float(g(msg, "value_high", _NAN)),
            "second_value": float(g(msg, "second_value", _NAN)),
            "estimators_agree": bool(g(msg, "estimators_agree", False)),
            "window_motion_class": MOTION_NAMES.get(int(g(msg, "window_motion_class", g(msg, "motion_class", 0))),
                                                    "unknown"),
            "verdict": str(g(msg, "verdict", "")), "reason": str(g(msg, "reason", "")),
            "zero_one_k": float(g(msg, "zero_one_k", _NAN)), "poincare_spread": float(g(msg, "poincare_spread", _NAN)),
            "contraction_per_period": float(g(msg, "contraction_per_period", _NAN)),
            "poincare_points": int(g(msg, "poincare_points", 0))}


def poincare_fields(msg) -> dict:
    d = state_fields(msg.state)
    d.update(stamp=stamp_seconds(msg.header.stamp), period_index=int(msg.period_index),
             excitation_period=float(msg.excitation_period), section_phase=float(msg.section_phase))
    return d


def poincare_batch_fields(msg) -> list[dict]:
    """The points of a PoincareBatch as poincare_fields dicts (one per point, one sample each)."""
    d = state_fields(msg.states)
    n = d["time"].size
    first, stride = int(msg.first_period_index), int(msg.period_stride)
    out = []
    for i in range(n):
        p = {k: (v[i:i + 1] if hasattr(v, "shape") and v.shape[:1] == (n,) else v) for k, v in d.items()}
        p.update(stamp=float(d["time"][i]), period_index=first + stride * i,
                 excitation_period=float(msg.excitation_period), section_phase=float(msg.section_phase))
        out.append(p)
    return out


def wear_load_fields(msg) -> dict:
    return {"stamp": stamp_seconds(msg.header.stamp), "block_index": int(msg.block_index),
            "start_time": float(msg.start_time), "end_time": float(msg.end_time),
            "mesh_cycles": float(msg.mesh_cycles), "mean_sun_planet_force": float(msg.mean_sun_planet_force),
            "mean_planet_ring_force": float(msg.mean_planet_ring_force)}


def tvms_curve(mean: float, amplitude, phase, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(tau, k) of k(tau) = mean + sum_u a_u cos(2 pi u tau + phi_u), tau in [0, 1) of a mesh
    cycle from the pitch-point passage (``sim_core.stiffness.MeshStiffness.harmonics``)."""
    tau = np.arange(n) / n
    return tau, cosine_series(mean, amplitude, phase, tau)

