"""The writer of every twin message (numpy arrays -> the wire layout of wear_reducer_interfaces),
the live input's check of an OperatingPoint on top of its reader, and the reader of
ReaderProgress (a control message no recording reader needs).  Every other message has one
reader, live and in replay alike: wear_reducer.messages.fields (and messages.sensors).

Layout on the wire (see the .msg files): per-mesh arrays row-major [sample][planet],
per-shaft arrays row-major [sample][shaft], SI units.  Here the arrays are 2-D numpy
float64 arrays shaped (num_samples, num_planets) / (num_samples, num_shafts); a single
sample may be given as a 1-D array of length num_planets.  Float arrays are moved
through ``array.array('d')`` (the generated setters' fast path); the readers of
messages.fields return numpy arrays that may share memory with the message (callers read
them and copy what they keep; nothing writes into a received message).

Every reader checks the array lengths against the counts in the message and raises
:class:`wear_reducer.messages.fields.MessageLayoutError` naming the field when they disagree.
"""

from __future__ import annotations

import array
import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time

from wear_reducer.messages.fields import (
    FLANK_SERIES_FIELDS,
    MOTION_NAMES,
    WEAR_FLOATS,
    MessageLayoutError,
    ReaderProgressFields,
    operating_point_fields,
)
from wear_reducer_interfaces.msg import (
    LyapunovEstimate,
    MeshForces,
    MeshWear,
    OperatingPoint,
    PoincareBatch,
    PoincareSample,
    ReaderProgress,
    ReducerState,
    WearLoad,
    WearState,
)

__all__ = [
    "stamp_from_seconds",
    "reducer_state_to_msg",
    "mesh_forces_to_msg",
    "mesh_wear_to_msg",
    "wear_state_to_msg",
    "lyapunov_to_msg",
    "poincare_to_msg",
    "poincare_batch_to_msg",
    "wear_load_to_msg",
    "operating_point_to_msg",
    "operating_point_from_msg",
    "reader_progress_to_msg",
    "reader_progress_from_msg",
    "MOTION_CLASSES",
]

MOTION_CLASSES = {
    "unknown": LyapunovEstimate.MOTION_UNKNOWN,
    "periodic": LyapunovEstimate.MOTION_PERIODIC,
    "quasi_periodic": LyapunovEstimate.MOTION_QUASI_PERIODIC,
    "chaotic": LyapunovEstimate.MOTION_CHAOTIC,
    "diverged": LyapunovEstimate.MOTION_DIVERGED,
    "transient": LyapunovEstimate.MOTION_TRANSIENT,
}
_MOTION_NAMES = {v: k for k, v in MOTION_CLASSES.items()}
assert _MOTION_NAMES == MOTION_NAMES, "recording.fields.MOTION_NAMES must list LyapunovEstimate.MOTION_*"

_NS = 1_000_000_000


