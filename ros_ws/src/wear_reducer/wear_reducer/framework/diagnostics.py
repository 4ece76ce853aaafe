"""/diagnostics of a node, for people: one DiagnosticStatus about once a second (wall clock).

Every node of the twin reports its health on /diagnostics (REP 107 style:
diagnostic_msgs/DiagnosticArray): ``name`` "<node name>: <role>", ``hardware_id`` the
node's fully qualified name (so two twins in two namespaces are told apart), and the
values the node chooses.  Nothing of the physics reads them; the timer is a wall-clock one
because diagnostics are for people (sim_node stamps its own with the simulated time).
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from wear_reducer.messages.topics import TOPIC_DIAGNOSTICS

__all__ = ["NodeDiagnostics", "WorkMargin"]

OK, WARN, ERROR = 0, 1, 2


class NodeDiagnostics:
    """Publishes ``values()`` ({key: value}) and ``health()`` ((level, message); level 0 OK,
    1 WARN, 2 ERROR) of ``node`` under ``role`` every ``period_s`` seconds of wall time."""

    def __init__(self, node: Any, role: str, values: Callable[[], dict[str, Any]],
                 health: Callable[[], tuple[int, str]] | None = None, period_s: float = 1.0) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        from wear_reducer.framework.runtime import wall_timer
        from wear_reducer.messages.topics import qos_profile

        self.node, self.role, self._values, self._health = node, role, values, health
        from wear_reducer.messages.seal import sealed_publisher

        self._pub = sealed_publisher(node, node.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS,
                                                                 qos_profile("latched", 1)), TOPIC_DIAGNOSTICS)  # topics.py
        self._timer = wall_timer(node, period_s, self.publish)

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        try:
            level, message = self._health() if self._health is not None else (OK, "ok")
            vals = self._values()
            s = DiagnosticStatus(level={OK: DiagnosticStatus.OK, WARN: DiagnosticStatus.WARN}.get(
                                     int(level), DiagnosticStatus.ERROR), name=f"{self.node.get_name()}: {self.role}",
                                 message=str(message), hardware_id=self.node.get_fully_qualified_name(),
                                 values=[KeyValue(key=str(k), value=str(v)) for k, v in vals.items()])
            a = DiagnosticArray(status=[s])
            a.header.stamp = self.node.get_clock().now().to_msg()
            self._pub.publish(a)
        except Exception:  # noqa: BLE001 - diagnostics never take a node down (e.g. while closing)
            pass

    def close(self) -> None:
        """Stop the timer after one last report (what happened since the last tick, such as a
        rejection, reaches the twin's monitor before the node goes)."""
        self.publish()
        try:
            self._timer.cancel()
        except Exception:  # noqa: BLE001
            pass


class WorkMargin:
    """How far ahead of real time a reader of batched samples runs (wear_observer_node,
    condition_node): the simulated span of the samples it took over the wall time of its own
    work on them, reported on /diagnostics as ``real_time_margin``."""

    def __init__(self) -> None:
        self.t_first, self.t_last = math.inf, math.nan  # simulation time of the samples taken [s]
        self.busy_s = 0.0  # wall time of the work [s]

    def took(self, t_first_s: float, t_last_s: float) -> None:
        self.t_first, self.t_last = min(self.t_first, t_first_s), t_last_s

    @contextmanager
    def work(self) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.busy_s += time.perf_counter() - t0

    def values(self) -> dict[str, str]:
        span = self.t_last - self.t_first if math.isfinite(self.t_first) else 0.0
        margin = span / self.busy_s if self.busy_s > 0 else math.inf
        return {"sim_time_s": f"{self.t_last:.6g}", "busy_wall_s": f"{self.busy_s:.4g}",
                "real_time_margin": f"{margin:.4g}"}
