"""Managed (lifecycle) nodes: what sim_node, wear_node, analysis_node and the recorder share.

Every node of the twin is an ``rclpy.lifecycle.LifecycleNode`` (REP 2002 states
unconfigured, inactive, active, finalized; the standard services ``~/change_state``,
``~/get_state``, ... of lifecycle_msgs).  :class:`ManagedNode` maps the transitions to
four hooks of the node:

* the constructor only declares the parameters (a value that cannot be declared, of the
  wrong type or out of the descriptor's range, is declared as the default and kept as the
  reason the configure fails, until a valid value is set);
* ``on_configure``: the values are checked (:func:`wear_reducer.framework.params.checked_values`)
  and ``_configure(cfg)`` builds the model, the publishers (lifecycle publishers for the
  data: they drop what is published while the node is not active), subscriptions, timers
  and services.  Any error (a ParamError names the parameter and its allowed range) makes
  the transition return FAILURE with that reason in ``transition_error`` and in the log;
  what was created so far is destroyed, and the node stays unconfigured;
* ``on_activate``: the lifecycle publishers are enabled, then ``_activate()`` starts the
  work (the integration, taking data; latched states are published here);
* ``on_deactivate``: ``_deactivate()`` holds the work first (nothing is then published
  that would be dropped), then the publishers are disabled;
* ``on_cleanup``: ``_cleanup()`` stops threads and closes files, and every entity
  created by the configure is destroyed; ``on_shutdown`` does what is needed of both
  from any state and sets ``finalized`` (a node process then ends).

The ``autostart`` parameter (default true) configures and activates the node in its
constructor, so a node started alone (console script) runs as it always did and a
configure failure is raised as a ParamError (exit status 2 through the runtime); the
twin's manager starts its nodes with ``autostart:=false`` and drives the transitions.
"""

from __future__ import annotations

import threading
from typing import Any, Callable, Mapping, Sequence

from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.lifecycle.node import LifecycleNodeMixin, LifecycleState
from rclpy.lifecycle.publisher import LifecyclePublisher

from wear_reducer.framework.params import Param, ParamError, checked_values, declare, on_set
from wear_reducer.messages.seal import guard_lifecycle, refuse_remote_control

__all__ = ["AUTOSTART", "ManagedNode", "lifecycle_state"]

AUTOSTART = Param("autostart", "bool", True, "configure and activate the node at start; false: it stays "
                  "unconfigured until its lifecycle services (~/change_state) are driven (the twin's manager "
                  "does so)", read_only=True)

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
_KINDS = ("publishers", "subscriptions", "timers", "services", "clients")


def lifecycle_state(node: Any) -> str:
    """The label of a LifecycleNode's current state ('unconfigured', 'inactive', 'active', ...)."""
    return str(node._state_machine.current_state[1])


