"""``wear-reducer twin``: the whole ROS 2 twin without launch files.

    wear-reducer twin                              # the default scenario: wear-story
    wear-reducer twin --scenario steady --sim-duration 30 --omega-m 0.3731
    wear-reducer twin --layout single --set sim_node.publish_rate_hz=20000.0
    python -m wear_reducer.twin ...                # the same (also the `twin` console script)

Starts the recorder (``logs/<run>/mcap/``; ``--no-record`` to skip), wear_node,
analysis_node and sim_node, each in its own process (``--layout processes``, the default)
or the three nodes in this process (``--layout single``), and with ``--rerun`` the Rerun
sink (``logs/<run>/twin.rrd``).  Simulation time is the only clock of the physics: wear
blocks, analysis windows and the end of the run are counted in excitation periods, and
sim_node integrates nothing before every reader is up and matched, and never runs more
than a bounded number of messages ahead of the recorder, wear_node and analysis_node
(:mod:`wear_reducer.flow`).  So the recording is the same at any speed and in either
layout.  The console shows a progress bar in simulated time.  Ctrl-C (SIGINT) or
SIGTERM stops the integration within about a second, closes the recording, then writes
the report of what was recorded; a second Ctrl-C skips the report.  If the recorder
dies, the twin starts a new one on the next split file of the same run and goes on.
From an unsourced shell the command re-executes itself with the environment of
``scripts/ros-env.sh``.  ``--record-profile`` chooses what the recorder keeps
(:mod:`wear_reducer.recording_profile`): every message (wear-story, steady) or the state and
mesh forces at full rate around events and decimated between them (drive-cycle: a whole UDDS
in about 0.67 GB of MCAP and .rrd together instead of 1.3 GB).

Scenario ``wear-story`` (the README's main job): Omega_m = 0.215, where the healthy
reducer runs on a stable period-1 orbit and the worn one (sun-planet backlash 1 -> 2
b_d at 2e12 mesh cycles) is chaotic (tangent-space MLE about +0.3 per period from about
1.4e12 cycles on).  One wear update per simulated second (a wear block of whole
excitation periods); wear_node's acceleration takes the reducer from healthy to 2e12
cycles in the first 80 % of the 20 s of simulated time; the rest runs fully worn.  One
live estimate at the end of each wear block, on its last 500 periods.  At the end the
replay report and the .rrd are written next to the MCAP and their paths printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from wear_reducer import run_outcome as ro
from wear_reducer.scenarios import READERS, SCENARIOS, build_config, wire
from wear_reducer.sim_status import ENDED
from wear_reducer.topics import namespace_args
from wear_reducer.twin_children import (
    NODE_COMMON_PARAMS,
    PROCESS_NODES,
    RECORDER,
    RERUN_SINK,
    Child,
    Monitor,
    Recorders,
    reader_node,
    ready_topics,
    recorder_arguments,
    rerun_arguments,
)
from wear_reducer.twin_children import ros_args_of as _ros_args
from wear_reducer.twin_children import with_ros_args as _with_ros_args
from wear_reducer.twin_children import without_param as _without_param
from wear_reducer.twin_manager import Manager

__all__ = ["register", "run", "main", "SCENARIOS", "ros_environment", "PROCESS_NODES", "RECORDER", "RERUN_SINK",
           "NODE_COMMON_PARAMS",
           "ready_topics", "recorder_arguments", "rerun_arguments"]

ENV_MARK = "WEAR_REDUCER_TWIN_ENV"
def _root() -> Path:
    env = os.environ.get("WEAR_REDUCER_ROOT")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for p in here.parents:
        if (p / "scripts" / "ros-env.sh").is_file():
            return p
    return Path.cwd()


def ros_environment(root: Path | None = None) -> dict:
    """os.environ plus what ``VENV=<this venv> source scripts/ros-env.sh`` sets."""
    root = root or _root()
    if not (root / "ros_ws" / "install" / "setup.bash").is_file():
        raise RuntimeError(f"{root}/ros_ws is not built: run scripts/setup.sh (or VENV=.venv bash scripts/build-ros.sh)")
    cmd = f'VENV="{sys.prefix}" source "{root}/scripts/ros-env.sh" >/dev/null 2>&1 && env -0'
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, timeout=60, check=True).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # let the child bootstrap its own loader path
    env.setdefault("PYTHONUNBUFFERED", "1")
    env[ENV_MARK] = "1"
    return env


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", choices=sorted(SCENARIOS), default="wear-story",
                   help="wear-story (default): healthy to 2e12 cycles, periodic to chaotic; steady: one operating "
                        "point; drive-cycle: a car's in-wheel reducer on a FASTSim cycle")
    p.add_argument("--vehicle", default="zoe", help="drive-cycle: zoe (default), leaf, bolt, model3 or a FASTSim name")
    p.add_argument("--cycle", default="udds", help="drive-cycle: udds (default), hwfet or a CSV (docs/drive-cycle.md)")
    p.add_argument("--test-amplitude", type=float, default=None, metavar="NM",
                   help="reversal-test: the motor's alternating torque amplitude [N m] (default 20)")
    p.add_argument("--test-frequency", type=float, default=None, metavar="HZ", help="reversal-test: frequency (default 0.5)")
    p.add_argument("--test-cycles", type=int, default=None, metavar="N", help="reversal-test: cycles (default 8)")
    p.add_argument("--condition", action="store_true",
                   help="condition indicators (condition_node on reducer/condition) from a housing sensor; a turning "
                        "carrier (docs/condition.md)")
    p.add_argument("--repeat", type=int, default=1, help="drive-cycle: times the cycle is driven (default 1)")
    p.add_argument("--duration", type=float, default=None,
                   help="wall-clock limit [s] for people in a hurry (the recording then ends wherever the "
                        "simulation was; default: the scenario's end; steady: until SIGINT)")
    p.add_argument("--sim-duration", type=float, default=None,
                   help="simulated time [s] after which sim_node stops (wear-story default 20)")
    p.add_argument("--layout", choices=("processes", "single"), default="processes",
                   help="processes (default): one process per node; single: the three nodes in this process")
    p.add_argument("--separate-processes", action="store_const", const="processes", dest="layout",
                   help=argparse.SUPPRESS)
    p.add_argument("--no-record", action="store_true", help="do not record (default: MCAP in logs/<run>/mcap)")
    p.add_argument("--record-profile", choices=("full", "events"), default=None,
                   help="the recorder's profile: full (every message) or events (state and mesh forces at full "
                        "rate around events, 1 message in 10 between); default: events for drive-cycle, full "
                        "otherwise; its settings with --set recorder.NAME=VALUE (docs/drive-cycle.md)")
    p.add_argument("--rerun", action="store_true", help="also log to logs/<run>/twin.rrd live (Rerun sink)")
    p.add_argument("--no-report", action="store_true", help="skip the replay report and .rrd at the end")
    p.add_argument("--logs", default="logs", help="folder of the runs (default logs)")
    p.add_argument("--run-name", default=None, help="run folder name (default twin-<scenario>-<time>)")
    p.add_argument("--omega-m", type=float, default=None, help="sim_node omega_m")
    p.add_argument("--motor-speed-rpm", type=float, default=None, help="sim_node motor_speed_rpm")
    p.add_argument("--real-time-factor", type=float, default=None, help="sim_node real_time_factor (0: fastest)")
    p.add_argument("--publish-rate", type=float, default=None, help="sim_node publish_rate_hz")
    p.add_argument("--wear-acceleration", type=float, default=None, help="wear_node wear_acceleration")
    p.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                   help="any node parameter, e.g. --set analysis_node.window_periods=500 (repeatable)")
    p.add_argument("--no-progress", action="store_true", help="no live progress display")
    p.add_argument("--json", action="store_true", help="print a JSON summary at the end")
    p.add_argument("--namespace", default="", metavar="NS",
                   help="run the twin under the ROS namespace NS: its topics become /NS/reducer/..., and /clock "
                        "and /diagnostics are remapped to /NS/clock and /NS/diagnostics, so that twins can share "
                        "a ROS domain (default: the root namespace, /clock and /diagnostics absolute)")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments for every node of the twin (remappings -r, parameters -p, --log-level, ...), "
                        "after this flag until the end of the command line")


def register(subparsers) -> None:
    p = subparsers.add_parser("twin", help="run the ROS 2 digital twin (sim, wear, analysis nodes; recorded)",
                              description=__doc__.split("\n\n")[0] + " See docs/twin.md.")
    add_arguments(p)
    p.set_defaults(func=run)


# -- running ---------------------------------------------------------------------------
def _in_twin_env() -> bool:
    return os.environ.get(ENV_MARK) == "1"


def run(a) -> int:
    """func of the subcommand: re-exec with the ROS environment when needed, then run."""
    if not _in_twin_env():
        try:
            env = ros_environment()
        except (RuntimeError, subprocess.SubprocessError, OSError) as exc:
            print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
            return 2
        argv = getattr(a, "_argv", None)
        if argv is None:
            argv = sys.argv[sys.argv.index("twin") + 1:] if "twin" in sys.argv else sys.argv[1:]
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, [sys.executable, "-m", "wear_reducer.twin", *argv], env)
    return _run(a)


def _run(a) -> int:
    import rclpy

    from wear_reducer.params import ParamError
    from wear_reducer.runtime import StopFlag, install_signal_handlers, make_executor, no_signal_handlers

    try:
        cfg = build_config(a)
    except ValueError as exc:
        print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
        return 2
    params = cfg["params"]
    ns = a.namespace.strip("/")
    if ns and not all(part and (part[0].isalpha() or part[0] == "_") and all(c.isalnum() or c == "_" for c in part)
                      for part in ns.split("/")):
        print(f"wear-reducer twin: error: --namespace = {a.namespace!r} is invalid: allowed ROS names "
              f"(letters, digits and _, not starting with a digit, parts separated by /)", file=sys.stderr)
        return 2
    extra = [x for x in (a.ros_args or []) if x != "--ros-args"]
    # for every node of the twin; the twin's nodes log on simulated time (their timers are
    # wall timers: runtime.wall_timer), which the user's own -p use_sim_time:=false overrides
    node_args = [*namespace_args(ns), *_ros_args(NODE_COMMON_PARAMS)[1:], *extra]
    # the recorder and the Rerun sink: the user's arguments but use_sim_time, which would make the
    # recorder wait for /clock (rosbag2's --use-sim-time) while sim_node waits for the recorder
    tool_args = [*namespace_args(ns), *_without_param(extra, "use_sim_time")]
    record = not a.no_record
    wire(params, record)
    for name in params:  # the manager drives the transitions (twin_manager): every node starts unconfigured
        params[name]["autostart"] = False
    logs = Path(a.logs)
    if not logs.is_absolute():
        logs = Path.cwd() / logs
    run_name = a.run_name or f"twin-{a.scenario}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = logs / run_name
    if run_dir.exists() and any(run_dir.iterdir()):
        print(f"wear-reducer twin: error: --run-name {run_name!r}: {run_dir} exists and is not empty "
              f"(allowed a new run folder)", file=sys.stderr)
        return 2
    if a.rerun:
        try:
            from wear_reducer import rerun_sink  # noqa: F401
        except ImportError as exc:
            print(f"wear-reducer twin: error: --rerun needs wear_reducer.rerun_sink, which is not available ({exc})",
                  file=sys.stderr)
            return 2
    rate = _recording_rate(a, cfg) if record or a.rerun else 0.0
    try:
        why = ro.space_problem(logs, rate, cfg["sim_duration_s"]) if rate > 0 else None
        if why:
            print(f"wear-reducer twin: error: {why}", file=sys.stderr)
            return ro.EXIT_DISK_FULL
        run_dir.mkdir(parents=True, exist_ok=True)
        ro.atomic_write_text(run_dir / "config.json", json.dumps(
            {"scenario": a.scenario, "layout": a.layout, "namespace": "/" + ns, "ros_args": extra, **cfg}, indent=2))
    except OSError as exc:
        print(f"wear-reducer twin: error: {run_dir / 'config.json'} cannot be written: {exc}", file=sys.stderr)
        return ro.EXIT_DISK_FULL if ro.is_disk_full(exc) else ro.EXIT_REFUSED
    if cfg["sim_duration_s"] <= 0:  # said at the start: a run without an end is a choice, not an accident
        span = ro.free_bytes(run_dir) / rate if rate > 0 else 0.0
        held = f"; the free space holds about {span:.0f} s of simulated time of its recording" if span >= 10 else \
            f"; the free space holds about {span:.2g} s of simulated time of its recording" if rate > 0 else ""
        limit = f" or --duration {a.duration:g} s of wall time" if a.duration else ""
        print(f"twin: no simulated end (--sim-duration 0): runs until Ctrl-C{limit}{held}", flush=True)
    profile = _root() / "ros_ws" / "src" / "wear_reducer" / "config" / "fastdds.xml"
    if profile.is_file():  # the transport settings the flow control is sized for (config/fastdds.xml)
        os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))
    # the run key (wear_reducer.seal): the twin's nodes seal what they publish and take only
    # sealed messages and requests; handed to them in the environment, never on the domain
    from wear_reducer.seal import ENV_KEY, Seal, new_key

    try:
        Seal(os.environ.setdefault(ENV_KEY, new_key()))
    except ValueError as exc:
        print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
        return 2
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    py = sys.executable
    stop = StopFlag()
    old = install_signal_handlers(stop)
    mcap_dir = run_dir / "mcap"
    rrd_path = run_dir / "twin.rrd"
    children: list[Child] = []
    recorders = None
    rclpy.init(args=["--ros-args", *node_args] if node_args else None, signal_handler_options=no_signal_handlers())
    nodes: list = []
    ex = make_executor()
    ending = ro.Ending("failed", message="the twin stopped before its nodes were up")
    t_start = time.monotonic()
    summary: dict = {"run_dir": str(run_dir), "scenario": a.scenario, "layout": a.layout}
    sim_child = None
    # sim_node's last diagnostics, for the summary, also when the monitor never matched it
    report_path = run_dir / "sim_node_report.json"
    report = {"report_file": str(report_path)}
    try:
        monitor_node = rclpy.create_node("twin_monitor")
        sp = params["sim_node"]
        block_s = sp.get("wear_block_periods", 0) / cfg["mesh_frequency_hz"]
        monitor = Monitor(monitor_node, lag_s=sp.get("wear_lag_blocks", 1) * block_s)  # applied lag blocks later
        nodes.append(monitor_node)
        ex.add_node(monitor_node)
        if record:
            recorders = Recorders(py, env, run_dir, mcap_dir, params, [*tool_args, "-p", "autostart:=false"],
                                  profile=cfg["record_profile"], min_free_bytes=rate * ro.MIN_FREE_SIM_S)
        if a.rerun:
            sink_args = rerun_arguments(rrd_path, cfg["record_profile"])
            children.append(Child(RERUN_SINK[1], [py, "-m", f"wear_reducer.{RERUN_SINK[0]}", *sink_args,
                                                  *_with_ros_args([], tool_args)], env, run_dir))
        drive = cfg.get("drive_cycle")
        source = {k: v for k, v in drive.items() if k in ("vehicle", "cycle", "repeat") or k.startswith("test_")} \
            if drive else None
        for name in (r for r in READERS if r in params):  # the wear observer, the condition node: not managed
            if a.layout == "processes":
                children.append(Child(name, [py, "-m", f"wear_reducer.{name}",
                                             *_with_ros_args(_ros_args(params[name]), node_args)], env, run_dir))
            else:
                reader = reader_node(name, params[name])
                nodes.insert(0, reader)
                ex.add_node(reader)
        if source is not None and a.layout == "processes":  # the operating point's source, not a managed node
            children.append(Child("drive_cycle_node", [py, "-m", "wear_reducer.drive_cycle_node",
                                                       *_with_ros_args(_ros_args(source), node_args)], env, run_dir))
        elif source is not None:
            from wear_reducer.drive_cycle_node import DriveCycleNode

            src = DriveCycleNode(source)
            nodes.insert(0, src)
            ex.add_node(src)
        if a.layout == "processes":
            for exe, name in PROCESS_NODES:
                own = {**params[name], **(report if name == "sim_node" else {})}
                children.append(Child(name, [py, "-m", f"wear_reducer.{exe}",
                                             *_with_ros_args(_ros_args(own), node_args)], env, run_dir))
            sim_child = children[-1]
        else:
            from wear_reducer.analysis_node import AnalysisNode
            from wear_reducer.sim_node import SimNode
            from wear_reducer.wear_node import WearNode

            try:
                built = [WearNode(params["wear_node"]), AnalysisNode(params["analysis_node"]),
                         SimNode({**params["sim_node"], **report})]
            except ParamError as exc:
                print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
                return 2
            for n in built:
                nodes.insert(0, n)  # closed before the monitor, sim_node first
                ex.add_node(n)
        manager = Manager(monitor_node, ex, stop)
        targets = [manager.remote(RECORDER[1], lambda: recorders.child)] if recorders is not None else []
        if a.layout == "processes":
            targets += [manager.remote(c.name, lambda c=c: c) for c in children if c.name in params
                        and c.name not in READERS]
        else:
            targets += [manager.local(n) for n in built]
        why = manager.bring_up(targets)  # recorder, wear_node, analysis_node, then sim_node
        summary["bring_up_s"] = round(time.monotonic() - t_start, 2)  # started, configured, activated
        summary["bring_up"] = {**manager.timings, "lost_answers": manager.lost_answers}
        if why:
            print(f"twin: {why}", file=sys.stderr)
            ending = ro.Ending("refused" if "configure failed" in why else "failed", message=why)
        else:
            manager.states.clear()  # from now on a node that goes unconfigured or finalized ends the run
            ending = _watch(a, cfg, monitor, ex, nodes, children, sim_child, recorders, stop, t_start, summary,
                            lambda: manager.bring_up(targets[:1]), manager.left, run_dir, rate)
            summary["bring_up"]["lost_answers"] = manager.lost_answers  # the recorder restarts' too
    finally:
        _shutdown(ex, nodes, children, sim_child, recorders)
        if rclpy.ok():
            rclpy.shutdown()
    summary.update(_final(monitor, report_path))
    return _finish(a, cfg, ending, summary, stop, old, recorders, run_dir, mcap_dir, rrd_path, t_start)


def _recording_rate(a, cfg: dict) -> float:
    """Bytes per simulated second of the run's recording (run_outcome.recording_rate) from
    sim_node's sample rate at its starting speed (scenarios.build_config) and the recording
    profile."""
    from wear_reducer.gear_set import gear_set

    return ro.recording_rate(cfg["samples_per_period"] * cfg["mesh_frequency_hz"], gear_set().n_planets,
                             cfg["record_profile"] if not a.no_record else None)


def _finish(a, cfg, ending, summary, stop, old, recorders, run_dir: Path, mcap_dir: Path, rrd_path: Path,
            t_start: float) -> int:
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
        summary["recording_profile"] = _kept(mcap_dir, cfg["record_profile"])
    out = ro.outcome(ending, summary.get("sim_node") or {}, cfg["sim_duration_s"])
    summary["outcome"] = out
    rc = out["exit_code"]
    if out["status"] != "finished":
        dur = f" of {out['sim_duration_s']:g}" if out["sim_duration_s"] > 0 else ""
        print(f"twin: outcome: {out['text']} ({out['sim_time_s']:.4g}{dur} s simulated)", file=sys.stderr)
    rc = max(rc, _write_summary(run_dir, summary))
    outputs: dict = {}
    if out["status"] == "disk full" or rc == ro.EXIT_DISK_FULL:
        print(f"twin: the disk is full: the report and the .rrd are not written (later, with space: "
              f"wear-reducer replay {mcap_dir})", file=sys.stderr)
        a.no_report = True
    elif stop.count >= 2:
        print("twin: second interrupt: report skipped", file=sys.stderr)
        a.no_report = True
    try:
        outputs = _postprocess(a, mcap_dir, rrd_path, run_dir, stop, out)
    except KeyboardInterrupt:
        pass
    summary["outputs"] = outputs
    rc = max(rc, _write_summary(run_dir, summary))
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


def _write_summary(run_dir: Path, summary: dict) -> int:
    """summary.json whole or not at all; the exit status it adds (EXIT_DISK_FULL on a full disk)."""
    try:
        ro.atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=str))
    except OSError as exc:
        print(f"twin: {run_dir / 'summary.json'} not written: {exc}", file=sys.stderr)
        return ro.EXIT_DISK_FULL if ro.is_disk_full(exc) else ro.EXIT_FAILED
    return ro.EXIT_OK


def _kept(mcap_dir: Path, settings: dict) -> dict:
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


def _shutdown(ex, nodes, children, sim_child, recorders) -> None:
    """Stop in order: sim_node (integration ends within a chunk), then the other nodes
    (they finish what they hold: the last wear state, pending estimates), then the
    recorder (it drains what is in flight and closes its file)."""
    from wear_reducer.runtime import close_nodes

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


def _progress_info(d: dict, monitor) -> str:
    cyc = monitor.wear["mesh_cycles"] if monitor.wear else 0.0
    bl = ""
    if monitor.wear and ("sun_planet", -1) in monitor.wear["meshes"]:
        bl = f"b_sp {float(d.get('backlash_sun_planet', 'nan')):.3f} b_d"
    ly = monitor.lyap
    mle = f"{ly['motion_class']} (MLE {ly['value']:+.3g} {ly['units']})" if ly else "motion -"
    return f"RTF {float(d.get('real_time_factor', 0) or 0):5.1f}  cycles {cyc:.3g}  {bl}  {mle}"


def _watch(a, cfg, monitor, ex, nodes, children, sim_child, recorders, stop, t_start, summary,
           bring_up_recorder=None, left=None, run_dir: Path | None = None, rate: float = 0.0) -> ro.Ending:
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
            if progress is not None and now - last_ui > 0.25:
                last_ui = now
                sim_t = float(d.get("sim_time_s", 0.0) or 0.0)
                status = d.get("status", "starting")
                frac = min(1.0, sim_t / sim_dur) if sim_dur > 0 else (min(1.0, el / a.duration) if a.duration else 0)
                t = f"t_sim {sim_t:6.2f}/{sim_dur:g} s" if sim_dur > 0 else f"t_sim {sim_t:.2f} s"
                info = _progress_info(d, monitor) if status not in ("starting", "waiting for readers") else status
                progress.update(task, completed=100 * frac, t=t, info=info)
            if d.get("level") == 2 or (sim_node is not None and sim_node.error):
                msg = d.get("message") or sim_node.error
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


def rejected_of(monitor, sim: dict) -> list[dict]:
    """Every message and request the run's nodes took from nobody (wear_reducer.seal): one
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


