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

Start-up and back-pressure (:mod:`wear_reducer.framework.flow`): nothing is integrated before every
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

A managed (lifecycle) node (:mod:`wear_reducer.framework.managed`): configure builds the model,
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
from typing import TYPE_CHECKING, Any

from sim_core.dynamics.stepper import model_change
from sim_core.dynamics.stream import publish_decimation
from sim_core.mesh.phase_load import FlankLoadBlock
from wear_reducer.framework.gear_set import (
    base_dynamics,
    deflection_limit_m,
    dynamics_from_wear_message,
    reducer_model,
)
from wear_reducer.framework.params import ParamError
from wear_reducer.framework.runtime import run_node, wall_timer
from wear_reducer.messages.seal import guard, sealed_publisher, sealed_subscription
from wear_reducer.messages.topics import (
    TOPIC_CLOCK,
    TOPIC_DIAGNOSTICS,
    TOPIC_FORCES,
    TOPIC_POINCARE,
    TOPIC_SENSORS,
    TOPIC_STATE,
    TOPIC_TRUTH,
    TOPIC_WEAR_LOAD,
    TOPIC_WEAR_STATE,
)
from wear_reducer.messages.topics import rel as topic_name
from wear_reducer.sim.input import SimInput
from wear_reducer.sim.lifecycle import SimLifecycle
from wear_reducer.sim.loop import SimLoop
from wear_reducer.sim.reports import SimReports
from wear_reducer.sim.services import SimServices

__all__ = ["SimNode", "PARAMS", "main", "base_dynamics", "dynamics_from_wear_message"]

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

    from sim_core.dynamics.params import OperatingPoint
    from wear_reducer.messages.fields import WearStateFields
    from wear_reducer_interfaces.msg import WearState

NODE_NAME = "sim_node"

from wear_reducer.sim.params import PARAMS  # noqa: E402  (the node's parameter specs, re-exported)


def _operating_point(cfg: dict, dyn: Any, speed_from: str) -> OperatingPoint:
    from sim_core.dynamics.params import OperatingPoint
    from sim_core.dynamics.scaling import omega_m_from_motor_speed

    if speed_from == "rpm" and cfg["motor_speed_rpm"] > 0:
        om = omega_m_from_motor_speed(dyn, cfg["motor_speed_rpm"] * math.pi / 30.0)
    else:
        om = cfg["omega_m"]
    return OperatingPoint(om, cfg["motor_torque_nm"], cfg["wheel_torque_nm"])


from wear_reducer.framework.managed import AUTOSTART, ManagedNode  # noqa: E402  (the docstring and pure helpers above need no ROS)

PARAMS = (*PARAMS, AUTOSTART)


