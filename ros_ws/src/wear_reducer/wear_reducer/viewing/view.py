"""Serve a run's Rerun recording to the web viewer, on loopback only.

    wear-reducer view logs/run1                 # a run folder: its twin.rrd, else its .mcap files converted
    wear-reducer view logs/run1/twin.rrd        # an .rrd file
    wear-reducer view logs/run1/run1_0.mcap     # an MCAP, converted with rerun_sink.mcap_to_rrd
    wear-reducer view RUN --port 9090 --grpc-port 9876     # 0: free ports (the default is 9090 / 9876)

Starts the Rerun CLI bundled with rerun-sdk (``rerun --serve-web --bind 127.0.0.1``: the SDK's
``serve_grpc`` / ``serve_web_viewer`` listen on every interface, this does not), prints the URL
to open (the web viewer with ``?url=`` naming the gRPC proxy that streams the recording) and
runs until Ctrl-C / SIGTERM, then stops the server and exits 0.  In Python::

    with serve_rrd("twin.rrd", web_port=0, grpc_port=0) as server:
        print(server.url)
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any, Sequence
from urllib.parse import quote

__all__ = ["ViewError", "ViewServer", "resolve_rrd", "serve_rrd", "viewer_url", "rerun_cli", "register", "main"]

PROG = "wear-reducer view"
HOST = "127.0.0.1"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876
RRD_MAGIC = b"RRF2"
MCAP_MAGIC = b"\x89MCAP0\r\n"
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_GRPC_RE = re.compile(r"Listening for gRPC connections on [^\s:]+:(\d+)")
_WEB_RE = re.compile(r"Hosting a web-viewer at http://[^\s:]+:(\d+)")


class ViewError(ValueError):
    """RUN cannot be viewed, or the viewer could not start (the message names the cause)."""


def rerun_cli() -> str:
    """Path of the Rerun CLI binary (RERUN_CLI_PATH, else the one bundled with rerun-sdk)."""
    if os.environ.get("RERUN_CLI_PATH"):
        return os.environ["RERUN_CLI_PATH"]
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        exe = Path(spec.origin).parent / "rerun"
        if exe.is_file():
            return str(exe)
    found = shutil.which("rerun")
    if found is None:
        raise ViewError("the Rerun CLI was not found (install rerun-sdk==0.41.0 into the venv: scripts/setup.sh)")
    return found


def viewer_url(web_port: int, grpc_port: int, host: str = HOST, extra: str = "") -> str:
    """The web viewer's URL with ``?url=`` the gRPC proxy (``extra``: more query, e.g. ``renderer=webgl``)."""
    data = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={quote(data, safe='')}" + (f"&{extra}" if extra else "")


def _magic(path: Path) -> bytes:
    try:
        with path.open("rb") as f:
            return f.read(8)
    except OSError as exc:
        raise ViewError(f"RUN = {str(path)!r} cannot be read ({exc.strerror or exc})") from exc


