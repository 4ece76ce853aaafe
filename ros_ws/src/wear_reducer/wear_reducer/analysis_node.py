"""analysis_node: live, model-free largest Lyapunov exponent of the published motion.

    analysis_node [--ros-args -p window_periods:=300 ...]

Keeps a sliding window of ``signal`` (default the sun-planet relative displacement
X_sp of planet 0) from ``/reducer/state`` and, every ``estimate_period_s`` (wall
clock), runs Rosenstein's method (:func:`sim_core.analysis.lyapunov.rosenstein`) on
the last ``window_periods`` excitation periods of it, classifies the motion
(:func:`sim_core.analysis.classify.classify`, from the Poincare points of the same
window on ``/reducer/poincare`` and the exponent), and publishes a LyapunovEstimate on
``/reducer/lyapunov`` (value in 1/s or 1/T_ex, window, method, motion class).

The window restarts when the stream is not one uniform series any more: a gap or
backwards jump in time, a changed sample interval or a changed operating point (mesh
frequency), so that one estimate never mixes two motions.  Runs on simulation time.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque

import numpy as np
from rclpy.node import Node

from wear_reducer.params import Param, declare, on_set, run_standalone

__all__ = ["AnalysisNode", "PARAMS", "SIGNALS", "main"]

NODE_NAME = "analysis_node"
SIGNALS = ("sun_planet_displacement", "planet_ring_displacement", "sun_planet_velocity", "planet_ring_velocity")

PARAMS = (
    Param("signal", "str", "sun_planet_displacement", "analysed stream of /reducer/state (planet 0)",
          choices=SIGNALS),
    Param("window_periods", "int", 300, "excitation periods in the sliding window", 20, 100000, "1"),
    Param("estimate_period_s", "float", 1.0, "wall-clock period of the estimates", 0.05, 3600.0, "s"),
    Param("dimension", "int", 5, "delay-embedding dimension m", 1, 50, "1"),
    Param("delay", "int", 0, "embedding delay in samples; 0 = first 1/e autocorrelation crossing", 1, 100000, "1",
          zero_ok=True),
    Param("theiler", "int", 0, "Theiler window in samples; 0 = one mean period", 1, 1000000, "1", zero_ok=True),
    Param("horizon", "int", 0, "divergence horizon in samples; 0 = min(M/10, 5 mean periods)", 2, 1000000, "1",
          zero_ok=True),
    Param("min_samples_per_period", "float", 6.0, "fewer samples per excitation period than this are refused "
          "(the exponent would be meaningless)", 1.0, 1000.0, "1"),
    Param("units", "str", "1/s", "units of the published value", choices=("1/s", "1/T_ex")),
    Param("chaos_threshold", "float", 0.01, "classification tolerance on the exponent per excitation period",
          0.0, 10.0, "1/T_ex"),
)


def _motion_of(cls) -> tuple[str, int]:
    label = cls.label
    if label.startswith("period-"):
        return "periodic", int(cls.period)
    if label == "periodic-unresolved":
        return "periodic", 0
    return {"chaotic": ("chaotic", 0), "quasi-periodic": ("quasi_periodic", 0),
            "diverged": ("diverged", 0)}.get(label, ("unknown", 0))


class AnalysisNode(Node):
    """The analysis node; ``overrides`` as SimNode's.  ``latest`` holds the last estimate (dict)."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw):
        from rclpy.parameter import Parameter

        kw.setdefault("parameter_overrides", [Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        super().__init__(node_name, **kw)
        from wear_reducer_interfaces.msg import LyapunovEstimate, PoincareSample, ReducerState

        from wear_reducer.topics import qos_profile

        self._cfg = declare(self, PARAMS, overrides)
        self._lock = threading.Lock()
        self._chunks: deque = deque()  # (times, values) arrays of the current uniform series
        self._n = 0
        self._dt = None
        self._t_last = None
        self._freq = None
        self._poincare: deque = deque(maxlen=4096)  # (t, point)
        self.latest: dict | None = None
        self.estimates = 0
        self.resets = 0
        self.last_error: str | None = None
        self.on_state_hook = None  # called with (msg) after each state message (benchmarks)
        self.pub = self.create_publisher(LyapunovEstimate, "/reducer/lyapunov", qos_profile("reliable", 10))
        self.create_subscription(ReducerState, "/reducer/state", self._on_state, qos_profile("reliable", 1000))
        self.create_subscription(PoincareSample, "/reducer/poincare", self._on_poincare, qos_profile("reliable", 5000))
        on_set(self, PARAMS, self._apply)
        # Estimates run in a worker thread (wall clock): the executor keeps taking messages meanwhile.
        self._stop = threading.Event()
        self._worker = threading.Thread(target=self._work, name="analysis_node-estimator", daemon=True)
        self._worker.start()

    def _work(self) -> None:
        while not self._stop.wait(self._cfg["estimate_period_s"]):
            try:
                self.estimate()
            except Exception as exc:  # noqa: BLE001 - keep estimating; say why this one failed
                self.last_error = f"{type(exc).__name__}: {exc}"
                try:
                    self.get_logger().warning(f"estimate failed: {self.last_error}")
                except Exception:  # noqa: BLE001 - context gone while closing
                    return

    def close(self) -> None:
        self._stop.set()
        if self._worker.is_alive() and threading.current_thread() is not self._worker:
            self._worker.join(timeout=10)

    def _apply(self, changes: dict) -> str | None:
        with self._lock:
            self._cfg = {**self._cfg, **changes}
        return None

    def _reset(self) -> None:
        self._chunks.clear()
        self._n = 0
        self._dt = None
        self._poincare.clear()
        self.resets += 1

    def _on_state(self, msg) -> None:
        n = int(msg.num_samples)
        N = int(msg.num_planets)
        sig = self._cfg["signal"]
        vals = getattr(msg, sig)
        if n == 0 or N == 0 or len(msg.time) != n or len(vals) != n * N:
            return
        t = np.frombuffer(msg.time, dtype=np.float64).copy()
        x = np.frombuffer(vals, dtype=np.float64)[0::N].copy()
        f = float(msg.mesh_frequency)
        with self._lock:
            ok = self._t_last is not None and self._freq == f
            if ok and n > 1:
                d = np.diff(t)
                dt = float(np.median(d))
                ok = self._dt is None or abs(dt - self._dt) <= 1e-6 * self._dt
            if ok:
                dt = self._dt if self._dt is not None else (t[0] - self._t_last)
                gap = t[0] - self._t_last
                ok = dt > 0 and abs(gap - dt) <= 1e-6 * dt + 1e-12
            if not ok and self._t_last is not None:
                self._reset()
            if self._dt is None and n > 1:
                self._dt = float(np.median(np.diff(t)))
            elif self._dt is None and self._t_last is not None and t[0] > self._t_last:
                self._dt = float(t[0] - self._t_last)
            self._freq = f
            self._t_last = float(t[-1])
            self._chunks.append((t, x))
            self._n += n
            # keep a bit more than the window
            need = self._window_samples()
            while need and self._chunks and self._n - len(self._chunks[0][0]) >= need:
                self._n -= len(self._chunks.popleft()[0])
        hook = self.on_state_hook
        if hook is not None:
            hook(msg)

    def _window_samples(self) -> int:
        if not self._dt or not self._freq:
            return 0
        return int(round(self._cfg["window_periods"] / (self._freq * self._dt)))

    def _on_poincare(self, msg) -> None:
        s = msg.state
        N = int(s.num_planets)
        if N == 0 or len(s.sun_planet_displacement) < N:
            return
        p = (s.sun_planet_displacement[0], s.sun_planet_velocity[0], s.planet_ring_displacement[0],
             s.planet_ring_velocity[0], *s.shaft_displacement, *s.shaft_velocity)
        with self._lock:
            self._poincare.append((float(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9), np.array(p)))

    def window(self):
        """(times, values, dt, mesh frequency, Poincare points) of the current window, or None."""
        with self._lock:
            need = self._window_samples()
            if not need or self._n < need:
                return None
            t = np.concatenate([c[0] for c in self._chunks])[-need:]
            x = np.concatenate([c[1] for c in self._chunks])[-need:]
            pts = [p for (tp, p) in self._poincare if t[0] <= tp <= t[-1] + 0.5 * self._dt]
            return t, x, self._dt, self._freq, np.array(pts)

    def estimate(self) -> dict | None:
        """One estimate from the current window (published); None when the window is not full."""
        from sim_core.analysis.classify import classify
        from sim_core.analysis.lyapunov import SeriesError, rosenstein

        from wear_reducer.msg_convert import lyapunov_to_msg

        w = self.window()
        if w is None:
            return None
        t, x, dt, freq, pts = w
        cfg = self._cfg
        T = 1.0 / freq
        spp = T / dt
        if spp < cfg["min_samples_per_period"]:
            self.last_error = (f"{spp:.3g} samples per excitation period on /reducer/state: allowed at least "
                               f"min_samples_per_period = {cfg['min_samples_per_period']:g} (raise sim_node's "
                               f"publish_rate_hz)")
            self.get_logger().warning(self.last_error, throttle_duration_sec=10.0)
            return None
        try:
            r = rosenstein(x, dt, cfg["dimension"], cfg["delay"] or None, cfg["theiler"] or None,
                           cfg["horizon"] or None)
            lam_s, r2, delay, dim = r.per_time, r.r2, r.delay, r.dimension
        except SeriesError as exc:
            # e.g. a constant series (a static equilibrium): no divergence to measure
            self.last_error = str(exc)
            lam_s, r2, delay, dim = float("nan"), float("nan"), 0, cfg["dimension"]
        lam_T = lam_s * T
        cls = None
        if len(pts) >= 34:
            cls = classify(pts, lam_T if math.isfinite(lam_T) else None, tol=cfg["chaos_threshold"])
        if cls is not None:
            motion, period = _motion_of(cls)
        elif not math.isfinite(lam_T):
            motion, period = "unknown", 0
        else:
            thr = cfg["chaos_threshold"]
            motion, period = ("chaotic", 0) if lam_T > thr else (("periodic", 0) if lam_T < -thr else
                                                                  ("quasi_periodic", 0))
        per_s = cfg["units"] == "1/s"
        value = lam_s if per_s else lam_T
        msg = lyapunov_to_msg(float(t[-1]), value, motion_class=motion, method="rosenstein",
                              units="1/s" if per_s else "1/T_ex", window_duration=float(t[-1] - t[0] + dt),
                              window_samples=int(x.size), signal=f"{cfg['signal']}[0]", embedding_dimension=dim,
                              embedding_delay=delay * dt, fit_quality=r2 if math.isfinite(r2) else math.nan,
                              period=period)
        self.pub.publish(msg)
        self.estimates += 1
        self.latest = {"time": float(t[-1]), "per_second": lam_s, "per_period": lam_T, "motion": motion,
                       "period": period, "label": cls.label if cls is not None else motion,
                       "samples": int(x.size), "samples_per_period": spp, "r2": r2, "wall": time.time()}
        return self.latest


def main(argv=None) -> int:
    return run_standalone(lambda: AnalysisNode(), argv, NODE_NAME)


if __name__ == "__main__":
    import sys

    sys.exit(main())
