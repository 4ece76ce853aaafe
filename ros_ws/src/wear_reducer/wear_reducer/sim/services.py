"""sim_node's services (a mixin of :class:`wear_reducer.sim_node.SimNode`): ``~/pause``
(std_srvs/SetBool, the ``paused`` parameter), ``~/reset`` (std_srvs/Trigger, back to the
static equilibrium at the next chunk boundary; simulated time goes on) and ``~/step``
(wear_reducer_interfaces/srv/Step, N excitation periods while paused).  Requests are
answered from the integration thread, through a callback group of their own, so that a
step never blocks the executor that delivers the wear states it may wait for."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sim_core.dynamics.stepper import state_samples_now

__all__ = ["SimServices"]

if TYPE_CHECKING:
    from rclpy.task import Future
    from std_srvs.srv import SetBool, Trigger

    from wear_reducer.sim.state import SimNodeState as _Host
    from wear_reducer_interfaces.msg import ReducerState
    from wear_reducer_interfaces.srv import Step
else:
    _Host = object  # a plain mixin at run time; for the type checker, SimNode's state


class SimServices(_Host):
    """The services of sim_node; the node's state lives in SimNode."""

    def _make_services(self) -> None:
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
        from std_srvs.srv import SetBool, Trigger

        from wear_reducer_interfaces.srv import Step

        # ~/reset and ~/step answer when the integration thread has done the work (coroutines
        # awaiting a future it completes).  An executor holds a callback's group for as long
        # as the coroutine runs, so they get a group of their own: the default group (the
        # WearState and reader-progress subscriptions, the timers) keeps running meanwhile,
        # and the integration thread may be waiting for exactly those messages (_wait).
        self._service_group = MutuallyExclusiveCallbackGroup()
        self.srv_pause = self.create_service(SetBool, "~/pause", self._srv_pause)
        self.srv_reset = self.create_service(Trigger, "~/reset", self._srv_reset, callback_group=self._service_group)
        self.srv_step = self.create_service(Step, "~/step", self._srv_step, callback_group=self._service_group)

    def _srv_pause(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        from rclpy.parameter import Parameter

        from wear_reducer.messages.seal import refuse_remote_control

        why = refuse_remote_control(self, "~/pause", "a pause" if req.data else "a resume")
        if why:
            resp.success, resp.message = False, why
            return resp

        r = self.set_parameters([Parameter("paused", value=bool(req.data))])[0]
        resp.success = bool(r.successful)
        resp.message = ("paused" if req.data else "running") if r.successful else r.reason
        return resp

    def _request(self, kind: str, periods: int = 0) -> Future:
        """A future the integration thread completes with (success, message, state or None)
        at its next chunk boundary."""
        from rclpy.task import Future

        fut = Future(executor=self.executor)
        # a done callback makes set_result (from the integration thread) wake the executor
        fut.add_done_callback(lambda _f: None)
        with self._lock:
            alive = self._thread is not None and self._thread.is_alive() and not self._stop.is_set() and \
                not self._ended
            if alive:
                self._requests.append((kind, periods, fut))
        if not alive:
            fut.set_result((False, "the integration thread is not running", None))
        self._wake.set()
        return fut

    async def _srv_reset(self, req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        from wear_reducer.messages.seal import refuse_remote_control

        why = refuse_remote_control(self, "~/reset", "a reset")
        if why:
            resp.success, resp.message = False, why
            return resp
        ok, msg, _ = await self._request("reset")
        resp.success, resp.message = bool(ok), msg
        return resp

    def _step_refusal(self, periods: int) -> str | None:
        from wear_reducer.messages.seal import refuse_remote_control

        why = refuse_remote_control(self, "~/step", f"a step of {periods} periods")
        if why:
            return why
        if periods < 1:
            return "periods must be at least 1"
        if not self._active.is_set():
            return "the node is not active (lifecycle): activate it first"
        if self.error is not None:
            return f"integration stopped ({self.error}); ~/reset starts it again"
        if self.finished.is_set():
            return "the run is finished (duration_s reached)"
        if not self._cfg["paused"]:
            return "step is allowed only while paused (call ~/pause or set the parameter paused first)"
        return None

    async def _srv_step(self, req: Step.Request, resp: Step.Response) -> Step.Response:
        n = int(req.periods)
        why = self._step_refusal(n)
        if why is None:
            ok, msg, state = await self._request("step", n)
        else:
            ok, msg, state = False, why, None
        resp.success, resp.message = bool(ok), msg
        resp.sim_time = float(self.stepper.time_s)
        resp.period_index = int(self.stepper.periods_total)
        if state is not None:
            resp.state = state
        return resp

    def _serve_requests(self) -> None:
        """In the integration thread, at a chunk boundary: the queued resets and steps."""
        with self._lock:
            reqs, self._requests = self._requests, []
        for kind, periods, fut in reqs:
            try:
                out = self._do_reset() if kind == "reset" else self._do_step(periods)
            except Exception as exc:  # noqa: BLE001 - the caller gets the reason
                out = (False, f"{kind} failed: {type(exc).__name__}: {exc}", None)
            fut.set_result(out)

    def _state_msg(self) -> ReducerState:
        from sim_core.dynamics.stream import SHAFT_NAMES
        from wear_reducer.messages.convert import reducer_state_to_msg

        s = state_samples_now(self.stepper)
        return reducer_state_to_msg(s.t_s, s.sun_planet_m, s.sun_planet_m_s, s.planet_ring_m, s.planet_ring_m_s,
                                    s.shaft_rad, s.shaft_rad_s, SHAFT_NAMES, self.motor_speed_rad_s,
                                    self.mesh_frequency_hz)

    def _do_reset(self) -> tuple[bool, str, Any]:
        from sim_core.dynamics.models.equilibrium import static_equilibrium

        keep = bool(self._cfg["reset_keeps_wear"])
        with self._lock:
            cfg, self._pending_cfg = self._pending_cfg, None
            speed_from = self._speed_from
            if not keep:
                self._wear_live = None
        rebuild = cfg is not None
        if not keep and self._wear is not None:
            self._wear = None
            rebuild = True
        if rebuild:
            self._rebuild(cfg or self._cfg, speed_from)
        st = self.stepper
        st.y = static_equilibrium(st.dyn, st.op, st.reducer_model)
        was = self.error
        self.error = None
        self.resets += 1
        msg = (f"reset to the static equilibrium at t = {st.time_s:.9g} s (period {st.periods_total}); wear "
               f"{'kept' if keep else 'reset to the healthy meshes'}" + (f"; cleared: {was}" if was else ""))
        self.get_logger().info(msg)
        return True, msg, self._state_msg()

    def _do_step(self, periods: int) -> tuple[bool, str, Any]:
        why = self._step_refusal(periods)
        if why is not None:
            return False, why, None
        self.status = "stepping"
        p0, done = self.stepper.periods_total, 0
        note = ""
        while done < periods and not self._stop.is_set():
            n = self._chunk(periods - done)
            if n == 0:
                note = "; duration_s reached"
                break
            if n < 0:
                note = f"; {self.error}" if self.error else "; stopped"
                break
            done += n
        self.status = "paused"
        ok = done == periods
        msg = f"stepped {done} of {periods} periods (period {p0} -> {self.stepper.periods_total}){note}"
        return ok, msg, self._state_msg()

    # -- integration ---------------------------------------------------------------------

    def _answer_pending(self, why: str, ended: bool = False) -> None:
        with self._lock:
            reqs, self._requests = self._requests, []
            self._ended = self._ended or ended
        for _kind, _n, fut in reqs:
            if not fut.done():
                fut.set_result((False, why, None))
