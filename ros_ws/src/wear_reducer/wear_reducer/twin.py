"""``wear-reducer twin``: the whole ROS 2 twin without launch files.

    wear-reducer twin                              # the default scenario: wear-story
    wear-reducer twin --scenario steady --duration 30 --omega-m 0.3731
    wear-reducer twin --separate-processes --set sim_node.publish_rate_hz=20000.0
    python -m wear_reducer.twin ...                # the same (also the `twin` console script)

Starts sim_node, wear_node and analysis_node (in this process on one executor, or each
as its own process with ``--separate-processes``), the recorder (a child process,
writing ``logs/<run>/mcap/``; ``--no-record`` to skip) and with ``--rerun`` the Rerun
sink (``logs/<run>/twin.rrd``).  SIGINT / SIGTERM stop everything cleanly (the recorder
closes its file).  From an unsourced shell the command re-executes itself with the
environment of ``scripts/ros-env.sh``.

Scenario ``wear-story`` (the README's main job): Omega_m = 0.215, where the healthy
reducer runs on a stable period-1 orbit and the worn one (sun-planet backlash 1 -> 2
b_d at 2e12 mesh cycles) is chaotic (tangent-space MLE about +0.3 per period from about
1.4e12 cycles on).  The wear node's acceleration takes the reducer from healthy to 2e12
cycles in the first 80 % of the simulated time; the rest runs fully worn.  At the end
the replay report and the .rrd are written next to the MCAP and their paths printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

__all__ = ["register", "run", "main", "SCENARIOS", "ros_environment"]

ENV_MARK = "WEAR_REDUCER_TWIN_ENV"

SCENARIOS = {
    "wear-story": {
        "description": "healthy -> 2e12 mesh cycles at Omega_m = 0.215: period-1 orbit -> chaos",
        "sim_duration_s": 20.0, "wear_fraction": 0.8, "target_cycles": 2e12,
        "sim_node": {"omega_m": 0.215, "publish_rate_hz": 25000.0, "real_time_factor": 0.25,
                     "samples_per_message": 500},
        "wear_node": {"update_period_s": 1.0},
        "analysis_node": {"window_periods": 300, "estimate_period_s": 1.0},
    },
    "steady": {
        "description": "a steady operating point (no wear limit), until --duration or SIGINT",
        "sim_duration_s": 0.0, "wear_fraction": 0.0, "target_cycles": 0.0,
        "sim_node": {}, "wear_node": {}, "analysis_node": {},
    },
}
NODES = ("sim_node", "wear_node", "analysis_node")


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


def _parse_value(text: str):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", choices=sorted(SCENARIOS), default="wear-story",
                   help="wear-story (default): healthy to 2e12 cycles, periodic to chaotic; steady: one operating point")
    p.add_argument("--duration", type=float, default=None,
                   help="wall-clock limit [s] (default: the scenario's end; steady: until SIGINT)")
    p.add_argument("--sim-duration", type=float, default=None,
                   help="simulated time [s] after which sim_node stops (wear-story default 20)")
    p.add_argument("--separate-processes", action="store_true", help="each node in its own process")
    p.add_argument("--no-record", action="store_true", help="do not record (default: MCAP in logs/<run>/mcap)")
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


def register(subparsers) -> None:
    p = subparsers.add_parser("twin", help="run the ROS 2 digital twin (sim, wear, analysis nodes; recorded)",
                              description=__doc__.split("\n\n")[0] + " See docs/twin.md.")
    add_arguments(p)
    p.set_defaults(func=run)


def _specs():
    import importlib

    return {n: {s.name: s for s in importlib.import_module(f"wear_reducer.{n}").PARAMS} for n in NODES}


def build_config(a) -> dict:
    """The run's node parameters and scenario numbers, checked against the nodes' specs."""
    from wear_reducer.params import ParamError, check

    sc = SCENARIOS[a.scenario]
    params = {n: dict(sc[n]) for n in NODES}
    shortcuts = {"omega_m": ("sim_node", a.omega_m), "motor_speed_rpm": ("sim_node", a.motor_speed_rpm),
                 "real_time_factor": ("sim_node", a.real_time_factor),
                 "publish_rate_hz": ("sim_node", a.publish_rate),
                 "wear_acceleration": ("wear_node", a.wear_acceleration)}
    for name, (node, v) in shortcuts.items():
        if v is not None:
            params[node][name] = v
    specs = _specs()
    for item in a.set:
        if "=" not in item or "." not in item.split("=", 1)[0]:
            raise ValueError(f"--set {item!r} is invalid: allowed NODE.PARAM=VALUE with NODE in {NODES}")
        key, val = item.split("=", 1)
        node, name = key.split(".", 1)
        if node not in specs or name not in specs[node]:
            raise ValueError(f"--set {item!r}: unknown parameter; allowed NODE in {NODES} and one of its "
                             f"parameters (docs/twin.md)")
        params[node][name] = _parse_value(val)
    for node, vals in params.items():
        for name, v in vals.items():
            try:
                vals[name] = check(specs[node][name], v)
            except ParamError as exc:
                raise ValueError(f"{node}.{exc}") from None
    sim_dur = sc["sim_duration_s"] if a.sim_duration is None else a.sim_duration
    if not (sim_dur >= 0 and math.isfinite(sim_dur)):
        raise ValueError(f"--sim-duration = {sim_dur!r} is invalid: allowed a time >= 0 s")
    if a.duration is not None and not (a.duration > 0 and math.isfinite(a.duration)):
        raise ValueError(f"--duration = {a.duration!r} is invalid: allowed a time > 0 s")
    if sim_dur > 0:
        params["sim_node"]["duration_s"] = float(sim_dur)
    if sc["target_cycles"] > 0 and sim_dur > 0:
        # accelerate so that target_cycles are reached after wear_fraction of the simulated time
        from sim_core.dynamics_params import ReducerDynamics
        from sim_core.scaling import omega_m_from_motor_speed, scales

        sim = {**{s.name: s.default for s in specs["sim_node"].values()}, **params["sim_node"]}
        dyn = ReducerDynamics()
        om = (omega_m_from_motor_speed(dyn, sim["motor_speed_rpm"] * math.pi / 30)
              if sim["motor_speed_rpm"] > 0 else sim["omega_m"])
        f_mesh = scales(dyn).mesh_frequency_rad_s(om) / (2 * math.pi)
        params["wear_node"].setdefault("wear_acceleration",
                                       sc["target_cycles"] / (sc["wear_fraction"] * sim_dur * f_mesh))
        params["wear_node"].setdefault("max_cycles", sc["target_cycles"])
    return {"params": params, "sim_duration_s": sim_dur, "target_cycles": sc["target_cycles"]}


# -- running ---------------------------------------------------------------------------
class Child:
    """A child process with its output collected to a log file."""

    def __init__(self, name: str, args: list, env: dict, log_dir: Path):
        self.name = name
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "w")
        self.p = subprocess.Popen(args, env=env, stdout=self._log, stderr=subprocess.STDOUT)

    def stop(self, timeout: float = 20.0) -> int:
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self._log.close()
        return self.p.returncode


def _ros_args(params: dict) -> list:
    out = []
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif isinstance(v, float):
            v = repr(v)
        out += ["-p", f"{k}:={v}"]
    return ["--ros-args", *out] if out else []


class Monitor:
    """Subscribes to what the progress display shows (any process mode)."""

    def __init__(self, node):
        from diagnostic_msgs.msg import DiagnosticArray
        from wear_reducer_interfaces.msg import LyapunovEstimate, WearState

        from wear_reducer.topics import qos_profile

        self.diag: dict = {}
        self.wear: dict | None = None
        self.lyap: dict | None = None
        self.history: list = []
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos_profile("reliable", 10))
        node.create_subscription(WearState, "/reducer/wear_state", self._on_wear, qos_profile("latched", 1))
        node.create_subscription(LyapunovEstimate, "/reducer/lyapunov", self._on_lyap, qos_profile("reliable", 10))

    def _on_diag(self, msg):
        for s in msg.status:
            if s.name.startswith("sim_node"):
                self.diag = {kv.key: kv.value for kv in s.values}
                self.diag["level"] = int.from_bytes(s.level, "little") if isinstance(s.level, bytes) else int(s.level)
                self.diag["message"] = s.message

    def _on_wear(self, msg):
        from wear_reducer.msg_convert import wear_state_from_msg

        self.wear = wear_state_from_msg(msg)

    def _on_lyap(self, msg):
        from wear_reducer.msg_convert import lyapunov_from_msg

        self.lyap = lyapunov_from_msg(msg)
        bl = None
        if self.wear:
            m = self.wear["meshes"].get(("sun_planet", -1))
            bl = m["backlash"] if m else None
        self.history.append({"sim_time_s": self.lyap["stamp"], "mle": self.lyap["value"], "units": self.lyap["units"],
                             "motion": self.lyap["motion_class"],
                             "mesh_cycles": self.wear["mesh_cycles"] if self.wear else 0.0,
                             "backlash_sun_planet_m": bl})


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
    from rclpy.signals import SignalHandlerOptions

    from wear_reducer.params import ParamError, make_executor

    try:
        cfg = build_config(a)
    except ValueError as exc:
        print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
        return 2
    params = cfg["params"]
    root = _root()
    logs = Path(a.logs)
    if not logs.is_absolute():
        logs = Path.cwd() / logs
    run_name = a.run_name or f"twin-{a.scenario}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = logs / run_name
    if run_dir.exists() and any(run_dir.iterdir()):
        print(f"wear-reducer twin: error: --run-name {run_name!r}: {run_dir} exists and is not empty "
              f"(allowed a new run folder)", file=sys.stderr)
        return 2
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.json").write_text(json.dumps({"scenario": a.scenario, **cfg}, indent=2))
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    py = sys.executable
    children: list[Child] = []
    stop = threading.Event()
    why = {}

    def on_signal(signum, _frame):
        why.setdefault("signal", signal.Signals(signum).name)
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    rerun_sink = None
    if a.rerun:
        try:
            from wear_reducer import rerun_sink as rerun_sink  # noqa: F811
        except ImportError as exc:
            print(f"wear-reducer twin: error: --rerun needs wear_reducer.rerun_sink, which is not available ({exc})",
                  file=sys.stderr)
            return 2
    mcap_dir = run_dir / "mcap"
    rrd_path = run_dir / "twin.rrd"
    # Recorder and Rerun sink first: they must see every message from the start.
    if not a.no_record:
        children.append(Child("recorder", [py, "-m", "wear_reducer.recorder_node", "-o", str(mcap_dir)], env, run_dir))
    if a.rerun:
        children.append(Child("rerun_sink", [py, "-m", "wear_reducer.rerun_sink", "--rrd", str(rrd_path)], env, run_dir))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    ex = make_executor()
    rc = 0
    t_start = time.monotonic()
    summary = {"run_dir": str(run_dir), "scenario": a.scenario}
    try:
        _wait_for_recorder(children, stop)
        monitor_node = rclpy.create_node("twin_monitor")
        monitor = Monitor(monitor_node)
        nodes.append(monitor_node)
        if a.separate_processes:
            for name in ("wear_node", "analysis_node", "sim_node"):
                children.append(Child(name, [py, "-m", f"wear_reducer.{name}", *_ros_args(params[name])], env, run_dir))
        else:
            from wear_reducer.analysis_node import AnalysisNode
            from wear_reducer.sim_node import SimNode
            from wear_reducer.wear_node import WearNode

            try:
                nodes.append(WearNode(params["wear_node"]))
                nodes.append(AnalysisNode(params["analysis_node"]))
                nodes.append(SimNode(params["sim_node"]))
            except ParamError as exc:
                print(f"wear-reducer twin: error: {exc}", file=sys.stderr)
                return 2
        for n in nodes:
            ex.add_node(n)
        spinner = threading.Thread(target=ex.spin, daemon=True)
        spinner.start()
        rc = _watch(a, cfg, monitor, children, stop, t_start, why)
        summary.update(_final(monitor))
    finally:
        for n in nodes:
            close = getattr(n, "close", None)
            if close:
                close()
        for c in reversed(children):  # nodes first, the recorder last (it drains what is in flight)
            if c.name != "recorder":
                c.stop()
        ex.shutdown(timeout_sec=2)
        for n in nodes:
            n.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        for c in children:
            if c.name == "recorder":
                c.stop(timeout=60)
        for s, h in old.items():
            signal.signal(s, h)
    wall = time.monotonic() - t_start
    summary["wall_s"] = round(wall, 1)
    if "signal" in why:
        summary["stopped_by"] = why["signal"]
    outputs = _postprocess(a, mcap_dir, rrd_path, run_dir)
    summary["outputs"] = outputs
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    print(f"twin: run folder {run_dir}")
    for k, v in outputs.items():
        print(f"twin: {k}: {v}")
    if a.json:
        print(json.dumps(summary, default=str))
    return rc


def _wait_for_recorder(children, stop, timeout=30.0):
    rec = [c for c in children if c.name == "recorder"]
    if not rec:
        return
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout and not stop.is_set():
        if "recording to" in rec[0].log_path.read_text():
            time.sleep(0.5)  # its subscriptions are created right after that line
            return
        if rec[0].p.poll() is not None:
            raise RuntimeError(f"recorder exited early; see {rec[0].log_path}")
        time.sleep(0.1)


def _watch(a, cfg, monitor, children, stop, t_start, why) -> int:
    """Wait for the end (scenario done, --duration, a signal), showing progress."""
    target = cfg["target_cycles"]
    sim_dur = cfg["sim_duration_s"]
    progress = None
    if not a.no_progress:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                            TimeElapsedColumn(), TextColumn("{task.fields[info]}"), refresh_per_second=4)
        progress.start()
        task = progress.add_task("twin", total=100.0, info="starting")
    rc = 0
    try:
        while not stop.wait(0.25):
            el = time.monotonic() - t_start
            d = monitor.diag
            sim_t = float(d.get("sim_time_s", 0.0) or 0.0)
            status = d.get("status", "starting")
            if progress is not None:
                cyc = monitor.wear["mesh_cycles"] if monitor.wear else 0.0
                bl = ""
                if monitor.wear and ("sun_planet", -1) in monitor.wear["meshes"]:
                    bl = f"b_sp {d.get('backlash_sun_planet', '?')} b_d"
                ly = monitor.lyap
                mle = (f"MLE {ly['value']:+.3g} {ly['units']} ({ly['motion_class']})" if ly else "MLE -")
                info = (f"t_sim {sim_t:.2f} s  RTF {float(d.get('real_time_factor', 0) or 0):.2f}  "
                        f"cycles {cyc:.3g}  {bl}  {mle}")
                if sim_dur > 0:
                    frac = min(1.0, sim_t / sim_dur)
                elif a.duration:
                    frac = min(1.0, el / a.duration)
                else:
                    frac = 0.0
                progress.update(task, completed=100 * frac, info=info)
            if d.get("level") == 2:
                print(f"twin: sim_node reports an error: {d.get('message')}", file=sys.stderr)
                rc = 1
                break
            if status == "finished":
                time.sleep(1.5)  # let the last estimates and wear state arrive
                break
            if a.duration and el >= a.duration:
                break
            dead = [c for c in children if c.p.poll() is not None]
            if dead:
                print(f"twin: {dead[0].name} exited with {dead[0].p.returncode}; see {dead[0].log_path}",
                      file=sys.stderr)
                rc = 1
                break
    finally:
        if progress is not None:
            progress.stop()
    del target
    return rc


def _final(monitor) -> dict:
    out = {"sim_node": monitor.diag, "lyapunov_history": monitor.history}
    if monitor.wear:
        w = monitor.wear
        out["wear"] = {"mesh_cycles": w["mesh_cycles"],
                       "meshes": {k[0]: {kk: vv for kk, vv in v.items() if not hasattr(vv, "shape")}
                                  for k, v in w["meshes"].items()}}
    if monitor.history:
        first, last = monitor.history[0], monitor.history[-1]
        print(f"twin: MLE first {first['mle']:+.4g} {first['units']} ({first['motion']}) at "
              f"{first['mesh_cycles']:.3g} cycles; last {last['mle']:+.4g} {last['units']} ({last['motion']}) at "
              f"{last['mesh_cycles']:.3g} cycles")
    return out


def _postprocess(a, mcap_dir: Path, rrd_path: Path, run_dir: Path) -> dict:
    out = {}
    if a.no_record:
        return out
    files = sorted(mcap_dir.glob("*.mcap"))
    if not files:
        print("twin: no MCAP file was written", file=sys.stderr)
        return out
    mcap = files[0]
    out["mcap"] = str(mcap) if len(files) == 1 else ", ".join(map(str, files))
    if a.no_report:
        return out
    try:
        from wear_reducer import rerun_sink as _rs
        mcap_to_rrd = getattr(_rs, "mcap_to_rrd")
    except (ImportError, AttributeError) as exc:
        print(f"twin: skipping the .rrd: wear_reducer.rerun_sink.mcap_to_rrd is not available ({exc})")
        mcap_to_rrd = None
    if mcap_to_rrd is not None and not a.rerun:
        try:
            mcap_to_rrd(str(mcap), str(rrd_path))
            out["rrd"] = str(rrd_path)
        except Exception as exc:  # noqa: BLE001 - the recording is kept whatever happens here
            print(f"twin: the .rrd could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)
    elif a.rerun and rrd_path.exists():
        out["rrd"] = str(rrd_path)
    try:
        from wear_reducer import replay as _rp
        write_report = getattr(_rp, "write_report")
    except (ImportError, AttributeError) as exc:
        print(f"twin: skipping the replay report: wear_reducer.replay.write_report is not available ({exc})")
        write_report = None
    if write_report is not None:
        try:
            rep = write_report(str(mcap), str(run_dir / "report"))
            md = sorted((run_dir / "report").glob("*.md"))
            out["report"] = str(md[0] if md else run_dir / "report")
            if isinstance(rep, dict) and rep.get("messages"):
                out["report_messages"] = str(rep["messages"])
        except Exception as exc:  # noqa: BLE001
            print(f"twin: the replay report could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)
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
