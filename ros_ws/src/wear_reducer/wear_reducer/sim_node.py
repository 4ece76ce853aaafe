"""sim_node: the reducer dynamics (sim_core's streaming RK4 Stepper) on ROS 2 topics.

    sim_node [--ros-args -p omega_m:=0.3731 -p publish_rate_hz:=20000.0 ...]

Simulation time is the only clock of what it computes.  An integration thread advances
:meth:`sim_core.dynamics.stepper.Stepper.advance_periods` in chunks of ``chunk_periods`` whole
excitation periods (cut at wear-block boundaries and at ``duration_s``) and publishes per
chunk:

* ``/reducer/state`` (ReducerState) and ``/reducer/mesh_forces`` (MeshForces): samples
  every ``decimation`` RK4 steps of the run, decimation = round(step rate /
  ``publish_rate_hz``) but at least ``min_samples_per_period`` samples per excitation period
  (sim_core.dynamics.stream.publish_decimation), at most ``samples_per_message`` per message;
* ``/reducer/poincare`` (PoincareBatch): the state at phase 0 of every
  ``poincare_every``-th period of the chunk, one message;
* ``/clock`` (simulation time, reliable), after the chunk's data;
* at the end of each wear block (``wear_block_periods`` periods) ``/reducer/wear_load``
  (WearLoad): the block's mean mesh loads over every RK4 step.  wear_node answers with the
  WearState of that block, which is applied at the start of block b + 1 +
  ``wear_lag_blocks``; the node does not integrate past that point until it has it (a
  handshake, so the wear history is the same at any speed).  The first chunk waits for the
  wear node's starting state (its WearState of block -1, or the newest of a node already
  running) and runs on it: a held worn state (wear_node ``initial_cycles`` =
  ``max_cycles``) is the plant from t = 0, also at standstill, where no block ever ends.
* optionally ``/reducer/lyapunov_ground_truth``: the tangent-space (Benettin) MLE of
  sim_core from the state at every ``ground_truth_every_periods``-th period;
* ``/diagnostics`` every ``diagnostics_period_s`` of wall time (for people).

Start-up and back-pressure (:mod:`wear_reducer.flow`): nothing is integrated before every
node named in ``wait_for`` reports ready and this node's publishers are matched to it; the
node never runs more than ``max_in_flight`` messages per topic ahead of any of them.  At
``duration_s`` it waits (at most ``finish_timeout_s``) until they have taken everything,
then sets ``finished``.

Services (answered while the integration thread works; in a callback group of their own,
so that WearState and reader-progress messages keep arriving while an answer waits):

* ``~/pause`` (std_srvs/SetBool): sets the ``paused`` parameter (one state: either shows
  the other);
* ``~/reset`` (std_srvs/Trigger): back to the static equilibrium at the next chunk
  boundary; simulated time and the period count go on forward; ``reset_keeps_wear``
  says whether the model keeps its wear;
* ``~/step`` (wear_reducer_interfaces/Step): only while paused, integrates exactly
  ``periods`` excitation periods (published as in a run, wear handshake included) and
  answers with the time, the period index and the state at the end.

A managed (lifecycle) node (:mod:`wear_reducer.managed`): configure builds the model,
activate starts or resumes the integration, deactivate holds it at a chunk boundary (as
paused); ``autostart`` (default true) does configure and activate at start.

Parameter changes are applied at the next chunk boundary.  On
:class:`sim_core.dynamics.divergence.DivergenceError` the node publishes an ERROR diagnostic,
publishes nothing of the diverging chunk and stops integrating (it keeps answering).
"""

from __future__ import annotations

import math
import threading
import time
from types import SimpleNamespace
from typing import Any

import numpy as np

