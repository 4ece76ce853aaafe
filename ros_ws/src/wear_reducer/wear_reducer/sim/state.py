"""Sim_node's state as the type checker sees it (``SimNodeState``, defined under TYPE_CHECKING only).

The mixins of :class:`wear_reducer.sim_node.SimNode` (loop, lifecycle, services, reports, input)
use state that SimNode sets (in its ``__init__`` and ``_configure``) and methods of one another.
Each derives from ``SimNodeState`` under TYPE_CHECKING and from ``object`` at run time, so the
runtime classes and SimNode's MRO are as without it; at run time this module defines nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

__all__ = ["SimNodeState"]

if TYPE_CHECKING:
    import threading

    from rclpy.lifecycle.publisher import LifecyclePublisher

    from sim_core.dynamics.params import IntegrationSettings
    from sim_core.dynamics.schedule import ScheduleBuffer
    from sim_core.dynamics.stream import Chunk
    from sim_core.mesh.phase_load import FlankLoadBlock
    from sim_core.monitoring.sensors import SensorBank
    from wear_reducer.framework.flow import FlowGate
    from wear_reducer.framework.managed import ManagedNode
    from wear_reducer.messages.fields import WearStateFields
    from wear_reducer.messages.seal import Rejected, Seal

    class SimNodeState(ManagedNode):
        """For the type checker only: the state of :class:`SimNode` (set in its ``__init__`` and
        ``_configure``) and the methods of SimNode and of its mixins (sim/loop, lifecycle,
        services, reports, input) that the other mixins use; each mixin derives from it under
        TYPE_CHECKING, from ``object`` at run time."""

        finished: threading.Event
        _stop: threading.Event
        _lock: threading.Lock
        _chunk_lock: threading.Lock
        _active: threading.Event
        _wake: threading.Event
        _requests: list[tuple[str, int, Any]]
        _ended: bool
        _thread: threading.Thread | None
        stepper: Any
        status: str
        waiting: str
        error: str | None
        _end_status: str
        _cfg: dict[str, Any]
        _pending_cfg: dict[str, Any] | None
        _speed_from: str
        _wear_in: dict[int, WearStateFields]
        _wear_live: WearStateFields | None
        _wear: WearStateFields | None
        _wear_start: WearStateFields | None
        _started: bool
        model_revision: int
        model_since_period: int
        settings: IntegrationSettings
        _deflection_limit_m: float
        seal: Seal
        rejected: Rejected
        pub_clock: LifecyclePublisher
        pub_state: Any  # SealedPublisher (wear_reducer.messages.seal)
        pub_forces: Any
        pub_poincare: Any
        pub_load: Any
        pub_truth: Any
        pub_diag: Any
        pub_sensors: Any
        sensors: SensorBank | None
        published: dict[str, int]
        gate: FlowGate
        _Clock: Any  # rosgraph_msgs.msg.Clock
        samples_published: int
        wear_applied: int
        wear_updates_unmeasurable: int
        resets: int
        wear_log: list[tuple[int, int]]
        start_wear_cycles: float
        wear_blocks: int
        _block_force: list[float]  # the wear block's [sun-planet sum, planet-ring sum, periods]
        _block_flank: FlankLoadBlock
        _block_start_s: float
        wait_wall_s: dict[str, float]
        check_wall_s: dict[str, float]
        _rtf_window: list[float]
        real_time_factor: float
        _throttle_ref: tuple[float, float] | None
        decimation: int
        mesh_frequency_hz: float
        motor_speed_rad_s: float
        input_buffer: ScheduleBuffer
        input_received: int

        # SimNode's
        def start(self) -> None: ...
        def close(self) -> None: ...
        def _rebuild(self, cfg: dict[str, Any], speed_from: str, wear_only: bool = False) -> None: ...
        # sim/loop's
        def _wait(self, what: str, blocked: Callable[[], str], timeout: float | None = None) -> bool: ...
        def _chunk(self, cap: int | None = None) -> int: ...
        # sim/input's
        def _input_finished(self) -> bool: ...
        def _advance_input(self, periods: int, decimation: int) -> Any: ...
        # sim/reports'
        def _publish(self, c: Chunk) -> None: ...
        def _ground_truth(self, chunk: Any) -> None: ...
        def publish_diagnostics(self) -> None: ...
        def write_report(self) -> None: ...
        # sim/services'
        def _serve_requests(self) -> None: ...
        def _answer_pending(self, why: str, ended: bool = False) -> None: ...
