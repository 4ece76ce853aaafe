"""Fields of the twin's messages as dicts of floats and numpy arrays: the one reader of each
message, used by the live nodes and by the replay alike (the writers are messages.convert).

Duck-typed: the functions read any object with the message's attributes, so they work on
mcap_ros2 decoded messages, on rclpy messages and on the numpy views of
:mod:`wear_reducer.messages.decode`; the arrays they return may share memory with the message.
A layout that does not match the message's counts raises :class:`MessageLayoutError`.
No ROS import here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypedDict, cast

import numpy as np
import numpy.typing as npt

from sim_core.mesh.fourier import cosine_series

__all__ = [
    "FLANK_SERIES_FIELDS",
    "flank_fields",
    "flank_loads_of",
    "MeshWearMsgFields",
    "GearContacts",
    "WearStateFields",
    "LyapunovEstimateFields",
    "PoincareBatchFields",
    "ReaderProgressFields",
    "operating_point_fields",
    "wear_estimate_fields",
    "condition_fields",
    "MESHES",
    "MOTION_NAMES",
    "verdict_fields",
    "class_name",
    "VerdictFields",
    "WEAR_FLOATS",
    "StateFields",
    "ForcesFields",
    "PoincareFields",
    "MeshWearFields",
    "MeshKey",
    "WearTotals",
    "WearFields",
    "LyapunovFields",
    "WearLoadValues",
    "WearLoadFields",
    "stamp_seconds",
    "state_fields",
    "forces_fields",
    "wear_fields",
    "mesh_wear_msg_fields",
    "mesh_wear_values",
    "wear_state_fields",
    "lyapunov_fields",
    "lyapunov_estimate_fields",
    "poincare_fields",
    "poincare_batch_fields",
    "poincare_batch_arrays",
    "MessageLayoutError",
    "wear_load_fields",
    "tvms_curve",
]

#: the indicators of a ConditionIndicators message (sim_core.monitoring.condition.INDICATOR_NAMES)
CONDITION_INDICATORS = ("rms", "crest_factor", "kurtosis", "fm0", "fm4", "na4", "energy_ratio", "sideband_ratio")
MESHES = ("sun_planet", "planet_ring")
MOTION_NAMES = {0: "unknown", 1: "periodic", 2: "quasi_periodic", 3: "chaotic", 4: "diverged", 5: "transient"}
_NAN = float("nan")


class MessageLayoutError(ValueError):
    """A message's arrays do not match its counts (or given arrays do not match each other)."""


# ======================================================================================
# The dicts returned (one definition each; msg_convert's *_from_msg return the same ones)
# ======================================================================================
class StateFields(TypedDict):
    """Fields of a ReducerState: S samples, N planets, n_shafts shafts."""

    time: np.ndarray  # [s] simulation time of each sample, (S,)
    sun_planet_displacement: np.ndarray  # [m] (S, N)
    sun_planet_velocity: np.ndarray  # [m/s] (S, N)
    planet_ring_displacement: np.ndarray  # [m] (S, N)
    planet_ring_velocity: np.ndarray  # [m/s] (S, N)
    shaft_names: list[str]  # one per shaft column
    shaft_displacement: np.ndarray  # [rad] relative twist, (S, n_shafts)
    shaft_velocity: np.ndarray  # [rad/s] (S, n_shafts)
    motor_speed: float  # [rad/s] input speed of the operating point
    mesh_frequency: float  # [Hz] mesh frequency of the operating point
    stamp: float  # [s] header stamp (simulation time of the last sample)


class ForcesFields(TypedDict):
    """Fields of a MeshForces: S samples, N planets."""

    time: np.ndarray  # [s] (S,)
    sun_planet_force: np.ndarray  # [N] (S, N)
    planet_ring_force: np.ndarray  # [N] (S, N)
    sun_planet_stiffness: np.ndarray  # [N/m] (S, N), or (0, N) when not published
    planet_ring_stiffness: np.ndarray  # [N/m] (S, N), or (0, N) when not published
    stamp: float  # [s] header stamp (simulation time of the last sample)


