"""The one node runtime of the twin: start, signals, spin, graceful close, worker threads.

Every console script of the package (sim_node, wear_node, analysis_node, recorder_node,
rerun_sink, the twin's in-process layout) runs through :func:`run_nodes`:

1. ``rclpy.init`` without rclpy's own signal handlers (SIGINT/SIGTERM set a
   :class:`StopFlag` instead, so nothing raises KeyboardInterrupt inside a callback);
2. the nodes are built by a factory; a :class:`~wear_reducer.framework.params.ParamError` (or any
   ``ValueError``) there exits 2 with the message, which names the parameter and range;
3. the executor spins in the main thread, ``spin_once`` at a time, so that it stops
   between callbacks, never inside one: one process per node (a thread pool only adds
   contention for the GIL), on rclpy's EventsExecutor where the node allows it
   (:func:`make_executor`), else the SingleThreadedExecutor;
4. it returns when a stop is requested (signal, or ``request_stop``) or when every node
   that has a ``finished`` event has set it (then it lingers ``linger_s`` so that
   reliable readers acknowledge the last messages);
5. close in order: each node's ``close()`` (its worker threads stop and join), the
   executor is shut down, the nodes are destroyed, ``rclpy.shutdown``.  No future is left
   pending, so rclpy has no "exception was never retrieved" to print.

:class:`Worker` is the worker-thread loop the nodes share: it runs a function on each item
put into its queue (or on a period), logs and survives exceptions, and stops promptly.
The nodes are managed (lifecycle) nodes (:mod:`wear_reducer.framework.managed`): with their
``autostart`` parameter (default) they configure and activate themselves in the factory
(a failed configure is the ParamError of step 2); without it they wait for their lifecycle
services, and a node that is shut down (finalized) ends the spin like a finished one.
"""

from __future__ import annotations

import os
import queue
import signal
import sys
import threading
import time
from contextlib import contextmanager
from types import FrameType
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, Sequence, Union

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.signals import SignalHandlerOptions

__all__ = ["StopFlag", "Worker", "run_nodes", "run_node", "make_executor", "install_signal_handlers", "ros_session",
           "spin_until", "drain", "node_command_line", "serve_until_stopped", "wall_timer", "close_nodes",
           "take_waiting", "no_signal_handlers"]


# What signal.signal returns: the previous handler (a function, SIG_DFL/SIG_IGN, or None).
SignalHandler = Union[Callable[[int, Union[FrameType, None]], Any], int, None]


