"""Benchmark of the whole twin: sustained real-time factor against the bare kernel's.

    .venv/bin/python bench/bench_twin.py [--runs 1] [--layout processes] [--profile] [--condition]
                                         [--scenario wear-story] [--sim-duration 20]

One run of ``wear-reducer twin`` (default scenario, everything on: state and forces at
25 kHz, a Poincare point per period, live analysis, wear updates, recording), as a user
starts it, in its own ROS domain.  It prints, measured in this one run:

* the twin's sustained real-time factor: simulated span / wall span of the recorded
  /clock (log times), and the slowest 5 % of its 1-s wall windows;
* the bare kernel's real-time factor at the same operating point (``Stepper.advance`` of
  whole periods, nothing recorded), measured in this process right after the run, and the
  ratio twin / kernel;
* CPU seconds per simulated second of every process of the run (user + system, from
  /proc, sampled every 50 ms until the process exits);
* messages per topic in the recording against what sim_node says it published;
* with ``--profile``: where the time goes in each process (py-spy, top frames by
  inclusive share), the figures of docs/twin.md.

Nothing here is a test: numbers only, machines are noisy; compare within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLK_TCK = os.sysconf("SC_CLK_TCK")


def _env() -> dict:
    from wear_reducer.framework.ros_env import ros_environment  # the environment of scripts/ros-env.sh

    env = ros_environment(ROOT)
    env["ROS_DOMAIN_ID"] = str(100 + os.getpid() % 50)
    return env


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, IndexError, ValueError):
                pass
    return out


def _cpu(pid: int) -> tuple[str, float] | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return None
    f = stat.rsplit(")", 1)[1].split()
    m = re.search(r"wear_reducer\.(\w+)", cmd)
    name = m.group(1) if m else cmd.split(" ")[0]
    return name, (int(f[11]) + int(f[12])) / CLK_TCK


def run_twin(args, env, logs: Path, profile: Path | None) -> tuple[dict, float]:
    cmd = [sys.executable, "-m", "wear_reducer.twin", "--scenario", args.scenario, "--layout", args.layout,
           "--logs", str(logs), "--run-name", "bench", "--no-progress", "--no-report"]
    if args.sim_duration is not None:
        cmd += ["--sim-duration", str(args.sim_duration)]
    for item in args.set:
        cmd += ["--set", item]
    if args.condition:
        cmd += ["--condition"]
    if profile is not None:
        cmd = [shutil.which("py-spy") or str(Path(sys.executable).parent / "py-spy"), "record", "--subprocesses",
               "--nonblocking", "--format", "raw", "-r", "200", "-o", str(profile), "--"] + cmd
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    cpu: dict[int, tuple[str, float]] = {}
    series: list = []  # (wall time.time(), {pid: cpu s})
    while p.poll() is None:
        todo = [p.pid]
        seen = set()
        while todo:
            q = todo.pop()
            if q in seen:
                continue
            seen.add(q)
            c = _cpu(q)
            if c is not None:  # a zombie has no command line any more: keep the first name
                cpu[q] = (cpu[q][0] if q in cpu and cpu[q][0] else c[0], c[1])
            todo += _children(q)
        series.append((time.time(), {q: c for q, (_, c) in cpu.items()}))
        time.sleep(0.05)
    out = p.stdout.read() if p.stdout else ""
    wall = time.monotonic() - t0
    if p.returncode != 0:
        print(out)
        raise SystemExit(f"twin exited with {p.returncode}")
    per = defaultdict(float)
    for name, s in cpu.values():
        per[name] += s
    names = {q: n for q, (n, _) in cpu.items()}
    return {"total": dict(per), "series": series, "names": names}, wall


def cpu_in_window(cpu: dict, w0: float, w1: float) -> dict:
    """CPU seconds of each process between wall times w0 and w1 (the recorded run)."""
    def at(t):
        best = None
        for ts, d in cpu["series"]:
            if ts <= t:
                best = d
        return best or {}
    a, b = at(w0), at(w1)
    out = defaultdict(float)
    for q, c in b.items():
        out[cpu["names"].get(q, "?")] += c - a.get(q, 0.0)
    return dict(out)


def clock_rtf(mcap_dir: Path) -> dict:
    import numpy as np
    from mcap.reader import make_reader

    ts, ls = [], []
    for f in sorted(mcap_dir.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _s, _c, m in make_reader(fh).iter_messages(topics=["/clock"]):
                b = m.data
                ts.append(int.from_bytes(b[4:8], "little", signed=True) + int.from_bytes(b[8:12], "little") * 1e-9)
                ls.append(m.log_time * 1e-9)
    t, w = np.array(ts), np.array(ls)
    o = np.argsort(t)
    t, w = t[o], w[o]
    wins = []
    for a in np.arange(w[0], w[-1] - 1.0 + 1e-9, 0.25):  # 1-s windows every 0.25 s
        i = np.nonzero((w >= a) & (w < a + 1.0))[0]
        if i.size > 1:
            wins.append((t[i[-1]] - t[i[0]]) / (w[i[-1]] - w[i[0]]))
    return {"sim_span_s": float(t[-1] - t[0]), "wall_span_s": float(w[-1] - w[0]), "wall_0": float(w[0]),
            "wall_1": float(w[-1]),
            "rtf": float((t[-1] - t[0]) / (w[-1] - w[0])),
            "rtf_p5_1s": float(np.percentile(wins, 5)) if wins else float("nan"),
            "rtf_min_1s": float(min(wins)) if wins else float("nan")}


def output_rate(mcap_dir: Path, wall_span: float) -> dict:
    """Messages and payload bytes per wall second the recorder took during the run."""
    from mcap.reader import make_reader

    n = b = 0
    for f in sorted(mcap_dir.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _s, _c, m in make_reader(fh).iter_messages():
                n += 1
                b += len(m.data)
    return {"msg_per_s": n / wall_span, "mb_per_s": b / wall_span / 1e6, "messages": n, "bytes": b}


def kernel_rtf(omega_m: float, seconds: float = 2.0) -> float:
    from sim_core.dynamics.params import OperatingPoint, ReducerDynamics
    from sim_core.dynamics.stepper import Stepper

    st = Stepper(ReducerDynamics(), OperatingPoint(omega_m))
    n = st.settings.steps_per_period
    st.advance(n)  # numba load outside the timing
    t0, s0 = time.perf_counter(), st.time_s
    while time.perf_counter() - t0 < seconds:
        st.advance(32 * n)
    return (st.time_s - s0) / (time.perf_counter() - t0)


def profile_summary(path: Path, top: int = 8) -> dict:
    incl: dict = defaultdict(Counter)
    tot: Counter = Counter()
    skip = ("_find_and_load", "_call_with_frames", "_load_unlocked", "exec_module", "_run_code", "_run_module",
            "<module>", "Thread._bootstrap", "Thread.run", "main")
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        stack, n = line.rsplit(" ", 1)
        if not n.isdigit():  # a process's command line split over lines by py-spy: not a sample
            continue
        frames = stack.split(";")
        procs = [f for f in frames if f.startswith("process ")]
        m = re.search(r"wear_reducer\.(\w+)", procs[-1] if procs else "")
        proc = m.group(1) if m else "?"
        tot[proc] += int(n)
        seen = set()
        for f in frames:
            if f.startswith("process "):
                continue
            k = re.sub(r" \(.*?:\d+\)", "", f)
            if k.startswith(skip) or k in seen:
                continue
            seen.add(k)
            incl[proc][k] += int(n)
    return {p: [(f, round(100 * c / tot[p], 1)) for f, c in incl[p].most_common(top)] for p in tot}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="wear-story")
    ap.add_argument("--layout", default="processes", choices=("processes", "single"))
    ap.add_argument("--sim-duration", type=float, default=None)
    ap.add_argument("--profile", action="store_true", help="py-spy the run (slower) and print where time goes")
    ap.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE", help="passed to the twin")
    ap.add_argument("--condition", action="store_true", help="the twin's --condition (housing sensor, condition_node)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    env = _env()
    os.environ.update({k: v for k, v in env.items() if k in ("LD_LIBRARY_PATH", "AMENT_PREFIX_PATH")})
    tmp = Path(tempfile.mkdtemp(prefix="bench_twin_"))
    prof = tmp / "profile.txt" if args.profile else None
    cpu, wall = run_twin(args, env, tmp, prof)
    run = tmp / "bench"
    cfg = json.loads((run / "config.json").read_text())
    summ = json.loads((run / "summary.json").read_text())
    rtf = clock_rtf(run / "mcap")
    out_rate = output_rate(run / "mcap", rtf["wall_span_s"])
    om = float(cfg["params"]["sim_node"].get("omega_m", 0.251))
    k = kernel_rtf(om)
    sim = rtf["sim_span_s"]
    res = {"layout": args.layout, "scenario": args.scenario, "twin_wall_s": round(wall, 2), **rtf,
           "kernel_rtf": k, "ratio_twin_to_kernel": rtf["rtf"] / k, "recorded_output": out_rate,
           "cpu_s_per_sim_s": {n: round(c / sim, 4) for n, c in sorted(cpu["total"].items())},
           "cpu_s_per_sim_s_during_run": {n: round(c / sim, 4) for n, c in
                                          sorted(cpu_in_window(cpu, rtf["wall_0"], rtf["wall_1"]).items())},
           "published": {k2: summ["sim_node"].get(k2) for k2 in ("messages_published", "poincare_published")},
           "wait_wall_s": summ["sim_node"].get("wait_wall_s"),
           "wait_and_check_wall_s": summ["sim_node"].get("wait_and_check_wall_s")}
    if prof is not None and prof.exists():
        res["profile"] = profile_summary(prof)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"twin ({args.layout}, {args.scenario}): {sim:.2f} s simulated in {rtf['wall_span_s']:.2f} s of "
              f"recorded /clock: RTF {rtf['rtf']:.2f} (1-s windows: p5 {rtf['rtf_p5_1s']:.2f}, "
              f"min {rtf['rtf_min_1s']:.2f}); whole command {wall:.1f} s")
        print(f"bare kernel at Omega_m {om}: RTF {k:.1f}; twin / kernel = {res['ratio_twin_to_kernel']:.3f}")
        print(f"recorded output at this speed: {out_rate['msg_per_s']:.0f} msg/s, {out_rate['mb_per_s']:.1f} MB/s "
              f"({out_rate['messages']} messages, {out_rate['bytes'] / 1e6:.0f} MB; the recorder's limits: "
              f"bench/bench_recorder.py)")
        print("CPU s per simulated s, whole command: " +
              ", ".join(f"{n} {v:.3f}" for n, v in res["cpu_s_per_sim_s"].items()))
        print("CPU s per simulated s, during the recorded run: " +
              ", ".join(f"{n} {v:.3f}" for n, v in res["cpu_s_per_sim_s_during_run"].items()))
        print(f"sim_node waits (wall s, blocked): {res['wait_wall_s']}; with the checks' own work: "
              f"{res['wait_and_check_wall_s']}")
        for p, rows in res.get("profile", {}).items():
            print(f"  {p}: " + "; ".join(f"{f} {s}%" for f, s in rows))
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
