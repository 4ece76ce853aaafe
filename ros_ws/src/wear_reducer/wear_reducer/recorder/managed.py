"""The recorder as a managed (lifecycle) node: ``recorder_node``'s process.

:class:`ManagedRecorder` hosts a :class:`wear_reducer.recorder.node.RecorderNode`
(:mod:`wear_reducer.framework.managed` for the states):

* the constructor declares the recorder's parameters (its flags are their defaults);
* configure validates them and opens the output (the folder, the first split file,
  ``metadata.yaml`` at the end): a bad value or an output folder that already holds
  .mcap files fails the transition with the reason;
* activate subscribes (the twin's topics, those named, with ``--all`` every topic that
  appears) and writes what arrives; it reports ready (ReaderProgress) only from now on,
  so the twin's sim_node does not start before the recorder takes data;
* deactivate holds what arrives (not written, not counted as taken: a sim_node that waits
  for the recorder then holds within its in-flight window) and activate writes it first,
  so nothing received is lost; cleanup (and shutdown) finishes the files and prints the
  summary; a recorder process that is shut down (finalized) exits 0;
* a write that fails (a full disk) stops the recording at once: what is on disk stays
  readable up to its last whole record (mcap_sink), the process says so in one line and
  exits with ``run_outcome.EXIT_DISK_FULL``, which tells the twin not to start a recorder
  into the same disk.

With ``autostart`` (default true) it configures and activates at start, as the recorder
always did; the twin's manager starts it with ``-p autostart:=false``.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Sequence

from wear_reducer.framework.managed import AUTOSTART, ManagedNode
from wear_reducer.framework.params import ParamError
from wear_reducer.recorder.config import RecorderConfig, RecorderConfigError
from wear_reducer.recorder.node import NODE_NAME, RecorderNode
from wear_reducer.recorder.params import config_summary as _config_summary
from wear_reducer.recorder.params import declare_parameters
from wear_reducer.recorder.params import read_parameters as _read_parameters

__all__ = ["ManagedRecorder", "run_managed"]


class ManagedRecorder(ManagedNode):
    """The recorder node; ``flags``: the command line's settings (defaults of the parameters)."""

    def __init__(self, flags: RecorderConfig, log: Callable[[str], Any] = print,
                 on_write_error: Callable[[], None] | None = None, **kw: Any) -> None:
        from rclpy.parameter import Parameter

        # --use-sim-time wins over the parameter, as rosbag2's (a parameter override)
        over = [Parameter("use_sim_time", value=True)] if flags.use_sim_time else []
        super().__init__(NODE_NAME, (AUTOSTART,), None, lambda _changes: None, parameter_overrides=over, **kw)
        self.flags = flags
        self.log = log
        self.on_write_error = on_write_error  # a write failed: the process should stop (run_managed)
        self.write_error: str = ""  # what failed, for the exit line
        self.rec: RecorderNode | None = None
        self._values: dict[str, Any] = {}
        try:
            self._values = declare_parameters(self, flags)
        except RecorderConfigError as exc:
            self._declare_error = self._declare_error or str(exc)
        self.autostart()

    def _configure(self, cfg: dict) -> None:
        conf = _read_parameters(self, self.flags, self._values)
        self.rec = RecorderNode(conf, node=self, log=self.log, taking=False)
        self.rec.sink.on_write_error = self._write_failed
        self.log(f"recorder: {self.get_fully_qualified_name()}: " + ", ".join(
            f"{k}={v!r}" for k, v in _config_summary(conf).items()))
        self.log(f"recorder: recording to {self.rec.sink.folder} (pid {os.getpid()})")

    def _write_failed(self) -> None:
        """The sink could not write (it has ended itself): say what, once, and stop the process."""
        sk = self.rec.sink if self.rec is not None else None
        exc = sk.write_error if sk is not None else None
        where = f" {sk.failed_file}" if sk is not None and sk.failed_file is not None else ""
        self.write_error = f"writing{where} failed: {exc}" if exc is not None else "a write failed"
        if self.on_write_error is not None:
            self.on_write_error()

    def _activate(self) -> None:
        self.active = True
        if self.rec is not None:
            self.rec.start_taking()

    def _deactivate(self) -> None:
        self.active = False
        if self.rec is not None:
            self.rec.hold()

    def _cleanup(self) -> None:
        self.finish()

    def stop_taking(self) -> None:
        if self.rec is not None:
            self.rec.stop_subscriptions()

    def taken(self) -> int:
        return self.rec.sink.message_count if self.rec is not None else 0

    def finish(self, why: str = "") -> None:
        """Close the files (idempotent) and print what was recorded."""
        rec, self.rec = self.rec, None
        if rec is None:
            return
        counts = rec.close()
        total = sum(counts.values())
        detail = ", ".join(f"{t}: {n}" for t, n in sorted(counts.items()) if n)
        sk = rec.sink
        span = ((sk.last_write_s - sk.first_write_s)  # set together, at the first write
                if sk.first_write_s is not None and sk.last_write_s is not None else 0.0)
        self.log(f"recorder: closed{why}: {total} messages in {len(sk.files)} file(s) in {sk.folder}"
                 f" ({detail or 'no messages'}); first to last write {span:.3f} s")
        seqs = ", ".join(f"{t}: {n}" for t, n in sorted(rec.last_sequence.items()) if n)
        if seqs:
            self.log(f"recorder: last publication sequence numbers: {seqs}")
        for f in sk.files:
            self.log(f"recorder: file {f}")


def run_managed(flags: RecorderConfig, argv: Sequence[str] | None = None) -> int:
    """recorder_node's process: the managed recorder until SIGINT/SIGTERM or its shutdown."""
    from wear_reducer.framework.run_outcome import EXIT_DISK_FULL
    from wear_reducer.framework.runtime import ros_session, serve_until_stopped

    rc = 0
    with ros_session(argv) as stop:
        node = None
        try:
            try:
                node = ManagedRecorder(flags, log=lambda m: print(m, flush=True),
                                       on_write_error=lambda: stop.set("write error"))
            except (ParamError, ValueError) as exc:  # RecorderConfigError, SinkError: the reason
                print(f"recorder_node: error: {exc}", file=sys.stderr, flush=True)
                return 2
            serve_until_stopped(node, stop, node.stop_taking, node.taken)
        except Exception as exc:  # noqa: BLE001 - close the file whatever happened
            print(f"recorder_node: error: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
            rc = 1
        finally:
            if node is not None:
                node.finish(f" on {stop.first}" if stop.first else "")
                if node.write_error:
                    print(f"recorder_node: error: {node.write_error}; recording stopped (the file is readable up "
                          f"to its last whole chunk)", file=sys.stderr, flush=True)
                    rc = EXIT_DISK_FULL
                node.destroy_node()
    return rc
