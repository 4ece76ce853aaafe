"""How a twin run ended, and the disk space around its output (issue 24, items 4 and 5).

A run that stops early must say so where people look: ``summary.json`` (``outcome``), the
report's status line and the exit status.  :func:`outcome` turns what the twin saw (an
:class:`Ending`: sim_node finished, a signal, a child that exited, ...) and sim_node's last
diagnostics (its ``report_file``: status ``stalled``, ``diverged``, ``failed`` with the message)
into one record; :func:`report_status` is the report's line of it.

The exit statuses of ``wear-reducer twin`` (docs/twin.md, "Exit status"), here once: the
recorder exits with :data:`EXIT_DISK_FULL` too when a write of its fails, which is how the twin
tells a full disk from a crash (and does not start a recorder into it).

Disk space: :func:`recording_rate` is what the run's recording takes per simulated second,
:func:`space_problem` the refusal at the start when that cannot fit, :func:`atomic_write_text`
how the twin writes its own files (whole or not at all), :func:`sweep` what it removes at the
end (temporary files, empty files: what a write cut short leaves).
"""

from __future__ import annotations

import errno
import math
import os
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["EXIT_OK", "EXIT_FAILED", "EXIT_REFUSED", "EXIT_STALLED", "EXIT_DISK_FULL", "Ending", "outcome",
           "report_status", "code_text", "is_disk_full", "free_bytes", "recording_rate", "space_problem",
           "atomic_write_text", "sweep", "MIN_FREE_SIM_S"]

EXIT_OK = 0  # finished; or stopped by the user (SIGINT, SIGTERM) or at --duration: what was asked
EXIT_FAILED = 1  # a node failed (exited, reported an error, was shut down from outside) or the run diverged
EXIT_REFUSED = 2  # refused before anything ran: bad input, a configure that failed
EXIT_STALLED = 3  # sim_node stalled: one of its waits ran past its wall-time bound
EXIT_DISK_FULL = 4  # not enough disk space for the run, or a write failed on a full disk

# The free space a run must keep for this much simulated time of its recording: an unbounded
# run (--sim-duration 0) is refused below it, and a dead recorder is not replaced below it.
MIN_FREE_SIM_S = 1.0

_DISK_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT)


def is_disk_full(exc: BaseException | None) -> bool:
    """The error of a write on a full disk (or over a quota)."""
    return isinstance(exc, OSError) and exc.errno in _DISK_FULL_ERRNOS


def code_text(code: int | None) -> str:
    """A child's exit status as people read it: ``-9`` is ``-9 (SIGKILL)``."""
    if code is None:
        return "?"
    if code < 0:
        try:
            return f"{code} ({signal.Signals(-code).name})"
        except ValueError:
            pass
    return str(code)


@dataclass
class Ending:
    """What ended a run, as the twin saw it: ``kind`` one of finished, user (a signal: node is
    its name), wall_limit (--duration), node_error (sim_node's ERROR diagnostics), child_exited
    (``node`` exited with ``code``), left (a node cleaned up or shut down from outside),
    disk_full (``node`` could not write), failed (anything else, ``message`` says what),
    refused (bring-up refused, e.g. a configure failed)."""

    kind: str
    node: str = ""
    code: int | None = None
    message: str = ""


def _sim_time(sim: dict[str, Any]) -> float:
    try:
        t = float(sim.get("sim_time_s") or 0.0)
    except (TypeError, ValueError):
        return 0.0
    return t if math.isfinite(t) else 0.0


def outcome(ending: Ending, sim: dict[str, Any], sim_duration_s: float) -> dict[str, Any]:
    """summary.json's ``outcome``: ``status`` (finished, stopped, failed, stalled, diverged,
    disk full, refused), ``reason`` (short: what the report's line says), ``text`` (the whole
    sentence), ``exit_code``, ``sim_time_s`` (the simulated span covered: sim_node's last time),
    ``sim_duration_s`` (asked for; 0: until stopped) and ``complete`` (the run covered what was
    asked: finished, or an unbounded run stopped by the user).  ``sim``: sim_node's last
    diagnostics (status, message, sim_time_s)."""
    t = _sim_time(sim)
    at = f"at t = {t:.4g} s"
    sim_status = str(sim.get("status", ""))
    sim_msg = str(sim.get("message", "") or "")
    k = ending.kind
    if k == "disk_full":
        status, reason, code = "disk full", f"disk full ({ending.node}: {ending.message or 'a write failed'})", \
            EXIT_DISK_FULL
    elif k == "child_exited":
        status, reason, code = "failed", f"{ending.node} exited {code_text(ending.code)}", EXIT_FAILED
    elif k == "refused":
        status, reason, code = "refused", ending.message, EXIT_REFUSED
    elif sim_status == "stalled":
        status, reason, code = "stalled", sim_msg or "stalled", EXIT_STALLED
    elif sim_status == "diverged":
        status, reason, code = "diverged", sim_msg or "diverged", EXIT_FAILED
    elif sim_status == "failed" or k == "node_error":
        status, reason, code = "failed", f"sim_node: {sim_msg or ending.message or sim_status}", EXIT_FAILED
    elif k in ("left", "failed"):
        status, reason, code = "failed", ending.message, EXIT_FAILED
    elif k == "user":
        status, reason, code = "stopped", f"stopped by the user ({ending.node or 'a signal'})", EXIT_OK
    elif k == "wall_limit":
        status, reason, code = "stopped", f"stopped at the wall-clock limit ({ending.message})", EXIT_OK
    elif sim_status == "finished" or (sim_duration_s > 0 and t >= sim_duration_s):
        status, reason, code = "finished", "finished", EXIT_OK
    else:  # sim_node's process ended without finishing and without an error
        status, reason, code = "failed", f"sim_node ended with status {sim_status or 'unknown'!r}", EXIT_FAILED
    text = reason if status in ("finished", "refused") or reason.startswith(status) else f"{status}: {reason}"
    if status not in ("finished", "refused", "stalled") and "t = " not in text:
        text = f"{text} {at}"
    complete = status == "finished" or (status == "stopped" and sim_duration_s <= 0 and k == "user")
    return {"status": status, "reason": reason, "text": text, "exit_code": code, "sim_time_s": t,
            "sim_duration_s": float(sim_duration_s), "complete": complete}


