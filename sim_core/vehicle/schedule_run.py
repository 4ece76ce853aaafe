"""Following a schedule chunk by chunk: the one set of decisions (motion, standstill, rolling
to a stop, end) that sim_node's operating-point input (wear_reducer.sim.input) and an offline
run of a whole drive cycle (:func:`run_schedule`; bench/drive_cycle_bounded.py) share.

A chunk is at most :data:`MAX_CHUNK_S` of simulated time (a chunk's message carries one motor
speed); a stop within :data:`STOP_SEARCH_S` bounds its whole periods; a car rolling to a
stop within less than one more mesh cycle holds the phase (standstill); at standstill the
phase is frozen and time goes on to the speed's return, a chunk at most.  Every decision
reads the schedule in [t, t + STOP_SEARCH_S] (or to the end of the input or of the run), so
a streaming source must be final that far ahead (sim_input waits until it is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:
    from sim_core.dynamics.schedule import OperatingSchedule, PeriodPlan
    from sim_core.dynamics.stepper import Stepper
    from sim_core.dynamics.stream import Chunk

__all__ = ["MAX_CHUNK_S", "STOP_SEARCH_S", "ChunkDecision", "decide_chunk", "advance_chunk", "run_schedule"]

#: simulation time [s] of one chunk at most while following: a message carries one motor
#: speed (its chunk's last period's), so a chunk is kept short enough for the speed to change
#: little in it (a car's 2 m/s^2 changes a 10 m/s speed by 1 % in 50 ms)
MAX_CHUNK_S = 0.05
#: how far ahead [s] a stop is looked for before a chunk (more than a chunk and its last period);
#: the schedule must be final that far ahead, so a source publishes at least two samples and
#: this much ahead of /clock
STOP_SEARCH_S = 0.25


@dataclass(frozen=True)
class ChunkDecision:
    """What the next chunk is: ``kind`` "motion" (``periods`` whole periods of ``plan``),
    "standstill", "end" (no further whole period before the end) or "wait" (a streaming
    input has not yet a whole period); ``until_s`` the schedule is not read beyond."""

    kind: str
    until_s: float
    periods: int = 0
    plan: "PeriodPlan | None" = None


def decide_chunk(st: "Stepper", sch: "OperatingSchedule", periods: int, limit_s: float,
                 at_end: bool) -> ChunkDecision:
    """The next chunk from the Stepper's time on ``sch``, read up to ``limit_s``; ``at_end``:
    nothing of the schedule comes after limit_s (its last sample, or the run's end)."""
    if sch.is_standstill(st.dyn, st.time_s):
        return ChunkDecision("standstill", limit_s)
    f = float(sch.omega_m(st.scales, st.time_s)) * st.scales.omega_d / (2 * math.pi)
    n = max(1, min(periods, int(MAX_CHUNK_S * f)))
    stop = sch.next_stop(st.dyn, st.time_s, min(limit_s, st.time_s + STOP_SEARCH_S))
    if stop is not None:
        limit_s = stop
    plan = sch.plan(st.dyn, st.time_s, n, limit_s)
    if plan is not None:
        return ChunkDecision("motion", limit_s, n, plan)
    if stop is not None:  # rolling to a stop within less than one more mesh cycle: hold the phase
        return ChunkDecision("standstill", limit_s)
    return ChunkDecision("end" if at_end else "wait", limit_s)


def advance_chunk(st: "Stepper", sch: "OperatingSchedule", d: ChunkDecision, decimation: int) -> "Chunk":
    """Integrate the chunk of a "motion" or "standstill" decision."""
    if d.kind == "motion":
        chunk = st.follow(sch, d.periods, decimation, d.until_s, d.plan)
        assert chunk is not None  # the plan was made for this time
        return chunk
    horizon = min(st.time_s + MAX_CHUNK_S, d.until_s)
    t1 = horizon if not sch.is_standstill(st.dyn, st.time_s) else \
        min(sch.standstill_until(st.dyn, st.time_s, 1e-3, horizon), d.until_s)
    return st.advance_standstill(max(t1 - st.time_s, 1e-6), sch.motor_torque, decimation=decimation)


def run_schedule(st: "Stepper", sch: "OperatingSchedule", until_s: float | None = None, periods: int = 128,
                 decimation: int = 1, on_chunk: Callable[["Chunk"], bool | None] | None = None) -> int:
    """Follow the whole schedule (to its last sample, or ``until_s``) chunk by chunk as sim_node
    does; ``on_chunk(chunk)`` sees every chunk and stops the run by returning True. Returns the
    number of chunks. Raises DivergenceError like the Stepper."""
    end = float(sch.time_s[-1]) if until_s is None else min(float(until_s), float(sch.time_s[-1]))
    chunks = 0
    while st.time_s < end - 1e-12:
        d = decide_chunk(st, sch, periods, end, at_end=True)
        if d.kind in ("end", "wait"):
            break
        chunk = advance_chunk(st, sch, d, decimation)
        chunks += 1
        if on_chunk is not None and on_chunk(chunk):
            break
    return chunks