def resolve_rrd(run: str | os.PathLike[str], rrd_out: str | os.PathLike[str] | None = None,
                *, convert_dir: str | os.PathLike[str] | None = None) -> tuple[Path, str]:
    """The .rrd to serve for RUN and how it was found.

    RUN is an .rrd file (served as it is), an MCAP file (converted with
    :func:`wear_reducer.viewing.logger.mcap_to_rrd`), or a run folder: its ``twin.rrd``, else its
    only ``*.rrd``, else its ``*.mcap`` files converted.  A conversion is written to ``rrd_out``,
    else ``convert_dir/twin.rrd``, else a new temporary folder.  Raises :class:`ViewError`
    naming RUN when there is nothing to view.
    """
    p = Path(run)
    if not p.exists():
        raise ViewError(f"RUN = {str(run)!r}: no such file or folder (allowed: a run folder under logs/, "
                        "an .rrd file or an .mcap file)")
    mcap_source: Path
    if p.is_dir():
        rrds = sorted(p.glob("*.rrd"))
        chosen = p / "twin.rrd" if (p / "twin.rrd").is_file() else (rrds[0] if len(rrds) == 1 else None)
        if chosen is not None:
            if _magic(chosen)[:4] != RRD_MAGIC:
                raise ViewError(f"RUN = {str(run)!r}: {chosen.name} is not an .rrd file (no RRF2 header)")
            return chosen, f"{chosen} (the run folder's recording)"
        if len(rrds) > 1:
            raise ViewError(f"RUN = {str(run)!r}: several .rrd files ({', '.join(r.name for r in rrds)}) and no "
                            "twin.rrd: name one of them")
        if not sorted(p.glob("*.mcap")):
            raise ViewError(f"RUN = {str(run)!r}: the folder holds no .rrd and no .mcap file")
        mcap_source = p
    else:
        head = _magic(p)
        if head[:4] == RRD_MAGIC:
            return p, f"{p}"
        if head != MCAP_MAGIC:
            what = "the file is empty (0 bytes)" if not head else f"it starts with {head!r}"
            raise ViewError(f"RUN = {str(run)!r} is neither an .rrd nor an MCAP file ({what})")
        mcap_source = p
    from wear_reducer.recording.read import ReplayError
    from wear_reducer.viewing.logger import mcap_to_rrd

    if rrd_out is not None:
        out = Path(rrd_out)
    else:
        out = Path(convert_dir if convert_dir is not None else tempfile.mkdtemp(prefix="wear-reducer-view-")) / "twin.rrd"
    try:
        conv = mcap_to_rrd(mcap_source, out)
    except ReplayError as exc:
        raise ViewError(f"RUN = {str(run)!r} cannot be converted: {exc}") from exc
    n = sum(conv["messages"].values())
    note = "" if conv["complete"] else f"; incomplete: {'; '.join(conv['notes'])}"
    return Path(conv["rrd"]), f"{out} (converted from {mcap_source}: {n} messages, {len(conv['entities'])} entities{note})"