class PoincareFields(StateFields):
    """One Poincare point: the state at the crossing (one sample) plus the section data."""

    period_index: int  # [1] excitation periods since the start of the run
    excitation_period: float  # [s] T_ex
    section_phase: float  # [rad] excitation phase of the section


class MeshWearFields(TypedDict):
    """Fields of one MeshWear (:func:`mesh_wear_values`)."""

    driver_wear_mean: float  # [m]
    driver_wear_max: float  # [m]
    driven_wear_mean: float  # [m]
    driven_wear_max: float  # [m]
    gap_mean: float  # [m] mean of h_driver + h_driven over the contact path
    mean_stiffness: float  # [N/m]
    backlash: float  # [m]
    coast_driver_wear_mean: float  # [m] the flanks in coast contact (negative force); NaN in older recordings
    coast_driver_wear_max: float  # [m]
    coast_driven_wear_mean: float  # [m]
    coast_driven_wear_max: float  # [m]
    harmonic_amplitude: np.ndarray  # [N/m] stiffness harmonics u = 1..n, (n,)
    harmonic_phase: np.ndarray  # [rad] (n,)
    # per-flank series {"coast_stiffness" [N/m], "drive_error" [m], "coast_error" [m]:
    # (mean, amplitudes, phases [rad])} (sim_core.dynamics.coupling.FlankSeries); None: not in the message
    flanks: dict[str, tuple[float, np.ndarray, np.ndarray]] | None


MeshKey = tuple[str, int]  # (mesh, planet_index): "sun_planet"/"planet_ring", -1 for all planets alike


class WearTotals(TypedDict):
    """The scalar fields of a WearState (the stamp, its mesh cycles and acceleration)."""

    stamp: float  # [s] simulation time of the state
    mesh_cycles: float  # [1] mesh cycles since the healthy state
    wear_acceleration: float  # [1] mesh cycles per simulated mesh cycle


class WearFields(WearTotals):
    """Fields of a WearState."""

    meshes: dict[MeshKey, MeshWearFields]


class VerdictFields(TypedDict):
    """The verdict's evidence in a LyapunovEstimate (format 3; sim_core.analysis.verdict)."""

    value_low: float  # unit of ``units``; lower end of the exponent's interval (NaN if none)
    value_high: float  # unit of ``units``; upper end
    second_value: float  # unit of ``units``; Kantz's estimate (NaN if not run)
    estimators_agree: bool
    window_motion_class: str  # a name of MOTION_NAMES: the window alone, before hysteresis
    verdict: str  # "period-n", "converging", "quasi-periodic", "chaotic", "transient", "unknown", "diverged"
    reason: str  # the evidence, in words
    zero_one_k: float  # [1] K of the 0-1 test (NaN if not computed)
    poincare_spread: float  # [1] return distance relative to the attractor's size
    contraction_per_period: float  # [1] d ln(return distance) / d period
    poincare_points: int  # [1] Poincare points used


class LyapunovFields(VerdictFields):
    """Fields of a LyapunovEstimate."""

    stamp: float  # [s] simulation time at the end of the window
    value: float  # [1/s] or [1/T_ex], as ``units`` says
    units: str  # "1/s" or "1/T_ex"
    method: str  # "rosenstein+kantz" (format 3), "rosenstein" (older) or "tangent_space"
    signal: str  # the stream analysed
    fit_quality: float  # [1] R^2 of the fit (NaN when not applicable)
    window_duration: float  # [s]
    motion_class: str  # a name of MOTION_NAMES
    period: int  # [1] period-n of a periodic motion (0 if not periodic)


class WearLoadValues(TypedDict):
    """Fields of a WearLoad besides its stamp."""

    block_index: int  # [1]
    start_time: float  # [s]
    end_time: float  # [s]
    mesh_cycles: float  # [1] simulated mesh cycles in the block
    mean_sun_planet_force: float  # [N]
    mean_planet_ring_force: float  # [N]
    # {"sun_planet", "planet_ring": (2, n) mean drive (row 0) / coast (row 1) load per
    # mesh-phase bin [N]} (sim_core.mesh.phase_load); None in recordings without the fields
    flank_loads: dict[str, np.ndarray] | None