# -- time ------------------------------------------------------------------------------
def stamp_from_seconds(t: float) -> Time:
    """builtin_interfaces/Time of a simulation time t [s] >= 0 (rounded to the nearest ns)."""
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise ValueError(f"t = {t!r} is invalid: allowed a finite time in [0, inf) s")
    ns = int(round(t * _NS))
    return Time(sec=ns // _NS, nanosec=ns % _NS)


# -- helpers ---------------------------------------------------------------------------
def to_float64_field(values: npt.ArrayLike) -> array.array:
    a = np.ascontiguousarray(values, dtype=np.float64).ravel()
    out = array.array("d")
    out.frombytes(a.tobytes())
    return out


def from_float64_field(values: Any) -> np.ndarray:
    return np.frombuffer(values, dtype=np.float64).copy() if len(values) else np.zeros(0)


def _as_2d(name: str, values: Any, n_samples: int | None, n_cols: int | None) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise MessageLayoutError(f"{name}: expected an array shaped (samples, columns) or (columns,), "
                                 f"got shape {np.shape(values)}")
    if n_samples is not None and a.shape[0] != n_samples:
        raise MessageLayoutError(f"{name}: {a.shape[0]} samples, expected {n_samples}")
    if n_cols is not None and a.shape[1] != n_cols:
        raise MessageLayoutError(f"{name}: {a.shape[1]} columns, expected {n_cols}")
    return a


def _times(name: str, time: npt.ArrayLike, n_samples: int) -> np.ndarray:
    t = np.atleast_1d(np.asarray(time, dtype=np.float64))
    if t.ndim != 1 or t.size != n_samples:
        raise MessageLayoutError(f"{name}: {t.size} times, expected one per sample ({n_samples})")
    return t


# -- ReducerState ----------------------------------------------------------------------
def reducer_state_to_msg(
    time: npt.ArrayLike,
    sun_planet_displacement: npt.ArrayLike,
    sun_planet_velocity: npt.ArrayLike,
    planet_ring_displacement: npt.ArrayLike,
    planet_ring_velocity: npt.ArrayLike,
    shaft_displacement: npt.ArrayLike | None = None,
    shaft_velocity: npt.ArrayLike | None = None,
    shaft_names: Sequence[str] = (),
    motor_speed: float = 0.0,
    mesh_frequency: float = 0.0,
    frame_id: str = "",
) -> ReducerState:
    """ReducerState from arrays [m, m/s, rad, rad/s] shaped (samples, planets) / (samples, shafts).

    The header is stamped with the simulation time of the last sample.
    """
    sp = _as_2d("sun_planet_displacement", sun_planet_displacement, None, None)
    n_s, n_p = sp.shape
    spv = _as_2d("sun_planet_velocity", sun_planet_velocity, n_s, n_p)
    pr = _as_2d("planet_ring_displacement", planet_ring_displacement, n_s, n_p)
    prv = _as_2d("planet_ring_velocity", planet_ring_velocity, n_s, n_p)
    t = _times("time", time, n_s)
    names = list(shaft_names)
    n_sh = len(names)
    if n_sh:
        sd = _as_2d("shaft_displacement", shaft_displacement, n_s, n_sh)
        sv = _as_2d("shaft_velocity", shaft_velocity, n_s, n_sh)
    elif shaft_displacement is not None or shaft_velocity is not None:
        raise MessageLayoutError("shaft_names: required when shaft_displacement/shaft_velocity are given")
    else:
        sd = sv = np.zeros((n_s, 0))
    m = ReducerState()
    m.header.stamp = stamp_from_seconds(t[-1])
    m.header.frame_id = frame_id
    m.num_planets, m.num_samples = n_p, n_s
    m.time = to_float64_field(t)
    m.sun_planet_displacement = to_float64_field(sp)
    m.sun_planet_velocity = to_float64_field(spv)
    m.planet_ring_displacement = to_float64_field(pr)
    m.planet_ring_velocity = to_float64_field(prv)
    m.shaft_names = names
    m.shaft_displacement = to_float64_field(sd)
    m.shaft_velocity = to_float64_field(sv)
    m.motor_speed = float(motor_speed)
    m.mesh_frequency = float(mesh_frequency)
    return m


# -- MeshForces ------------------------------------------------------------------------
def mesh_forces_to_msg(time: npt.ArrayLike, sun_planet_force: npt.ArrayLike, planet_ring_force: npt.ArrayLike,
                       sun_planet_stiffness: npt.ArrayLike | None = None,
                       planet_ring_stiffness: npt.ArrayLike | None = None, frame_id: str = "") -> MeshForces:
    """MeshForces from forces [N] (and optionally stiffness [N/m]) shaped (samples, planets)."""
    sp = _as_2d("sun_planet_force", sun_planet_force, None, None)
    n_s, n_p = sp.shape
    pr = _as_2d("planet_ring_force", planet_ring_force, n_s, n_p)
    t = _times("time", time, n_s)
    m = MeshForces()
    m.header.stamp = stamp_from_seconds(t[-1])
    m.header.frame_id = frame_id
    m.num_planets, m.num_samples = n_p, n_s
    m.time = to_float64_field(t)
    m.sun_planet_force = to_float64_field(sp)
    m.planet_ring_force = to_float64_field(pr)
    if (sun_planet_stiffness is None) != (planet_ring_stiffness is None):
        raise MessageLayoutError("sun_planet_stiffness, planet_ring_stiffness: give both or neither")
    if sun_planet_stiffness is not None:
        m.sun_planet_stiffness = to_float64_field(_as_2d("sun_planet_stiffness", sun_planet_stiffness, n_s, n_p))
        m.planet_ring_stiffness = to_float64_field(_as_2d("planet_ring_stiffness", planet_ring_stiffness, n_s, n_p))
    return m


# -- WearState -------------------------------------------------------------------------
_MESH_WEAR_FLOATS = WEAR_FLOATS
_MESHES = (MeshWear.MESH_SUN_PLANET, MeshWear.MESH_PLANET_RING)


def mesh_wear_to_msg(mesh: str, *, planet_index: int = -1, harmonic_amplitude: npt.ArrayLike = (),
                     harmonic_phase: npt.ArrayLike = (), flanks: Mapping[str, Any] | None = None,
                     **values: float) -> MeshWear:
    """MeshWear of one mesh ("sun_planet" or "planet_ring"); ``values`` are the float fields
    (driver_wear_mean, ... [m], mean_stiffness [N/m], backlash [m]); missing ones are NaN.
    ``flanks``: the per-flank series {name: (mean, amplitudes, phases)} of
    recording.fields.FLANK_SERIES_FIELDS (sim_core.dynamics.coupling.FlankSeries._asdict()), or None
    (NaN means, empty harmonics)."""
    if mesh not in _MESHES:
        raise ValueError(f"mesh = {mesh!r} is invalid: allowed {' or '.join(map(repr, _MESHES))}")
    unknown = set(values) - set(_MESH_WEAR_FLOATS)
    if unknown:
        raise ValueError(f"unknown MeshWear field(s) {sorted(unknown)}: allowed {list(_MESH_WEAR_FLOATS)}")
    amp = np.atleast_1d(np.asarray(harmonic_amplitude, dtype=np.float64))
    ph = np.atleast_1d(np.asarray(harmonic_phase, dtype=np.float64))
    if amp.shape != ph.shape:
        raise MessageLayoutError(f"harmonic_amplitude ({amp.size}) and harmonic_phase ({ph.size}) differ in length")
    w = MeshWear()
    w.mesh = mesh
    w.planet_index = int(planet_index)
    for k in _MESH_WEAR_FLOATS:
        setattr(w, k, float(values.get(k, math.nan)))
    w.stiffness_harmonic_amplitude = to_float64_field(amp)
    w.stiffness_harmonic_phase = to_float64_field(ph)
    for name, (m, a, p) in FLANK_SERIES_FIELDS.items():
        mean, fa, fp = flanks[name] if flanks is not None else (math.nan, (), ())
        fa, fp = np.atleast_1d(np.asarray(fa, dtype=np.float64)), np.atleast_1d(np.asarray(fp, dtype=np.float64))
        if fa.shape != fp.shape:
            raise MessageLayoutError(f"flanks[{name!r}]: amplitudes ({fa.size}) and phases ({fp.size}) differ in length")
        setattr(w, m, float(mean))
        setattr(w, a, to_float64_field(fa))
        setattr(w, p, to_float64_field(fp))
    return w


def wear_state_to_msg(sim_time: float, mesh_cycles: float, meshes: Iterable[MeshWear | Mapping[str, Any]],
                      wear_acceleration: float = 1.0, contacts: Mapping[str, float] | None = None,
                      frame_id: str = "", block_index: int = -1) -> WearState:
    """WearState at simulation time ``sim_time`` [s].

    meshes: MeshWear messages or dicts of :func:`mesh_wear_to_msg` keyword arguments
    (with "mesh").  contacts: contacts per tooth of each gear, keys as
    ``sim_core.mesh.params.PlanetarySet.contacts_per_mesh_cycle`` ("sun", "planet_sun_flank",
    "planet_ring_flank", "ring") times the mesh cycles; missing ones are NaN.
    """
    m = WearState()
    m.header.stamp = stamp_from_seconds(sim_time)
    m.header.frame_id = frame_id
    m.block_index = int(block_index)
    m.mesh_cycles = float(mesh_cycles)
    m.wear_acceleration = float(wear_acceleration)
    c = dict(contacts or {})
    unknown = set(c) - {"sun", "planet_sun_flank", "planet_ring_flank", "ring"}
    if unknown:
        raise ValueError(f"contacts: unknown gear(s) {sorted(unknown)}: allowed sun, planet_sun_flank, planet_ring_flank, ring")
    m.sun_contacts = float(c.get("sun", math.nan))
    m.planet_sun_flank_contacts = float(c.get("planet_sun_flank", math.nan))
    m.planet_ring_flank_contacts = float(c.get("planet_ring_flank", math.nan))
    m.ring_contacts = float(c.get("ring", math.nan))
    out = []
    for x in meshes:
        if isinstance(x, MeshWear):
            out.append(x)
        else:
            d = dict(x)
            out.append(mesh_wear_to_msg(d.pop("mesh"), **d))
    m.meshes = out
    return m


# -- LyapunovEstimate ------------------------------------------------------------------
def lyapunov_to_msg(sim_time: float, value: float, *, motion_class: str = "unknown", method: str = "rosenstein",
                    units: str = "1/s", window_duration: float = 0.0, window_samples: int = 0,
                    signal: str = "", embedding_dimension: int = 0, embedding_delay: float = 0.0,
                    fit_quality: float = math.nan, period: int = 0, frame_id: str = "",
                    value_low: float = math.nan, value_high: float = math.nan, second_value: float = math.nan,
                    estimators_agree: bool = False, window_motion_class: str | None = None, verdict: str = "",
                    reason: str = "", zero_one_k: float = math.nan, poincare_spread: float = math.nan,
                    contraction_per_period: float = math.nan, poincare_points: int = 0) -> LyapunovEstimate:
    """LyapunovEstimate; value, value_low, value_high and second_value in ``units`` ("1/s" or
    "1/T_ex"), window in s; ``window_motion_class`` defaults to ``motion_class``; the rest is
    the evidence of sim_core.analysis.verdict.MotionVerdict."""
    if motion_class not in MOTION_CLASSES:
        raise ValueError(f"motion_class = {motion_class!r} is invalid: allowed {sorted(MOTION_CLASSES)}")
    methods = (LyapunovEstimate.METHOD_ROSENSTEIN, LyapunovEstimate.METHOD_TANGENT_SPACE,
               LyapunovEstimate.METHOD_ROSENSTEIN_KANTZ)
    if method not in methods:
        raise ValueError(f"method = {method!r} is invalid: allowed {methods}")
    unit_set = (LyapunovEstimate.UNITS_PER_SECOND, LyapunovEstimate.UNITS_PER_PERIOD)
    if units not in unit_set:
        raise ValueError(f"units = {units!r} is invalid: allowed {unit_set}")
    m = LyapunovEstimate()
    m.header.stamp = stamp_from_seconds(sim_time)
    m.header.frame_id = frame_id
    m.value = float(value)
    m.units = units
    m.window_duration = float(window_duration)
    m.window_samples = int(window_samples)
    m.method = method
    m.signal = signal
    m.embedding_dimension = int(embedding_dimension)
    m.embedding_delay = float(embedding_delay)
    m.fit_quality = float(fit_quality)
    m.motion_class = MOTION_CLASSES[motion_class]
    m.period = int(period)
    wmc = motion_class if window_motion_class is None else window_motion_class
    if wmc not in MOTION_CLASSES:
        raise ValueError(f"window_motion_class = {wmc!r} is invalid: allowed {sorted(MOTION_CLASSES)}")
    m.window_motion_class = MOTION_CLASSES[wmc]
    m.value_low, m.value_high, m.second_value = float(value_low), float(value_high), float(second_value)
    m.estimators_agree = bool(estimators_agree)
    m.verdict, m.reason = str(verdict), str(reason)
    m.zero_one_k, m.poincare_spread = float(zero_one_k), float(poincare_spread)
    m.contraction_per_period = float(contraction_per_period)
    m.poincare_points = int(poincare_points)
    return m


# -- PoincareSample --------------------------------------------------------------------
def poincare_to_msg(sim_time: float, period_index: int, excitation_period: float, section_phase: float,
                    sun_planet_displacement: npt.ArrayLike, sun_planet_velocity: npt.ArrayLike,
                    planet_ring_displacement: npt.ArrayLike, planet_ring_velocity: npt.ArrayLike,
                    shaft_displacement: npt.ArrayLike | None = None, shaft_velocity: npt.ArrayLike | None = None,
                    shaft_names: Sequence[str] = (),
                    motor_speed: float = 0.0, mesh_frequency: float = 0.0, frame_id: str = "") -> PoincareSample:
    """PoincareSample at the crossing time ``sim_time`` [s]; arrays are one sample (planets,)."""
    m = PoincareSample()
    m.header.stamp = stamp_from_seconds(sim_time)
    m.header.frame_id = frame_id
    m.period_index = int(period_index)
    m.excitation_period = float(excitation_period)
    m.section_phase = float(section_phase)
    m.state = reducer_state_to_msg(
        [sim_time], sun_planet_displacement, sun_planet_velocity, planet_ring_displacement, planet_ring_velocity,
        shaft_displacement, shaft_velocity, shaft_names, motor_speed, mesh_frequency, frame_id)
    if m.state.num_samples != 1:
        raise MessageLayoutError("PoincareSample.state: one sample expected")
    return m


# -- PoincareBatch (one message per integration chunk) ---------------------------------
def poincare_batch_to_msg(samples: Any, first_period_index: int, period_stride: int, excitation_period: float,
                          section_phase: float, shaft_names: Sequence[str], motor_speed: float,
                          mesh_frequency: float, frame_id: str = "", model_revision: int = 0,
                          model_since_period: int = 0) -> PoincareBatch:
    """PoincareBatch of the crossings in ``samples`` (a ``sim_core.dynamics.stream.StateSamples``
    with at least one point): the header is stamped with the last crossing's time;
    ``model_revision`` holds since period ``model_since_period``."""
    m = PoincareBatch()
    m.states = reducer_state_to_msg(samples.t_s, samples.sun_planet_m, samples.sun_planet_m_s,
                                    samples.planet_ring_m, samples.planet_ring_m_s, samples.shaft_rad,
                                    samples.shaft_rad_s, shaft_names, motor_speed, mesh_frequency, frame_id)
    m.header = m.states.header
    m.first_period_index = int(first_period_index)
    m.period_stride = int(period_stride)
    m.excitation_period = float(excitation_period)
    m.section_phase = float(section_phase)
    m.model_revision = int(model_revision)
    m.model_since_period = int(model_since_period)
    return m


# -- WearLoad --------------------------------------------------------------------------
def wear_load_to_msg(block_index: int, start_time: float, end_time: float, mesh_cycles: float,
                     mean_sun_planet_force: float, mean_planet_ring_force: float, frame_id: str = "",
                     flank_loads: Mapping[str, npt.ArrayLike] | None = None) -> WearLoad:
    """WearLoad of block ``block_index`` spanning [start_time, end_time] s; forces in N;
    ``flank_loads``: {"sun_planet": (2, n), "planet_ring": (2, n)} mean drive (row 0) and
    coast (row 1) load per mesh-phase bin [N], or None (empty fields)."""
    m = WearLoad()
    for mesh in ("sun_planet", "planet_ring"):
        a = np.zeros((2, 0)) if flank_loads is None else np.asarray(flank_loads[mesh], dtype=np.float64)
        if a.ndim != 2 or a.shape[0] != 2:
            raise MessageLayoutError(f"flank_loads[{mesh!r}] {a.shape} is invalid: allowed (2, n_bins)")
        setattr(m, f"{mesh}_drive_load", to_float64_field(a[0]))
        setattr(m, f"{mesh}_coast_load", to_float64_field(a[1]))
    m.header.stamp = stamp_from_seconds(end_time)
    m.header.frame_id = frame_id
    m.block_index = int(block_index)
    m.start_time, m.end_time = float(start_time), float(end_time)
    m.mesh_cycles = float(mesh_cycles)
    m.mean_sun_planet_force = float(mean_sun_planet_force)
    m.mean_planet_ring_force = float(mean_planet_ring_force)
    return m


# -- OperatingPoint --------------------------------------------------------------------
def operating_point_to_msg(sim_time: float, motor_speed_rad_s: float, motor_torque_nm: float,
                           speed_demand_m_s: float = math.nan, last: bool = False, frame_id: str = "") -> OperatingPoint:
    """OperatingPoint sample at simulation time ``sim_time`` [s]: motor speed [rad/s] (>= 0,
    finite), motor torque [N m] (finite), the driver's speed demand [m/s] or NaN; ``last``:
    no samples follow."""
    if not (math.isfinite(motor_speed_rad_s) and motor_speed_rad_s >= 0):
        raise ValueError(f"motor_speed_rad_s = {motor_speed_rad_s!r} is invalid: allowed a finite speed >= 0 rad/s")
    if not math.isfinite(motor_torque_nm):
        raise ValueError(f"motor_torque_nm = {motor_torque_nm!r} is invalid: allowed a finite torque [N m]")
    m = OperatingPoint()
    m.header.stamp = stamp_from_seconds(sim_time)
    m.header.frame_id = frame_id
    m.motor_speed = float(motor_speed_rad_s)
    m.motor_torque = float(motor_torque_nm)
    m.speed_demand = float(speed_demand_m_s)
    m.last = bool(last)
    return m


def operating_point_from_msg(msg: OperatingPoint) -> dict[str, Any]:
    """{"stamp" [s], "motor_speed" [rad/s], "motor_torque" [N m], "speed_demand" [m/s], "last"};
    MessageLayoutError for a negative or non-finite speed or a non-finite torque."""
    d = operating_point_fields(msg)
    w, tq = d["motor_speed"], d["motor_torque"]
    if not (math.isfinite(w) and w >= 0):
        raise MessageLayoutError(f"OperatingPoint.motor_speed = {w!r} is invalid: allowed a finite speed >= 0 rad/s")
    if not math.isfinite(tq):
        raise MessageLayoutError(f"OperatingPoint.motor_torque = {tq!r} is invalid: allowed a finite torque")
    return d


# -- ReaderProgress --------------------------------------------------------------------
def reader_progress_to_msg(node: str, instance: int, ready: bool, received: Mapping[str, int],
                           wall_time_ns: int, last_sequence: Mapping[str, int] | None = None) -> ReaderProgress:
    m = ReaderProgress()
    m.header.stamp = Time(sec=wall_time_ns // _NS, nanosec=wall_time_ns % _NS)
    m.node = str(node)
    m.instance = int(instance)
    m.ready = bool(ready)
    m.topics = list(received)
    m.received = [int(v) for v in received.values()]
    seq = last_sequence or {}
    m.last_sequence = [int(seq.get(t, 0)) for t in received]
    return m


def reader_progress_from_msg(msg: ReaderProgress) -> ReaderProgressFields:
    if len(msg.topics) != len(msg.received):
        raise MessageLayoutError(f"ReaderProgress.received: {len(msg.received)} counts for {len(msg.topics)} topics")
    seq = list(msg.last_sequence) or [0] * len(msg.topics)
    if len(seq) != len(msg.topics):
        raise MessageLayoutError(f"ReaderProgress.last_sequence: {len(seq)} values for {len(msg.topics)} topics")
    return {"node": str(msg.node), "instance": int(msg.instance), "ready": bool(msg.ready),
            "received": dict(zip(list(msg.topics), (int(v) for v in msg.received))),
            "last_sequence": dict(zip(list(msg.topics), (int(v) for v in seq)))}
