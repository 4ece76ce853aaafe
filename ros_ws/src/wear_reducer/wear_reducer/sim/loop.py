"""sim_node's integration loop (a mixin of :class:`wear_reducer.sim_node.SimNode`): the thread that
integrates chunk after chunk, waits at the handshakes (wear state due, readers behind,
paused), throttles to a target real-time factor, and ends the run.  Simulation time decides
what is computed; the waits only decide when (docs/twin.md, "Time in the twin")."""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Callable

from sim_core.mesh.phase_load import FlankLoadBlock
from wear_reducer.messages.topics import (
    TOPIC_WEAR_LOAD,
)

__all__ = ["SimLoop"]

if TYPE_CHECKING:
    from sim_core.dynamics.stream import Chunk
    from wear_reducer.sim.state import SimNodeState as _Host
else:
    _Host = object  # a plain mixin at run time; for the type checker, SimNode's state


class SimLoop(_Host):
    """The integration thread of sim_node; the node's state lives in SimNode."""

    def _wait(self, what: str, blocked: Callable[[], str], timeout: float | None = None) -> bool:
        """Wait while ``blocked()`` returns a non-empty reason; False on stop or timeout, and
        (but the start) when the node is deactivated: nothing has been done yet then.  Without
        a ``timeout`` of its own a wait is bounded by stall_timeout_s (wall time): past it
        the run ends "stalled" with what it waited for, at ERROR (nothing waits for ever)."""
        t0 = time.monotonic()
        since = None  # blocked from then on: what wait_wall_s counts (not the checks' own work)
        stall = self._cfg["stall_timeout_s"] if timeout is None else None
        try:
            while True:
                why = blocked()
                if not why:
                    return True
                now = time.monotonic()
                since = now if since is None else since
                self.waiting = f"{what}: {why}"
                if self._stop.is_set() or (what != "start" and not self._active.is_set()):
                    return False
                if timeout is not None and now - t0 > timeout:
                    return False
                if stall is not None and now - since > stall:
                    self._fail(f"stalled: waiting for {why} since t = {self.stepper.time_s:.9g} s (stall_timeout_s = "
                               f"{stall:g} s of wall time)", status="stalled")
                    return False
                self.gate.changed.wait(0.005)
                self.gate.changed.clear()
        finally:
            self.wait_wall_s[what] = self.wait_wall_s.get(what, 0.0) + (time.monotonic() - since if since else 0.0)
            self.check_wall_s[what] = self.check_wall_s.get(what, 0.0) + time.monotonic() - t0
            self.waiting = ""

    def _run(self) -> None:
        try:
            self._run_integration()
        finally:  # a request that came in as the thread ended (start time-out, stop) gets its answer
            self._answer_pending("the integration thread has stopped", ended=True)
            self.write_report()

    def _run_integration(self) -> None:
        self.status = "waiting for readers"
        if not self._wait("start", lambda: ", ".join(self.gate.not_ready()), self._cfg["start_timeout_s"]):
            if not self._stop.is_set():
                self.error = f"readers not ready after {self._cfg['start_timeout_s']:g} s: " + \
                    ", ".join(self.gate.not_ready())
                self.status = "failed"
                self.get_logger().error(self.error)
                self.publish_diagnostics()
            return
        self._rtf_window = [time.perf_counter(), self.stepper.time_s]
        while not self._stop.is_set():
            if self._requests:
                with self._chunk_lock:
                    self._serve_requests()
                continue
            cfg = self._cfg
            active = self._active.is_set()
            if self.error is not None or cfg["paused"] or self.finished.is_set() or not active:
                self.status = self._end_status if self.error else ("finished" if self.finished.is_set() else
                                                                   "paused" if active else "inactive")
                self._throttle_ref = None
                self._wake.wait(0.02)
                self._wake.clear()
                continue
            with self._chunk_lock:
                if not self._active.is_set():
                    continue
                self.status = "running"
                n = self._chunk()
                if n == 0:
                    self._finish()
            if n > 0:
                self._throttle()

    def _chunk(self, cap: int | None = None) -> int:
        """Integrate and publish one chunk (at most ``cap`` periods); its periods, 0 when
        duration_s is reached, -1 when nothing was integrated (stop, divergence)."""
        from sim_core.dynamics.divergence import DivergenceError

        try:
            follow = self._cfg["operating_point_input"]
            periods = self._next_chunk_periods(cap)
            if periods == 0 or (follow and self._input_finished()):
                return 0
            if not self._before_chunk():
                return -1
            chunk = self._advance_input(periods, self.decimation) if follow else \
                self.stepper.advance_periods(periods, self.decimation)
            if chunk is None:  # a wait for operating-point samples given up
                return -1
        except DivergenceError as exc:
            self._fail(f"divergence: {exc}")
            return -1
        except Exception as exc:  # noqa: BLE001 - report, do not publish garbage
            self._fail(f"integration failed: {type(exc).__name__}: {exc}")
            return -1
        self._publish(chunk)
        self._after_chunk(chunk)
        if chunk.peak_mesh_deflection_m > self._deflection_limit_m:  # published: it happened; then stop
            self._fail(f"deflection bound: a mesh deflection of {chunk.peak_mesh_deflection_m * 1e6:.4g} um in "
                       f"{chunk.start_s:.6g}-{chunk.end_s:.6g} s exceeds the {self._deflection_limit_m * 1e6:.4g} um "
                       f"of deflection_limit = {self._cfg['deflection_limit']:g} x the static deflection")
            return -1
        return max(chunk.periods, 1)  # a standstill chunk has none but took time

    def _fail(self, why: str, status: str = "diverged") -> None:
        """End the integration: ``status`` "diverged" (the physics left its bounds) or
        "stalled" (a wait past stall_timeout_s); the node keeps answering."""
        self.error = why
        self._end_status = status
        self.status = status
        self.get_logger().error(f"{self.error}; integration stopped")
        self.publish_diagnostics()

    def _next_chunk_periods(self, cap: int | None = None) -> int:
        """Periods of the next chunk: chunk_periods (at most ``cap``), cut at the next wear-block
        boundary and at duration_s (0 when the duration is reached)."""
        cfg = self._cfg
        st = self.stepper
        n = cfg["chunk_periods"] if cap is None else min(cfg["chunk_periods"], cap)
        B = cfg["wear_block_periods"]
        if B:
            n = min(n, B - st.periods_total % B)
        dur = cfg["duration_s"]
        if dur > 0:
            T = 1.0 / self.mesh_frequency_hz
            left = math.ceil((dur - st.time_s) / T - 1e-9)
            n = min(n, max(0, left))
        return n

    def _before_chunk(self) -> bool:
        """At a chunk boundary: back-pressure, parameter changes, the wear due now."""
        if not self._wait("readers", lambda: ", ".join(self.gate.behind())):
            return False
        B, lag = self._cfg["wear_block_periods"], self._cfg["wear_lag_blocks"]
        p = self.stepper.periods_total
        if B and not self._started:
            # The first chunk runs on the wear node's state (its initial_cycles, or the wear a
            # running node has accumulated), not on the healthy reducer: a held worn state at
            # standstill, where no block ever ends, is the reversal test's plant.
            if not self._wait("wear", lambda: "" if self._wear_start is not None else "the starting WearState"):
                return False
            with self._lock:
                self._started = True
                start, self._wear_start = self._wear_start, None
                assert start is not None  # the wait above returns once it is set; nothing clears it
                self._wear_in.clear()  # a running node's earlier blocks are not this run's
            self.start_wear_cycles = float(start["mesh_cycles"])
            if start["mesh_cycles"] > 0:  # a healthy start keeps the base model (bit for bit)
                self._wear = start
                self._rebuild(self._cfg, self._speed_from)
        due = p // B - 1 - lag if B and p % B == 0 and p // B >= 1 + lag else None
        if due is not None and self.wear_log and self.wear_log[-1][0] == p:
            due = None  # applied at this period already (standstill chunks pass no period)
        # every wait first: a wait given up (stop, deactivation) leaves nothing half done
        if due is not None and not self._wait("wear", lambda: "" if due in self._wear_in else
                                              f"WearState of block {due}"):
            return False
        with self._lock:
            cfg, self._pending_cfg = self._pending_cfg, None
            speed_from = self._speed_from
            live, self._wear_live = self._wear_live, None
            if due is not None:
                self._wear = self._wear_in.pop(due)
                for k in [k for k in self._wear_in if k < due]:
                    del self._wear_in[k]
        changed = cfg is not None
        if due is not None:
            self.wear_applied += 1
            self.wear_log.append((p, due))
            changed = True
        elif not B and live is not None:
            self._wear = live
            self.wear_applied += 1
            changed = True
        if changed:
            self._rebuild(cfg or self._cfg, speed_from, wear_only=cfg is None)
        return True

    def _after_chunk(self, chunk: Chunk) -> None:
        cfg = self._cfg
        st = self.stepper
        B = cfg["wear_block_periods"]
        if B and chunk.periods:  # a standstill chunk passes no period: no wear block ends in it
            acc = self._block_force
            acc[0] += chunk.mean_sun_planet_force_n * chunk.periods
            acc[1] += chunk.mean_planet_ring_force_n * chunk.periods
            acc[2] += chunk.periods
            # every chunk's bins are the steps_per_period phases, weighted per mesh cycle (Stepper._assemble)
            sp, rp, cnt = chunk.sun_planet_flank_load_sum_n, chunk.planet_ring_flank_load_sum_n, chunk.flank_load_count
            assert sp is not None and rp is not None and cnt is not None  # Stepper's chunks always carry them
            self._block_flank.add(sp, rp, cnt)
            if st.periods_total % B == 0:
                from wear_reducer.messages.convert import wear_load_to_msg

                b = st.periods_total // B - 1
                self.wear_blocks += 1  # first: the answer may come before publish returns
                self.pub_load.publish(wear_load_to_msg(b, self._block_start_s, chunk.end_s, float(acc[2]),
                                                       acc[0] / acc[2], acc[1] / acc[2],
                                                       flank_loads=self._block_flank.means()))
                self.published[TOPIC_WEAR_LOAD] += 1
                self._block_force = [0.0, 0.0, 0]
                self._block_flank = FlankLoadBlock()
                self._block_start_s = chunk.end_s
        g = cfg["ground_truth_every_periods"]
        if g and st.periods_total // g != (st.periods_total - chunk.periods) // g:
            self._ground_truth(chunk)

    def _finish(self) -> None:
        """duration_s reached: wait until the gated readers have everything, then finished."""
        done = self._wait("readers", lambda: ", ".join(self.gate.caught_up()), self._cfg["finish_timeout_s"])
        if not done and not self._active.is_set() and not self._stop.is_set():
            return  # deactivated meanwhile: finished once active again and the readers have it all
        self.finished.set()
        self.status = "finished"
        self.publish_diagnostics()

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
