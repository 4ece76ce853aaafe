"""A twin run while it runs and as it ends (``wear-reducer twin``, wear_reducer.twin): the watch
loop over the children and the progress line (:func:`watch`), the shutdown in order
(:func:`shutdown`), and the ending: summary.json, what the recording kept, the .rrd and the
replay report (:func:`finish_run`, :func:`postprocess`).
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wear_reducer.framework import run_outcome as ro
from wear_reducer.messages.status import ENDED

if TYPE_CHECKING:
    import argparse

    from rclpy.executors import Executor

    from wear_reducer.framework.runtime import SignalHandler, StopFlag
    from wear_reducer.orchestration.children import Child, Monitor, Recorders

__all__ = ["recording_rate", "finish_run", "write_summary", "kept_settings", "shutdown", "progress_info", "watch",
           "window_counts", "rejected_of", "final_outcome", "postprocess", "make_rrd", "make_report"]


def recording_rate(a: argparse.Namespace, cfg: dict) -> float:
    """Bytes per simulated second of the run's recording (run_outcome.recording_rate) from
    sim_node's sample rate at its starting speed (scenarios.build_config) and the recording
    profile."""
    from wear_reducer.framework.gear_set import gear_set

    return ro.recording_rate(cfg["samples_per_period"] * cfg["mesh_frequency_hz"], gear_set().n_planets,
                             cfg["record_profile"] if not a.no_record else None)


def finish_run(a: argparse.Namespace, cfg: dict, ending: ro.Ending, summary: dict, stop: StopFlag,
               old: dict[signal.Signals, SignalHandler], recorders: Recorders | None, run_dir: Path, mcap_dir: Path,
               rrd_path: Path, t_start: float) -> int:
    """After the nodes are down: the outcome (summary.json, the report's status line, the exit
    status), summary.json written before the report (whole or not at all: a report written
    later reads the outcome from it) and again with the outputs, the report unless the disk is
    full, and what a cut-short write left removed."""
    wall = time.monotonic() - t_start
    summary["wall_s"] = round(wall, 1)
    if stop.first:
        summary["stopped_by"] = stop.first
    if recorders is not None:
        summary["recorder_restarts"] = recorders.restarts
        summary["recording_profile"] = kept_settings(mcap_dir, cfg["record_profile"])
    out = ro.outcome(ending, summary.get("sim_node") or {}, cfg["sim_duration_s"])
    summary["outcome"] = out
    rc = out["exit_code"]
    if out["status"] != "finished":
        dur = f" of {out['sim_duration_s']:g}" if out["sim_duration_s"] > 0 else ""
        print(f"twin: outcome: {out['text']} ({out['sim_time_s']:.4g}{dur} s simulated)", file=sys.stderr)
    rc = max(rc, write_summary(run_dir, summary))
    outputs: dict = {}
    if out["status"] == "disk full" or rc == ro.EXIT_DISK_FULL:
        print(f"twin: the disk is full: the report and the .rrd are not written (later, with space: "
              f"wear-reducer replay {mcap_dir})", file=sys.stderr)
        a.no_report = True
    elif stop.count >= 2:
        print("twin: second interrupt: report skipped", file=sys.stderr)
        a.no_report = True
    try:
        outputs = postprocess(a, mcap_dir, rrd_path, run_dir, stop, out)
    except KeyboardInterrupt:
        pass
    summary["outputs"] = outputs
    rc = max(rc, write_summary(run_dir, summary))
    for p in ro.sweep(run_dir):
        print(f"twin: removed {p} (a write cut short)", file=sys.stderr)
    for s, h in old.items():
        signal.signal(s, h)
    print(f"twin: run folder {run_dir}")
    for k, v in outputs.items():
        print(f"twin: {k}: {v}")
    if a.json:
        print(json.dumps(summary, default=str))
    return rc


def write_summary(run_dir: Path, summary: dict) -> int:
    """summary.json whole or not at all; the exit status it adds (EXIT_DISK_FULL on a full disk)."""
    try:
        ro.atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=str))
    except OSError as exc:
        print(f"twin: {run_dir / 'summary.json'} not written: {exc}", file=sys.stderr)
        return ro.EXIT_DISK_FULL if ro.is_disk_full(exc) else ro.EXIT_FAILED
    return ro.EXIT_OK


def kept_settings(mcap_dir: Path, settings: dict) -> dict:
    """What the recording profile kept (the recorders' Metadata records), for summary.json."""
    out: dict = {"settings": settings}
    try:
        from wear_reducer.recording.read import profile_text, read_recording

        rec = read_recording(mcap_dir)
        out.update({"text": profile_text(rec), "recorders": rec.profiles})
    except Exception as exc:  # noqa: BLE001 - the summary is written whatever happens here
        out["text"] = f"not known ({type(exc).__name__}: {exc})"
    if settings.get("profile") == "full":
        out["text"] = "full profile: every message kept"
    return out


def shutdown(ex: Executor, nodes: list[Any], children: list[Child], sim_child: Child | None,
             recorders: Recorders | None) -> None:
    """Stop in order: sim_node (integration ends within a chunk), then the other nodes
    (they finish what they hold: the last wear state, pending estimates), then the
    recorder (it drains what is in flight and closes its file)."""
    from wear_reducer.framework.runtime import close_nodes

    if sim_child is not None:
        sim_child.stop(timeout=10)
    others = [c for c in children if c is not sim_child]
    for c in others:
        c.signal()
    # the monitor last, spun while the others finish: the estimates they publish as they close
    # (the last window's) reach summary.json as they reach the recording
    monitor = [n for n in nodes if n.get_name() == "twin_monitor"]
    close_nodes(ex, [n for n in nodes if n not in monitor], shutdown_executor=False)
    end = time.monotonic() + 20.0
    try:
        while any(c.alive() for c in others) and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        drain = time.monotonic() + 0.3
        while time.monotonic() < drain:
            ex.spin_once(timeout_sec=0.05)
    except Exception as exc:  # noqa: BLE001 - the children and the recorder must still be stopped
        print(f"twin: the monitor's last messages not taken: {type(exc).__name__}: {exc}", file=sys.stderr)
    close_nodes(ex, monitor)
    for c in others:
        c.wait(timeout=max(0.1, end - time.monotonic()))
    if recorders is not None:
        recorders.child.stop(timeout=60)


def progress_info(d: dict, monitor: Monitor) -> str:
    cyc = monitor.wear["mesh_cycles"] if monitor.wear else 0.0
    bl = ""
    if monitor.wear and ("sun_planet", -1) in monitor.wear["meshes"]:
        bl = f"b_sp {float(d.get('backlash_sun_planet', 'nan')):.3f} b_d"
    ly = monitor.lyap
    mle = f"{ly['motion_class']} (MLE {ly['value']:+.3g} {ly['units']})" if ly else "motion -"
    return f"RTF {float(d.get('real_time_factor', 0) or 0):5.1f}  cycles {cyc:.3g}  {bl}  {mle}"


def watch(a: argparse.Namespace, cfg: dict, monitor: Monitor, ex: Executor, nodes: list[Any], children: list[Child],
          sim_child: Child | None, recorders: Recorders | None, stop: StopFlag, t_start: float, summary: dict,
          bring_up_recorder: Callable[[], str | None] | None = None, left: Callable[[], str | None] | None = None,
          run_dir: Path | None = None, rate: float = 0.0) -> ro.Ending:
    """Spin the twin's own nodes and show progress until the end (the scenario's simulated
    duration, --duration, a signal, or a failure); returns what ended the run.  A dead
    recorder is replaced and the new one brought up (``bring_up_recorder``: configure,
    activate), unless its write failed or the disk is full (``rate``: the recording's bytes
    per simulated second); ``left()``: a node that was cleaned up or shut down from outside
    (the run stops)."""
    sim_dur = cfg["sim_duration_s"]
    progress = task = None
    if not a.no_progress:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        progress = Progress(TextColumn("[bold]twin[/] {task.fields[t]}"), BarColumn(),
                            TextColumn("{task.percentage:>5.1f}%"), TimeElapsedColumn(),
                            TextColumn("{task.fields[info]}"), refresh_per_second=4)
        progress.start()
        task = progress.add_task("twin", total=100.0, t="starting", info="")
    sim_node = next((n for n in nodes if n.get_name() == "sim_node"), None)
    ending = None
    last_ui = 0.0

    def exited(name: str, code: int) -> ro.Ending:
        """A child that exited: on a full disk a disk-full ending, not a crash."""
        try:
            full = run_dir is not None and rate > 0 and ro.free_bytes(run_dir) < rate * ro.MIN_FREE_SIM_S
        except OSError:
            full = False
        return ro.Ending("disk_full" if full else "child_exited", name, code, "the disk is full" if full else "")

    try:
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            el = now - t_start
            d = monitor.diag
            if progress is not None and task is not None and now - last_ui > 0.25:  # (task: set with progress)
                last_ui = now
                sim_t = float(d.get("sim_time_s", 0.0) or 0.0)
                status = d.get("status", "starting")
                frac = min(1.0, sim_t / sim_dur) if sim_dur > 0 else (min(1.0, el / a.duration) if a.duration else 0)
                t = f"t_sim {sim_t:6.2f}/{sim_dur:g} s" if sim_dur > 0 else f"t_sim {sim_t:.2f} s"
                info = progress_info(d, monitor) if status not in ("starting", "waiting for readers") else status
                progress.update(task, completed=100 * frac, t=t, info=info)
            if d.get("level") == 2 or (sim_node is not None and sim_node.error):
                msg = d.get("message") or (sim_node.error if sim_node is not None else "")
                print(f"twin: sim_node reports an error: {msg}", file=sys.stderr)
                ending = ro.Ending("node_error", "sim_node", message=str(msg))
                break
            if sim_node is not None and sim_node.finished.is_set():
                ending = ro.Ending("finished")
                break
            if sim_child is not None and not sim_child.alive():
                code = sim_child.p.returncode
                ending = ro.Ending("finished")
                if code != 0:
                    print(f"twin: sim_node exited with {ro.code_text(code)}; see {sim_child.log_path}",
                          file=sys.stderr)
                    ending = exited("sim_node", code)
                break
            if a.duration and el >= a.duration:
                ending = ro.Ending("wall_limit", message=f"--duration {a.duration:g} s")
                break
            gone = left() if left is not None else None
            if gone:
                print(f"twin: {gone}", file=sys.stderr)
                ending = ro.Ending("left", message=str(gone))
                break
            if recorders is not None:
                what = recorders.check()
                if what:
                    print(f"twin: {what}", file=sys.stderr)
                    if recorders.write_failed is not None:  # not restarted into a full disk
                        ending = ro.Ending("disk_full", "recorder", recorders.exit_code, recorders.write_failed)
                        break
                    why = bring_up_recorder() if bring_up_recorder is not None else None
                    if why:
                        print(f"twin: the new recorder did not come up: {why}", file=sys.stderr)
                        ending = ro.Ending("failed", "recorder", message=f"the new recorder did not come up: {why}")
                        break
            dead = [c for c in children if c is not sim_child and not c.alive()]
            if dead:
                code = dead[0].p.returncode
                print(f"twin: {dead[0].name} exited with {ro.code_text(code)}; see {dead[0].log_path}",
                      file=sys.stderr)
                ending = exited(dead[0].name, code)
                break
        if ending is None:  # the loop ended on a signal
            ending = ro.Ending("user", stop.first or "")
        # sim_node's last diagnostics (status finished, the published counts) for the summary
        t_end = time.monotonic() + 2.0
        while ending.kind in ("finished", "wall_limit") and \
                monitor.diag.get("status") not in ENDED and \
                time.monotonic() < t_end and not stop.is_set():
            ex.spin_once(timeout_sec=0.05)
    finally:
        if progress is not None:
            progress.stop()
    return ending


def window_counts(history: list, sim: dict) -> dict:
    """The analysis windows of a run by what became of them (issue #20, item 3): published
    with a class, or judged "transient" because the model changed too few Poincare points
    before the window's end (a wear update that moved the model by more than sim_node's
    model_change_rtol); and sim_node's wear updates that did not (no new model revision)."""
    from collections import Counter

    by = Counter(h.get("verdict") or h["motion"] for h in history)
    # by each window's own class (the published one has the hysteresis)
    classes = ("periodic", "quasi_periodic", "chaotic")  # sim_core.analysis.verdict.MOTIONS with a class
    return {"published": len(history), "classified": sum(h.get("window_motion", h["motion"]) in classes
                                                           for h in history),
            "transient_after_model_change": by.get("transient", 0), "by_verdict": dict(by),
            "wear_updates_unmeasurable": int(sim.get("wear_updates_unmeasurable", 0) or 0),
            "model_revision": int(sim.get("model_revision", 0) or 0)}


def rejected_of(monitor: Monitor, sim: dict) -> list[dict]:
    """Every message and request the run's nodes took from nobody (wear_reducer.messages.seal): one
    entry {node, topic, writer, reason, count} per node, topic, writer and reason.  sim_node's
    from its report_file (its last word), the others' from their last /diagnostics, and the
    twin's own monitor."""
    out: list[dict] = []
    sim_list = sim.get("rejected") if isinstance(sim.get("rejected"), list) else None
    if sim_list is None and sim.get("rejected_json"):
        try:
            sim_list = json.loads(sim["rejected_json"])
        except ValueError:
            sim_list = None
    for node, items in sorted(monitor.nodes_rejected.items()):
        if node.rsplit("/", 1)[-1] == "sim_node" and sim_list is not None:
            continue
        out += [{"node": node, **r} for r in items]
    out += [{"node": "sim_node", **r} for r in (sim_list or [])]
    out += [{"node": "twin_monitor", **r} for r in monitor.rejected.as_list()]
    return out


def final_outcome(monitor: Monitor, report_path: Path) -> dict:
    """The summary's end of run: sim_node's report_file (written as the node ended, after the
    monitor's last /diagnostics sample), else what the monitor received."""
    diag = monitor.diag
    try:
        diag = json.loads(report_path.read_text())
    except (OSError, ValueError):
        pass
    out = {"sim_node": diag, "lyapunov_history": monitor.history, **({"readers": monitor.readers} if monitor.readers else {})}
    if monitor.wear:
        w = monitor.wear
        out["wear"] = {"mesh_cycles": w["mesh_cycles"],
                       "meshes": {k[0]: {kk: vv for kk, vv in v.items() if not hasattr(vv, "shape")}
                                  for k, v in w["meshes"].items()}}
    out["windows"] = window_counts(monitor.history, diag)
    out["rejected"] = rejected_of(monitor, diag)
    if monitor.history:
        first, last = monitor.history[0], monitor.history[-1]

        def value(h: dict) -> str:  # a periodic window may publish no exponent (analysis.live.published_exponent)
            return f"{h['mle']:+.4g} {h['units']}" if math.isfinite(h["mle"]) else "no exponent"

        print(f"twin: MLE first {value(first)} ({first['motion']}) at {first['mesh_cycles']:.3g} cycles; "
              f"last {value(last)} ({last['motion']}) at {last['mesh_cycles']:.3g} cycles")
    return out


def postprocess(a: argparse.Namespace, mcap_dir: Path, rrd_path: Path, run_dir: Path, stop: StopFlag | None = None,
                outcome: dict | None = None) -> dict:
    """The replay report (its status line from ``outcome``) and the .rrd of the recording (all
    its split files), with progress.  A Ctrl-C (SIGINT, SIGTERM) while a step runs skips the
    rest at once, that step included: the signal handler's callback raises KeyboardInterrupt
    in this, the main, thread (a check between steps would wait for a step of minutes), and
    what the interrupted step had written of its file is removed."""
    out: dict = {}
    if a.no_record:
        return out
    files = sorted(mcap_dir.glob("*.mcap"))
    if not files:
        print("twin: no MCAP file was written", file=sys.stderr)
        return out
    out["mcap"] = str(files[0]) if len(files) == 1 else ", ".join(map(str, files))
    if a.no_report:
        return out
    src = str(mcap_dir) if len(files) > 1 else str(files[0])
    steps = []
    if not a.rerun:
        steps.append(("rrd", "Rerun .rrd", lambda: make_rrd(src, rrd_path)))
    steps.append(("report", "replay report", lambda: make_report(src, run_dir, outcome)))
    partial = {"rrd": [rrd_path], "report": [run_dir / "report" / "report.md"]}  # what a cut-short step leaves
    if a.rerun and rrd_path.exists():
        out["rrd"] = str(rrd_path)
    progress = None
    if not a.no_progress:
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
        progress.start()
    seen = stop.count if stop is not None else 0  # signals before the report: one more skips it

    def interrupt(count: int) -> None:
        if count > seen:
            raise KeyboardInterrupt

    again = " again" if seen else ""
    if stop is not None:
        stop.callbacks.append(interrupt)
    key = ""
    try:
        for key, label, fn in steps:
            if stop is not None and stop.count > seen:
                raise KeyboardInterrupt
            if progress is not None:
                task = progress.add_task(f"writing the {label} (Ctrl-C{again} to skip)", total=None)
            else:
                task = None
                print(f"twin: writing the {label} (Ctrl-C{again} to skip)", flush=True)
            try:
                res = fn()
                if res:
                    out.update(res)
            except Exception as exc:  # noqa: BLE001 - the recording is kept whatever happens here
                print(f"twin: the {label} could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)
                for p in partial.get(key, []):
                    p.unlink(missing_ok=True)
            if progress is not None and task is not None:
                progress.update(task, description=f"wrote the {label}", completed=1, total=1)
    except KeyboardInterrupt:
        for p in partial.get(key, []):  # the step that was cut short: its file is not a whole one
            p.unlink(missing_ok=True)
        out.pop(key, None)
        print(f"twin: {'second ' if seen else ''}interrupt: the rest of the report skipped", file=sys.stderr)
    finally:
        if stop is not None and interrupt in stop.callbacks:
            stop.callbacks.remove(interrupt)
        if progress is not None:
            progress.stop()
    return out


def make_rrd(src: str, rrd_path: Path) -> dict:
    from wear_reducer.viewing.logger import mcap_to_rrd

    mcap_to_rrd(src, str(rrd_path))
    return {"rrd": str(rrd_path)}


def make_report(src: str, run_dir: Path, outcome: dict | None = None) -> dict:
    from wear_reducer.recording.report import write_report

    rep = write_report(src, str(run_dir / "report"), outcome=outcome)
    md = sorted((run_dir / "report").glob("*.md"))
    out = {"report": str(md[0] if md else run_dir / "report")}
    if isinstance(rep, dict) and rep.get("messages"):
        out["report_messages"] = str(rep["messages"])
    return out
