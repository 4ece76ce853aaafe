"""Offline replay of a twin recording: an analysis report, or the messages published again.

    wear-reducer replay RUN.mcap [--out DIR]                 # PNG figures + report.md
    wear-reducer replay RUN.mcap --play [--rate X] [--topics T ...]   # like ros2 bag play
    replay logs/run1            # the console script; a recording folder (its *.mcap files) works too

The analysis needs only the MCAP readers (``mcap``, ``mcap_ros2``): messages are decoded
from the schemas in the file, never through rclpy, so a report can be made on a machine
without the ROS workspace.  ``--play`` needs rclpy and the built message packages.

Reading is forgiving: an empty file, a file that is not MCAP, or an MCAP from another
source (no ROS 2 ``cdr`` twin topics) gives a one-line reason and exit status 2; a file
without summary (the recorder was killed, or the file was cut) is read record by record
with :func:`wear_reducer.recorder.mcap_sink.recover_mcap`, the report is written from what was
recovered and says what was lost (exit status 1).

The report is described in :mod:`wear_reducer.recording.report`.  Entry points:
:func:`register` (the ``replay`` subcommand of ``wear-reducer``) and :func:`main` (the
``replay`` console script, ``python -m wear_reducer.recording.cli``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from wear_reducer.recording import PROG
from wear_reducer.recording.play import play
from wear_reducer.recording.read import ReplayError
from wear_reducer.recording.report import write_report

__all__ = ["register", "main", "run"]


def _positive_or_zero(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"rate = {text!r} is invalid: allowed a number > 0 or 0") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a finite number >= 0")
    return v


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", metavar="RUN.mcap", help="an .mcap file, or a recording folder (its *.mcap files)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="report folder (default: <recording folder>/report); with --play the report is "
                        "written only when --out is given")
    p.add_argument("--play", action="store_true",
                   help="publish the recording back onto its topics (needs rclpy and the built workspace)")
    p.add_argument("--rate", type=_positive_or_zero, default=1.0,
                   help="with --play: factor on the recorded rate (1: as recorded, 10: ten times faster, "
                        "0: as fast as possible; default 1)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", default=None,
                   help="only these topics (for --play and the report)")
    p.add_argument("--wait-subscribers", type=_positive_or_zero, default=1.0, metavar="SEC",
                   help="with --play: wait up to SEC s for a subscriber on every topic before publishing (default 1)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON line")
    p.add_argument("--export-sensors", metavar="FILE.csv", default=None,
                   help="write the recording's reducer/sensors as the CSV of 'wear-reducer estimate-wear --signals' "
                        "and stop")


def _reexec_with_ros_environment() -> None:
    """--play from an unsourced shell: run again with the environment of scripts/ros-env.sh
    (the message libraries must be on LD_LIBRARY_PATH before the process starts), as the
    twin does."""
    import os

    from wear_reducer.framework.ros_env import ENV_MARK, ros_environment

    if os.environ.get(ENV_MARK) == "1":
        return
    try:
        env = ros_environment()
    except Exception:  # noqa: BLE001 - not built: play() reports the missing pieces itself
        return
    argv = sys.argv[2:] if len(sys.argv) > 1 and sys.argv[1] == "replay" else sys.argv[1:]
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable, "-m", "wear_reducer.recording.cli", *argv], env)


def run(args: argparse.Namespace) -> int:
    """Run the parsed command; returns the exit status (0 complete, 1 partial, 2 nothing read / error)."""
    if args.play:
        _reexec_with_ros_environment()
    try:
        rc = 0
        if args.export_sensors:
            from wear_reducer.recording.sensors_export import export_sensors

            n = export_sensors(args.recording, args.export_sensors)
            print(f"{PROG}: {n} sensor samples written to {args.export_sensors}")
            return 0
        if args.play:
            res = play(args.recording, rate=args.rate, topics=args.topics, wait_subscribers=args.wait_subscribers)
            total = sum(res["published"].values())
            print(f"{PROG}: published {total} message(s) on {len(res['published'])} topic(s) in "
                  f"{res['wall_s']:.2f} s" + (f" (interrupted by {res['interrupted']})" if res["interrupted"] else ""))
            for t, n in sorted(res["published"].items()):
                print(f"{PROG}:   {t}: {n}")
            if args.json:
                print(json.dumps({"published": res["published"], "skipped": res["skipped"],
                                  "interrupted": res["interrupted"]}))
            if res["interrupted"]:
                rc = 130
            if args.out is None:
                return rc
        rep = write_report(args.recording, args.out, topics=args.topics)
        for n in rep["notes"]:
            print(f"{PROG}: note: {n}", file=sys.stderr)
        total = sum(rep["messages"].values())
        print(f"{PROG}: {'partial ' if not rep['complete'] else ''}report {rep['report']} "
              f"({len(rep['figures'])} figure(s), {total} message(s) read)")
        if rep.get("run_status"):
            print(f"{PROG}: warning: the run was {rep['run_status']} (its summary.json)", file=sys.stderr)
        if not rep["complete"]:
            print(f"{PROG}: warning: the recording is incomplete; the report shows what could be read "
                  f"(see 'What was lost' in {rep['report']})", file=sys.stderr)
        if args.json:
            print(json.dumps({"report": str(rep["report"]), "figures": [str(f) for f in rep["figures"]],
                              "status": rep["status"], "messages": rep["messages"], "files": rep["files"],
                              "notes": rep["notes"]}, default=str))
        return max(rc, 0 if rep["complete"] else 1)
    except ReplayError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback for a bad recording: say what failed
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"{PROG}: error: {args.recording}: {type(exc).__name__}: {exc} (in {Path(where.filename).name}:"
              f"{where.lineno}; please report it)", file=sys.stderr)
        return 2


def register(subparsers: Any) -> None:
    """Add the ``replay`` subcommand to the wear-reducer CLI (entry-point group wear_reducer.commands)."""
    p = subparsers.add_parser("replay", help="analyse a recording into a report, or publish it again (--play)",
                              description=__doc__.split("\n\n")[0])
    _add_arguments(p)
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    """The ``replay`` console script (same arguments as ``wear-reducer replay``)."""
    p = argparse.ArgumentParser(prog=PROG, description="Analyse a twin recording into a report (PNG figures + "
                                "report.md), or publish it back onto its topics with --play.")
    _add_arguments(p)
    args = p.parse_args(argv)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