from sim_core.dynamics.stepper import model_change
from sim_core.dynamics.stream import publish_decimation
from sim_core.mesh.phase_load import FlankLoadBlock
from wear_reducer.gear_set import base_dynamics, deflection_limit_m, dynamics_from_wear_message, reducer_model
from wear_reducer.params import ParamError
from wear_reducer.runtime import run_node, wall_timer
from wear_reducer.seal import guard, sealed_publisher, sealed_subscription
from wear_reducer.sim_input import SimInput
from wear_reducer.sim_lifecycle import SimLifecycle
from wear_reducer.sim_reports import SimReports
from wear_reducer.sim_services import SimServices
from wear_reducer.topics import rel as topic_name

__all__ = ["SimNode", "PARAMS", "main", "base_dynamics", "dynamics_from_wear_message", "state_samples_now"]

NODE_NAME = "sim_node"

from wear_reducer.sim_params import PARAMS  # noqa: E402  (the node's parameter specs, re-exported)

T_STATE, T_FORCES, T_POINCARE = "/reducer/state", "/reducer/mesh_forces", "/reducer/poincare"
T_CLOCK, T_LOAD, T_TRUTH = "/clock", "/reducer/wear_load", "/reducer/lyapunov_ground_truth"
T_SENSORS, T_WEAR = "/reducer/sensors", "/reducer/wear_state"


def _operating_point(cfg: dict, dyn, speed_from: str):
    from sim_core.dynamics.params import OperatingPoint
    from sim_core.dynamics.scaling import omega_m_from_motor_speed

    if speed_from == "rpm" and cfg["motor_speed_rpm"] > 0:
        om = omega_m_from_motor_speed(dyn, cfg["motor_speed_rpm"] * math.pi / 30.0)
    else:
        om = cfg["omega_m"]
    return OperatingPoint(om, cfg["motor_torque_nm"], cfg["wheel_torque_nm"])


def state_samples_now(st, y=None):
    """The Stepper's state ``y`` (default its current one) at its current phase and time as
    one :class:`sim_core.dynamics.stream.StateSamples` sample, converted as the chunks are."""
    from sim_core.dynamics.stream import state_samples_si

    y = st.y if y is None else y
    S = st.series(np.asarray(y, dtype=float)[None, :], np.array([st.k], dtype=np.int64))
    N = st.dyn.pset.n_planets

    def planets(a):  # the symmetric model's planets move alike
        return np.repeat(a, N, axis=1) if a.shape[1] == 1 and N > 1 else np.ascontiguousarray(a)

    return state_samples_si(np.array([st.time_s]), planets(S.x_sp), planets(S.v_sp), planets(S.x_rp),
                            planets(S.v_rp), S.x_ms, S.v_ms, S.x_cw, S.v_cw, st.scales)


from wear_reducer.managed import AUTOSTART, ManagedNode  # noqa: E402  (the docstring and pure helpers above need no ROS)

PARAMS = (*PARAMS, AUTOSTART)


