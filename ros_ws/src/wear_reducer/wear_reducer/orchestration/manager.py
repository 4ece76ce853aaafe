"""The twin's lifecycle manager: it brings the managed nodes up in order and says why not.

``wear-reducer twin`` starts the recorder, wear_node, analysis_node and sim_node with
``autostart:=false`` (unconfigured), then (:meth:`Manager.bring_up`):

1. waits for the lifecycle services of every node started as a process
   (``<node>/change_state`` of lifecycle_msgs, relative: under the twin's namespace);
2. configures every node: a process as soon as it answered, while the others are still
   starting, so that they build their models in parallel (their compiled code is loaded
   in their constructors); nodes in the twin's process (``--layout single``) by
   ``trigger_configure()``;
3. activates them one by one in the order given (recorder, wear_node, analysis_node,
   sim_node), each after the previous one answered: the readers take data, wear_node's
   latched state is out, and only then does sim_node start its integration thread, which
   still integrates nothing before every reader reports ready and its publishers are
   matched (the handshake of :mod:`wear_reducer.framework.flow`).

A failed transition is reported with the node's reason (in-process: its
``transition_error``; a process: the line of its log where it said why), and the twin
exits non-zero.  rclpy has no bond: the twin watches its nodes itself: a child process that
exits is reported, a dead recorder is replaced and brought up again
(twin_children.Recorders and :meth:`bring_up` on the new one), and every node's
``~/transition_event`` is followed: one cleaned up or shut down from outside the twin
stops the run with its name (:meth:`left`); a deactivated one holds the run until it is
activated again.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:
    from rclpy.client import Client

__all__ = ["Manager", "Target"]

TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")
GOAL = {"configure": "inactive", "activate": "active", "deactivate": "inactive", "cleanup": "unconfigured",
        "shutdown": "finalized"}  # the primary state each transition ends in on success
# the transition state each passes through; shutdown ends in finalized whether its callback
# succeeds or fails (rcl_lifecycle), so its event cannot stand for the answer
VIA = {"configure": "configuring", "activate": "activating", "deactivate": "deactivating", "cleanup": "cleaningup"}


class Target:
    """A managed node of the twin: in this process (``node``) or a child process (``child``:
    a callable giving the current twin_children.Child, which may be replaced)."""

    get_client: Client  # the GetState client, set by Manager.remote (remote targets only)

    def __init__(self, name: str, node: Any = None, child: Callable[[], Any] | None = None) -> None:
        self.name, self.node, self.child = name, node, child
        self.client: Any = None


class Manager:
    """Drives the transitions of the twin's nodes from the twin's own node and executor."""

    def __init__(self, node: Any, executor: Any, stop: Any, service_timeout_s: float = 60.0,
                 transition_timeout_s: float = 120.0) -> None:
        self.node, self.ex, self.stop = node, executor, stop
        self.service_timeout_s = service_timeout_s
        self.transition_timeout_s = transition_timeout_s
        self.timings: dict[str, float] = {}  # wall seconds of the phases of the last bring_up
        self.states: dict[str, str] = {}  # node -> the state its last ~/transition_event went to
        self.events: dict[str, list[tuple[str, str]]] = {}  # node -> its ~/transition_events (start, goal)
        self.lost_answers = 0  # transitions done whose ~/change_state answer never came
        from wear_reducer.messages.seal import Seal

        self.seal = Seal.from_env()  # the run key: the nodes take only sealed transitions
        self._counter = 0

    # -- targets -----------------------------------------------------------------------
    def local(self, node: Any) -> Target:
        return self._watch(Target(node.get_name(), node=node))

    def remote(self, name: str, child: Callable[[], Any]) -> Target:
        from lifecycle_msgs.srv import ChangeState, GetState

        t = Target(name, child=child)
        t.client = self.node.create_client(ChangeState, f"{name}/change_state")
        t.get_client = self.node.create_client(GetState, f"{name}/get_state")
        return self._watch(t)

    def _watch(self, t: Target) -> Target:
        """Follow the node's ``~/transition_event``s (rclpy has no bond: this, and the twin's
        watch of its child processes, is how the manager knows its nodes)."""
        from lifecycle_msgs.msg import TransitionEvent

        def on_event(msg: Any, name: str = t.name) -> None:
            self.states[name] = str(msg.goal_state.label)
            self.events.setdefault(name, []).append((str(msg.start_state.label), str(msg.goal_state.label)))

        self.node.create_subscription(TransitionEvent, f"{t.name}/transition_event", on_event, 10)
        return t

    def left(self) -> str | None:
        """After the bring-up: a node that someone else cleaned up or shut down (a deactivated
        node only holds the run, which goes on when it is activated again), or None."""
        for name, label in self.states.items():
            if label in ("unconfigured", "finalized"):
                return f"{name} went {label} (a lifecycle transition from outside the twin); the run cannot go on"
        return None

    # -- bringing up ---------------------------------------------------------------------
    def bring_up(self, targets: list[Target]) -> str | None:
        """Configure all, then activate in order; None when all are active, else why not
        (also None after a stop request: the twin then shuts down as usual)."""
        remote = [t for t in targets if t.node is None]
        t0 = time.monotonic()
        futures: dict[str, Any] = {}  # each process configures as soon as it is up, while the others start
        why = self._wait_for_services(remote, lambda t: futures.setdefault(t.name, self._send(t, "configure")))
        self.timings = {"services_s": round(time.monotonic() - t0, 3)}
        if why or self.stop.is_set():
            return why
        for t in targets:
            if t.node is not None:
                why = self._local(t, "configure")
                if why:
                    return why
        for t in remote:
            why = self._result(t, "configure", futures[t.name])
            if why or self.stop.is_set():
                return why
        self.timings["configure_s"] = round(time.monotonic() - t0 - self.timings["services_s"], 3)
        t1 = time.monotonic()
        for t in targets:
            why = self._local(t, "activate") if t.node is not None else \
                self._result(t, "activate", self._send(t, "activate"))
            if why or self.stop.is_set():
                return why
        self.timings["activate_s"] = round(time.monotonic() - t1, 3)
        return None

    def transition(self, t: Target, what: str) -> str | None:
        """One transition of one node; None on success, else the reason."""
        if t.node is not None:
            return self._local(t, what)
        why = self._wait_for_services([t])
        return why or self._result(t, what, self._send(t, what))

    # -- in this process -----------------------------------------------------------------
    def _local(self, t: Target, what: str) -> str | None:
        from rclpy.lifecycle import TransitionCallbackReturn

        r = getattr(t.node, f"trigger_{what}")()
        if r == TransitionCallbackReturn.SUCCESS:
            return None
        return f"{t.name}: {getattr(t.node, 'transition_error', None) or f'{what} failed'}"

    # -- over the lifecycle services ---------------------------------------------------------
    def _gone(self, t: Target) -> str | None:
        c = t.child() if t.child is not None else None
        if c is not None and not c.alive():
            return f"{t.name} exited with {c.p.returncode} while being brought up{_reason(c)}; see {c.log_path}"
        return None

    def _spin_until(self, done: Callable[[], bool], timeout: float, targets: list[Target]) -> str | None:
        t_end = time.monotonic() + timeout
        while not done():
            if self.stop.is_set():
                return ""
            for t in targets:
                why = self._gone(t)
                if why:
                    return why
            if time.monotonic() > t_end:
                return "timeout"
            self.ex.spin_once(timeout_sec=0.05)
        return None

    def _wait_for_services(self, targets: list[Target], on_up: Callable[[Target], Any] | None = None) -> str | None:
        """Until every target has answered a ~/get_state request.  Not just "service ready":
        after a SIGKILL (the recorder restart) the dead process's servers stay in the graph
        until their lease ends, and a request sent before the new process was discovered
        would reach only the dead one.  An answer comes from a live process, and the new
        process's endpoints are discovered together.  ``on_up(target)`` when it answered."""
        from lifecycle_msgs.srv import GetState

        answered: set[str] = set()
        sent: dict[str, tuple[float, Any]] = {}

        def poll() -> bool:
            now = time.monotonic()
            for t in targets:
                if t.name in answered:
                    continue
                last = sent.get(t.name)
                if last is not None and last[1].done():
                    answered.add(t.name)
                    if on_up is not None:
                        on_up(t)
                    continue
                if t.get_client.service_is_ready() and (last is None or now - last[0] > 0.25):
                    if last is not None:
                        t.get_client.remove_pending_request(last[1])
                    sent[t.name] = (now, t.get_client.call_async(GetState.Request()))
            return len(answered) == len(targets)

        why = self._spin_until(poll, self.service_timeout_s, targets)
        if why == "timeout":
            late = [t.name for t in targets if t.name not in answered]
            return f"no answer from the lifecycle services of {', '.join(late)} after {self.service_timeout_s:g} s"
        return why or None

    def _send(self, t: Target, what: str) -> Any:
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        req = ChangeState.Request()
        req.transition.id = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
                             "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP,
                             "shutdown": Transition.TRANSITION_INACTIVE_SHUTDOWN}[what]
        if self.seal.enforced:  # the nodes take only sealed transitions (wear_reducer.messages.seal.guard_lifecycle)
            self._counter = max(self._counter + 1, time.time_ns())
            req.transition.label = self.seal.token(t.name.rsplit("/", 1)[-1], req.transition.id, self._counter)
        fut = t.client.call_async(req)
        fut.events_before = len(self.events.get(t.name, []))
        return fut

    def _outcome(self, t: Target, what: str, before: int | None) -> bool | None:
        """What the node's own events say of the transition sent when it had published
        ``before`` events: True (it went from the transition state into the goal), False (it
        left the transition state for another state: the callback failed or raised), None (not
        known yet, or not to be told by events: shutdown).  Only events after one into the
        transition state count, so an older event still queued is not taken for the answer."""
        via = VIA.get(what)
        if before is None or via is None:
            return None
        started = False
        for start, goal in self.events.get(t.name, [])[before:]:
            if goal == via:
                started = True
            elif started and start == via:
                return goal == GOAL[what]
        return None

    def _result(self, t: Target, what: str, fut: Any) -> str | None:
        """The answer to a transition sent by :meth:`_send`.  Fast DDS drops a service's
        response when it has not matched the client's response reader within 100 ms ("client
        will not receive response"; rmw_fastrtps #467), which a loaded machine sees at start:
        the node's own ``~/transition_event``s, published after the request was sent, then
        tell the outcome (:meth:`_outcome`)."""
        before = getattr(fut, "events_before", None)
        why = self._spin_until(lambda: fut.done() or self._outcome(t, what, before) is not None,
                               self.transition_timeout_s, [t])
        if why == "timeout":
            return f"{t.name}: no answer to {what} after {self.transition_timeout_s:g} s"
        if why is not None:
            return why or None
        ok = None
        if not fut.done():  # the events told: give the answer a moment, then count it lost
            self._spin_until(fut.done, 1.0, [t])
            if not fut.done():
                self.lost_answers += 1
                t.client.remove_pending_request(fut)
                ok = self._outcome(t, what, before)
        if ok is None:
            ok = fut.result() is not None and bool(fut.result().success)
        if ok:
            return None
        c = t.child() if t.child is not None else None
        time.sleep(0.1)  # the node logged its reason before it answered; let the log reach its file
        return f"{t.name}: {what} failed{_reason(c)}" + (f"; see {c.log_path}" if c is not None else "")


def _reason(child: Any) -> str:
    """The reason a node logged for its last failed transition (ManagedNode._transition)."""
    if child is None:
        return ""
    try:
        lines = child.log_path.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    for line in reversed(lines):
        for what in TRANSITIONS:
            key = f"{what} failed: "
            if key in line:
                return ": " + line.split(key, 1)[1].strip()
        if "error: " in line:  # a node that could not even be built (wrong parameter type)
            return ": " + line.split("error: ", 1)[1].strip()
    return ""