class SimNode(SimLoop, SimLifecycle, SimServices, SimReports, SimInput, ManagedNode):
    """The simulation node, a managed (lifecycle) node (:mod:`wear_reducer.framework.managed`):
    configure builds the model, the publishers and the services; activate starts (or
    resumes) the integration; deactivate holds it at a chunk boundary (the state is kept:
    the same as paused); cleanup stops the integration thread.  ``overrides``: parameter
    values (over the defaults, under --ros-args); with ``autostart`` (the default) the
    constructor configures and activates."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw: Any) -> None:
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
        # configure's compiled code, loaded at start in parallel with the twin's other processes
        # (configure then only builds): the stepper and its kernels, the equilibrium solver
        import sim_core.dynamics.models.equilibrium  # noqa: F401
        import sim_core.dynamics.stepper  # noqa: F401
        self.autostart()

    def _configure(self, cfg: dict) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock

        from sim_core.dynamics.params import IntegrationSettings
        from sim_core.dynamics.stepper import Stepper
        from sim_core.mesh.excitation import planetary_excitation
        from wear_reducer.framework.flow import FlowGate
        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import LyapunovEstimate, MeshForces, PoincareBatch, ReducerState, WearLoad, WearState

        self._speed_from = "rpm" if cfg["motor_speed_rpm"] > 0 else "omega_m"
        self._cfg = cfg
        self._pending_cfg: dict | None = None
        self._wear_in: dict[int, WearStateFields] = {}  # WearState by block index, until applied
        self._wear_live: WearStateFields | None = None  # wear_block_periods = 0: the latest WearState
        self._wear: WearStateFields | None = None  # the wear state in the model
        self._wear_start: WearStateFields | None = None  # wear_block_periods > 0: the state to start from (newest block)
        self._wear_taken: WearStateFields | None = None  # the last WearState taken (wear_checks: wear only grows)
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
        # the run's key seals what the node publishes and checks what it takes (wear_reducer.messages.seal)
        self.seal, self.rejected = guard(self)
        self._module_m = base.pset.sun.module_m  # the set has one module (coaxial standard gears)

        # lifecycle publishers: they drop what is published while the node is not active, so the
        # integration holds before deactivation (_deactivate) and nothing is published then
        def pub(kind: Any, name: str, qos: QoSProfile) -> Any:
            return sealed_publisher(self, self.create_lifecycle_publisher(kind, topic_name(name), qos), name)

        self.pub_clock = self.create_lifecycle_publisher(Clock, TOPIC_CLOCK, rel)
        self.pub_state = pub(ReducerState, TOPIC_STATE, rel)
        self.pub_forces = pub(MeshForces, TOPIC_FORCES, rel)
        self.pub_poincare = pub(PoincareBatch, TOPIC_POINCARE, rel)
        self.pub_load = pub(WearLoad, TOPIC_WEAR_LOAD, rel)
        self.pub_truth = pub(LyapunovEstimate, TOPIC_TRUTH, qos_profile("reliable", 100))
        # /diagnostics for people, also while inactive; latched: a reader that joins late (the
        # twin's monitor, after a short run) still gets the last report
        self.pub_diag = sealed_publisher(self, self.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS,
                                                                     qos_profile("latched", 1)), TOPIC_DIAGNOSTICS)
        sealed_subscription(self, WearState, TOPIC_WEAR_STATE, self._on_wear, qos_profile("latched", 100))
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
            self.pub_sensors = pub(SensorSamples, TOPIC_SENSORS, rel)
        self.published = dict.fromkeys((TOPIC_STATE, TOPIC_FORCES, TOPIC_POINCARE, TOPIC_WEAR_LOAD, TOPIC_CLOCK, TOPIC_TRUTH,
                                        TOPIC_SENSORS), 0)
        readers = [r.strip() for r in cfg["wait_for"].split(",") if r.strip()]
        pubs = {TOPIC_STATE: self.pub_state, TOPIC_FORCES: self.pub_forces, TOPIC_POINCARE: self.pub_poincare,
                TOPIC_WEAR_LOAD: self.pub_load, TOPIC_CLOCK: self.pub_clock, TOPIC_TRUTH: self.pub_truth}
        if self.sensors is not None:
            pubs[TOPIC_SENSORS] = self.pub_sensors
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

    def _on_wear(self, msg: WearState) -> None:
        """A WearState, held for its block once it passes wear_checks (else rejected and
        counted): before the start only as the starting state (a running wear node's newest)."""
        from wear_reducer.messages.fields import MessageLayoutError, wear_state_fields

        try:
            d = wear_state_fields(msg)
        except (MessageLayoutError, ValueError) as exc:
            self.rejected.count(TOPIC_WEAR_STATE, f"undecodable: {exc}")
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
            self.rejected.count(TOPIC_WEAR_STATE, why)

    def _wear_problem(self, d: WearStateFields, started: bool) -> str:
        """wear_checks.wear_state_problem against this run's sequence (before the start: only
        the content, the state a running wear node has reached being the one to start from)."""
        from wear_reducer.sim.wear_checks import wear_state_problem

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



def main(argv: list[str] | None = None) -> int:
    return run_node(lambda: SimNode(), argv, NODE_NAME, description=(__doc__ or "").split("\n\n")[0], specs=PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