def report_status(out: dict[str, Any] | None) -> str | None:
    """The report's status of a run that did not cover what was asked, e.g. ``incomplete: 3.7
    of 20 s, wear_node exited -9 (SIGKILL)``; None when it did (or nothing is known)."""
    if not out or out.get("complete", True):
        return None
    t, dur = float(out.get("sim_time_s", 0.0)), float(out.get("sim_duration_s", 0.0))
    span = f"{t:.3g} of {dur:g} s" if dur > 0 else f"{t:.3g} s"
    return f"incomplete: {span}, {out.get('reason') or out.get('status')}"


# -- disk space ------------------------------------------------------------------------------
def free_bytes(path: str | os.PathLike[str]) -> int:
    """Bytes free to this user on the file system of ``path`` (its nearest existing folder)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    st = os.statvfs(p)
    return int(st.f_bavail * st.f_frsize)


def recording_rate(sample_rate_hz: float, planets: int, profile: dict[str, Any] | None) -> float:
    """Bytes per simulated second the run's recording takes, about: the payload of
    /reducer/state (time and four mesh coordinates per planet) and /reducer/mesh_forces (time
    and two forces per planet) at sim_node's sample rate, 8 bytes a value, divided by the
    recording profile's decimation for the events profile (its full-rate windows come on top).
    Measured on the wear story (20 s, full profile): 125 MB of payload, 39 MB of MCAP (zstd)
    and 62 MB of .rrd; this estimate, 81 MB, is of the order of the MCAP and the .rrd together
    (the shafts, the stiffness and the other topics left out)."""
    per_sample = 8 * ((1 + 4 * planets) + (1 + 2 * planets))
    rate = float(sample_rate_hz) * per_sample
    if profile and profile.get("profile", "full") != "full":
        rate /= max(1, int(profile.get("decimation", 1)))
    return rate


def _mb(n: float) -> str:
    return f"{n / 1e6:.3g} MB"


def space_problem(folder: str | os.PathLike[str], rate_b_per_s: float, sim_duration_s: float,
                  free: int | None = None) -> str | None:
    """Why the run cannot fit in the free space of ``folder`` (one line), or None: a bounded
    run needs its whole recording (``rate_b_per_s`` x ``sim_duration_s``), an unbounded one
    at least :data:`MIN_FREE_SIM_S` of it."""
    free = free_bytes(folder) if free is None else free
    span = sim_duration_s if sim_duration_s > 0 else MIN_FREE_SIM_S
    need = rate_b_per_s * span
    if free >= need:
        return None
    what = f"{span:g} s" if sim_duration_s > 0 else f"the first {span:g} s of a run until Ctrl-C"
    return (f"not enough disk space in {folder}: {_mb(free)} free, the recording needs about {_mb(need)} "
            f"({what} at {_mb(rate_b_per_s)} per simulated second); allowed a folder with that much free "
            f"(--logs), a shorter --sim-duration, --record-profile events or --no-record")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``path`` whole or not at all: a temporary file beside it, synced, renamed over it;
    on an error (a full disk) the temporary file is removed, an older ``path`` stays as it was,
    and the error is raised."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def sweep(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove what writes cut short leave in a run folder: temporary files (``*.tmp``) and
    empty files (but the nodes' logs: an empty log is a quiet node); returns what was removed."""
    removed: list[Path] = []
    root = Path(folder)
    if not root.is_dir():
        return removed
    for p in sorted(root.rglob("*")):
        try:
            if not p.is_file() or p.is_symlink():
                continue
            if p.name.endswith(".tmp") or (p.stat().st_size == 0 and p.suffix != ".log"):
                p.unlink()
                removed.append(p)
        except OSError:
            continue
    return removed