class WearLoadFields(WearLoadValues):
    """Fields of a WearLoad."""

    stamp: float  # [s] simulation time at the end of the block


# ======================================================================================
# Field extraction (duck-typed: works on mcap_ros2 decoded messages and rclpy messages)
# ======================================================================================

# -- the dicts of msg_convert's *_from_msg that the recordings' reader does not share -------
class MeshWearMsgFields(MeshWearFields):
    """Fields of a MeshWear (:func:`mesh_wear_msg_fields`): the recordings' plus its key."""

    mesh: str  # "sun_planet" or "planet_ring"
    planet_index: int  # [1] planet 0..N-1, or -1 when all planets wear alike


class GearContacts(TypedDict):
    """Contacts seen by one tooth of each gear (WearState.*_contacts)."""

    sun: float  # [1]
    planet_sun_flank: float  # [1]
    planet_ring_flank: float  # [1]
    ring: float  # [1]


class WearStateFields(WearTotals):
    """Fields of a WearState (:func:`wear_state_fields`)."""

    block_index: int  # [1] wear block of this state; -1: the initial state
    contacts: GearContacts
    meshes: dict[MeshKey, MeshWearMsgFields]


class LyapunovEstimateFields(LyapunovFields):
    """Fields of a LyapunovEstimate (:func:`lyapunov_estimate_fields`): the recordings' plus the window."""

    window_samples: int  # [1] samples in the window
    embedding_dimension: int  # [1] (0 for tangent space)
    embedding_delay: float  # [s] (0 for tangent space)


class PoincareBatchFields(StateFields):
    """Fields of a PoincareBatch (:func:`wear_reducer.messages.fields.poincare_batch_arrays`): the S
    points' states plus the section."""

    period_index: np.ndarray  # [1] int64 index of each point, (S,)
    excitation_period: float  # [s] T_ex
    section_phase: float  # [rad]
    model_revision: int  # [1] revision of the model's parameters (0 in format 2)
    model_since_period: int  # [1] period index from which it holds


class ReaderProgressFields(TypedDict):
    """Fields of a ReaderProgress (:func:`wear_reducer.messages.convert.reader_progress_from_msg`)."""

    node: str  # the reader's fully qualified node name
    instance: int  # [1] random id of the reader process
    ready: bool
    received: dict[str, int]  # [1] messages taken per topic
    last_sequence: dict[str, int]  # [1] publication sequence number of the last one per topic (0: unknown)


