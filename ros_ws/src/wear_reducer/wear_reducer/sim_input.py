"""sim_node's operating-point input (a mixin of :class:`wear_reducer.sim_node.SimNode`;
issue #14 item 1): with ``operating_point_input`` the node follows the OperatingPoint
samples on ``reducer/operating_point`` as a schedule in simulated time
(:class:`sim_core.schedule.ScheduleBuffer` -> :meth:`sim_core.stepper.Stepper.follow`, or
:meth:`~sim_core.stepper.Stepper.advance_standstill` where the schedule stands still).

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
from typing import Any

__all__ = ["SimInput", "T_OPERATING_POINT"]

T_OPERATING_POINT = "/reducer/operating_point"
#: simulation time [s] of one chunk at most while following: a message carries one motor
#: speed (its chunk's last period's), so a chunk is kept short enough for the speed to change
#: little in it (a car's 2 m/s^2 changes a 10 m/s speed by 1 % in 50 ms)
STANDSTILL_CHUNK_S = 0.05
#: how far ahead [s] a stop is looked for before a chunk (more than a chunk and its last period);
#: the schedule must be final that far ahead, so a source publishes at least two samples and
#: this much ahead of /clock
STOP_SEARCH_S = 0.25


class SimInput:
    """The operating-point input of sim_node; the node's state lives in SimNode."""

    def _make_input(self, cfg: dict) -> None:
        from sim_core.schedule import ScheduleBuffer
        from wear_reducer.topics import qos_profile
        from wear_reducer.topics import rel as topic_name
        from wear_reducer_interfaces.msg import OperatingPoint

        self._input_lock = threading.Lock()
        self.input_buffer = ScheduleBuffer()
        self.input_received = 0
        self.input_errors = 0
        self._input_done = False
        self._input_sub = None
        if cfg["operating_point_input"]:
            self._input_sub = self.create_subscription(  # type: ignore[attr-defined]
                OperatingPoint, topic_name(T_OPERATING_POINT), self._on_operating_point, qos_profile("latched", 1000))

    def _on_operating_point(self, msg: Any) -> None:
        from wear_reducer.msg_convert import MessageLayoutError, operating_point_from_msg

        try:
            d = operating_point_from_msg(msg)
        except MessageLayoutError as exc:
            self.input_errors += 1
            self.get_logger().warning(f"operating point dropped: {exc}")  # type: ignore[attr-defined]
            return
        with self._input_lock:
            self.input_received += 1
            if not self.input_buffer.ended:
                self.input_buffer.add(d["stamp"], d["motor_speed"], d["motor_torque"])
                if d["last"]:
                    self.input_buffer.ended = True
        self.gate.changed.set()  # type: ignore[attr-defined]  # wakes a _wait on the input

    def _input_finished(self) -> bool:
        """The schedule has ended and the run has reached its last sample, or no further whole
        period fits before duration_s."""
        with self._input_lock:
            buf = self.input_buffer
            return self._input_done or (buf.ended and self.stepper.time_s >= buf.final_until() - 1e-12)  # type: ignore[attr-defined]

    def _advance_input(self, periods: int, decimation: int) -> Any:
        """The next chunk of the schedule (None: a wait given up, stop or deactivation).  The
        schedule is read only where it is final (deterministic); without enough of it the
        node waits, as for a WearState."""
        st = self.stepper  # type: ignore[attr-defined]
        cfg = self._cfg  # type: ignore[attr-defined]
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
            if sch.is_standstill(st.dyn, st.time_s):
                state["chunk"] = "standstill"
            else:
                # at most STANDSTILL_CHUNK_S of simulated time per chunk (one motor speed per message)
                f = float(sch.omega_m(st.scales, st.time_s)) * st.scales.omega_d / (2 * math.pi)
                state["periods"] = n = max(1, min(periods, int(STANDSTILL_CHUNK_S * f)))
                # a stop ahead (within the next STOP_SEARCH_S) bounds the whole periods
                stop = sch.next_stop(st.dyn, st.time_s, min(limit, st.time_s + STOP_SEARCH_S))
                if stop is not None:
                    limit = stop
                plan = sch.plan(st.dyn, st.time_s, n, limit)
                if plan is not None:
                    state["chunk"], state["plan"] = "motion", plan  # follow() integrates this plan
                elif stop is not None:  # rolling to a stop within less than one more mesh cycle: hold the phase
                    state["chunk"] = "standstill"
                elif (limit == dur and dur < upto) or buf.ended:  # no further whole period before the end
                    state["chunk"] = "end"
                else:
                    return f"operating point samples for a whole period after t = {st.time_s:.6g} s"
            state["schedule"], state["until"] = sch, limit
            return ""

        if not self._wait("operating point", blocked):  # type: ignore[attr-defined]
            return None
        if state["chunk"] == "end":
            self._input_done = True
            return None
        sch, until = state["schedule"], state["until"]
        with self._input_lock:
            self.input_buffer.discard_before(st.time_s)
        if state["chunk"] == "motion":
            return st.follow(sch, state["periods"], decimation, until, state["plan"])
        # standstill: the phase frozen, time goes on (to the speed's return, a chunk at most; rolling
        # to a stop: a chunk, then decided again)
        horizon = min(st.time_s + STANDSTILL_CHUNK_S, until)
        t1 = horizon if not sch.is_standstill(st.dyn, st.time_s) else \
            min(sch.standstill_until(st.dyn, st.time_s, 1e-3, horizon), until)
        return st.advance_standstill(max(t1 - st.time_s, 1e-6), float(sch.motor_torque(st.time_s)),
                                     decimation=decimation)