class SimNode(SimLifecycle, SimServices, SimReports, SimInput, ManagedNode):
    """The simulation node, a managed (lifecycle) node (:mod:`wear_reducer.managed`):
    configure builds the model, the publishers and the services; activate starts (or
    resumes) the integration; deactivate holds it at a chunk boundary (the state is kept:
    the same as paused); cleanup stops the integration thread.  ``overrides``: parameter
    values (over the defaults, under --ros-args); with ``autostart`` (the default) the
    constructor configures and activates."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw):
        super().__init__(node_name, PARAMS, overrides, self._apply, **kw)
        self.finished = threading.Event()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._chunk_lock = threading.Lock()  # held by the integration thread while it integrates and publishes
        self._active = threading.Event()
        self._wake = threading.Event()
        self._requests: list[tuple[str, int, Any]] = []  # (kind, periods, future) for the integration thread
        self._ended = False  # the integration thread has ended: no more requests
        self._thread: threading.Thread | None = None
        self.stepper: Any = None
        self.status = "unconfigured"
        self.waiting = ""
        self.error: str | None = None
        import sim_core.dynamics.models.equilibrium  # noqa: F401  (configure's compiled code, loaded at start in parallel
        import sim_core.integrate  # noqa: F401  with the twin's other processes: configure only builds)
        self.autostart()

    def _configure(self, cfg: dict) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock

        from sim_core.dynamics.params import IntegrationSettings
        from sim_core.dynamics.stepper import Stepper
        from sim_core.mesh.excitation import planetary_excitation
        from wear_reducer.flow import FlowGate
        from wear_reducer.topics import qos_profile
        from wear_reducer_interfaces.msg import LyapunovEstimate, MeshForces, PoincareBatch, ReducerState, WearLoad, WearState

        self._speed_from = "rpm" if cfg["motor_speed_rpm"] > 0 else "omega_m"
        self._cfg = cfg
        self._pending_cfg: dict | None = None
        self._wear_in: dict[int, dict] = {}  # WearState by block index, until applied
        self._wear_live: dict | None = None  # wear_block_periods = 0: the latest WearState
        self._wear: dict | None = None  # the wear state in the model
        self._wear_start: dict | None = None  # wear_block_periods > 0: the state to start from (newest block)
        self._wear_taken: dict | None = None  # the last WearState taken (wear_checks: wear only grows)
        self._started = False  # the start state has been applied
        self.model_revision = 0  # +1 at every change of the model's parameters (PoincareBatch)
        self._revision_model: tuple | None = None  # Stepper.model_snapshot when the revision began
        self.model_since_period = 0  # period index at which the current revision took effect
        try:
            base = base_dynamics(cfg)
            op = _operating_point(cfg, base, self._speed_from)
            self.settings = IntegrationSettings(steps_per_period=cfg["steps_per_period"],
                                                divergence_bound=cfg["divergence_bound"])
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        nh = max(base.sun_planet.n_harmonics, 1)
        healthy = planetary_excitation(base.pset, None, nh)
        self._healthy_means = {k: healthy[k].mean_n_per_m for k in ("sun_planet", "planet_ring")}
        stepper = Stepper(base, op, self.settings, model=reducer_model(cfg))
        self._deflection_limit_m = deflection_limit_m(cfg, base)
        if cfg["drive_line"] != "paper" and cfg["ground_truth_every_periods"]:
            raise ParamError("ground_truth_every_periods: the tangent-space ground truth is the paper model's; "
                             "allowed 0 with drive_line 'vehicle'")
        why = self._check_rate(cfg, stepper)
        if why:
            raise ParamError(why)
        self.stepper = stepper
        self._revision_model = stepper.model_snapshot
        self._set_rates()

        depth = max(1000, 4 * cfg["max_in_flight"])
        rel = qos_profile("reliable", depth)
        # the run's key seals what the node publishes and checks what it takes (wear_reducer.seal)
        self.seal, self.rejected = guard(self)
        self._module_m = base.pset.sun.module_m  # the set has one module (coaxial standard gears)

        # lifecycle publishers: they drop what is published while the node is not active, so the
        # integration holds before deactivation (_deactivate) and nothing is published then
        def pub(kind, name, qos):
            return sealed_publisher(self, self.create_lifecycle_publisher(kind, topic_name(name), qos), name)

        self.pub_clock = self.create_lifecycle_publisher(Clock, T_CLOCK, rel)
        self.pub_state = pub(ReducerState, T_STATE, rel)
        self.pub_forces = pub(MeshForces, T_FORCES, rel)
        self.pub_poincare = pub(PoincareBatch, T_POINCARE, rel)
        self.pub_load = pub(WearLoad, T_LOAD, rel)
        self.pub_truth = pub(LyapunovEstimate, T_TRUTH, qos_profile("reliable", 100))
        # /diagnostics for people, also while inactive; latched: a reader that joins late (the
        # twin's monitor, after a short run) still gets the last report
        self.pub_diag = sealed_publisher(self, self.create_publisher(DiagnosticArray, "/diagnostics",
                                                                     qos_profile("latched", 1)), "/diagnostics")
        sealed_subscription(self, WearState, T_WEAR, self._on_wear, qos_profile("latched", 100))
        self.sensors = None  # sim_core.monitoring.sensors.SensorBank with sensor_rate_hz > 0
        if cfg["housing_sensor"] and cfg["sensor_rate_hz"] <= 0:
            raise ParamError("housing_sensor = true needs the sensors: allowed with sensor_rate_hz > 0")
        self.stepper.drive_signals = cfg["sensor_rate_hz"] > 0  # the chunks' true signals only for the sensors
        if cfg["sensor_rate_hz"] > 0:
            from sim_core.monitoring.housing import HousingSensor
            from sim_core.monitoring.sensors import SensorBank, SensorSpec
            from wear_reducer_interfaces.msg import SensorSamples

            fc, nyq = cfg["housing_anti_alias_hz"], 0.5 * cfg["sensor_rate_hz"]
            if cfg["housing_sensor"] and cfg["housing_anti_alias_order"] > 0 and fc >= nyq:
                raise ParamError(f"housing_anti_alias_hz = {fc:g} is invalid: allowed below half of sensor_rate_hz, "
                                 f"{nyq:g} Hz (0: sensor_rate_hz / 2.56)")
            housing = HousingSensor(noise_rms_n=cfg["housing_noise_n"], anti_alias_order=cfg["housing_anti_alias_order"],
                                    anti_alias_hz=fc) if cfg["housing_sensor"] else None
            self.sensors = SensorBank(SensorSpec(sample_rate_hz=cfg["sensor_rate_hz"], seed=cfg["sensor_seed"],
                                                 housing=housing))
            self.pub_sensors = pub(SensorSamples, T_SENSORS, rel)
        self.published = {T_STATE: 0, T_FORCES: 0, T_POINCARE: 0, T_LOAD: 0, T_CLOCK: 0, T_TRUTH: 0, T_SENSORS: 0}
        readers = [r.strip() for r in cfg["wait_for"].split(",") if r.strip()]
        pubs = {T_STATE: self.pub_state, T_FORCES: self.pub_forces, T_POINCARE: self.pub_poincare,
                T_LOAD: self.pub_load, T_CLOCK: self.pub_clock, T_TRUTH: self.pub_truth}
        if self.sensors is not None:
            pubs[T_SENSORS] = self.pub_sensors
        self.gate = FlowGate(self, readers, pubs, self.published, cfg["max_in_flight"])

        self._Clock = Clock
        self.finished.clear()
        self._stop = threading.Event()
        self.status = "inactive"
        self.waiting = ""  # why the integration waits, if it does
        self.error = None
        self._end_status = "diverged"  # the status an error ends the run with (_fail)
        self.samples_published = 0
        self.wear_applied = 0
        self.wear_updates_unmeasurable = 0  # applied wear states within model_change_rtol: no new revision
        self.resets = 0
        self.wear_log: list[tuple[int, int]] = []  # (period index, wear block) of each applied state
        self.start_wear_cycles = 0.0  # mesh cycles of the wear state the run started from
        self.wear_blocks = 0
        self._block_force = [0.0, 0.0, 0]  # sums of chunk means x periods, periods
        self._block_flank = FlankLoadBlock()  # per-phase flank loads of the wear block
        self._block_start_s = 0.0
        self.wait_wall_s = {"start": 0.0, "readers": 0.0, "wear": 0.0}  # blocked, per reason
        self.check_wall_s: dict[str, float] = {}  # in _wait in all: blocked plus the checks' own work
        self._rtf_window = [time.perf_counter(), 0.0]
        self.real_time_factor = 0.0
        self._throttle_ref: tuple[float, float] | None = None
        self._diag_timer = wall_timer(self, cfg["diagnostics_period_s"], self.publish_diagnostics)
        self._requests = []
        self._ended = False
        self._make_services()
        self._make_input(cfg)
        self._thread = threading.Thread(target=self._run, name="sim_node-integrator", daemon=True)

    # -- parameters ----------------------------------------------------------------------
    @staticmethod
    def _check_rate(cfg: dict, st: Any) -> str | None:
        step_rate = 1.0 / (st.h / st.scales.omega_d)
        n = cfg["steps_per_period"]
        if cfg["min_samples_per_period"] > n:
            return (f"min_samples_per_period = {cfg['min_samples_per_period']:g} is invalid: allowed [1, {n}] "
                    f"(steps_per_period: a sample is an RK4 step)")
        if cfg["publish_rate_hz"] > step_rate * 1.0000001:
            return (f"publish_rate_hz = {cfg['publish_rate_hz']:g} is invalid: allowed at most the RK4 step rate "
                    f"{step_rate:.6g} Hz at this operating point")
        return None

    def _apply(self, changes: dict) -> str | None:
        """Validate a set of changes against sim_core and queue them for the next chunk boundary."""
        cand = {**self._cfg, **changes}
        speed_from = self._speed_from
        if "motor_speed_rpm" in changes:
            speed_from = "rpm" if changes["motor_speed_rpm"] > 0 else "omega_m"
        elif "omega_m" in changes:
            speed_from = "omega_m"
        try:
            base = base_dynamics(cand)
            op = _operating_point(cand, base, speed_from)
        except ValueError as exc:  # sim_core's ParameterError names the parameter and range
            return str(exc)
        probe = SimpleNamespace(h=2 * math.pi / (op.omega_m * self.settings.steps_per_period),
                                scales=self.stepper.scales)
        why = self._check_rate(cand, probe)
        if why:
            return why
        with self._lock:
            self._cfg = cand
            self._speed_from = speed_from
            self._pending_cfg = cand
        if "diagnostics_period_s" in changes:
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = wall_timer(self, changes["diagnostics_period_s"], self.publish_diagnostics)
        if "real_time_factor" in changes:
            self._throttle_ref = None
        return None

    def _on_wear(self, msg) -> None:
        """A WearState, held for its block once it passes wear_checks (else rejected and
        counted): before the start only as the starting state (a running wear node's newest)."""
        from wear_reducer.msg_convert import MessageLayoutError, wear_state_from_msg

        try:
            d = wear_state_from_msg(msg)
        except (MessageLayoutError, ValueError) as exc:
            self.rejected.count(T_WEAR, f"undecodable: {exc}")
            return
        with self._lock:
            started = self._started
            try:
                why = self._wear_problem(d, started)
            except Exception as exc:  # noqa: BLE001 - a message the checks cannot read is not taken
                why = f"unreadable: {type(exc).__name__}: {exc}"
            if not why:
                self._wear_taken = d
                if d["block_index"] >= 0:
                    self._wear_in[d["block_index"]] = d
                if not started and (self._wear_start is None or d["block_index"] >= self._wear_start["block_index"]):
                    self._wear_start = d
                if self._cfg["wear_block_periods"] == 0:
                    self._wear_live = d
        if why:
            self.rejected.count(T_WEAR, why)

    def _wear_problem(self, d: dict, started: bool) -> str:
        """wear_checks.wear_state_problem against this run's sequence (before the start: only
        the content, the state a running wear node has reached being the one to start from)."""
        from wear_reducer.wear_checks import wear_state_problem

        why = wear_state_problem(d, blocks_published=self.wear_blocks if started else None,
                                 held=self._wear_in if started else {},
                                 applied_through=self.wear_log[-1][1] if started and self.wear_log else -1,
                                 last=self._wear_taken if started else None, module_m=self._module_m,
                                 healthy_means=self._healthy_means)
        if not why and started and d["block_index"] < 0 and self._cfg["wear_block_periods"]:
            why = "a starting WearState (block -1) after the start"
        return why

    def _rebuild(self, cfg: dict, speed_from: str, wear_only: bool = False) -> None:
        """Run on the model of ``cfg`` and the current wear state.  A new model revision (the
        analysis then judges only what follows it) unless the change is a wear update that
        moved the model by at most ``model_change_rtol`` (sim_core.dynamics.stepper.model_change):
        such an update is applied, and counted, but the attractor is the same one."""
        base = base_dynamics(cfg)
        dyn = base if self._wear is None else dynamics_from_wear_message(base, self._wear, self._healthy_means,
                                                                         cfg["wear_coupling"])
        st = self.stepper
        st.set_operating_point(_operating_point(cfg, base, speed_from))
        st.set_dynamics(dyn)
        self._set_rates()
        # measured against the model the revision started on: small updates cannot add up unseen
        if wear_only and self._revision_model is not None and \
                model_change(self._revision_model, st.model_snapshot) <= cfg["model_change_rtol"]:
            self.wear_updates_unmeasurable += 1
            return
        self._revision_model = st.model_snapshot
        self.model_revision += 1
        self.model_since_period = int(st.periods_total)

    def _set_rates(self) -> None:
        st = self.stepper
        s = st.scales
        step_rate = 1.0 / (st.h / s.omega_d)
        self.decimation = publish_decimation(self.settings.steps_per_period, step_rate, self._cfg["publish_rate_hz"],
                                             self._cfg["min_samples_per_period"])
        self.mesh_frequency_hz = s.mesh_frequency_rad_s(st.op.omega_m) / (2 * math.pi)
        self.motor_speed_rad_s = s.sun_speed_rad_s(st.op.omega_m)

    # -- services --------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None and not self._thread.is_alive() and not self._stop.is_set():
            self._thread.start()

    def close(self) -> None:
        """Stop the integration thread (idempotent); returns within about one chunk."""
        self._stop.set()
        self._wake.set()
        t = self._thread
        if t is not None and t.is_alive() and threading.current_thread() is not t:
            t.join(timeout=10)
        self._answer_pending("the node is closing")

    def _wait(self, what: str, blocked, timeout: float | None = None) -> bool:
        """Wait while ``blocked()`` returns a non-empty reason; False on stop or timeout, and
        (but the start) when the node is deactivated: nothing has been done yet then.  Without
        a ``timeout`` of its own a wait is bounded by stall_timeout_s (wall time): past it
        the run ends "stalled" with what it waited for, at ERROR (nothing waits for ever)."""
        t0 = time.monotonic()
        since = None  # blocked from then on: what wait_wall_s counts (not the checks' own work)
        stall = self._cfg["stall_timeout_s"] if timeout is None else None
        try:
            while True:
                why = blocked()
                if not why:
                    return True
                now = time.monotonic()
                since = now if since is None else since
                self.waiting = f"{what}: {why}"
                if self._stop.is_set() or (what != "start" and not self._active.is_set()):
                    return False
                if timeout is not None and now - t0 > timeout:
                    return False
                if stall is not None and now - since > stall:
                    self._fail(f"stalled: waiting for {why} since t = {self.stepper.time_s:.9g} s (stall_timeout_s = "
                               f"{stall:g} s of wall time)", status="stalled")
                    return False
                self.gate.changed.wait(0.005)
                self.gate.changed.clear()
        finally:
            self.wait_wall_s[what] = self.wait_wall_s.get(what, 0.0) + (time.monotonic() - since if since else 0.0)
            self.check_wall_s[what] = self.check_wall_s.get(what, 0.0) + time.monotonic() - t0
            self.waiting = ""

    def _run(self) -> None:
        try:
            self._run_integration()
        finally:  # a request that came in as the thread ended (start time-out, stop) gets its answer
            self._answer_pending("the integration thread has stopped", ended=True)
            self.write_report()

    def _run_integration(self) -> None:
        self.status = "waiting for readers"
        if not self._wait("start", lambda: ", ".join(self.gate.not_ready()), self._cfg["start_timeout_s"]):
            if not self._stop.is_set():
                self.error = f"readers not ready after {self._cfg['start_timeout_s']:g} s: " + \
                    ", ".join(self.gate.not_ready())
                self.status = "failed"
                self.get_logger().error(self.error)
                self.publish_diagnostics()
            return
        self._rtf_window = [time.perf_counter(), self.stepper.time_s]
        while not self._stop.is_set():
            if self._requests:
                with self._chunk_lock:
                    self._serve_requests()
                continue
            cfg = self._cfg
            active = self._active.is_set()
            if self.error is not None or cfg["paused"] or self.finished.is_set() or not active:
                self.status = self._end_status if self.error else ("finished" if self.finished.is_set() else
                                                                   "paused" if active else "inactive")
                self._throttle_ref = None
                self._wake.wait(0.02)
                self._wake.clear()
                continue
            with self._chunk_lock:
                if not self._active.is_set():
                    continue
                self.status = "running"
                n = self._chunk()
                if n == 0:
                    self._finish()
            if n > 0:
                self._throttle()

    def _chunk(self, cap: int | None = None) -> int:
        """Integrate and publish one chunk (at most ``cap`` periods); its periods, 0 when
        duration_s is reached, -1 when nothing was integrated (stop, divergence)."""
        from sim_core.dynamics.divergence import DivergenceError

        try:
            follow = self._cfg["operating_point_input"]
            periods = self._next_chunk_periods(cap)
            if periods == 0 or (follow and self._input_finished()):
                return 0
            if not self._before_chunk():
                return -1
            chunk = self._advance_input(periods, self.decimation) if follow else \
                self.stepper.advance_periods(periods, self.decimation)
            if chunk is None:  # a wait for operating-point samples given up
                return -1
        except DivergenceError as exc:
            self._fail(f"divergence: {exc}")
            return -1
        except Exception as exc:  # noqa: BLE001 - report, do not publish garbage
            self._fail(f"integration failed: {type(exc).__name__}: {exc}")
            return -1
        self._publish(chunk)
        self._after_chunk(chunk)
        if chunk.peak_mesh_deflection_m > self._deflection_limit_m:  # published: it happened; then stop
            self._fail(f"deflection bound: a mesh deflection of {chunk.peak_mesh_deflection_m * 1e6:.4g} um in "
                       f"{chunk.start_s:.6g}-{chunk.end_s:.6g} s exceeds the {self._deflection_limit_m * 1e6:.4g} um "
                       f"of deflection_limit = {self._cfg['deflection_limit']:g} x the static deflection")
            return -1
        return max(chunk.periods, 1)  # a standstill chunk has none but took time

    def _fail(self, why: str, status: str = "diverged") -> None:
        """End the integration: ``status`` "diverged" (the physics left its bounds) or
        "stalled" (a wait past stall_timeout_s); the node keeps answering."""
        self.error = why
        self._end_status = status
        self.status = status
        self.get_logger().error(f"{self.error}; integration stopped")
        self.publish_diagnostics()

    def _next_chunk_periods(self, cap: int | None = None) -> int:
        """Periods of the next chunk: chunk_periods (at most ``cap``), cut at the next wear-block
        boundary and at duration_s (0 when the duration is reached)."""
        cfg = self._cfg
        st = self.stepper
        n = cfg["chunk_periods"] if cap is None else min(cfg["chunk_periods"], cap)
        B = cfg["wear_block_periods"]
        if B:
            n = min(n, B - st.periods_total % B)
        dur = cfg["duration_s"]
        if dur > 0:
            T = 1.0 / self.mesh_frequency_hz
            left = math.ceil((dur - st.time_s) / T - 1e-9)
            n = min(n, max(0, left))
        return n

    def _before_chunk(self) -> bool:
        """At a chunk boundary: back-pressure, parameter changes, the wear due now."""
        if not self._wait("readers", lambda: ", ".join(self.gate.behind())):
            return False
        B, lag = self._cfg["wear_block_periods"], self._cfg["wear_lag_blocks"]
        p = self.stepper.periods_total
        if B and not self._started:
            # The first chunk runs on the wear node's state (its initial_cycles, or the wear a
            # running node has accumulated), not on the healthy reducer: a held worn state at
            # standstill, where no block ever ends, is the reversal test's plant.
            if not self._wait("wear", lambda: "" if self._wear_start is not None else "the starting WearState"):
                return False
            with self._lock:
                self._started = True
                start, self._wear_start = self._wear_start, None
                self._wear_in.clear()  # a running node's earlier blocks are not this run's
            self.start_wear_cycles = float(start["mesh_cycles"])
            if start["mesh_cycles"] > 0:  # a healthy start keeps the base model (bit for bit)
                self._wear = start
                self._rebuild(self._cfg, self._speed_from)
        due = p // B - 1 - lag if B and p % B == 0 and p // B >= 1 + lag else None
        if due is not None and self.wear_log and self.wear_log[-1][0] == p:
            due = None  # applied at this period already (standstill chunks pass no period)
        # every wait first: a wait given up (stop, deactivation) leaves nothing half done
        if due is not None and not self._wait("wear", lambda: "" if due in self._wear_in else
                                              f"WearState of block {due}"):
            return False
        with self._lock:
            cfg, self._pending_cfg = self._pending_cfg, None
            speed_from = self._speed_from
            live, self._wear_live = self._wear_live, None
            if due is not None:
                self._wear = self._wear_in.pop(due)
                for k in [k for k in self._wear_in if k < due]:
                    del self._wear_in[k]
        changed = cfg is not None
        if due is not None:
            self.wear_applied += 1
            self.wear_log.append((p, due))
            changed = True
        elif not B and live is not None:
            self._wear = live
            self.wear_applied += 1
            changed = True
        if changed:
            self._rebuild(cfg or self._cfg, speed_from, wear_only=cfg is None)
        return True

    def _after_chunk(self, chunk) -> None:
        cfg = self._cfg
        st = self.stepper
        B = cfg["wear_block_periods"]
        if B and chunk.periods:  # a standstill chunk passes no period: no wear block ends in it
            acc = self._block_force
            acc[0] += chunk.mean_sun_planet_force_n * chunk.periods
            acc[1] += chunk.mean_planet_ring_force_n * chunk.periods
            acc[2] += chunk.periods
            # every chunk's bins are the steps_per_period phases, weighted per mesh cycle (Stepper._assemble)
            self._block_flank.add(chunk.sun_planet_flank_load_sum_n, chunk.planet_ring_flank_load_sum_n,
                                  chunk.flank_load_count)
            if st.periods_total % B == 0:
                from wear_reducer.msg_convert import wear_load_to_msg

                b = st.periods_total // B - 1
                self.wear_blocks += 1  # first: the answer may come before publish returns
                self.pub_load.publish(wear_load_to_msg(b, self._block_start_s, chunk.end_s, float(acc[2]),
                                                       acc[0] / acc[2], acc[1] / acc[2],
                                                       flank_loads=self._block_flank.means()))
                self.published[T_LOAD] += 1
                self._block_force = [0.0, 0.0, 0]
                self._block_flank = FlankLoadBlock()
                self._block_start_s = chunk.end_s
        g = cfg["ground_truth_every_periods"]
        if g and st.periods_total // g != (st.periods_total - chunk.periods) // g:
            self._ground_truth(chunk)

    def _finish(self) -> None:
        """duration_s reached: wait until the gated readers have everything, then finished."""
        done = self._wait("readers", lambda: ", ".join(self.gate.caught_up()), self._cfg["finish_timeout_s"])
        if not done and not self._active.is_set() and not self._stop.is_set():
            return  # deactivated meanwhile: finished once active again and the readers have it all
        self.finished.set()
        self.status = "finished"
        self.publish_diagnostics()

    def _throttle(self) -> None:
        rtf = self._cfg["real_time_factor"]
        now = time.perf_counter()
        t = self.stepper.time_s
        w0, s0 = self._rtf_window
        if now - w0 >= 0.5:
            self.real_time_factor = (t - s0) / (now - w0)
            self._rtf_window = [now, t]
        if rtf <= 0:
            return
        if self._throttle_ref is None:
            self._throttle_ref = (now, t)
            return
        wr, sr = self._throttle_ref
        lag = (t - sr) / rtf - (now - wr)
        if lag > 0:
            self._stop.wait(min(lag, 1.0))
        elif lag < -1.0:  # far behind (slower than the target): do not try to catch up
            self._throttle_ref = (now, t)


def main(argv=None) -> int:
    return run_node(lambda: SimNode(), argv, NODE_NAME, description=(__doc__ or "").split("\n\n")[0], specs=PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
