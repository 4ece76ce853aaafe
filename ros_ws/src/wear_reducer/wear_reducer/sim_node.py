"""sim_node: the reducer dynamics (sim_core's streaming RK4 Stepper) on ROS 2 topics.

    sim_node [--ros-args -p omega_m:=0.3731 -p publish_rate_hz:=20000.0 ...]

An integration thread advances :class:`sim_core.integrate.Stepper` in chunks of whole
excitation periods and publishes

* ``/clock`` (simulation time; the other nodes run with ``use_sim_time``), once per chunk;
* ``/reducer/state`` (ReducerState) and ``/reducer/mesh_forces`` (MeshForces): samples
  every ``decimation`` RK4 steps, decimation = round(step rate / ``publish_rate_hz``),
  batched up to ``samples_per_message`` samples per message (and at least one message
  per chunk);
* ``/reducer/poincare`` (PoincareSample): the state at the start of every excitation
  period (phase 0), every ``poincare_every``-th period;
* ``/diagnostics``: real-time factor and health, every ``diagnostics_period_s`` (wall);
* optionally ``/reducer/lyapunov_ground_truth``: the tangent-space (Benettin) MLE of
  sim_core at the current state and parameters, every ``ground_truth_interval_s``.

Parameter changes (operating point as ``omega_m`` or ``motor_speed_rpm``, torques,
damping ratio, transmission error, backlash, publish rate, real-time factor ...) and
new wear states from ``/reducer/wear_state`` are applied at the next excitation-period
boundary (chunks end there).  A wear state enters the model as
:func:`sim_core.coupling.dynamics_at_wear` does (see :func:`dynamics_from_wear`).  On
:class:`sim_core.integrate.DivergenceError` the node publishes an ERROR diagnostic,
publishes nothing of the diverging chunk and stops integrating (it keeps answering).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from wear_reducer.params import Param, ParamError, declare, on_set, run_standalone

__all__ = ["SimNode", "PARAMS", "dynamics_from_wear", "main"]

NODE_NAME = "sim_node"
SHAFTS = ("input", "output")

PARAMS = (
    Param("omega_m", "float", 0.251, "operating point: dimensionless mesh frequency Omega_m = w_mesh / w_d "
          "(used unless motor_speed_rpm > 0)", 1e-3, 20.0, "1"),
    Param("motor_speed_rpm", "float", 0.0, "operating point as motor (sun) speed; 0 = use omega_m; setting "
          "omega_m afterwards switches back to omega_m", 1.0, 1e5, "rpm", zero_ok=True),
    Param("motor_torque_nm", "float", 1000.0 / 3.0, "motor torque on the sun Tm", -1e6, 1e6, "N m"),
    Param("wheel_torque_nm", "float", 1000.0, "load torque on the wheel Tw", -1e6, 1e6, "N m"),
    Param("damping_ratio", "float", 0.05, "mesh damping ratio xi", 0.0, 1.0, "1"),
    Param("te_amplitude", "float", 1.5, "transmission error amplitude E / b_d", 0.0, 100.0, "1"),
    Param("backlash_sun_planet", "float", 1.0, "healthy dimensionless half clearance b / b_d of the sun-planet "
          "mesh (wear adds its gap on top)", 0.0, 1000.0, "1"),
    Param("backlash_planet_ring", "float", 1.0, "healthy dimensionless half clearance of the planet-ring mesh",
          0.0, 1000.0, "1"),
    Param("steps_per_period", "int", 200, "RK4 steps per excitation period (T_ex / n)", 8, 100000, "1",
          read_only=True),
    Param("divergence_bound", "float", 1e4, "|dimensionless displacement| beyond which the motion counts as "
          "diverged", 1.0001, 1e12, "1", read_only=True),
    Param("publish_rate_hz", "float", 25000.0, "sample rate of /reducer/state and /reducer/mesh_forces in "
          "simulation time (decimated from the RK4 steps; at most the step rate)", 1.0, 1e7, "Hz"),
    Param("samples_per_message", "int", 200, "most samples batched into one state/force message", 1, 100000, "1"),
    Param("publish_forces", "bool", True, "publish /reducer/mesh_forces"),
    Param("publish_stiffness", "bool", True, "include the instantaneous mesh stiffness in MeshForces"),
    Param("poincare_every", "int", 1, "publish the Poincare sample of every n-th excitation period; 0 = off",
          1, 1000000, "1", zero_ok=True),
    Param("real_time_factor", "float", 0.0, "target simulated seconds per wall second; 0 = as fast as possible",
          1e-4, 1e4, "1", zero_ok=True),
    Param("duration_s", "float", 0.0, "stop integrating after this much simulation time; 0 = run until stopped",
          1e-6, 1e9, "s", zero_ok=True),
    Param("paused", "bool", False, "hold the integration (the state is kept)"),
    Param("diagnostics_period_s", "float", 1.0, "wall-clock period of /diagnostics", 0.05, 60.0, "s"),
    Param("ground_truth_interval_s", "float", 0.0, "wall-clock interval of the tangent-space MLE on "
          "/reducer/lyapunov_ground_truth; 0 = off", 0.1, 3600.0, "s", zero_ok=True),
    Param("ground_truth_periods", "int", 300, "excitation periods of each tangent-space estimate", 10, 100000, "1"),
    Param("lyapunov_units", "str", "1/s", "units of the ground-truth estimate", choices=("1/s", "1/T_ex")),
    Param("chunk_wall_s", "float", 0.01, "target wall time of one integration chunk (whole excitation periods; "
          "sets the /clock granularity)", 1e-4, 1.0, "s"),
)
_BY_NAME = {p.name: p for p in PARAMS}


def dynamics_from_wear(base, wear: dict, healthy: dict):
    """``base`` ReducerDynamics with the stiffness and backlash of a wear state received as
    a WearState message (``msg_convert.wear_state_from_msg`` dict).

    Same as :func:`sim_core.coupling.dynamics_at_wear` on the WearState it came from:
    the worn TVMS shape (the message's mean and harmonics, which wear_node takes from
    ``sim_core.excitation.planetary_excitation``) scaled to base mean x worn/healthy
    mean (``healthy``: planetary_excitation of the unworn set), backlash base +
    gap_mean / b_d, reference stiffness pinned to the base's.
    """
    from sim_core.dynamics_params import Backlash, StiffnessSeries

    meshes = wear["meshes"]
    series, gaps = {}, {}
    for key in ("sun_planet", "planet_ring"):
        w = meshes.get((key, -1))
        cur = getattr(base, key)
        if w is None or not math.isfinite(w["mean_stiffness"]):
            series[key], gaps[key] = cur, 0.0
            continue
        nh = max(cur.n_harmonics, 1)
        exc = SimpleNamespace(mean_n_per_m=w["mean_stiffness"], amplitudes_n_per_m=w["harmonic_amplitude"],
                              phases_rad=w["harmonic_phase"])
        ratio = w["mean_stiffness"] / healthy[key].mean_n_per_m
        series[key] = StiffnessSeries.from_excitation(exc, mean_n_per_m=cur.mean_n_per_m * ratio, n_harmonics=nh)
        gaps[key] = w["gap_mean"] if math.isfinite(w["gap_mean"]) else 0.0
    b_d = base.displacement_scale_m
    bl = Backlash(base.backlash.sun_planet + gaps["sun_planet"] / b_d,
                  base.backlash.planet_ring + gaps["planet_ring"] / b_d)
    return replace(base, sun_planet=series["sun_planet"], planet_ring=series["planet_ring"], backlash=bl,
                   reference_stiffness_n_per_m=base.k_ref)


def _base_dynamics(cfg: dict):
    from sim_core.dynamics_params import Backlash, ReducerDynamics, TransmissionError

    return ReducerDynamics(damping_ratio=cfg["damping_ratio"],
                           transmission_error=TransmissionError(amplitude=cfg["te_amplitude"]),
                           backlash=Backlash(cfg["backlash_sun_planet"], cfg["backlash_planet_ring"]))


def _operating_point(cfg: dict, dyn, speed_from: str):
    from sim_core.dynamics_params import OperatingPoint
    from sim_core.scaling import omega_m_from_motor_speed

    if speed_from == "rpm" and cfg["motor_speed_rpm"] > 0:
        om = omega_m_from_motor_speed(dyn, cfg["motor_speed_rpm"] * math.pi / 30.0)
    else:
        om = cfg["omega_m"]
    return OperatingPoint(om, cfg["motor_torque_nm"], cfg["wheel_torque_nm"])


from rclpy.node import Node  # noqa: E402  (the module docstring and pure helpers above need no ROS)


class SimNode(Node):
    """The simulation node.  ``overrides``: parameter values (over the defaults, under
    --ros-args); ``autostart``: start the integration thread at once."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, autostart: bool = True, **kw):
        super().__init__(node_name, **kw)
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from sim_core.dynamics_params import IntegrationSettings
        from sim_core.excitation import planetary_excitation
        from sim_core.integrate import Stepper
        from wear_reducer_interfaces.msg import LyapunovEstimate, MeshForces, PoincareSample, ReducerState, WearState

        from wear_reducer.topics import qos_profile

        cfg = declare(self, PARAMS, overrides)
        self._speed_from = "rpm" if cfg["motor_speed_rpm"] > 0 else "omega_m"
        self._cfg = cfg
        self._lock = threading.Lock()
        self._pending_cfg: dict | None = None
        self._pending_wear: dict | None = None
        self._wear: dict | None = None
        try:
            base = _base_dynamics(cfg)
            op = _operating_point(cfg, base, self._speed_from)
            self.settings = IntegrationSettings(steps_per_period=cfg["steps_per_period"],
                                                divergence_bound=cfg["divergence_bound"])
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        self._healthy = planetary_excitation(base.pset, None, max(base.sun_planet.n_harmonics, 1))
        self.stepper = Stepper(base, op, self.settings)
        why = self._check_rate(cfg, self.stepper)
        if why:
            raise ParamError(why)
        self._refresh_tables()

        self.pub_clock = self.create_publisher(Clock, "/clock", qos_profile("sensor", 10))
        self.pub_state = self.create_publisher(ReducerState, "/reducer/state", qos_profile("reliable", 1000))
        self.pub_forces = self.create_publisher(MeshForces, "/reducer/mesh_forces", qos_profile("reliable", 1000))
        self.pub_poincare = self.create_publisher(PoincareSample, "/reducer/poincare", qos_profile("reliable", 5000))
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos_profile("reliable", 10))
        self.pub_truth = self.create_publisher(LyapunovEstimate, "/reducer/lyapunov_ground_truth",
                                               qos_profile("reliable", 10))
        self.create_subscription(WearState, "/reducer/wear_state", self._on_wear, qos_profile("latched", 1))
        on_set(self, PARAMS, self._apply)

        self._Clock = Clock
        self.finished = threading.Event()
        self._stop = threading.Event()
        self.status = "starting"
        self.error: str | None = None
        self.period_index = 0  # excitation periods since the start
        self._steps = 0  # RK4 steps since the start (decimation phase)
        self.samples_published = 0
        self.messages_published = 0
        self.poincare_published = 0
        self.wear_applied = 0
        self._chunk_periods = 1
        self._rtf_window = [time.perf_counter(), 0.0]  # wall, sim at the window start
        self.real_time_factor = 0.0
        self._throttle_ref = None
        self._poincare_pts: list = []
        self._truth_busy = False
        self._last_truth = time.monotonic()
        self._diag_timer = self.create_timer(cfg["diagnostics_period_s"], self.publish_diagnostics)
        self._thread = threading.Thread(target=self._run, name="sim_node-integrator", daemon=True)
        if autostart:
            self.start()

    # -- parameters ----------------------------------------------------------------------
    def _check_rate(self, cfg, st) -> str | None:
        step_rate = 1.0 / (st.h / st.scales.omega_d)
        if cfg["publish_rate_hz"] > step_rate * 1.0000001:
            return (f"publish_rate_hz = {cfg['publish_rate_hz']:g} is invalid: allowed at most the RK4 step rate "
                    f"{step_rate:.6g} Hz at this operating point")
        return None

    def _apply(self, changes: dict) -> str | None:
        """Validate a set of changes against sim_core and queue them for the next period boundary."""
        from sim_core.integrate import Stepper

        cand = {**self._cfg, **changes}
        speed_from = self._speed_from
        if "motor_speed_rpm" in changes:
            speed_from = "rpm" if changes["motor_speed_rpm"] > 0 else "omega_m"
        elif "omega_m" in changes:
            speed_from = "omega_m"
        try:
            base = _base_dynamics(cand)
            op = _operating_point(cand, base, speed_from)
        except ValueError as exc:  # sim_core's ParameterError names the parameter and range
            return str(exc)
        probe = SimpleNamespace(h=2 * math.pi / (op.omega_m * self.settings.steps_per_period),
                                scales=self.stepper.scales)
        why = self._check_rate(cand, probe)
        if why:
            return why
        del Stepper
        with self._lock:
            self._cfg = cand
            self._speed_from = speed_from
            self._pending_cfg = cand
        if "diagnostics_period_s" in changes:
            self._diag_timer.cancel()
            self.destroy_timer(self._diag_timer)
            self._diag_timer = self.create_timer(changes["diagnostics_period_s"], self.publish_diagnostics)
        if "real_time_factor" in changes:
            self._throttle_ref = None
        return None

    def _on_wear(self, msg) -> None:
        from wear_reducer.msg_convert import wear_state_from_msg

        d = wear_state_from_msg(msg)
        with self._lock:
            self._pending_wear = d

    def _dynamics(self, cfg):
        base = _base_dynamics(cfg)
        if self._wear is not None:
            return dynamics_from_wear(base, self._wear, self._healthy)
        return base

    def _apply_pending(self) -> None:
        """At an excitation-period boundary: new parameters and/or wear into the Stepper."""
        with self._lock:
            cfg, wear = self._pending_cfg, self._pending_wear
            self._pending_cfg = self._pending_wear = None
            speed_from = self._speed_from
        if cfg is None and wear is None:
            return
        if wear is not None:
            self._wear = wear
            self.wear_applied += 1
        cfg = cfg or self._cfg
        dyn = self._dynamics(cfg)
        op = _operating_point(cfg, _base_dynamics(cfg), speed_from)
        st = self.stepper
        st.set_operating_point(op)
        st.set_dynamics(dyn)
        self._refresh_tables()

    def _refresh_tables(self) -> None:
        from sim_core.integrate import sym_tables
        from sim_core.scaling import symmetric_parameters

        st = self.stepper
        self._tab = sym_tables(st.dyn, st.settings.steps_per_period)
        self._p = symmetric_parameters(st.dyn, st.op)
        s = st.scales
        step_rate = 1.0 / (st.h / s.omega_d)
        self.decimation = max(1, int(round(step_rate / self._cfg["publish_rate_hz"])))
        self.mesh_frequency_hz = s.mesh_frequency_rad_s(st.op.omega_m) / (2 * math.pi)
        self.motor_speed_rad_s = s.sun_speed_rad_s(st.op.omega_m)

    # -- integration ---------------------------------------------------------------------
    def start(self) -> None:
        if not self._thread.is_alive():
            self._thread.start()

    def close(self) -> None:
        """Stop the integration thread (idempotent)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=10)

    def _run(self) -> None:
        from sim_core.integrate import DivergenceError

        self.status = "running"
        self._rtf_window = [time.perf_counter(), self.stepper.time_s]
        while not self._stop.is_set():
            cfg = self._cfg
            if self.error is not None or cfg["paused"] or self.finished.is_set():
                self.status = "diverged" if self.error else ("finished" if self.finished.is_set() else "paused")
                self._throttle_ref = None
                time.sleep(0.02)
                continue
            self.status = "running"
            try:
                self._apply_pending()
                t0 = time.perf_counter()
                out = self._integrate(self._chunk_periods)
            except DivergenceError as exc:
                self.error = str(exc)
                self.status = "diverged"
                self.get_logger().error(f"divergence: {exc}; integration stopped")
                self.publish_diagnostics()
                continue
            except Exception as exc:  # noqa: BLE001 - report, do not publish garbage
                self.error = f"{type(exc).__name__}: {exc}"
                self.status = "diverged"
                self.get_logger().error(f"integration failed: {self.error}")
                self.publish_diagnostics()
                continue
            self._publish(out)
            wall = time.perf_counter() - t0
            self._adapt_chunk(wall)
            self._throttle()
            self._maybe_ground_truth()
            dur = cfg["duration_s"]
            if dur > 0 and self.stepper.time_s >= dur - 1e-12:
                self.finished.set()
                self.status = "finished"
                self.publish_diagnostics()

    def _adapt_chunk(self, wall: float) -> None:
        target = self._cfg["chunk_wall_s"]
        rtf = self._cfg["real_time_factor"]
        T = 1.0 / self.mesh_frequency_hz
        per_wall = self._chunk_periods / max(wall, 1e-6)
        want = target * per_wall
        if rtf > 0:  # with a target speed, a chunk spans at most target_wall of wall time
            want = min(want, max(1.0, target * rtf / T))
        dur = self._cfg["duration_s"]
        if dur > 0:
            left = (dur - self.stepper.time_s) / T
            want = min(want, max(1.0, math.ceil(left - 1e-9)))
        self._chunk_periods = int(min(max(1, round(0.5 * self._chunk_periods + 0.5 * want)), 100000))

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

    def _integrate(self, periods: int) -> dict:
        """Advance ``periods`` whole excitation periods from phase 0; returns the samples
        (dimensionless states, phase indices, times [s]) and the Poincare states."""
        st = self.stepper
        n = st.settings.steps_per_period
        dec = self.decimation
        total = periods * n - st.k
        tau0, h, wd = st.tau, st.h, st.scales.omega_d
        k0 = st.k
        if dec >= 64:  # few samples: step from event to event, no recording of every step
            ys, ks, ts, pc = [], [], [], []
            done = 0
            while done < total:
                adv = min(dec - self._steps % dec, n - st.k, total - done)
                y = st.advance(adv)
                done += adv
                self._steps += adv
                if self._steps % dec == 0:
                    ys.append(y)
                    ks.append(st.k)
                    ts.append(st.time_s)
                if st.k == 0:
                    pc.append((st.time_s, y))
            Y = np.array(ys).reshape(-1, 8)
            K = np.array(ks, dtype=np.int64)
            T = np.array(ts)
        else:
            A = st.advance(total, record=True)
            i = np.arange(1, total + 1)
            sel = (self._steps + i) % dec == 0
            kk = (k0 + i) % n
            self._steps += total
            Y = np.ascontiguousarray(A[sel])
            K = kk[sel].astype(np.int64)
            T = (tau0 + i[sel] * h) / wd
            b = np.nonzero(kk == 0)[0]
            pc = [((tau0 + (j + 1) * h) / wd, A[j]) for j in b]
        return {"Y": Y, "K": K, "T": T, "poincare": pc}

    # -- publishing ----------------------------------------------------------------------
    def _si(self, Y):
        s = self.stepper.scales
        N = self.stepper.dyn.pset.n_planets
        xd, vd = s.b_d, s.b_d * s.omega_d
        rep = lambda col: np.repeat(col[:, None], N, axis=1)  # noqa: E731 - symmetric model: planets alike
        return {
            "sp": rep(Y[:, 2] * xd), "spv": rep(Y[:, 3] * vd), "rp": rep(Y[:, 4] * xd), "rpv": rep(Y[:, 5] * vd),
            "sd": np.column_stack([Y[:, 0] * xd / s.R_s, Y[:, 6] * xd / s.R_c]),
            "sv": np.column_stack([Y[:, 1] * vd / s.R_s, Y[:, 7] * vd / s.R_c]),
        }

    def _publish(self, out: dict) -> None:
        from sim_core.integrate import sym_forces_series

        from wear_reducer.msg_convert import (mesh_forces_to_msg, poincare_fast_to_msg, reducer_state_to_msg,
                                              stamp_from_seconds)

        cfg = self._cfg
        st = self.stepper
        Y, K, T = out["Y"], out["K"], out["T"]
        if len(T):
            si = self._si(Y)
            N = st.dyn.pset.n_planets
            forces = stiff = None
            if cfg["publish_forces"]:
                F = st.scales.force_n(sym_forces_series(Y, K, self._tab, self._p))
                forces = (np.repeat(F[:, 1:2], N, 1), np.repeat(F[:, 2:3], N, 1))
                if cfg["publish_stiffness"]:
                    kr = st.scales.k_ref
                    stiff = (np.repeat(self._tab[2 * K, 0][:, None] * kr, N, 1),
                             np.repeat(self._tab[2 * K, 1][:, None] * kr, N, 1))
            B = cfg["samples_per_message"]
            for a in range(0, len(T), B):
                sl = slice(a, a + B)
                self.pub_state.publish(reducer_state_to_msg(
                    T[sl], si["sp"][sl], si["spv"][sl], si["rp"][sl], si["rpv"][sl], si["sd"][sl], si["sv"][sl],
                    SHAFTS, self.motor_speed_rad_s, self.mesh_frequency_hz))
                if forces is not None:
                    self.pub_forces.publish(mesh_forces_to_msg(
                        T[sl], forces[0][sl], forces[1][sl],
                        None if stiff is None else stiff[0][sl], None if stiff is None else stiff[1][sl]))
                self.messages_published += 1
            self.samples_published += len(T)
        every = cfg["poincare_every"]
        if out["poincare"]:
            sc = st.scales
            N = st.dyn.pset.n_planets
            xd, vd = sc.b_d, sc.b_d * sc.omega_d
            T_ex = 1.0 / self.mesh_frequency_hz
            for t, y in out["poincare"]:
                self.period_index += 1
                if len(self._poincare_pts) >= 64:
                    self._poincare_pts.pop(0)
                y = [float(v) for v in y]
                self._poincare_pts.append(y)
                if every and self.period_index % every == 0:
                    self.pub_poincare.publish(poincare_fast_to_msg(
                        t, self.period_index, T_ex, 0.0, N, y[2] * xd, y[3] * vd, y[4] * xd, y[5] * vd,
                        (y[0] * xd / sc.R_s, y[6] * xd / sc.R_c), (y[1] * vd / sc.R_s, y[7] * vd / sc.R_c),
                        SHAFTS, self.motor_speed_rad_s, self.mesh_frequency_hz))
                    self.poincare_published += 1
        self.pub_clock.publish(self._Clock(clock=stamp_from_seconds(st.time_s)))

    def _maybe_ground_truth(self) -> None:
        iv = self._cfg["ground_truth_interval_s"]
        if iv <= 0 or self._truth_busy or time.monotonic() - self._last_truth < iv:
            return
        st = self.stepper
        if st.k != 0:
            return
        self._truth_busy = True
        self._last_truth = time.monotonic()
        args = (st.dyn, st.op, np.array(st.y), st.time_s, list(self._poincare_pts), self._cfg["ground_truth_periods"])
        threading.Thread(target=self._ground_truth, args=args, daemon=True).start()

    def _ground_truth(self, dyn, op, y, t, pts, periods) -> None:
        from sim_core.analysis.classify import classify
        from sim_core.analysis.tangent import benettin

        from wear_reducer.msg_convert import lyapunov_to_msg

        try:
            r = benettin(dyn, op, self.settings, periods=periods, transient_periods=0, y0=y)
            cls = classify(np.array(pts), r.per_period) if len(pts) >= 32 else None
            motion, period = _motion(cls, r.per_period)
            T = 1.0 / self.mesh_frequency_hz
            per_s = self._cfg["lyapunov_units"] == "1/s"
            self.pub_truth.publish(lyapunov_to_msg(
                t, r.per_second if per_s else r.per_period, motion_class=motion, method="tangent_space",
                units="1/s" if per_s else "1/T_ex", window_duration=periods * T, window_samples=periods,
                signal="tangent vector of the model state (Benettin)", period=period))
        except Exception as exc:  # noqa: BLE001 - e.g. divergence of the tangent run: report it
            self.get_logger().warning(f"ground truth failed: {exc}")
        finally:
            self._truth_busy = False

    def publish_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from wear_reducer.msg_convert import stamp_from_seconds

        st = self.stepper
        cfg = self._cfg
        level = DiagnosticStatus.OK
        msg = self.status
        if self.error is not None:
            level, msg = DiagnosticStatus.ERROR, f"diverged, integration stopped: {self.error}"
        elif cfg["real_time_factor"] > 0 and self.status == "running" and 0 < self.real_time_factor < 0.8 * cfg["real_time_factor"]:
            level, msg = DiagnosticStatus.WARN, (f"running below the target real-time factor "
                                                 f"({self.real_time_factor:.3g} < {cfg['real_time_factor']:g})")
        vals = {
            "status": self.status, "real_time_factor": f"{self.real_time_factor:.6g}",
            "target_real_time_factor": f"{cfg['real_time_factor']:g}", "sim_time_s": f"{st.time_s:.9g}",
            "omega_m": f"{st.op.omega_m:.9g}", "motor_speed_rpm": f"{self.motor_speed_rad_s * 30 / math.pi:.6g}",
            "mesh_frequency_hz": f"{self.mesh_frequency_hz:.9g}", "decimation": str(self.decimation),
            "sample_rate_hz": f"{self.mesh_frequency_hz * st.settings.steps_per_period / self.decimation:.9g}",
            "steps_per_period": str(st.settings.steps_per_period), "period_index": str(self.period_index),
            "samples_published": str(self.samples_published), "messages_published": str(self.messages_published),
            "poincare_published": str(self.poincare_published), "wear_states_applied": str(self.wear_applied),
            "backlash_sun_planet": f"{st.dyn.backlash.sun_planet:.9g}",
            "backlash_planet_ring": f"{st.dyn.backlash.planet_ring:.9g}",
            "k_sun_planet_mean_n_per_m": f"{st.dyn.sun_planet.mean_n_per_m:.9g}",
            "k_planet_ring_mean_n_per_m": f"{st.dyn.planet_ring.mean_n_per_m:.9g}",
            "wear_mesh_cycles": f"{self._wear['mesh_cycles']:.6g}" if self._wear else "0",
        }
        s = DiagnosticStatus(level=level, name=f"{self.get_name()}: integrator", message=msg,
                             hardware_id="wear_reducer_twin",
                             values=[KeyValue(key=k, value=v) for k, v in vals.items()])
        a = DiagnosticArray(status=[s])
        a.header.stamp = stamp_from_seconds(st.time_s)
        try:
            self.pub_diag.publish(a)
        except Exception:  # noqa: BLE001 - context shut down while closing
            pass


def _motion(cls, lam_per_period: float):
    """(motion class name of msg_convert.MOTION_CLASSES, period) of a sim_core Classification."""
    if cls is None:
        if not math.isfinite(lam_per_period):
            return "unknown", 0
        return ("chaotic", 0) if lam_per_period > 0.01 else (("periodic", 0) if lam_per_period < -0.01
                                                              else ("quasi_periodic", 0))
    label = cls.label if hasattr(cls, "label") else str(cls[0])
    n = int(getattr(cls, "period", 0) or 0)
    if label.startswith("period"):
        return "periodic", n
    return {"chaotic": ("chaotic", 0), "quasi-periodic": ("quasi_periodic", 0),
            "diverged": ("diverged", 0)}.get(label, ("unknown", 0))


def main(argv=None) -> int:
    return run_standalone(lambda: SimNode(), argv, NODE_NAME)


if __name__ == "__main__":
    import sys

    sys.exit(main())
