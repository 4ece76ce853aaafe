"""sim_node's lifecycle transitions (a mixin of :class:`wear_reducer.sim_node.SimNode`, called by
:class:`wear_reducer.framework.managed.ManagedNode`): activate starts or resumes the integration thread,
deactivate holds it at a chunk boundary before the lifecycle publishers are disabled (so
nothing is published that they would drop), cleanup stops it.  Configure is
``SimNode._configure``."""

from __future__ import annotations

from typing import TYPE_CHECKING

__all__ = ["SimLifecycle"]

if TYPE_CHECKING:
    from wear_reducer.sim.state import SimNodeState as _Host
else:
    _Host = object  # a plain mixin at run time; for the type checker, SimNode's state


class SimLifecycle(_Host):
    """The transition hooks of sim_node; the node's state lives in SimNode."""

    def _activate(self) -> None:
        """Start the integration (first activation) or resume it where it was held."""
        self.active = True
        self._active.set()
        self._wake.set()
        self.start()

    def _deactivate(self) -> None:
        """Hold the integration at the chunk boundary (the state and simulated time are kept,
        as paused): a chunk in progress is published whole before the publishers are
        disabled; a chunk waiting for readers or a wear state is not started."""
        self.active = False
        self._active.clear()
        self._wake.set()
        if hasattr(self, "gate"):
            self.gate.changed.set()
        if self._chunk_lock.acquire(timeout=30.0):
            self._chunk_lock.release()
        if self.status in ("running", "stepping"):
            self.status = "inactive"

    def _cleanup(self) -> None:
        self.close()
        self.status = "unconfigured"
