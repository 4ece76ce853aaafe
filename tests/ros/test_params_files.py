"""Each shipped params file (ros_ws/src/wear_reducer/config/*.yaml) loads into its node, run
as a process under another namespace and node name (the files are keyed by ``/**``):
the node starts, has the file's values (read back with the get_parameters service), takes a
second file's override, and exits 0 on SIGINT."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from test_recorder_process import Proc

CONFIG = Path(__file__).resolve().parents[2] / "ros_ws" / "src" / "wear_reducer" / "config"
# node module -> (line that says it is ready, a parameter and a value other than the file's)
NODES = {
    "sim_node": ("sim_node: running", "diagnostics_period_s", 0.5),
    "wear_node": ("wear_node: running", "n_harmonics", 12),
    "analysis_node": ("analysis_node: running", "dimension", 6),
    "recorder_node": ("recorder: recording to", "flush_interval", 0.5),
}
FILES = {"sim_node": "sim_node.yaml", "wear_node": "wear_node.yaml", "analysis_node": "analysis_node.yaml",
         "recorder_node": "recorder.yaml"}


class InDir(Proc):
    """Proc started in a working directory (the recorder's file writes a relative folder)."""

    def __init__(self, args, env, cwd):
        self.p = subprocess.Popen(args, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = []
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()


def test_every_config_file_has_a_node_test():
    assert sorted(p.name for p in CONFIG.glob("*.yaml")) == sorted(FILES.values())


def file_values(path: Path) -> dict:
    import yaml

    data = yaml.safe_load(path.read_text())
    assert list(data) == ["/**"], f"{path.name}: keyed by {list(data)}, expected /**"
    out = {}
    for k, v in data["/**"]["ros__parameters"].items():
        if isinstance(v, str):  # PyYAML reads 5e-06 as a string, the ROS parser as a double
            try:
                v = float(v)
            except ValueError:
                pass
        out[k] = v
    return out


def get_parameters(fqn: str, names: list[str]) -> tuple[dict, list[str]]:
    """The values of ``names`` and the names of every declared parameter of node ``fqn``."""
    import rclpy
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import parameter_value_to_python

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("params_file_probe", context=ctx)
    try:
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)

        def call(srv, name, req):
            # read-only requests: sent again when an answer was dropped (lifecycle_helpers.Client._client)
            cli = node.create_client(srv, f"{fqn}/{name}")
            assert cli.wait_for_service(timeout_sec=30), f"no {fqn}/{name}"
            for _ in range(15):
                fut = cli.call_async(req)
                ex.spin_until_future_complete(fut, timeout_sec=2)
                if fut.done():
                    return fut.result()
                cli.remove_pending_request(fut)
            raise AssertionError(f"{fqn}/{name} did not answer in 30 s")

        declared = list(call(ListParameters, "list_parameters", ListParameters.Request()).result.names)
        res = call(GetParameters, "get_parameters", GetParameters.Request(names=names))
        ex.shutdown()
        return {n: parameter_value_to_python(v) for n, v in zip(names, res.values)}, declared
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("module", sorted(NODES))
def test_shipped_params_file_loads_applies_and_exits_cleanly(ros_env, tmp_path, module):
    ready, key, other = NODES[module]
    shipped = CONFIG / FILES[module]
    want = file_values(shipped)
    override = tmp_path / "override.yaml"
    override.write_text(f"/**:\n  ros__parameters:\n    {key}: {other}\n")
    name = f"{module}_pf"
    args = [sys.executable, "-m", f"wear_reducer.{module}", "--ros-args", "--params-file", str(shipped),
            "--params-file", str(override), "-r", "__ns:=/pf", "-r", f"__node:={name}"]
    p = InDir(args, ros_env, tmp_path)
    try:
        p.wait_for(lambda ls: any(line.startswith(ready) for line in ls), 60, f"{module} ready")
        got, declared = get_parameters(f"/pf/{name}", list(want))
        # a key the node does not declare would be ignored without a word: none may be stale
        assert not set(want) - set(declared), f"{shipped.name}: not parameters of {module}: {set(want) - set(declared)}"
        want[key] = other
        assert got == want, (got, want)
        p.p.send_signal(signal.SIGINT)
        rc = p.finish(timeout=30)
    finally:
        p.kill()
    assert rc == 0, "\n".join(p.lines[-30:])
    assert not any("error" in line.lower() for line in p.lines), "\n".join(p.lines[-30:])
    if module == "recorder_node":
        # output = logs/recording from the file, relative to the working directory; twin topics
        assert (tmp_path / "logs" / "recording" / "metadata.yaml").is_file()
        # the twin's topics, resolved under the node's namespace (relative names, topics.rel)
        assert any(line.startswith("recorder: subscribed /pf/reducer/state ") for line in p.lines)
        assert any(line.startswith("recorder: /pf/recorder_node_pf: ") and "topics=[]" in line and
                   "flush_interval=0.5" in line for line in p.lines)


def test_a_recorder_flag_wins_over_the_params_file(ros_env, tmp_path):
    """Issue #20, item 5: ``recorder_node -o DIR --ros-args --params-file config/recorder.yaml``
    wrote to the file's logs/recording (and a second run exited 2 there); an explicit flag now
    wins over a file's value, and the file still sets what no flag gives."""
    override = tmp_path / "override.yaml"
    override.write_text("/**:\n  ros__parameters:\n    flush_interval: 0.5\n")
    out = tmp_path / "mine"
    args = [sys.executable, "-m", "wear_reducer.recorder_node", "-o", str(out), "--compression", "lz4",
            "--ros-args", "--params-file", str(CONFIG / "recorder.yaml"), "--params-file", str(override),
            "-r", "__node:=rec_flag"]
    p = InDir(args, ros_env, tmp_path)
    try:
        p.wait_for(lambda ls: any(line.startswith("recorder: recording to") for line in ls), 60, "recorder ready")
        got, _ = get_parameters("/rec_flag", ["output", "compression", "flush_interval", "twin"])
        p.p.send_signal(signal.SIGINT)
        rc = p.finish(timeout=30)
    finally:
        p.kill()
    assert rc == 0, "\n".join(p.lines[-30:])
    assert (out / "metadata.yaml").is_file() and not (tmp_path / "logs" / "recording").exists()
    assert any(f"recording to {out}" in line for line in p.lines), "\n".join(p.lines[-30:])
    # the node's parameters say what it does: the flags', then the files'
    assert got == {"output": str(out), "compression": "lz4", "flush_interval": 0.5, "twin": True}, got
