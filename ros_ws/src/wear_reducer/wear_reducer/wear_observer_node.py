"""wear_observer_node: the reducer's clearance and mean flank wear from the signals a car has
(issue #15; sim_core.monitoring.observer, docs/observer.md).

It subscribes only to ``reducer/sensors`` (SensorSamples: never to the wear or state topics)
and publishes ``reducer/wear_estimate`` (WearEstimate, latched): every ``every_s`` of
simulation time, the estimate over the last ``window_s`` of samples (the equivalent clearance
b_sp + b_rp with its interval, the reversals used, the implied mean flank wear) or "not
observable" with the reason. Windows are cut on the samples' own times, so the estimates do
not depend on how fast the twin runs; a gated reader of sim_node (``wait_for``), so it is
never overrun. On stop the last window is estimated and published.

Parameters: ``window_s``, ``every_s``, ``ratio``, ``healthy_backlash_sum_m``, ``level``,
``ready_subscribers`` (the latched estimate's readers to wait for before reporting ready).
"""

from __future__ import annotations

from collections import deque
from typing import Any

from rclpy.node import Node

from wear_reducer.framework.params import Param, declare
from wear_reducer.framework.runtime import run_node
from wear_reducer.messages.topics import TOPIC_SENSORS, TOPIC_WEAR_ESTIMATE
from wear_reducer.messages.topics import rel as topic_name

__all__ = ["WearObserverNode", "PARAMS", "main"]

NODE_NAME = "wear_observer_node"

PARAMS = (
    Param("window_s", "float", 60.0, "simulation time of sensor samples each estimate uses (the latest)", 0.1, 1e6,
          "s", read_only=True),
    Param("every_s", "float", 2.0, "simulation time between estimates", 0.01, 1e6, "s", read_only=True),
    Param("ratio", "float", 3.0, "the reducer's ratio, motor speed / wheel speed", 1.0001, 1000.0, "1",
          read_only=True),
    Param("healthy_backlash_sum_m", "float", 1e-5, "b_sp + b_rp of the healthy reducer (the design's), for the "
          "implied wear", 0.0, 1.0, "m", zero_ok=True, read_only=True),
    Param("level", "float", 0.9, "level of the interval", 0.5, 0.999, "1", read_only=True),
    Param("ready_subscribers", "int", 0, "readers of reducer/wear_estimate to wait for before reporting ready",
          0, 100, "1", zero_ok=True, read_only=True),
)


class WearObserverNode(Node):
    """Estimates the clearance from reducer/sensors on simulation time."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw: Any):
        super().__init__(node_name, **kw)
        from sim_core.monitoring.observer import ObserverSettings
        from wear_reducer.framework.flow import sensor_reader
        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import SensorSamples, WearEstimate

        cfg = declare(self, PARAMS, overrides)
        self._cfg = cfg
        self.settings = ObserverSettings(ratio=cfg["ratio"], healthy_backlash_sum_m=cfg["healthy_backlash_sum_m"],
                                         level=cfg["level"])
        self._parts: deque = deque()  # SensorSamples of the current window, oldest first
        self._next_s = cfg["every_s"]
        self._t_last = 0.0
        self.estimates = 0
        self.latest: dict | None = None
        from wear_reducer.messages.seal import sealed_publisher, sealed_subscription

        self.pub = sealed_publisher(self, self.create_publisher(WearEstimate, topic_name(TOPIC_WEAR_ESTIMATE),
                                                                qos_profile("latched", 100)), TOPIC_WEAR_ESTIMATE)
        sub = sealed_subscription(self, SensorSamples, TOPIC_SENSORS, self._on_sensors, qos_profile("reliable", 1000))
        self.counts, self.margin, self.diagnostics, self.progress = sensor_reader(
            self, sub, TOPIC_SENSORS, self.pub, "observer", lambda: {"estimates": self.estimates}, cfg["ready_subscribers"])

    def _on_sensors(self, msg: Any) -> None:
        from wear_reducer.messages.fields import MessageLayoutError
        from wear_reducer.messages.sensors import sensor_samples_from_msg

        try:
            s = sensor_samples_from_msg(msg)
        except MessageLayoutError as exc:
            self.get_logger().warning(f"sensor samples dropped: {exc}")
            return
        finally:
            self.counts[TOPIC_SENSORS] += 1
        if not len(s):
            return
        self._parts.append(s)
        self.margin.took(float(s.time_s[0]), float(s.time_s[-1]))
        self._t_last = float(s.time_s[-1])
        while self._t_last >= self._next_s:
            self._estimate(self._next_s)
            self._next_s += self._cfg["every_s"]

    def _window(self, until_s: float) -> Any:
        import numpy as np

        from sim_core.monitoring.sensors import SensorSamples

        t0 = until_s - self._cfg["window_s"]
        while self._parts and float(self._parts[0].time_s[-1]) < t0:
            self._parts.popleft()
        fields = SensorSamples.__dataclass_fields__
        cols = {f: np.concatenate([getattr(p, f) for p in self._parts]) if self._parts else np.zeros(0) for f in fields}
        keep = (cols["time_s"] >= t0) & (cols["time_s"] <= until_s)
        # (a channel the sensors do not have, the housing without a transducer, stays empty)
        return SensorSamples(**{f: v[keep] if v.size == keep.size else v[:0] for f, v in cols.items()}), t0

    def _estimate(self, until_s: float) -> None:
        from sim_core.monitoring.observer import estimate_wear
        from wear_reducer.messages.sensors import wear_estimate_to_msg

        with self.margin.work():
            s, t0 = self._window(until_s)
            est = estimate_wear(s, self.settings)
        start = float(s.time_s[0]) if len(s) else max(t0, 0.0)
        self.pub.publish(wear_estimate_to_msg(est, until_s, start))
        self.estimates += 1
        self.latest = {"time": until_s, **est.as_dict()}

    def close(self) -> None:
        """The samples since the last estimate are estimated and published first."""
        if self._parts and self._t_last > self._next_s - self._cfg["every_s"]:
            self._estimate(self._t_last)
        self.progress.close()
        self.diagnostics.publish()
        self.diagnostics.close()


def main(argv: Any = None) -> int:
    return run_node(lambda: WearObserverNode(), argv, NODE_NAME, description=(__doc__ or "").split("\n\n")[0],
                    specs=PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