class ManagedNode(LifecycleNode):
    """A LifecycleNode with the twin's transition hooks (module docstring).  ``specs``: the
    node's parameters (AUTOSTART among them), ``apply``: the node's set-parameters
    function, called only while configured (before, the values are read at configure)."""

    def __init__(self, node_name: str, specs: Sequence[Param], overrides: Mapping[str, Any] | None,
                 apply: Callable[[dict], str | None], **kw: Any) -> None:
        super().__init__(node_name, **kw)
        self._specs = specs
        self.transition_error: str | None = None
        self.configured = False
        self.active = False
        self.finalized = threading.Event()
        self._state_lock = threading.RLock()
        self._created: dict[str, list] | None = None
        self._declare_error: str | None = None
        self._bad_values: dict[str, str] = {}  # parameters whose given value could not be declared
        try:
            declare(self, specs, overrides, check_values=False, errors=self._bad_values)
        except ParamError as exc:
            self._declare_error = str(exc)

        def changed(changes: dict) -> str | None:
            if self.configured:  # a twin's nodes take no parameter change from the domain (seal)
                why = refuse_remote_control(self, "~/set_parameters", f"a change of {', '.join(sorted(changes))}")
                if why:
                    return why
            for name in changes:  # a valid value replaces the one that could not be declared
                self._bad_values.pop(name, None)
            return apply(changes) if self.configured else None

        on_set(self, specs, changed)
        guard_lifecycle(self)

    def autostart(self) -> None:
        """With the ``autostart`` parameter: configure and activate now (ParamError with the
        reason when configuring fails, RuntimeError when activating does)."""
        want = self.get_parameter("autostart").value if self.has_parameter("autostart") else True
        if want is False:
            return
        if self.trigger_configure() != SUCCESS:
            raise ParamError(self.transition_error or "configure failed")
        if self.trigger_activate() != SUCCESS:
            raise RuntimeError(self.transition_error or "activate failed")

    # -- hooks (overridden by the nodes) ---------------------------------------------------
    def _configure(self, cfg: dict) -> None:
        pass

    def _activate(self) -> None:
        self.active = True

    def _deactivate(self) -> None:
        self.active = False

    def _cleanup(self) -> None:
        pass

    # -- transitions -----------------------------------------------------------------------
    def _transition(self, name: str, fn: Callable[[], None]) -> TransitionCallbackReturn:
        try:
            fn()
        except Exception as exc:  # noqa: BLE001 - a failed transition says why, it never crashes the node
            why = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            self.transition_error = f"{name} failed: {why}"
            self.get_logger().error(self.transition_error)
            return FAILURE
        self.transition_error = None
        return SUCCESS

    def _snapshot(self) -> dict[str, list]:
        return {k: list(getattr(self, k)) for k in _KINDS}

    def _release(self, before: dict[str, list] | None) -> None:
        """Destroy every entity created since ``before``."""
        if before is None:
            return
        for kind in _KINDS:
            old = {id(e) for e in before[kind]}
            for e in [e for e in getattr(self, kind) if id(e) not in old]:
                try:
                    if isinstance(e, LifecyclePublisher):
                        self.destroy_lifecycle_publisher(e)
                    else:
                        getattr(self, f"destroy_{kind[:-1]}")(e)
                except Exception:  # noqa: BLE001 - already gone
                    pass

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go() -> None:
            if self._declare_error or self._bad_values:
                raise ParamError(self._declare_error or next(iter(self._bad_values.values())))
            cfg = checked_values(self, self._specs)
            before = self._snapshot()
            try:
                self._configure(cfg)
            except BaseException:
                self._cleanup_quietly()
                self._release(before)
                raise
            self._created = before
            self.configured = True

        return self._transition("configure", go)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go() -> None:
            LifecycleNodeMixin.on_activate(self, state)  # enables the lifecycle publishers
            self._activate()

        return self._transition("activate", go)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go() -> None:
            self._deactivate()
            LifecycleNodeMixin.on_deactivate(self, state)

        return self._transition("deactivate", go)

    def _cleanup_quietly(self) -> None:
        try:
            self._cleanup()
        except Exception as exc:  # noqa: BLE001 - release the rest anyway
            self.get_logger().warning(f"cleanup: {type(exc).__name__}: {exc}")

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go() -> None:
            self._cleanup_quietly()
            self._release(self._created)
            self._created = None
            self.configured = False

        return self._transition("cleanup", go)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        def go() -> None:
            if self.active:
                self._deactivate()
                LifecycleNodeMixin.on_deactivate(self, state)
            if self.configured:
                self._cleanup_quietly()
                self._release(self._created)
                self._created = None
                self.configured = False
            self.finalized.set()

        return self._transition("shutdown", go)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """An exception in a transition (the hooks catch theirs, so rare): release and go back
        to unconfigured."""
        self.active = False
        if self.configured:
            self._cleanup_quietly()
            self._release(self._created)
            self._created = None
            self.configured = False
        return SUCCESS