def _arr(values: Any) -> np.ndarray:
    if values is None:
        return np.zeros(0)
    try:
        return np.asarray(values, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        return np.asarray(list(values), dtype=np.float64).ravel()


def stamp_seconds(stamp: Any) -> float:
    """Seconds of a builtin_interfaces/Time (any object with sec and nanosec)."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def _rows(msg: Any, name: str, n_s: int, n_c: int, allow_empty: bool = False) -> np.ndarray:
    a = _arr(getattr(msg, name))
    if allow_empty and a.size == 0:
        return np.zeros((0, n_c))
    if a.size != n_s * n_c:
        raise MessageLayoutError(f"{type(msg).__name__}.{name}: {a.size} values, expected num_samples * columns = "
                                 f"{n_s} * {n_c}")
    return a.reshape(n_s, n_c)


def _times(msg: Any, n_s: int) -> np.ndarray:
    t = _arr(msg.time)
    if t.size != n_s:
        raise MessageLayoutError(f"{type(msg).__name__}.time: {t.size} times, expected one per sample ({n_s})")
    return t


def state_fields(msg: Any) -> StateFields:
    """Arrays of a ReducerState: time (S,), mesh arrays (S, planets), shaft arrays (S, shafts)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    names = [str(s) for s in msg.shaft_names]
    return {
        "time": _times(msg, n_s),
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


def forces_fields(msg: Any) -> ForcesFields:
    """Arrays of a MeshForces: time (S,), forces (S, planets), stiffness (S, planets) or (0, planets)."""
    n_s, n_p = int(msg.num_samples), int(msg.num_planets)
    return {
        "time": _times(msg, n_s),
        "sun_planet_force": _rows(msg, "sun_planet_force", n_s, n_p),
        "planet_ring_force": _rows(msg, "planet_ring_force", n_s, n_p),
        "sun_planet_stiffness": _rows(msg, "sun_planet_stiffness", n_s, n_p, True),
        "planet_ring_stiffness": _rows(msg, "planet_ring_stiffness", n_s, n_p, True),
        "stamp": stamp_seconds(msg.header.stamp),
    }


WEAR_FLOATS = ("driver_wear_mean", "driver_wear_max", "driven_wear_mean", "driven_wear_max",
               "gap_mean", "mean_stiffness", "backlash", "coast_driver_wear_mean", "coast_driver_wear_max",
               "coast_driven_wear_mean", "coast_driven_wear_max")


#: MeshWear's per-flank fields: series -> (mean, harmonic amplitudes, harmonic phases)
FLANK_SERIES_FIELDS = {
    "coast_stiffness": ("coast_mean_stiffness", "coast_stiffness_harmonic_amplitude", "coast_stiffness_harmonic_phase"),
    "drive_error": ("drive_error_mean", "drive_error_harmonic_amplitude", "drive_error_harmonic_phase"),
    "coast_error": ("coast_error_mean", "coast_error_harmonic_amplitude", "coast_error_harmonic_phase"),
}


def flank_fields(w: Any) -> dict[str, tuple[float, np.ndarray, np.ndarray]] | None:
    """The per-flank series of a MeshWear (an rclpy or a decoded message), None when it has
    none (a recording older than the fields, or a NaN mean: not computed)."""
    out = {}
    for name, (m, a, p) in FLANK_SERIES_FIELDS.items():
        mean = float(getattr(w, m, float("nan")))
        if not np.isfinite(mean):
            return None
        amp, ph = _arr(getattr(w, a)), _arr(getattr(w, p))
        if amp.size != ph.size:
            raise ValueError(f"{a} and {p} differ in length")
        out[name] = (mean, amp, ph)
    return out


def mesh_wear_values(w: Any) -> MeshWearFields:
    """One MeshWear: the wear floats (NaN where a recording is older than a field), the
    stiffness harmonics and the per-flank series."""
    d = cast(MeshWearFields, {k: float(getattr(w, k, float("nan"))) for k in WEAR_FLOATS})
    d["harmonic_amplitude"] = _arr(w.stiffness_harmonic_amplitude)
    d["harmonic_phase"] = _arr(w.stiffness_harmonic_phase)
    if d["harmonic_amplitude"].size != d["harmonic_phase"].size:
        raise MessageLayoutError("MeshWear.stiffness_harmonic_amplitude and stiffness_harmonic_phase differ in length")
    d["flanks"] = flank_fields(w)
    return d


def mesh_wear_msg_fields(w: Any) -> MeshWearMsgFields:
    """:func:`mesh_wear_values` with its mesh and planet index, every layout error a
    MessageLayoutError (what the live readers count as undecodable)."""
    try:
        d = cast(MeshWearMsgFields, mesh_wear_values(w))
    except MessageLayoutError:
        raise
    except ValueError as exc:
        raise MessageLayoutError(f"MeshWear: {exc}") from exc
    d["mesh"] = str(w.mesh)
    d["planet_index"] = int(w.planet_index)
    return d


def _wear_totals(msg: Any) -> WearTotals:
    return {"stamp": stamp_seconds(msg.header.stamp), "mesh_cycles": float(msg.mesh_cycles),
            "wear_acceleration": float(msg.wear_acceleration)}


def wear_fields(msg: Any) -> WearFields:
    """A WearState as the recordings' readers take it: stamp, mesh_cycles, wear_acceleration,
    meshes {(mesh, planet_index): mesh_wear_values}."""
    meshes = {(str(w.mesh), int(w.planet_index)): mesh_wear_values(w) for w in msg.meshes}
    return {**_wear_totals(msg), "meshes": meshes}


def wear_state_fields(msg: Any) -> WearStateFields:
    """A WearState as sim_node and the twin's monitor take it live: the totals, the block index
    (-1: the initial state, or a recording older than it), the contacts per tooth and
    meshes {(mesh, planet_index): mesh_wear_msg_fields}."""
    meshes: dict[MeshKey, MeshWearMsgFields] = {}
    for w in msg.meshes:
        d = mesh_wear_msg_fields(w)
        meshes[(d["mesh"], d["planet_index"])] = d
    return {**_wear_totals(msg), "block_index": int(getattr(msg, "block_index", -1)),
            "contacts": {"sun": msg.sun_contacts, "planet_sun_flank": msg.planet_sun_flank_contacts,
                         "planet_ring_flank": msg.planet_ring_flank_contacts, "ring": msg.ring_contacts},
            "meshes": meshes}


def lyapunov_fields(msg: Any) -> LyapunovFields:
    return {"stamp": stamp_seconds(msg.header.stamp), "value": float(msg.value), "units": str(msg.units),
            "method": str(msg.method), "signal": str(msg.signal), "fit_quality": float(msg.fit_quality),
            "window_duration": float(msg.window_duration),
            "motion_class": MOTION_NAMES.get(int(msg.motion_class), "unknown"), "period": int(msg.period),
            **verdict_fields(msg)}


def lyapunov_estimate_fields(msg: Any) -> LyapunovEstimateFields:
    """:func:`lyapunov_fields` plus the window's samples and embedding: what the twin's monitor
    reads live (the recordings' reader needs only the former)."""
    return {**lyapunov_fields(msg), "window_samples": int(msg.window_samples),
            "embedding_dimension": int(msg.embedding_dimension), "embedding_delay": float(msg.embedding_delay)}


def class_name(e: Mapping[str, Any]) -> str:
    """A decoded estimate's class as the figures and the report name it: "period-n" for a
    periodic one with a known period, else its motion class."""
    return f"period-{e['period']}" if e["motion_class"] == "periodic" and e["period"] else e["motion_class"]


def verdict_fields(msg: Any) -> VerdictFields:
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


def poincare_fields(msg: Any) -> PoincareFields:
    d = state_fields(msg.state)
    return {**d, "stamp": stamp_seconds(msg.header.stamp), "period_index": int(msg.period_index),
            "excitation_period": float(msg.excitation_period), "section_phase": float(msg.section_phase)}


def poincare_batch_arrays(msg: Any) -> PoincareBatchFields:
    """state_fields of the points plus "period_index" (S,) and the section data (the live reader)."""
    d = state_fields(msg.states)
    n = d["time"].size
    return {**d, "period_index": int(msg.first_period_index) + int(msg.period_stride) * np.arange(n, dtype=np.int64),
            "excitation_period": float(msg.excitation_period), "section_phase": float(msg.section_phase),
            "stamp": stamp_seconds(msg.header.stamp),
            "model_revision": int(getattr(msg, "model_revision", 0)),  # format 2 lacks them
            "model_since_period": int(getattr(msg, "model_since_period", 0))}


def poincare_batch_fields(msg: Any) -> list[PoincareFields]:
    """The points of a PoincareBatch as poincare_fields dicts (one per point, one sample each)."""
    d = state_fields(msg.states)
    n = d["time"].size
    first, stride = int(msg.first_period_index), int(msg.period_stride)
    items: dict[str, Any] = cast("dict[str, Any]", d)  # the same dict, its values by key
    out: list[PoincareFields] = []
    for i in range(n):
        p = cast(PoincareFields,
                 {k: (v[i:i + 1] if hasattr(v, "shape") and v.shape[:1] == (n,) else v) for k, v in items.items()})
        p["stamp"] = float(d["time"][i])
        p["period_index"] = first + stride * i
        p["excitation_period"] = float(msg.excitation_period)
        p["section_phase"] = float(msg.section_phase)
        out.append(p)
    return out


def flank_loads_of(msg: Any) -> dict[str, np.ndarray] | None:
    """A WearLoad's per-phase flank loads {mesh: (2, n) [N]}, None when it has none (empty
    fields, or a recording older than them)."""
    out = {}
    for mesh in ("sun_planet", "planet_ring"):
        d = _arr(getattr(msg, f"{mesh}_drive_load", ()))
        c = _arr(getattr(msg, f"{mesh}_coast_load", ()))
        if d.size != c.size:
            raise MessageLayoutError(f"WearLoad.{mesh}_drive_load and {mesh}_coast_load differ in length")
        if d.size == 0:
            return None
        out[mesh] = np.vstack([d, c])
    return out


def wear_load_fields(msg: Any) -> WearLoadFields:
    return {"stamp": stamp_seconds(msg.header.stamp), "block_index": int(msg.block_index),
            "start_time": float(msg.start_time), "end_time": float(msg.end_time),
            "mesh_cycles": float(msg.mesh_cycles), "mean_sun_planet_force": float(msg.mean_sun_planet_force),
            "mean_planet_ring_force": float(msg.mean_planet_ring_force), "flank_loads": flank_loads_of(msg)}


def tvms_curve(mean: float, amplitude: npt.ArrayLike, phase: npt.ArrayLike, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(tau, k) of k(tau) = mean + sum_u a_u cos(2 pi u tau + phi_u), tau in [0, 1) of a mesh
    cycle from the pitch-point passage (``sim_core.mesh.stiffness.MeshStiffness.harmonics``)."""
    tau = np.arange(n) / n
    return tau, cosine_series(mean, amplitude, phase, tau)


def operating_point_fields(msg: Any) -> dict[str, Any]:
    """An OperatingPoint: stamp [s], motor_speed [rad/s], motor_torque [N m], speed_demand [m/s],
    last (no samples follow).  As recorded: the live input checks the values on top
    (wear_reducer.messages.convert.operating_point_from_msg)."""
    return {"stamp": stamp_seconds(msg.header.stamp), "motor_speed": float(msg.motor_speed),
            "motor_torque": float(msg.motor_torque), "speed_demand": float(msg.speed_demand),
            "last": bool(getattr(msg, "last", False))}


def wear_estimate_fields(msg: Any) -> dict[str, Any]:
    """A WearEstimate (wear_observer_node): stamp and window_start [s], observable, reason,
    backlash_sum and its interval low/high [m], level, reversals, mean_flank_wear [m]."""
    return {"stamp": stamp_seconds(msg.header.stamp), "window_start": float(msg.window_start),
            "observable": bool(msg.observable), "reason": str(msg.reason), "backlash_sum": float(msg.backlash_sum),
            "low": float(msg.backlash_sum_low), "high": float(msg.backlash_sum_high), "level": float(msg.level),
            "reversals": int(msg.reversals), "mean_flank_wear": float(msg.mean_flank_wear),
            # (recordings before the load-sharing check: unknown)
            "load_sharing": str(getattr(msg, "load_sharing", "unknown")), "advice": str(getattr(msg, "advice", ""))}


def condition_fields(msg: Any) -> dict[str, Any]:
    """A ConditionIndicators (condition_node): stamp and window_start [s], signal, units,
    revolutions and the indicators by name."""
    return {"stamp": stamp_seconds(msg.header.stamp), "window_start": float(msg.window_start),
            "signal": str(msg.signal), "units": str(msg.units), "revolutions": int(msg.revolutions),
            "mesh_amplitude": float(msg.mesh_amplitude),
            **{k: float(getattr(msg, k)) for k in CONDITION_INDICATORS}}
