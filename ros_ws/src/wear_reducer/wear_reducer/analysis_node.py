"""analysis_node: the live motion verdict and model-free largest Lyapunov exponent.

    analysis_node [--ros-args -p window_periods:=500 -p estimate_every_periods:=1000 ...]

Windows are defined in simulation time by the run's own period count: estimate j is taken
at the end of excitation period e = j x ``estimate_every_periods`` on the last
``window_periods`` periods, i.e. on the ``signal`` samples of ``/reducer/state`` (planet
0) with crossing time of period e - W < t <= crossing time of period e, both crossing
times read from ``/reducer/poincare``.  So the windows, and the estimates, are the same
whatever the machine's speed.  A window is used only when it is complete: uniform sample
spacing, no missing sample, one operating point (mesh frequency); otherwise it is skipped
and counted (``windows_skipped_gap``).

With ``operating_point_input`` (a drive cycle) the node also takes the samples of
``/reducer/operating_point`` and judges each window's operating point on the schedule
sim_node follows (:func:`sim_core.analysis.steady.operating_window`: the relative change of
motor speed and torque over the window against ``steady_speed_rtol``,
``steady_torque_rtol`` and ``steady_torque_floor_nm``), by the stamps alone: a window waits
until the schedule is final over it.  A window whose operating point changes is published
as class unknown with the verdict ``operating-point-changing`` and the change in its
reason, without an estimate, and the hysteresis starts again after it; a quasi-steady one
is estimated on its mean period, resampled between its own crossing times (the period
varies a little), its samples complete within the speed's change.

The whole estimate of a window is :func:`sim_core.analysis.live.window_verdict`: the
exponent by Rosenstein's and Kantz's methods with its interval, on the signal resampled at
the same phases in every period, and the verdict of
:func:`sim_core.analysis.verdict.assess_motion` on the window's Poincare points (period,
trend, 0-1 test, exponent), relative to the attractor's extent per coordinate (the state's
half range over the window).  A window that spans a change of the model's parameters (the
``model_revision`` of ``/reducer/poincare``: a wear update) uses only what follows the
change, from where its Poincare points have settled.  The published class changes only when
``confirm_windows`` windows agree (:class:`sim_core.analysis.verdict.VerdictFilter`).  A
LyapunovEstimate with the evidence goes to ``/reducer/lyapunov``, stamped with the window's
end.  docs/analysis.md: what it is worth and what it costs.

Estimates run in a worker thread, pipelined with the intake of messages.  When
``max_pending_windows`` already wait, ``when_behind`` decides: "wait" (the default) takes
no more messages until the estimator has caught up, so that, as a gated reader of sim_node
(its ``wait_for``), the node holds the twin back and every window is estimated whatever
the machine's speed; "skip" drops the new window and counts it
(``windows_skipped_behind``), for live use where the twin must never wait for it.

A managed node (:mod:`wear_reducer.framework.managed`): its compiled code is loaded at start,
configure builds the estimator, activate starts taking messages.  While inactive, what arrives is held (not
counted as taken, so a sim_node that waits for this node holds within its in-flight window)
and an estimate finished meanwhile is held too (a lifecycle publisher would drop it); both
go on at the next activation, in order.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from wear_reducer.framework.managed import AUTOSTART, ManagedNode
from wear_reducer.framework.params import Param
from wear_reducer.framework.runtime import Worker, run_node
from wear_reducer.messages.seal import admit
from wear_reducer.messages.topics import TOPIC_LYAPUNOV, TOPIC_OPERATING_POINT, TOPIC_POINCARE, TOPIC_STATE
from wear_reducer.messages.topics import rel as topic_name

__all__ = ["AnalysisNode", "PARAMS", "SIGNALS", "main"]

if TYPE_CHECKING:
    from sim_core.analysis.live import WindowSettings
    from wear_reducer.framework.diagnostics import NodeDiagnostics
    from wear_reducer.framework.flow import ProgressReporter

NODE_NAME = "analysis_node"
SIGNALS = ("sun_planet_displacement", "planet_ring_displacement", "sun_planet_velocity", "planet_ring_velocity")
# the coordinates of a Poincare point, in order (then the shafts' twists and twist rates)
_POINT_FIELDS = ("sun_planet_displacement", "sun_planet_velocity", "planet_ring_displacement", "planet_ring_velocity")
# each displacement signal's time derivative in the same message (the velocities have none there)
_DERIVATIVE = {"sun_planet_displacement": "sun_planet_velocity", "planet_ring_displacement": "planet_ring_velocity"}

PARAMS = (
    Param("signal", "str", "sun_planet_displacement", "analysed stream of /reducer/state (planet 0)",
          choices=SIGNALS),
    Param("window_periods", "int", 500, "excitation periods in each window", 20, 100000, "1"),
    Param("estimate_every_periods", "int", 1000, "excitation periods between estimates (simulation time)",
          1, 10**9, "1"),
    Param("dimension", "int", 5, "delay-embedding dimension m", 1, 50, "1"),
    Param("delay", "int", 0, "embedding delay in samples; 0 = first 1/e autocorrelation crossing", 1, 100000, "1",
          zero_ok=True),
    Param("theiler", "int", 0, "Theiler window in samples; 0 = one mean period", 1, 1000000, "1", zero_ok=True),
    Param("horizon", "int", 0, "divergence horizon in samples; 0 = min(M/10, 5 mean periods)", 2, 1000000, "1",
          zero_ok=True),
    Param("min_samples_per_period", "float", 6.0, "fewer samples per excitation period than this are refused "
          "(the exponent would be meaningless)", 1.0, 1000.0, "1"),
    Param("units", "str", "1/s", "units of the published value", choices=("1/s", "1/T_ex")),
    Param("chaos_threshold", "float", 0.01, "an exponent whose whole confidence interval lies above this is "
          "positive (chaos needs it and the 0-1 test)", 0.0, 10.0, "1/T_ex"),
    Param("period_rtol", "float", 1e-3, "Poincare points that repeat to this fraction of the attractor's size are "
          "periodic", 1e-9, 0.5, "1"),
    Param("confirm_windows", "int", 2, "consecutive windows that must agree before the published class changes "
          "(hysteresis)", 1, 100, "1"),
    Param("analysis_samples_per_period", "float", 8.0, "the exponent's series is decimated to about this many "
          "samples per excitation period (cost; 0 = as published)", 4.0, 1000.0, "1", zero_ok=True),
    Param("max_pending_windows", "int", 2, "windows that may wait for the estimator thread; 0 = estimate in the "
          "message callback", 0, 1000, "1", zero_ok=True),
    Param("when_behind", "str", "wait", "with max_pending_windows waiting: 'wait' takes no more messages until "
          "one is done (a gated reader then holds the twin back: every window is estimated, the recording is "
          "the same at any speed); 'skip' drops the new window and counts it (live use, nothing recorded)",
          choices=("wait", "skip")),
    Param("operating_point_input", "bool", False, "judge each window's operating point on the samples of "
          "reducer/operating_point (a drive cycle): a window whose motor speed or torque changes beyond the "
          "steady_* tolerances is published as 'operating-point-changing' (class unknown), not classified",
          read_only=True),
    Param("steady_speed_rtol", "float", 0.01, "a window is steady when (max - min) / mean of the motor speed over it "
          "is at most this (the modes' 1 % damping: the band over which the forced response changes)", 1e-6, 10.0,
          "1"),
    Param("steady_torque_rtol", "float", 0.10, "... and (max - min) of the motor torque is at most this fraction of "
          "max(abs(mean), steady_torque_floor_nm)", 1e-6, 10.0, "1"),
    Param("steady_torque_floor_nm", "float", 10.0, "the torque below which changes are judged against this instead "
          "of the mean torque", 1e-6, 1e6, "N m"),
    Param("ready_subscribers", "int", 0, "subscribers /reducer/lyapunov must have before the node reports "
          "ready (the twin sets 1 when it records)", 0, 100, "1", zero_ok=True),
    AUTOSTART,
)


class AnalysisNode(ManagedNode):
    """The analysis node; ``overrides`` as SimNode's.  ``latest`` holds the last estimate (dict)."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw: Any) -> None:
        super().__init__(node_name, PARAMS, overrides, self._apply, **kw)
        self._lock = threading.Lock()
        self.progress: ProgressReporter | None = None
        self.diagnostics: NodeDiagnostics | None = None
        self._worker: Worker | None = None
        self._held_in: list = []  # (handler, raw message) that arrived while inactive
        self._held_out: list = []  # estimates finished while inactive
        self.latest: dict | None = None
        self.history: deque = deque(maxlen=10000)  # the latest dicts, oldest first (tests, benchmarks)
        _warm_up()  # compiled code loaded at start (in parallel with the twin's other processes), not at configure
        self.autostart()

    def _configure(self, cfg: dict) -> None:
        from wear_reducer.framework.flow import ProgressReporter, subscriptions_matched
        from wear_reducer.messages.decode import live_decoder
        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import LyapunovEstimate, OperatingPoint, PoincareBatch, ReducerState

        self._cfg = cfg
        self._held_in, self._held_out = [], []
        self._samples: deque = deque()  # (t, x, dx/dt or None, mesh frequency, extent) per state message
        self._crossings: dict[int, float] = {0: 0.0}  # period index -> crossing time [s] (0: the start)
        self._points: dict[int, np.ndarray] = {}  # period index -> Poincare point (planet 0)
        self._changes: list[int] = []  # period indices at which the model's parameters changed (ascending)
        self._t_last = -math.inf  # time of the last state sample received
        self._due: deque = deque()  # period indices of windows waiting for their samples
        self.latest = None
        self.history.clear()
        self.estimates = 0
        self.windows_skipped_behind = 0
        self.waited_behind = 0  # windows for which the node held its input back
        self.windows_skipped_gap = 0
        self.windows_changing = 0  # windows published as operating-point-changing
        self._op: tuple[list, list, list] = ([], [], [])  # operating-point samples: stamps [s], speeds, torques
        self._op_ended = False
        self.last_error: str | None = None
        self.on_state_hook = None  # called with (msg) after each state message (benchmarks)
        self.counts = {TOPIC_STATE: 0, TOPIC_POINCARE: 0}
        if cfg["operating_point_input"]:
            self.counts[TOPIC_OPERATING_POINT] = 0
        from sim_core.analysis.verdict import VerdictFilter

        self.verdicts = VerdictFilter(self._cfg["confirm_windows"])
        from wear_reducer.messages.seal import guard, sealed_publisher, sealed_subscription

        self.seal, self.rejected = guard(self)  # the run key (wear_reducer.messages.seal)
        self.pub = sealed_publisher(self, self.create_lifecycle_publisher(LyapunovEstimate, topic_name(TOPIC_LYAPUNOV),
                                                                          qos_profile("reliable", 100)), TOPIC_LYAPUNOV)
        # Raw subscriptions read with numpy (wear_reducer.messages.decode.fast_decoder): rclpy's
        # deserialisation of every float64[] element of ~80 kB messages was most of this
        # node's time.
        self._dec_state = live_decoder("wear_reducer_interfaces/msg/ReducerState", ReducerState)
        self._dec_poincare = live_decoder("wear_reducer_interfaces/msg/PoincareBatch", PoincareBatch)
        subs = [self.create_subscription(ReducerState, topic_name(TOPIC_STATE), self._on_state_raw, qos_profile("reliable", 1000),
                                         raw=True),
                self.create_subscription(PoincareBatch, topic_name(TOPIC_POINCARE), self._on_poincare_raw,
                                         qos_profile("reliable", 1000), raw=True)]
        if cfg["operating_point_input"]:
            subs.append(sealed_subscription(self, OperatingPoint, TOPIC_OPERATING_POINT, self._on_operating_point_msg,
                                            qos_profile("latched", 1000)))
        self.progress = ProgressReporter(
            self, self.counts,
            lambda: self.active and subscriptions_matched(subs) and
            self.pub.get_subscription_count() >= self._cfg["ready_subscribers"])
        self._worker = Worker("analysis_node-estimator", self._estimate_window, self._warn)
        from wear_reducer.framework.diagnostics import WARN, NodeDiagnostics

        self.diagnostics = NodeDiagnostics(self, "analysis", self._diagnostic_values,
                                           lambda: (WARN, self.last_error) if self.last_error else self.rejected.health())

    def _diagnostic_values(self) -> dict:
        la = self.latest or {}
        assert self._worker is not None  # configured: the diagnostics exist only then
        return {"estimates": self.estimates, "windows_skipped_gap": self.windows_skipped_gap,
                "windows_operating_point_changing": self.windows_changing,
                "windows_skipped_behind": self.windows_skipped_behind, "waited_behind": self.waited_behind,
                "pending": self._worker.pending(), "last_window_end_s": la.get("time", ""),
                "motion": la.get("motion", ""), "verdict": la.get("label", ""),
                "mle_per_period": la.get("per_period", ""), **self.rejected.values()}

    def _warn(self, text: str) -> None:
        self.last_error = text
        self.get_logger().warning(text)

    def close(self) -> None:
        """Stop; the windows already accepted are estimated and published first."""
        if self.progress is not None:
            self.progress.close()
        if self.diagnostics is not None:
            self.diagnostics.close()
        if self._worker is not None:
            self._worker.stop(timeout=10.0, drain=True)

    def _activate(self) -> None:
        """Publish the estimates held while inactive, then take the held messages, in order."""
        # the held messages first, then the node takes new ones itself: a message that arrives
        # meanwhile (another executor thread) is held too and taken in its turn, never before
        # older ones (which would then read as going back in time)
        while True:
            with self._state_lock:
                held_in, self._held_in = self._held_in, []
                if not held_in:
                    held, self._held_out = self._held_out, []  # estimates finished while inactive
                    for msg in held:
                        self.pub.publish(msg)
                    self.active = True
                    break
            for handler, data in held_in:
                handler(data, replay=True)

    def _hold(self, handler: Callable[..., None], data: Any) -> bool:
        """Hold a message that arrives while the node is not taking them (True: held)."""
        with self._state_lock:
            if self.active:
                return False
            self._held_in.append((handler, data))
            return True

    def _deactivate(self) -> None:
        with self._state_lock:
            self.active = False

    def _cleanup(self) -> None:
        self.close()
        self.progress = self.diagnostics = self._worker = None

    def _publish(self, msg: Any) -> None:
        """Publish an estimate, or hold it while the node is inactive (from the worker thread)."""
        with self._state_lock:
            if self.active:
                self.pub.publish(msg)
            else:
                self._held_out.append(msg)

    def _apply(self, changes: dict) -> str | None:
        with self._lock:
            self._cfg = {**self._cfg, **changes}
        return None

    # -- inputs --------------------------------------------------------------------------
    def _on_state_raw(self, data: bytes, replay: bool = False) -> None:
        if not replay and (not admit(self, data, TOPIC_STATE) or self._hold(self._on_state_raw, data)):
            return
        self._on_state(self._dec_state(data))

    def _on_poincare_raw(self, data: bytes, replay: bool = False) -> None:
        if not replay and (not admit(self, data, TOPIC_POINCARE) or self._hold(self._on_poincare_raw, data)):
            return
        self._on_poincare(self._dec_poincare(data))

    def _on_operating_point_msg(self, msg: Any, replay: bool = False) -> None:
        if not replay and self._hold(self._on_operating_point_msg, msg):
            return
        from wear_reducer.messages.convert import operating_point_from_msg
        from wear_reducer.messages.fields import MessageLayoutError

        self.counts[TOPIC_OPERATING_POINT] += 1
        try:
            d = operating_point_from_msg(msg)
        except MessageLayoutError as exc:
            self.rejected.count(TOPIC_OPERATING_POINT, f"undecodable: {exc}")
            return
        with self._lock:
            ts, ws, qs = self._op
            stale = self._op_ended or bool(ts and d["stamp"] <= ts[-1])  # bool: not the list itself
            if stale and ts and d["stamp"] == ts[-1] and d["motor_speed"] == ws[-1] and d["motor_torque"] == qs[-1]:
                return  # the last sample again (delivered twice around activation): nothing new
            if not stale:
                ts.append(d["stamp"])
                ws.append(d["motor_speed"])
                qs.append(d["motor_torque"])
                self._op_ended = bool(d["last"])
        if stale:  # as sim_node's ScheduleBuffer: only increasing stamps, nothing after the last
            self.rejected.count(TOPIC_OPERATING_POINT, "a sample after the one flagged last" if self._op_ended else
                                f"stamp {d['stamp']:.9g} s not after the last sample's {ts[-1]:.9g} s")
            return
        self._dispatch()

    def _op_final_until(self) -> float:
        """The time up to which the schedule through the samples is final (sim_core.dynamics.schedule.
        ScheduleBuffer.final_until: PCHIP's slope at a sample depends on its neighbours)."""
        ts = self._op[0]
        if self._op_ended:
            return ts[-1] if ts else -math.inf
        return ts[-2] if len(ts) >= 3 else -math.inf

    def _on_state(self, msg: Any) -> None:
        n, N = int(msg.num_samples), int(msg.num_planets)
        vals = getattr(msg, self._cfg["signal"])
        self.counts[TOPIC_STATE] += 1
        if n == 0 or N == 0 or len(msg.time) != n or len(vals) != n * N:
            return
        t = np.array(msg.time, dtype=np.float64)
        x = np.array(vals, dtype=np.float64)[0::N]
        # the signal's velocity where the message carries it: the resampling interpolates with
        # it (sim_core.analysis.live.phase_locked: 4x less interpolation error than without)
        dname = _DERIVATIVE.get(self._cfg["signal"])
        dvals = getattr(msg, dname) if dname else ()
        dx = np.array(dvals, dtype=np.float64)[0::N] if len(dvals) == n * N else None
        S = len(msg.shaft_names)
        cols = [np.asarray(getattr(msg, f), dtype=np.float64)[0::N] for f in _POINT_FIELDS]
        cols += [np.asarray(f, dtype=np.float64)[j::S] for f in (msg.shaft_displacement, msg.shaft_velocity)
                 for j in range(S) if len(f) == n * S]
        # the attractor's extent per Poincare coordinate, for the verdict's relative tolerance
        box = np.array([[c.min(), c.max()] for c in cols])
        with self._lock:
            if t[0] <= self._t_last:  # a new run (time went back): forget the old one
                self._samples.clear()
                self._crossings = {0: 0.0}
                self._points.clear()
                self._changes.clear()
                self._due.clear()
                self.verdicts.reset()
            self._samples.append((t, x, dx, float(msg.mesh_frequency), box))
            self._t_last = float(t[-1])
        self._dispatch()
        hook = self.on_state_hook
        if hook is not None:
            hook(msg)

    def _on_poincare(self, msg: Any) -> None:
        from wear_reducer.messages.fields import poincare_batch_arrays

        self.counts[TOPIC_POINCARE] += 1
        try:
            d = poincare_batch_arrays(msg)
        except ValueError:
            return
        if d["time"].size == 0:
            return
        E = self._cfg["estimate_every_periods"]
        with self._lock:
            since = int(d["model_since_period"])
            if since > 0 and (not self._changes or since > self._changes[-1]):
                self._changes.append(since)
            for i, (p, t) in enumerate(zip(d["period_index"].tolist(), d["time"].tolist())):
                self._crossings[p] = t
                self._points[p] = np.array([d["sun_planet_displacement"][i, 0], d["sun_planet_velocity"][i, 0],
                                            d["planet_ring_displacement"][i, 0], d["planet_ring_velocity"][i, 0],
                                            *d["shaft_displacement"][i], *d["shaft_velocity"][i]])
                if p % E == 0:
                    self._due.append(p)
        self._dispatch()

    # -- windows -------------------------------------------------------------------------
    def _dispatch(self) -> None:
        """Hand every due window whose samples have all arrived to the estimator."""
        while True:
            with self._lock:
                if not self._due:
                    return
                e = self._due[0]
                W = self._cfg["window_periods"]
                t_b = self._crossings.get(e)
                if t_b is None or self._t_last < t_b:
                    return  # its last samples are still on the way
                if self._cfg["operating_point_input"] and self._op_final_until() < t_b:
                    return  # the schedule over it is not final yet (decided by stamps, not by arrival)
                self._due.popleft()
                t_a = self._crossings.get(e - W)
                win = None if t_a is None else self._cut(t_a, t_b, e, W)
                self._trim(e)
            if win is None:
                if e - W >= 0:  # the window reaches before the run's start: not a gap
                    self.windows_skipped_gap += 1
                continue
            cap = self._cfg["max_pending_windows"]
            if cap == 0:
                self._estimate_window(win)
                continue
            assert self._worker is not None  # configured: messages are taken only then
            if self._worker.pending() >= cap:
                if self._cfg["when_behind"] == "skip":
                    self.windows_skipped_behind += 1
                    self.get_logger().warning(f"estimator behind: window at period {e} skipped "
                                              f"({self.windows_skipped_behind} so far)", throttle_duration_sec=5.0)
                    continue
                self.waited_behind += 1
                while self._worker.pending() >= cap and self._worker.thread.is_alive():
                    time.sleep(0.002)  # back-pressure: no message is taken meanwhile
            self._worker.put(win)

    def _cut(self, t_a: float, t_b: float, e: int, W: int) -> dict[str, Any] | None:
        """Samples with t_a < t <= t_b (complete, uniform, one operating point) or None; with
        operating_point_input a window whose operating point changes gives {"changing": ...}
        and a quasi-steady one may span several mesh frequencies."""
        opw = None
        if self._cfg["operating_point_input"]:
            from sim_core.analysis.steady import SteadyTolerance, operating_window

            c = self._cfg
            opw = operating_window(*self._op, t_a, t_b, SteadyTolerance(
                c["steady_speed_rtol"], c["steady_torque_rtol"], c["steady_torque_floor_nm"]))
            if not opw.steady:
                return {"changing": opw, "t_end": t_b, "end_period": e, "window_duration": t_b - t_a}
        ts, xs, dxs, fs, boxes = [], [], [], set(), []
        for t, x, dx, f, box in self._samples:
            if t[-1] <= t_a or t[0] > t_b:
                continue
            m = (t > t_a) & (t <= t_b)
            ts.append(t[m])
            xs.append(x[m])
            dxs.append(None if dx is None else dx[m])
            fs.add(f)
            boxes.append(box)
        if not ts or (len(fs) != 1 and opw is None):
            return None
        t, x = np.concatenate(ts), np.concatenate(xs)
        dxdt = None if any(d is None for d in dxs) else np.concatenate(cast("list[np.ndarray]", dxs))
        if t.size < 3:
            return None
        d = np.diff(t)
        dt = float(np.median(d))
        # no missing sample: uniform spacing inside (within the speed's change over a steady
        # window, where the spacing follows the period), the ends within one step of the crossings
        rel = 1e-6 if opw is None else 2.0 * opw.speed_change + 1e-6
        if dt <= 0 or np.max(np.abs(d - dt)) > rel * dt or t[0] - t_a > dt * (1 + rel) or \
                t_b - t[-1] > dt * (1 + rel):
            return None
        # a model change inside the window: only what follows it belongs to the current attractor
        change = max((c for c in self._changes if e - W < c < e), default=None)
        first = e - W + 1 if change is None else change
        idx = [p for p in range(first, e + 1) if p in self._points]
        pts = np.array([self._points[p] for p in idx])
        times = np.array([self._crossings.get(p, np.nan) for p in idx])
        b = np.stack(boxes)
        scale = 0.5 * (b[:, :, 1].max(axis=0) - b[:, :, 0].min(axis=0))
        crossings = None
        if opw is not None:  # the period varies a little: its mean, and the crossings for the resampling
            cr = [self._crossings.get(p) for p in range(first - 1, e + 1)]
            crossings = None if any(c is None for c in cr) else np.array(cr, dtype=float)
        freq = fs.pop() if opw is None else W / (t_b - t_a)
        return {"t": t, "x": x, "dxdt": dxdt, "dt": dt, "freq": freq, "points": pts, "point_times": times, "end_period": e,
                "t_end": t_b, "scale": scale[:pts.shape[1]] if pts.ndim == 2 else scale, "change": change,
                "crossings": crossings, "operating": opw}

    def _trim(self, e: int) -> None:
        """After the window ending at period e: drop what no later window can use (the
        next starts at e + E - W; called with the lock held)."""
        ref = min(e + self._cfg["estimate_every_periods"] - self._cfg["window_periods"], e)
        t_ref = self._crossings.get(ref)
        if t_ref is not None:
            while self._samples and self._samples[0][0][-1] <= t_ref:
                self._samples.popleft()
            k = int(np.searchsorted(np.asarray(self._op[0]), t_ref, side="right")) - 4  # PCHIP keeps its slopes
            if k > 0:
                for col in self._op:
                    del col[:k]
        for d in (self._crossings, self._points):
            for p in [p for p in d if p < ref]:
                del d[p]
        self._changes = [c for c in self._changes if c >= ref - self._cfg["window_periods"]]

    # -- estimate ------------------------------------------------------------------------
    def _settings(self) -> WindowSettings:
        from sim_core.analysis.live import WindowSettings

        c = self._cfg
        return WindowSettings(c["dimension"], c["delay"] or None, c["theiler"] or None, c["horizon"] or None,
                              c["analysis_samples_per_period"], c["chaos_threshold"], c["period_rtol"])

    def _estimate_window(self, w: dict) -> dict | None:
        """One verdict from a complete window (published): sim_core.analysis.live.window_verdict
        (both model-free exponents with their interval, the verdict on the window's Poincare
        points) and the hysteresis of sim_core.analysis.verdict.VerdictFilter."""
        from sim_core.analysis.live import published_exponent, samples_per_period_error, window_verdict
        from wear_reducer.messages.convert import lyapunov_to_msg

        if "changing" in w:
            return self._publish_changing(w)
        t, dt, T = w["t"], w["dt"], 1.0 / w["freq"]
        cfg = self._cfg
        too_few = samples_per_period_error(T / dt, cfg["min_samples_per_period"], " on /reducer/state")
        if too_few:
            self.last_error = too_few
            self.get_logger().warning(self.last_error, throttle_duration_sec=10.0)
            return None
        pts = w["points"] if len(w["points"]) else np.zeros((0, len(w["scale"])))
        r = window_verdict(t, w["x"], T, pts, w["point_times"], w["scale"], w["change"] is not None,
                           self._settings(), w.get("crossings"), w.get("dxdt"))
        if r.error:
            self.last_error = r.error
        v, est = r.verdict, r.mle
        if w.get("operating") is not None:  # the operating point it was judged steady on, for the reason
            from dataclasses import replace

            v = replace(v, reason=f"{v.reason}; {w['operating'].reason}")
        motion, period = self.verdicts.update(v)
        per_s = cfg["units"] == "1/s"
        f = 1.0 if per_s else T
        nan = math.nan
        pub = published_exponent(r, T, motion)  # never a positive exponent with a periodic window or class
        lam_s = pub.value
        reason = f"{v.reason}; {pub.note}" if pub.note else v.reason
        msg = lyapunov_to_msg(
            w["t_end"], lam_s * f, motion_class=motion, method="rosenstein+kantz",
            units="1/s" if per_s else "1/T_ex", window_duration=float(t[-1] - t[0] + dt),
            window_samples=r.samples, signal=f"{cfg['signal']}[0]",
            embedding_dimension=est.rosenstein_result.dimension if est is not None else cfg["dimension"],
            embedding_delay=est.rosenstein_result.delay * r.dt_s if est is not None else 0.0,
            fit_quality=float(est.r2[0]) if est is not None and math.isfinite(est.r2[0]) else nan, period=period,
            value_low=pub.low * f, value_high=pub.high * f,
            second_value=est.kantz * f if est is not None else nan, estimators_agree=bool(est is not None and est.agree),
            window_motion_class=v.motion, verdict=v.label, reason=reason, zero_one_k=v.zero_one_k,
            poincare_spread=v.spread, contraction_per_period=v.contraction_per_period, poincare_points=v.points)
        self._publish(msg)
        self.estimates += 1
        self.latest = {"time": w["t_end"], "end_period": w["end_period"], "per_second": lam_s, "per_period": lam_s * T,
                       "motion": motion, "period": period, "label": v.label, "window_motion": v.motion,
                       "window_period": v.period, "reason": reason, "samples": r.samples,
                       "samples_per_period": T / r.dt_s, "r2": est.r2[0] if est is not None else nan,
                       "wall": time.time()}
        self.history.append(self.latest)
        return self.latest

    def _publish_changing(self, w: dict) -> dict:
        """A window whose operating point changes: class unknown, verdict operating-point-changing,
        no estimate; the hysteresis starts again (the class before belongs to another operating point)."""
        from sim_core.analysis.live import changing_verdict
        from wear_reducer.messages.convert import lyapunov_to_msg

        opw = w["changing"]
        v = changing_verdict(opw.reason)
        self.verdicts.reset()
        cfg = self._cfg
        nan = math.nan
        msg = lyapunov_to_msg(
            w["t_end"], nan, motion_class="unknown", method="rosenstein+kantz",
            units="1/s" if cfg["units"] == "1/s" else "1/T_ex", window_duration=float(w["window_duration"]),
            window_samples=0, signal=f"{cfg['signal']}[0]", embedding_dimension=cfg["dimension"],
            window_motion_class="unknown", verdict=v.label, reason=v.reason)
        self._publish(msg)
        self.estimates += 1
        self.windows_changing += 1
        self.latest = {"time": w["t_end"], "end_period": w["end_period"], "per_second": nan, "per_period": nan,
                       "motion": "unknown", "period": 0, "label": v.label, "window_motion": "unknown",
                       "window_period": 0, "reason": v.reason, "samples": 0, "samples_per_period": nan, "r2": nan,
                       "operating": opw, "wall": time.time()}
        self.history.append(self.latest)
        return self.latest


def _warm_up() -> None:
    """Load the numba-compiled estimator before the run starts (its first call costs about
    0.5 s of cache loading, which would otherwise hold the first window up)."""
    from sim_core.analysis.lyapunov_estimate import estimate_mle
    from sim_core.analysis.zero_one import zero_one_k

    x = np.sin(0.3 * np.arange(2000)) + 0.01 * np.cos(0.037 * np.arange(2000) ** 1.5)
    estimate_mle(x, 1.0, 3)
    zero_one_k(x[:100])


def main(argv: list[str] | None = None) -> int:
    # all callbacks synchronous, none takes a MessageInfo: the EventsExecutor (runtime.make_executor)
    return run_node(lambda: AnalysisNode(), argv, NODE_NAME, description=(__doc__ or "").split("\n\n")[0], specs=PARAMS,
                    events=True)


if __name__ == "__main__":
    import sys

    sys.exit(main())
