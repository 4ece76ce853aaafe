"""condition_node: condition indicators of gear diagnostics from the sensors (issue #15 item 5;
sim_core.monitoring.condition_stream, docs/condition.md).

It subscribes to ``reducer/sensors`` (SensorSamples; the housing channel needs sim_node's
``housing_sensor``) and publishes ``reducer/condition`` (ConditionIndicators, latched): for
every window of ``revolutions_per_window`` whole carrier revolutions the samples complete, per
signal of ``signals`` ("housing", "dte"), the time-synchronous average's RMS, crest factor,
kurtosis, FM0, FM4, NA4 (on the run's first window), energy ratio and sideband ratio.  Windows
are cut on the carrier angle of the samples (the resolver's over the ratio), in simulation time,
so the indicators do not depend on how fast the twin runs; a gated reader of sim_node
(``wait_for``), so it is never overrun.  Where the carrier does not turn, no window is made.

Parameters: ``signals``, ``ratio``, ``mesh_order``, ``revolutions_per_window``,
``samples_per_revolution``, ``mesh_harmonics``, ``sideband_orders``, ``shaft_orders``,
``ready_subscribers``.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node

from wear_reducer.framework.params import Param, ParamError, declare
from wear_reducer.framework.runtime import run_node
from wear_reducer.messages.topics import TOPIC_CONDITION, TOPIC_SENSORS
from wear_reducer.messages.topics import rel as topic_name

__all__ = ["ConditionNode", "PARAMS", "main", "condition_to_msg"]

NODE_NAME = "condition_node"

PARAMS = (
    Param("signals", "str", "housing", "comma-separated signals: 'housing' (the ring transducer: sim_node "
          "housing_sensor) and/or 'dte' (motor angle - ratio x wheel angle: with an ABS-class wheel sensor the tone "
          "ring's staircase, no gear information)", read_only=True),
    Param("ratio", "float", 3.0, "the reducer's ratio, motor speed / carrier speed", 1.0001, 1000.0, "1",
          read_only=True),
    Param("mesh_order", "int", 96, "mesh cycles per carrier revolution (Z_r, fixed ring)", 1, 10000, "1",
          read_only=True),
    Param("revolutions_per_window", "int", 4, "carrier revolutions per window (the TSA's average)", 1, 100000, "1",
          read_only=True),
    Param("samples_per_revolution", "int", 2048, "points of the TSA's angle grid per revolution", 64, 65536, "1",
          read_only=True),
    Param("mesh_harmonics", "int", 3, "mesh harmonics taken as the gear's components", 1, 100, "1", read_only=True),
    Param("sideband_orders", "int", 3, "sidebands m Z_r +- 1..K counted as regular (3: the first planet-pass "
          "sidebands of 3 planets)", 0, 1000, "1", zero_ok=True, read_only=True),
    Param("shaft_orders", "int", 1, "carrier orders 1..S removed as shaft components", 0, 1000, "1", zero_ok=True,
          read_only=True),
    Param("ready_subscribers", "int", 0, "readers of reducer/condition to wait for before reporting ready",
          0, 100, "1", zero_ok=True, read_only=True),
)


def condition_to_msg(rec: Any, settings: Any, frame_id: str = "") -> Any:
    """ConditionIndicators message of a sim_core.monitoring.condition_stream.ConditionRecord."""
    from wear_reducer.messages.convert import stamp_from_seconds
    from wear_reducer_interfaces.msg import ConditionIndicators

    m = ConditionIndicators()
    m.header.stamp = stamp_from_seconds(float(rec.end_s))
    m.header.frame_id = frame_id
    m.signal, m.units = rec.signal, rec.units
    m.window_start = float(rec.start_s)
    m.revolutions = int(rec.revolutions)
    m.samples_per_revolution = int(settings.samples_per_revolution)
    m.mesh_order = float(settings.mesh_order)
    for k, v in rec.indicators.as_dict().items():
        setattr(m, k, float(v))
    amps = rec.indicators.mesh_amplitudes
    m.mesh_amplitude = float(amps[0]) if amps else float("nan")
    return m


class ConditionNode(Node):
    """Condition indicators from reducer/sensors on simulation time."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw: Any):
        super().__init__(node_name, **kw)
        from sim_core.monitoring.condition import ConditionSettings
        from sim_core.monitoring.condition_stream import ConditionMonitor
        from wear_reducer.framework.flow import sensor_reader
        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import ConditionIndicators, SensorSamples

        cfg = declare(self, PARAMS, overrides)
        self._cfg = cfg
        signals = tuple(s.strip() for s in cfg["signals"].split(",") if s.strip())
        try:
            self.settings = ConditionSettings(
                samples_per_revolution=cfg["samples_per_revolution"], revolutions_per_window=cfg["revolutions_per_window"],
                mesh_order=cfg["mesh_order"], mesh_harmonics=cfg["mesh_harmonics"],
                sideband_orders=cfg["sideband_orders"], shaft_orders=cfg["shaft_orders"])
            self.monitor = ConditionMonitor(self.settings, cfg["ratio"], signals)
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        self.published = 0
        self.errors = 0
        from wear_reducer.messages.seal import sealed_publisher, sealed_subscription

        self.pub = sealed_publisher(self, self.create_publisher(ConditionIndicators, topic_name(TOPIC_CONDITION),
                                                                qos_profile("latched", 1000)), TOPIC_CONDITION)
        sub = sealed_subscription(self, SensorSamples, TOPIC_SENSORS, self._on_sensors, qos_profile("reliable", 1000))
        self.counts, self.margin, self.diagnostics, self.progress = sensor_reader(
            self, sub, TOPIC_SENSORS, self.pub, "condition", lambda: {"published": self.published}, cfg["ready_subscribers"])

    def _on_sensors(self, msg: Any) -> None:
        from wear_reducer.messages.fields import MessageLayoutError
        from wear_reducer.messages.sensors import sensor_samples_from_msg

        try:
            s = sensor_samples_from_msg(msg)
            if len(s):
                self.margin.took(float(s.time_s[0]), float(s.time_s[-1]))
            with self.margin.work():
                recs = self.monitor.feed(s)
        except (MessageLayoutError, ValueError) as exc:
            self.errors += 1
            if self.errors <= 3:
                self.get_logger().warning(f"sensor samples not used: {exc}")
            return
        finally:
            self.counts[TOPIC_SENSORS] += 1
        for r in recs:
            self.pub.publish(condition_to_msg(r, self.settings))
            self.published += 1

    def close(self) -> None:
        self.progress.close()
        self.diagnostics.publish()
        self.diagnostics.close()


def main(argv: Any = None) -> int:
    return run_node(lambda: ConditionNode(), argv, NODE_NAME, description=(__doc__ or "").split("\n\n")[0],
                    specs=PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
