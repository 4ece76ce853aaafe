"""launch/twin.launch.py against what ``wear-reducer twin`` starts.

The launch package is not on PyPI: the file is read as Python (ast) and its node table
computed without it (launch and launch_ros are imported only inside its functions).  The
expected nodes, parameters, arguments and remappings come from wear_reducer.twin
(PROCESS_NODES, RECORDER, RERUN_SINK, recorder_arguments) and
wear_reducer.orchestration.scenarios.build_config / wire, so a change of either that the launch file
does not follow fails here.  Where launch and launch_ros are importable,
generate_launch_description() is called too.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import os
import sys
from pathlib import Path

import pytest
from test_package_layout import console_scripts

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = ROOT / "ros_ws" / "src" / "wear_reducer" / "launch" / "twin.launch.py"


def _tree() -> ast.Module:
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def _literal(name: str):
    for node in _tree().body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
        if any(isinstance(t, ast.Name) and t.id == name for t in targets) and node.value is not None:
            return ast.literal_eval(node.value)
    raise AssertionError(f"{LAUNCH.name} has no module-level {name} = <literal>")


def _module():
    spec = importlib.util.spec_from_file_location("twin_launch", LAUNCH)
    assert spec and spec.loader
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def _expected(scenario: str, record: bool, run_dir: str, namespace: str = "", sim_duration: str = "",
              rerun: bool = False) -> list:
    """What the twin starts for ``wear-reducer twin --scenario S [--no-record] [--rerun]``."""
    from wear_reducer import twin
    from wear_reducer.orchestration import children
    from wear_reducer.orchestration.scenarios import build_config, wire

    p = argparse.ArgumentParser()
    twin.add_arguments(p)
    argv = ["--scenario", scenario] + ([] if record else ["--no-record"]) + (["--rerun"] if rerun else [])
    if sim_duration:
        argv += ["--sim-duration", sim_duration]
    cfg = build_config(p.parse_args(argv))
    params = cfg["params"]
    wire(params, record)
    out = []
    if record:
        out.append((children.RECORDER, {}, children.recorder_arguments(os.path.join(run_dir, "mcap"), params,
                                                               profile=cfg["record_profile"])))
    if rerun:
        out.append((children.RERUN_SINK, {}, children.rerun_arguments(os.path.join(run_dir, "twin.rrd"), cfg["record_profile"])))
    from wear_reducer.messages.topics import namespace_remappings

    drive = cfg.get("drive_cycle")
    if drive:  # the source first, with its own three parameters
        from wear_reducer.orchestration.children import DRIVE_CYCLE

        out.append((DRIVE_CYCLE, {**{k: v for k, v in drive.items() if k in ("vehicle", "cycle", "repeat") or
                                     k.startswith("test_")}, **children.NODE_COMMON_PARAMS}, []))
    if "wear_observer_node" in params:  # the observer, not a managed node (the twin's child order)
        out.append((("wear_observer_node", "wear_observer_node"), {**params["wear_observer_node"],
                                                                   **children.NODE_COMMON_PARAMS}, []))
    out += [((exe, name), {**params[name], **children.NODE_COMMON_PARAMS}, []) for exe, name in children.PROCESS_NODES]
    return [{"package": "wear_reducer", "executable": e[0], "name": e[1], "namespace": namespace, "parameters": prm,
             "arguments": args, "remappings": namespace_remappings(namespace)} for e, prm, args in out]


def test_module_level_imports_need_no_launch():
    for node in _tree().body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for n in names:
                assert n.split(".")[0] in sys.stdlib_module_names, f"module-level import of {n} in {LAUNCH.name}"


def test_names_the_twins_executables_and_remappings():
    from wear_reducer.orchestration import children

    assert tuple(_literal("NODES")) == children.PROCESS_NODES
    assert tuple(_literal("RECORDER")) == children.RECORDER
    assert tuple(_literal("RERUN_SINK")) == children.RERUN_SINK
    assert _literal("REMAPPINGS") == []  # in the root namespace the twin remaps nothing
    assert _literal("PACKAGE") == "wear_reducer"
    exes = {e for e, _ in children.PROCESS_NODES} | {children.RECORDER[0], children.RERUN_SINK[0]}
    assert exes <= set(console_scripts()), "an executable of the launch file is not a console script of setup.py"


def test_uses_launch_ros_node_with_every_field():
    calls = [n for n in ast.walk(_tree()) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "Node"]
    assert len(calls) == 1
    kw = {k.arg for k in calls[0].keywords}
    assert {"package", "executable", "name", "namespace", "parameters", "arguments", "remappings"} <= kw
    froms = {(n.module, a.name) for n in ast.walk(_tree()) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert ("launch_ros.actions", "Node") in froms
    assert {("wear_reducer.orchestration.scenarios", "build_config"), ("wear_reducer.orchestration.scenarios", "wire")} <= froms
    assert ("launch.actions", "DeclareLaunchArgument") in froms


def test_launch_arguments():
    from wear_reducer import twin
    from wear_reducer.orchestration.scenarios import SCENARIOS

    args = _literal("ARGUMENTS")
    assert {"scenario", "namespace", "record"} <= set(args)
    p = argparse.ArgumentParser()
    twin.add_arguments(p)
    assert args["scenario"][0] == p.get_default("scenario")
    for s in SCENARIOS:
        assert s in args["scenario"][1], f"scenario {s} is not described in the launch argument"
    assert args["record"][0] == "true" and args["rerun"][0] == "false"  # the twin records, without Rerun, by default


@pytest.mark.parametrize("scenario", ["wear-story", "steady", "drive-cycle", "reversal-test"])
@pytest.mark.parametrize("record", [True, False])
def test_nodes_and_parameters_equal_the_twins(scenario, record):
    got = _module().twin_nodes(scenario, record, run_dir="logs/r1")
    assert got == _expected(scenario, record, "logs/r1")


def test_options():
    m = _module()
    got = m.twin_nodes("wear-story", True, namespace="ns1", run_dir="logs/r2", sim_duration="2.5", rerun=True)
    assert got == _expected("wear-story", True, "logs/r2", namespace="ns1", sim_duration="2.5", rerun=True)
    sim = next(n for n in got if n["name"] == "sim_node")
    assert sim["parameters"]["duration_s"] == 2.5
    assert [n["executable"] for n in got][:2] == ["recorder_node", "rerun_sink"]
    default = m.twin_nodes("steady", True)[0]["arguments"]
    assert default[1].startswith(os.path.join("logs", "twin-steady-")) and default[1].endswith("mcap")
    with pytest.raises(ValueError, match="scenario:=nope"):
        m.twin_nodes("nope")
    with pytest.raises(ValueError, match="boolean"):
        m._true("maybe")


def test_installed_with_the_package():
    from ament_index_python.packages import get_package_share_directory

    installed = Path(get_package_share_directory("wear_reducer")) / "launch" / "twin.launch.py"
    assert installed.is_file() and installed.read_text() == LAUNCH.read_text()
    assert (installed.parent.parent / "config" / "fastdds.xml").is_file()


def _have_launch() -> bool:
    try:
        import launch
        import launch_ros  # noqa: F401
    except ImportError:
        return False
    return hasattr(launch, "LaunchDescription")  # not the namespace package of a build folder named launch/


@pytest.mark.skipif(not _have_launch(), reason="launch and launch_ros are not installed (not on PyPI; full ROS 2 only)")
def test_generate_launch_description():
    from launch import LaunchContext
    from launch.actions import DeclareLaunchArgument

    ld = _module().generate_launch_description()
    declared = {e.name for e in ld.entities if isinstance(e, DeclareLaunchArgument)}
    assert {"scenario", "namespace", "record"} <= declared
    ctx = LaunchContext()
    for name, (default, _) in _literal("ARGUMENTS").items():
        ctx.launch_configurations[name] = default
    actions = _module()._launch_setup(ctx)
    assert len([a for a in actions if type(a).__name__ == "Node"]) == 4