def _final(monitor, report_path: Path) -> dict:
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


def _postprocess(a, mcap_dir: Path, rrd_path: Path, run_dir: Path, stop=None, outcome: dict | None = None) -> dict:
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
        steps.append(("rrd", "Rerun .rrd", lambda: _rrd(src, rrd_path)))
    steps.append(("report", "replay report", lambda: _report(src, run_dir, outcome)))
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


def _rrd(src: str, rrd_path: Path) -> dict:
    from wear_reducer.rerun_sink import mcap_to_rrd

    mcap_to_rrd(src, str(rrd_path))
    return {"rrd": str(rrd_path)}


def _report(src: str, run_dir: Path, outcome: dict | None = None) -> dict:
    from wear_reducer.recording.report import write_report

    rep = write_report(src, str(run_dir / "report"), outcome=outcome)
    md = sorted((run_dir / "report").glob("*.md"))
    out = {"report": str(md[0] if md else run_dir / "report")}
    if isinstance(rep, dict) and rep.get("messages"):
        out["report_messages"] = str(rep["messages"])
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="wear-reducer twin", description=__doc__.split("\n\n")[0])
    add_arguments(p)
    argv = sys.argv[1:] if argv is None else list(argv)
    a = p.parse_args(argv)
    a._argv = argv
    return run(a)


if __name__ == "__main__":
    sys.exit(main())
