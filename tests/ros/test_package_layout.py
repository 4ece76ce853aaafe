"""The wear_reducer package as ``ros2 run`` sees it, and package.xml against the code's imports.

ros2pkg (``ros2 run``, ``ros2 pkg executables``) finds a package's executables in
``<prefix>/lib/<package>/``, the prefix from the ament index (``get_package_prefix``): every
executable file there, hidden folders skipped.  :func:`executable_paths` does the same, so
these tests hold what ``ros2 run wear_reducer sim_node`` needs on a full ROS install.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PKG_SRC = ROOT / "ros_ws" / "src" / "wear_reducer"
PACKAGE = "wear_reducer"

# Python modules with a rosdep key: an import of one needs this exec_depend.
ROSDEP_PYTHON_KEYS = {"numpy": "python3-numpy", "yaml": "python3-yaml", "scipy": "python3-scipy"}
# Names that are ROS packages even where they are not installed (launch, ...).
ROS_NAME = re.compile(r"^(rcl\w*|rmw\w*|rosidl\w*|ament_\w+|launch(_\w+)?|rosbag2\w*|tf2\w*|message_filters|"
                      r"\w+_(msgs|srvs|interfaces))$")


def console_scripts() -> dict[str, str]:
    """{name: entry point} of setup.py's console_scripts (read, not run)."""
    tree = ast.parse((PKG_SRC / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            eps = ast.literal_eval(node.value)
            return {k.strip(): v.strip() for k, v in (s.split("=", 1) for s in eps["console_scripts"])}
    raise AssertionError("setup.py has no entry_points")


def executable_paths(package_name: str) -> list[str]:
    """ros2pkg.api.get_executable_paths: executable files under <prefix>/lib/<package>."""
    from ament_index_python import get_package_prefix

    base = os.path.join(get_package_prefix(package_name), "lib", package_name)
    out = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for f in sorted(filenames):
            p = os.path.join(dirpath, f)
            if os.access(p, os.X_OK):
                out.append(p)
    return out


def _executable(name: str) -> str:
    """ros2run.api.get_executable_path: the one executable of that basename."""
    found = [p for p in executable_paths(PACKAGE) if os.path.basename(p) == name]
    assert len(found) == 1, f"{name}: {len(found)} executables of that name under lib/{PACKAGE}: {found}"
    return found[0]


def test_prefix_is_the_workspace_install():
    from ament_index_python import get_package_prefix

    assert Path(get_package_prefix(PACKAGE)).resolve() == (ROOT / "ros_ws" / "install" / PACKAGE).resolve()


def test_every_console_script_is_where_ros2_run_looks():
    names = {os.path.basename(p) for p in executable_paths(PACKAGE)}
    scripts = set(console_scripts())
    assert {"sim_node", "wear_node", "analysis_node", "recorder_node", "rerun_sink"} <= scripts
    missing = scripts - names
    assert not missing, f"console scripts not in <prefix>/lib/{PACKAGE} (setup.cfg install_scripts/script_dir): {missing}"
    assert names == scripts, f"executables under lib/{PACKAGE} that setup.py does not declare: {names - scripts}"


def test_console_scripts_on_path_after_sourcing(ros_env):
    """scripts/ros-env.sh puts lib/wear_reducer on PATH: the README's commands keep working."""
    for name in console_scripts():
        found = shutil.which(name, path=ros_env["PATH"])
        assert found and Path(found).resolve() == Path(_executable(name)).resolve(), (name, found)


@pytest.mark.parametrize("name", sorted(console_scripts()))
def test_executable_runs(name, ros_env):
    """Each executable, started by path as ros2 run does: --help exits 0 with a usage;
    a bad command line exits 2 with the usage and the error (nothing is started)."""
    exe = _executable(name)
    r = subprocess.run([exe, "--help"], env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"{name} --help: {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert "usage:" in r.stdout, r.stdout
    r = subprocess.run([exe, "--no-such-flag"], env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, f"{name} --no-such-flag: {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert "usage:" in r.stderr and f"{name}: error:" in r.stderr, r.stderr


def test_node_help_lists_parameters(ros_env):
    from wear_reducer.sim_node import PARAMS

    r = subprocess.run([_executable("sim_node"), "-h"], env=ros_env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    for p in PARAMS:
        assert f"  {p.name} (default " in r.stdout, p.name


# -- package.xml ---------------------------------------------------------------------------
def package_xml() -> tuple[ET.Element, set[str], set[str]]:
    """The manifest, its dependency names (every *depend), the pip modules of its comments."""
    text = (PKG_SRC / "package.xml").read_text()
    root = ET.fromstring(text.split("?>", 2)[-1] if text.startswith("<?xml") else text)
    deps = {e.text.strip() for e in root if e.tag.endswith("depend") and e.text}
    pip = set(re.findall(r"^\s*pip: (\S+)", text, re.M))
    return root, deps, pip


def imports_of(source: str) -> set[str]:
    """Top-level names of the absolute imports in source (any nesting, TYPE_CHECKING too)."""
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def package_sources() -> list[Path]:
    files = sorted((PKG_SRC / PACKAGE).rglob("*.py")) + sorted((PKG_SRC / "launch").glob("*.py"))
    assert len(files) > 10
    return files


def _ament_packages() -> set[str]:
    from ament_index_python import get_packages_with_prefixes

    return set(get_packages_with_prefixes())


def undeclared(modules: set[str], deps: set[str], pip: set[str], ament: set[str]) -> list[str]:
    """Why each imported module is not covered by package.xml (empty: all are)."""
    why = []
    for m in sorted(modules):
        if m in sys.stdlib_module_names or m in (PACKAGE, "setuptools"):
            continue
        if m in ament or ROS_NAME.match(m):
            if m not in deps:
                why.append(f"{m}: a ROS package, not an <exec_depend> of package.xml")
        elif m in ROSDEP_PYTHON_KEYS:
            if ROSDEP_PYTHON_KEYS[m] not in deps:
                why.append(f"{m}: needs <exec_depend>{ROSDEP_PYTHON_KEYS[m]}</exec_depend>")
        elif m not in pip:
            why.append(f"{m}: neither a ROS package nor a rosdep key nor a documented 'pip: {m}' line of package.xml")
    return why


def test_package_xml_manifest():
    root, deps, _ = package_xml()
    assert root.get("format") == "3"
    assert root.findtext("name") == PACKAGE
    assert root.findtext("export/build_type") == "ament_python"
    assert {"rclpy", "rcl_interfaces", "python3-numpy", "python3-yaml", "wear_reducer_interfaces"} <= deps


def test_package_xml_lists_every_import():
    _, deps, pip = package_xml()
    ament = _ament_packages()
    modules: set[str] = set()
    for f in package_sources():
        modules |= imports_of(f.read_text())
    assert {"rclpy", "rcl_interfaces", "numpy", "yaml", "mcap", "sim_core", "launch", "launch_ros"} <= modules
    problems = undeclared(modules, deps, pip, ament)
    assert not problems, "package.xml misses:\n" + "\n".join(problems)


def test_documented_pip_dependencies_are_installed():
    _, _, pip = package_xml()
    assert {"sim_core", "mcap", "mcap_ros2"} <= pip
    for m in pip:
        assert importlib.util.find_spec(m) is not None, f"package.xml documents pip: {m}, which is not importable"


def test_import_check_catches_a_new_ros_import():
    """A new import of a ROS package (installed or not) without a package.xml entry fails."""
    _, deps, pip = package_xml()
    src = ("import os\nfrom example_interfaces.srv import Add\nimport action_msgs.msg\nfrom rosidl_runtime_py import x\n"
           "import numpy\nfrom wear_reducer import topics\nimport some_new_lib\n")
    problems = undeclared(imports_of(src), deps, pip, _ament_packages())
    named = {p.split(":")[0] for p in problems}
    assert named == {"example_interfaces", "action_msgs", "rosidl_runtime_py", "some_new_lib"}, problems
