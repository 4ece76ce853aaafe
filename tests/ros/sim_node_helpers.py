"""Helpers of the node tests (importable from tests/ros, which conftest puts on the path)."""

import math
import time


def rate_for(omega_m: float, samples_per_period: int) -> float:
    """publish_rate_hz giving exactly samples_per_period samples per excitation period at omega_m."""
    from sim_core.dynamics.params import ReducerDynamics
    from sim_core.dynamics.scaling import scales

    return scales(ReducerDynamics()).mesh_frequency_rad_s(omega_m) / (2 * math.pi) * samples_per_period


def until(pred, timeout, what, poll=0.02):
    """pred()'s first true value, polled every ``poll`` s; fails after ``timeout`` s naming ``what``
    (a deadline only to fail instead of hang: no test waits on wall-clock timing for its verdict)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = pred()
        if v:
            return v
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class InProcessRos:
    """Nodes of a test in this process: a context of their own and an executor spinning in a
    thread ("multi": MultiThreadedExecutor with ``threads``; "single": spin_once in a loop).
    ``add(node)`` puts a node on it; ``close()`` closes the nodes (their ``close()`` first),
    takes them off the executor before it shuts down (as runtime.close_nodes) and ends rclpy."""

    def __init__(self, executor: str = "multi", threads: int = 3) -> None:
        import threading

        import rclpy
        from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self._stop = threading.Event()
        self.nodes: list = []
        if executor == "multi":
            self.ex = MultiThreadedExecutor(num_threads=threads, context=self.ctx)
            self._thread = threading.Thread(target=self.ex.spin, daemon=True)
        else:
            self.ex = SingleThreadedExecutor(context=self.ctx)

            def loop():
                while not self._stop.is_set():
                    self.ex.spin_once(timeout_sec=0.05)

            self._thread = threading.Thread(target=loop, daemon=True)
        self._thread.start()

    def add(self, node):
        self.nodes.append(node)
        self.ex.add_node(node)
        return node

    def close(self) -> None:
        import rclpy

        for n in self.nodes:
            if hasattr(n, "close"):
                n.close()
        self._stop.set()
        for n in self.nodes:
            self.ex.remove_node(n)
        self.ex.shutdown(timeout_sec=2)
        self._thread.join(timeout=5)
        for n in self.nodes:
            n.destroy_node()
        rclpy.shutdown(context=self.ctx)


def start_node(name: str, params: dict, env: dict, ros_args=()):
    """``python -m wear_reducer.<name> --ros-args [ros_args] -p k:=v ...`` as a child process,
    its output collected (:func:`stop_node` returns it)."""
    import subprocess
    import sys

    args = [sys.executable, "-m", f"wear_reducer.{name}", "--ros-args", *ros_args]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop_node(p) -> tuple[int, str]:
    """SIGINT (if still running), wait 20 s, else kill: (return code, its output)."""
    import signal
    import subprocess

    if p.poll() is None:
        p.send_signal(signal.SIGINT)
    try:
        out = p.communicate(timeout=20)[0]
    except subprocess.TimeoutExpired:
        p.kill()
        out = p.communicate()[0]
    return p.returncode, out or ""


def run_twin(logs, name: str, args, ros_env: dict, timeout: float = 300.0):
    """``python -m wear_reducer.twin --logs LOGS --run-name NAME ARGS --no-progress`` as a user
    runs it, in the test's ROS environment; asserts that it exits 0 (its output's tail in the
    message otherwise) and returns the run folder (a pathlib.Path)."""
    import subprocess
    import sys
    from pathlib import Path

    env = dict(ros_env)
    env["WEAR_REDUCER_TWIN_ENV"] = "1"
    p = subprocess.run([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name, *args,
                        "--no-progress"], env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return Path(logs) / name


def xdist_worker() -> tuple[int, int]:
    """(index, count) of this pytest-xdist worker; (0, 1) without xdist."""
    import os

    w = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    n = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or 1)
    return int(w[2:]) if w[2:].isdigit() else 0, max(1, n)


def module_domain(slot: int) -> int:
    """A ROS domain for the runs of one test module (``slot`` 0, 1, ...) and this xdist worker
    alone, outside conftest's per-test range [20, 219]: 220 + 3 slot + worker (FastDDS allows
    ids up to 232: three workers, four slots)."""
    w, _n = xdist_worker()
    return 220 + 3 * slot + w % 3
