"""sim_node's operating-point input (a mixin of :class:`wear_reducer.sim_node.SimNode`;
issue #14 item 1): with ``operating_point_input`` the node follows the OperatingPoint
samples on ``reducer/operating_point`` as a schedule in simulated time
(:class:`sim_core.dynamics.schedule.ScheduleBuffer` -> :meth:`sim_core.dynamics.stepper.Stepper.follow`, or
:meth:`~sim_core.dynamics.stepper.Stepper.advance_standstill` where the schedule stands still).

It integrates a chunk only once the schedule is final beyond the chunk's end plus the
chunk's own length (the period plan evaluates the schedule a little beyond the periods it
keeps): the curve it follows does not depend on when the samples arrive, so the recording
is the same at any speed.  Without samples far enough ahead it waits (``waiting``: the
time it needs), as it waits for a WearState.  A sample flagged ``last`` ends the input:
the run finishes at that sample's time (or at ``duration_s`` if that comes first).
"""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING, Any

from sim_core.vehicle.operating_limits import OperatingLimits
from sim_core.vehicle.schedule_run import MAX_CHUNK_S, advance_chunk, decide_chunk
from sim_core.vehicle.schedule_run import STOP_SEARCH_S as _STOP_SEARCH_S
from wear_reducer.messages.topics import TOPIC_OPERATING_POINT

__all__ = ["SimInput", "TOPIC_OPERATING_POINT"]

if TYPE_CHECKING:
    from wear_reducer.sim.state import SimNodeState as _Host
else:
    _Host = object  # a plain mixin at run time; for the type checker, SimNode's state

#: the chunk cap and the stop search of every schedule run (sim_core.vehicle.schedule_run)
STANDSTILL_CHUNK_S = MAX_CHUNK_S
STOP_SEARCH_S = _STOP_SEARCH_S


class SimInput(_Host):
    """The operating-point input of sim_node; the node's state lives in SimNode."""

    def _make_input(self, cfg: dict) -> None:
        from sim_core.dynamics.schedule import ScheduleBuffer
        from wear_reducer.messages.seal import sealed_subscription
        from wear_reducer.messages.topics import qos_profile
        from wear_reducer_interfaces.msg import OperatingPoint

        self._input_lock = threading.Lock()
        self.input_buffer = ScheduleBuffer()
        self.input_received = 0
        self._input_done = False
        self._input_sub = None

        def bound(name: str) -> float:
            return cfg[name] if cfg[name] > 0 else math.inf

        self.operating_limits = OperatingLimits(
            motor_speed_max_rad_s=bound("operating_point_max_speed_rad_s"),
            motor_torque_max_nm=bound("operating_point_max_torque_nm"), power_max_w=bound("operating_point_max_power_w"),
            motor_accel_max_rad_s2=bound("operating_point_max_accel_rad_s2"),
            lookahead_max_s=bound("operating_point_max_lookahead_s"))
        if cfg["operating_point_input"]:
            self._input_sub = sealed_subscription(self, OperatingPoint, TOPIC_OPERATING_POINT, self._on_operating_point,
                                                  qos_profile("latched", 1000))

    def _on_operating_point(self, msg: Any) -> None:
        """A sample for the schedule, once it passes sim_core.vehicle.operating_limits (the vehicle's
        limits, the look-ahead bound) and comes after the last one; else rejected and counted."""
        from wear_reducer.messages.convert import operating_point_from_msg
        from wear_reducer.messages.fields import MessageLayoutError

        try:
            d = operating_point_from_msg(msg)
        except MessageLayoutError as exc:
            self.rejected.count(TOPIC_OPERATING_POINT, f"undecodable: {exc}")
            return
        with self._input_lock:
            buf = self.input_buffer
            prev = buf.last()
            if buf.ended:
                why = "a sample after the one flagged last"
            elif prev is not None and d["stamp"] <= prev[0]:
                why = f"stamp {d['stamp']:.9g} s not after the last sample's {prev[0]:.9g} s"
            else:
                why = self.operating_limits.check(d["stamp"], d["motor_speed"], d["motor_torque"],
                                                  self.stepper.time_s, prev)
            if not why:
                self.input_received += 1
                buf.add(d["stamp"], d["motor_speed"], d["motor_torque"])
                if d["last"]:
                    buf.ended = True
        if why:
            self.rejected.count(TOPIC_OPERATING_POINT, why)
            return
        self.gate.changed.set()  # wakes a _wait on the input

    def _input_finished(self) -> bool:
        """The schedule has ended and the run has reached its last sample, or no further whole
        period fits before duration_s."""
        with self._input_lock:
            buf = self.input_buffer
            return self._input_done or (buf.ended and self.stepper.time_s >= buf.final_until() - 1e-12)

    def _advance_input(self, periods: int, decimation: int) -> Any:
        """The next chunk of the schedule (None: a wait given up, stop or deactivation).  The
        schedule is read only where it is final (deterministic); without enough of it the
        node waits, as for a WearState."""
        st = self.stepper
        cfg = self._cfg
        dur = cfg["duration_s"]
        state: dict[str, Any] = {}

        def blocked() -> str:
            with self._input_lock:
                buf = self.input_buffer
                upto = buf.final_until()
                sch = buf.schedule()
            # every decision below reads the schedule in [t, t + STOP_SEARCH_S] (or to the end
            # of the input or of duration_s): it must be final there, or it would depend on
            # when the samples arrive
            need = min(st.time_s + STOP_SEARCH_S, dur) if dur > 0 else st.time_s + STOP_SEARCH_S
            if sch is None or upto <= st.time_s or (upto < need and not buf.ended):
                return f"operating point samples final to t = {need:.6g} s (now to {upto:.6g} s)"
            limit = min(upto, dur) if dur > 0 else upto  # (ended: upto is the last sample, where the run ends)
            d = decide_chunk(st, sch, periods, limit, at_end=(limit == dur and dur < upto) or buf.ended)
            if d.kind == "wait":
                return f"operating point samples for a whole period after t = {st.time_s:.6g} s"
            state["schedule"], state["decision"] = sch, d
            return ""

        if not self._wait("operating point", blocked):
            return None
        d = state["decision"]
        if d.kind == "end":
            self._input_done = True
            return None
        with self._input_lock:
            self.input_buffer.discard_before(st.time_s)
        return advance_chunk(st, state["schedule"], d, decimation)