class ViewServer:
    """A running ``rerun --serve-web`` on loopback serving one .rrd; :meth:`close` stops it."""

    def __init__(self, process: subprocess.Popen[str], rrd: Path, web_port: int, grpc_port: int,
                 log: collections.deque[str]) -> None:
        self.process = process
        self.rrd = rrd
        self.web_port = web_port
        self.grpc_port = grpc_port
        self.log = log  # the last lines the server printed

    @property
    def data_url(self) -> str:
        return f"rerun+http://{HOST}:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        return viewer_url(self.web_port, self.grpc_port)

    def close(self, timeout: float = 10.0) -> int | None:
        """Stop the server (SIGINT, then SIGKILL after ``timeout`` s); its exit status."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(5)
        return self.process.returncode

    def __enter__(self) -> ViewServer:
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


def serve_rrd(rrd: str | os.PathLike[str], web_port: int = DEFAULT_WEB_PORT, grpc_port: int = DEFAULT_GRPC_PORT,
              *, timeout: float = 30.0, echo: bool = False, server_memory_limit: str | None = None) -> ViewServer:
    """Start Rerun's web viewer and gRPC proxy on 127.0.0.1 serving ``rrd``; return once both listen.

    A port of 0 picks a free one (the ports bound are read from the server's log).  ``echo``:
    copy the server's log to stderr.  Raises :class:`ViewError` when it does not come up.
    """
    rrd = Path(rrd)
    for name, port in (("web_port", web_port), ("grpc_port", grpc_port)):
        if not 0 <= int(port) <= 65535:
            raise ViewError(f"{name} = {port} is invalid: allowed 0 (a free port) to 65535")
    cmd = [rerun_cli(), "--serve-web", "--bind", HOST, "--port", str(grpc_port), "--web-viewer-port", str(web_port)]
    if server_memory_limit:
        cmd += ["--server-memory-limit", server_memory_limit]
    cmd.append(str(rrd))
    env = dict(os.environ, NO_COLOR="1", RUST_LOG=os.environ.get("RUST_LOG", "info"))
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, errors="replace", env=env, start_new_session=True)
    log: collections.deque[str] = collections.deque(maxlen=200)
    ports: dict[str, int] = {}
    ready = threading.Event()

    def drain() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            line = _ANSI.sub("", line.rstrip("\n"))
            log.append(line)
            if echo:
                print(f"rerun: {line}", file=sys.stderr)
            for key, rx in (("grpc", _GRPC_RE), ("web", _WEB_RE)):
                m = rx.search(line)
                if m:
                    ports[key] = int(m.group(1))
            if len(ports) == 2:
                ready.set()
        ready.set()  # the server ended

    threading.Thread(target=drain, name="rerun-serve-log", daemon=True).start()
    deadline = time.monotonic() + timeout
    while not ready.wait(0.1) and time.monotonic() < deadline:
        pass
    if len(ports) < 2:
        if proc.poll() is None:
            proc.kill()
        proc.wait(5)
        tail = "\n  ".join(list(log)[-8:]) or "(nothing)"
        raise ViewError(f"the Rerun web viewer did not start within {timeout:g} s (web_port = {web_port}, "
                        f"grpc_port = {grpc_port}; exit status {proc.returncode}); it printed:\n  {tail}")
    return ViewServer(proc, rrd, ports["web"], ports["grpc"], log)


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", metavar="RUN", help="a run folder (logs/RUN: its twin.rrd, else its .mcap files), "
                   "an .rrd file, or an .mcap file (converted to .rrd first)")
    p.add_argument("--port", "--web-viewer-port", dest="port", type=int, default=DEFAULT_WEB_PORT,
                   help=f"HTTP port of the web viewer on 127.0.0.1 (default {DEFAULT_WEB_PORT}; 0: a free port)")
    p.add_argument("--grpc-port", type=int, default=DEFAULT_GRPC_PORT,
                   help=f"port of the gRPC proxy streaming the recording (default {DEFAULT_GRPC_PORT}; 0: a free port)")
    p.add_argument("--rrd", metavar="FILE", default=None,
                   help="where to write the .rrd converted from an MCAP (default: a temporary file, removed at exit)")
    p.add_argument("--server-memory-limit", default=None, help="passed to rerun (e.g. 2GiB)")
    p.add_argument("--verbose", action="store_true", help="copy the Rerun server's log to stderr")


def run(args: argparse.Namespace) -> int:
    """Resolve RUN, serve it, print the URL, wait for Ctrl-C / SIGTERM; exit status."""
    def fail(msg: object) -> int:
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return 2

    tmp = None if args.rrd is not None else tempfile.TemporaryDirectory(prefix="wear-reducer-view-")
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            rrd, how = resolve_rrd(args.run, args.rrd, convert_dir=tmp.name if tmp else None)
            server = serve_rrd(rrd, args.port, args.grpc_port, echo=args.verbose,
                               server_memory_limit=args.server_memory_limit)
        except ViewError as exc:
            return fail(exc)
        with server:
            print(f"{PROG}: serving {how}", flush=True)
            print(f"{PROG}: web viewer on http://{HOST}:{server.web_port}, recording at {server.data_url} "
                  "(loopback only; from another machine: ssh -N -L "
                  f"{server.web_port}:{HOST}:{server.web_port} -L {server.grpc_port}:{HOST}:{server.grpc_port} HOST)")
            print(f"open: {server.url}", flush=True)
            print(f"{PROG}: Ctrl-C to stop", flush=True)
            while not stop.wait(0.2):
                if server.process.poll() is not None:
                    tail = "\n  ".join(list(server.log)[-8:])
                    print(f"{PROG}: error: the Rerun server exited (status {server.process.returncode}):\n  {tail}",
                          file=sys.stderr)
                    return 1
        print(f"{PROG}: stopped", flush=True)
        return 0
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if tmp is not None:
            tmp.cleanup()


def register(subparsers: Any) -> None:
    """Add the ``view`` subcommand to the wear-reducer CLI (entry-point group wear_reducer.commands)."""
    p = subparsers.add_parser("view", help="serve a run's Rerun recording to the web viewer on loopback",
                              description=(__doc__ or "").split("\n\n")[0])
    _add_arguments(p)
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    """The ``view`` console script (same arguments as ``wear-reducer view``)."""
    p = argparse.ArgumentParser(prog=PROG, description=(__doc__ or "").split("\n\n")[0])
    _add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