class StopFlag:
    """Set by the first SIGINT/SIGTERM (``first``: its name); ``count``: signals seen."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.first: str | None = None
        self.count = 0
        self.callbacks: list[Callable[[int], None]] = []

    def set(self, why: str = "request") -> None:
        if self.first is None:
            self.first = why
        self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self.event.wait(timeout)

    def _on_signal(self, signum: int, _frame: Any) -> None:
        self.count += 1
        self.set(signal.Signals(signum).name)
        for cb in list(self.callbacks):
            cb(self.count)


def install_signal_handlers(flag: StopFlag) -> dict[signal.Signals, SignalHandler]:
    """SIGINT/SIGTERM -> ``flag``; returns the previous handlers (restore with signal.signal)."""
    return {s: signal.signal(s, flag._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}


def wall_timer(node: Any, period_s: float, callback: Callable[[], Any]) -> Any:
    """A timer on the steady (wall) clock, whatever ``use_sim_time`` says: the timers of this
    package are for people and for flow control (progress, diagnostics, flushing, discovery),
    never for the physics, and must run before the first /clock message (the start-up
    handshake) and while the simulation is paused."""
    from rclpy.clock import Clock, ClockType

    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


EXECUTOR_ENV = "WEAR_REDUCER_EXECUTOR"  # "single": the SingleThreadedExecutor everywhere (diagnosis)


def make_executor(events: bool = False) -> Executor:
    """The executor of a node process (see the module docstring).

    ``events``: rclpy's EventsExecutor (``rclpy.experimental``, in Jazzy since rclpy 7.1.4),
    which waits in C++ and dispatches each ready entity, instead of the SingleThreadedExecutor,
    whose wait loop rebuilds its wait set in Python at every wake: 0.25 ms per callback on a
    bare lifecycle node and some 30 us more per subscription (measured), paid for every
    message, progress report and /clock tick.  With the EventsExecutor wear_node's main thread
    took 98 ticks instead of 145, analysis_node's 153 instead of 185 over the same 5 s of a
    60-s wear story (docs/twin.md, "Measured again").  Only for nodes whose callbacks are all
    synchronous and take no MessageInfo: in this rclpy (7.1.6) the EventsExecutor neither
    passes a MessageInfo (the recorder's sequence numbers: "callback() missing 1 required
    positional argument: 'info'") nor resumes an ``async`` callback awaiting a Future
    (sim_node's ~/reset and ~/step; fixed upstream in 7.1.11), so those keep the
    SingleThreadedExecutor.  ``WEAR_REDUCER_EXECUTOR=single`` forces it everywhere."""
    from rclpy.executors import SingleThreadedExecutor

    if events and os.environ.get(EXECUTOR_ENV, "") != "single":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


class Worker:
    """A daemon thread that calls ``fn(item)`` for every item put into it (``period_s``:
    also ``fn(None)`` that often).  Exceptions are reported through ``log`` and the
    loop goes on; :meth:`stop` ends it after the item in hand."""

    def __init__(self, name: str, fn: Callable[[Any], object], log: Callable[[str], None],
                 period_s: float | None = None) -> None:
        self._fn, self._log, self._period = fn, log, period_s
        self._q: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self.busy = False
        self.thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self.thread.start()

    def put(self, item: Any) -> None:
        self._q.put(item)

    def pending(self) -> int:
        return self._q.qsize() + (1 if self.busy else 0)

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                item = self._q.get(timeout=self._period if self._period else 0.1)
            except queue.Empty:
                if not self._period:
                    continue
                item = None
            if self._stop.is_set():
                return
            self.busy = True
            try:
                self._fn(item)
            except Exception as exc:  # noqa: BLE001 - keep the node alive, say why
                try:
                    self._log(f"{self.thread.name}: {type(exc).__name__}: {exc}")
                except Exception:  # noqa: BLE001 - the logger is gone while closing
                    return
            finally:
                self.busy = False

    def stop(self, timeout: float = 5.0, drain: bool = False) -> None:
        """End the loop; with ``drain``, first finish the items already queued (at most
        ``timeout`` s), so that what a node has accepted is not dropped on a clean stop."""
        if drain:
            t_end = time.monotonic() + timeout
            while self.pending() and time.monotonic() < t_end and self.thread.is_alive():
                time.sleep(0.01)
        self._stop.set()
        if self.thread.is_alive() and threading.current_thread() is not self.thread:
            self.thread.join(timeout=timeout)


def take_waiting(holder: list, handle_message: Callable[[Any, dict], None], limit: int) -> None:
    """From inside a raw subscription's callback: take up to ``limit`` more messages that
    are already waiting and hand each (bytes, message info) to ``handle_message``.  One
    executor wake-up per batch instead of per message is what lets a Python reader keep up
    (several times the throughput for small messages; the recorder and the Rerun sink).
    ``holder``: a list holding the subscription once it exists."""
    sub = holder[0] if holder else None
    if sub is None:
        return
    try:
        with sub.handle:
            for _ in range(limit):
                got = sub.handle.take_message(sub.msg_type, True)
                if got is None:
                    break
                handle_message(got[0], got[1])
    except Exception:  # noqa: BLE001 - the subscription was destroyed meanwhile (shutdown)
        return


def _all_finished(nodes: Sequence[Any]) -> bool:
    events: list[Any] = [getattr(n, "finished", None) for n in nodes]
    events = [e for e in events if e is not None]
    return bool(events) and all(e.is_set() for e in events)


def _all_finalized(nodes: Sequence[Any]) -> bool:
    """Every managed node has been shut down (lifecycle state finalized)."""
    events: list[Any] = [getattr(n, "finalized", None) for n in nodes]
    events = [e for e in events if e is not None]
    return bool(events) and all(e.is_set() for e in events)


def spin_until(executor: Executor, nodes: Sequence[Any], stop: StopFlag, linger_s: float = 1.0,
               idle: Callable[[], None] | None = None) -> None:
    """Spin ``executor`` in this thread until ``stop``, until every node with a
    ``finished`` event is finished (then ``linger_s`` more) or until every managed node has
    been shut down (lifecycle shutdown: finalized)."""
    end: float | None = None
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
        if idle is not None:
            idle()
        if _all_finalized(nodes):
            return
        if end is None and _all_finished(nodes):
            end = time.monotonic() + linger_s
        if end is not None and time.monotonic() >= end:
            return


def flush_publishers(node: Any, deadline_s: float = 2.0) -> None:
    """Wait, at most ``deadline_s`` in all, until the readers of every publisher of ``node`` have
    acknowledged what it published (a no-op for best-effort ones): what a node publishes as it
    stops (the observer's last estimate) reaches the recorder before the node is destroyed,
    which would otherwise drop it with the writer (seen: the last WearEstimate of a run lost)."""
    from rclpy.duration import Duration

    t_end = time.monotonic() + deadline_s
    for p in list(getattr(node, "publishers", ())):
        left = t_end - time.monotonic()
        if left <= 0:
            return
        try:
            p.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except Exception:  # noqa: BLE001 - a destroyed or failed publisher: nothing to wait for
            pass


def close_nodes(executor: Executor | None, nodes: Iterable[Any], shutdown_executor: bool = True) -> None:
    """Close (worker threads first), let the readers acknowledge what the nodes published
    (:func:`flush_publishers`), shut the executor down (unless ``shutdown_executor`` is
    False: it then keeps spinning the nodes not given here), destroy the nodes."""
    nodes = list(nodes)
    for n in nodes:
        close = getattr(n, "close", None)
        if close is not None:
            try:
                close()
            except Exception as exc:  # noqa: BLE001 - go on closing the others
                print(f"close {n.get_name()}: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
    for n in nodes:
        flush_publishers(n)
    if executor is not None:
        for n in nodes:
            try:
                executor.remove_node(n)
            except Exception:  # noqa: BLE001
                pass
        if shutdown_executor:
            executor.shutdown(timeout_sec=1.0)
    for n in nodes:
        try:
            n.destroy_node()
        except Exception:  # noqa: BLE001
            pass


@contextmanager
def ros_session(argv: Sequence[str] | None = None) -> Iterator[StopFlag]:
    """rclpy initialised without its signal handlers, SIGINT/SIGTERM -> the yielded
    StopFlag; on exit the handlers are restored and rclpy is shut down."""
    import rclpy

    stop = StopFlag()
    rclpy.init(args=list(sys.argv if argv is None else argv), signal_handler_options=no_signal_handlers())
    old = install_signal_handlers(stop)
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if rclpy.ok():
            rclpy.shutdown()


def drain(executor: Executor, count: Callable[[], int], quiet_s: float = 0.3, max_s: float = 10.0) -> None:
    """After a stop: keep taking what has already arrived until nothing came for
    ``quiet_s`` (at most ``max_s``); ``count()`` is the number of messages taken so far."""
    t_end = time.monotonic() + max_s
    quiet, last = time.monotonic(), count()
    while time.monotonic() < t_end and time.monotonic() - quiet < quiet_s:
        executor.spin_once(timeout_sec=0.05)
        if count() != last:
            last, quiet = count(), time.monotonic()


def serve_until_stopped(node: Any, stop: StopFlag, stop_taking: Callable[[], None], taken: Callable[[], int]) -> None:
    """A recording tool's life (recorder, Rerun sink): spin ``node`` on its own executor until
    ``stop``, then stop taking new messages (``stop_taking``) and :func:`drain` what has
    already arrived (``taken()`` counts it), so that nothing received is lost."""
    executor = make_executor()
    executor.add_node(node)
    try:
        spin_until(executor, [node], stop)
        stop_taking()
        drain(executor, taken)
    finally:
        # shut down here, not when the garbage collector finds it: after the context's shutdown
        # its __del__ fails on the destroyed SIGINT guard condition (a traceback at exit, seen
        # with the Rerun sink once it took two more subscriptions)
        executor.remove_node(node)
        executor.shutdown(timeout_sec=1.0)


def node_command_line(argv: Sequence[str] | None, prog: str, description: str = "",
                      specs: Sequence[Any] = ()) -> int | None:
    """The arguments of a node's command line besides ``--ros-args ...``: ``-h``/``--help``
    prints the usage and the node's parameters (``specs``: :class:`wear_reducer.framework.params.Param`)
    and gives 0; any other argument is an error (usage on stderr, 2); None: none, go on."""
    import argparse

    from rclpy.utilities import remove_ros_args

    args = remove_ros_args(list(sys.argv if argv is None else argv))[1:]
    if not args:
        return None
    lines = [f"  {s.name} (default {s.default!r}): {s.allowed()}{'' if s.read_only else ', settable at run time'}; "
             f"{s.description}" for s in specs]
    ap = argparse.ArgumentParser(prog=prog, usage=f"{prog} [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE]]",
                                 description=description, formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="parameters (--ros-args -p NAME:=VALUE):\n" + "\n".join(lines) if lines else None)
    try:
        ap.parse_args(args)
    except SystemExit as exc:  # --help (0) or an unknown argument (2): argparse has printed why
        return exc.code if isinstance(exc.code, int) else 2
    return None


def run_nodes(make_nodes: Callable[[], Sequence[Any]], argv: Sequence[str] | None = None, prog: str = "node",
              linger_s: float = 1.0, stop: StopFlag | None = None, description: str = "",
              specs: Sequence[Any] | None = None, events: bool = False) -> int:
    """Console-script body (module docstring); returns the exit status: 0 after a clean
    stop, 2 for invalid parameters, 1 for any other failure.  With ``specs`` (the node's
    parameters) the command line is checked first (:func:`node_command_line`: ``--help``);
    ``events``: the nodes allow the EventsExecutor (:func:`make_executor`)."""
    from wear_reducer.framework.params import ParamError

    if specs is not None:
        early = node_command_line(argv, prog, description, specs)
        if early is not None:
            return early
    rc = 0
    with ros_session(argv) as session:
        stop = stop or session
        if stop is not session:
            session.callbacks.append(lambda _n: stop.set(session.first or "signal"))
        nodes: list = []
        executor = None
        try:
            try:
                nodes = list(make_nodes())
            except (ParamError, ValueError) as exc:
                print(f"{prog}: error: {exc}", file=sys.stderr, flush=True)
                return 2
            print(f"{prog}: running (pid {os.getpid()})", flush=True)
            executor = make_executor(events)
            for n in nodes:
                executor.add_node(n)
            spin_until(executor, nodes, stop, linger_s)
        except Exception as exc:  # noqa: BLE001 - report, then close cleanly
            print(f"{prog}: error: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
            rc = 1
        finally:
            close_nodes(executor, nodes)
            why = f" on {stop.first}" if stop.first else ""
            print(f"{prog}: stopped{why}", flush=True)
    return rc


def run_node(make_node: Callable[[], Any], argv: Sequence[str] | None = None, prog: str = "node",
             description: str = "", specs: Sequence[Any] | None = None, events: bool = False) -> int:
    """:func:`run_nodes` for one node."""
    return run_nodes(lambda: [make_node()], argv, prog, description=description, specs=specs, events=events)


def no_signal_handlers() -> SignalHandlerOptions:
    from rclpy.signals import SignalHandlerOptions

    return SignalHandlerOptions.NO
