"""Fixtures of the ROS tests: the workspace's runtime environment, a domain id per test.

The tests need rclpy (the ROS wheels in this interpreter's venv) and the built workspace
(ros_ws/install, from scripts/build-ros.sh).  When either is missing every test here is
skipped with the reason, so the sim_core suite still runs.  The environment of
scripts/ros-env.sh is computed once (by sourcing it in bash) and applied to this process
and to every child process, so `source scripts/ros-env.sh` beforehand is not needed.
"""

from __future__ import annotations

import itertools
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
_SKIP_REASON = None
ROS_ENV: dict | None = None


def _load_ros_env():
    """Environment after `source scripts/ros-env.sh` with VENV = this interpreter's venv."""
    if not (ROOT / "ros_ws" / "install" / "setup.bash").is_file():
        return None, "ros_ws is not built (run: VENV=<venv> bash scripts/build-ros.sh)"
    cmd = f'VENV="{sys.prefix}" source "{ROOT}/scripts/ros-env.sh" >/dev/null 2>&1 && env -0'
    try:
        out = subprocess.run(["bash", "-c", cmd], capture_output=True, timeout=60, check=True).stdout
    except (subprocess.SubprocessError, OSError) as exc:
        return None, f"sourcing scripts/ros-env.sh failed: {exc}"
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    return env, None


def _preload_workspace_libraries():
    """Load the workspace's type-support libraries into this process.

    rmw dlopen()s them by bare name, which the loader resolves with the LD_LIBRARY_PATH
    this process *started* with; a changed os.environ does not help.  A library already
    loaded (RTLD_GLOBAL) is found by its soname, so preloading makes in-process
    serialization work even when pytest was started without `source scripts/ros-env.sh`.
    Child processes get the full environment instead.
    """
    import ctypes

    libs = sorted((ROOT / "ros_ws" / "install").glob("*/lib/lib*.so"))
    for _ in range(len(libs)):  # retry until no progress: some libraries need others first
        left = []
        for lib in libs:
            try:
                ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            except OSError:
                left.append(lib)
        if not left or len(left) == len(libs):
            break
        libs = left


def _setup():
    global ROS_ENV, _SKIP_REASON
    try:
        import rclpy  # noqa: F401
    except ImportError as exc:
        _SKIP_REASON = f"rclpy is not importable in {sys.executable} ({exc}); install with scripts/build-ros.sh"
        return
    env, why = _load_ros_env()
    if env is None:
        _SKIP_REASON = why
        return
    for key in ("LD_LIBRARY_PATH", "AMENT_PREFIX_PATH", "PYTHONPATH", "PATH", "RMW_IMPLEMENTATION",
                "COLCON_PREFIX_PATH", "CMAKE_PREFIX_PATH", "FASTRTPS_DEFAULT_PROFILES_FILE"):
        if key in env:
            os.environ[key] = env[key]
    for p in reversed(env.get("PYTHONPATH", "").split(os.pathsep)):
        if p and p not in sys.path:
            sys.path.insert(0, p)
    _preload_workspace_libraries()
    try:
        import wear_reducer.recorder_node  # noqa: F401
        import wear_reducer_interfaces.msg  # noqa: F401
    except ImportError as exc:
        _SKIP_REASON = f"the built workspace is not importable ({exc}); rebuild with scripts/build-ros.sh"
        return
    ROS_ENV = env


_setup()


def pytest_collection_modifyitems(config, items):
    if _SKIP_REASON is None:
        return
    mark = pytest.mark.skip(reason=_SKIP_REASON)
    for item in items:
        if HERE in Path(str(item.fspath)).resolve().parents:
            item.add_marker(mark)


_domains = itertools.count(random.SystemRandom().randrange(0, 1000))

if os.environ.get("PYTEST_XDIST_WORKER"):  # a worker's own default domain, for tests without ros_domain
    from sim_node_helpers import module_domain

    os.environ["ROS_DOMAIN_ID"] = str(module_domain(3))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"


@pytest.fixture
def ros_domain():
    """A ROS_DOMAIN_ID of this test alone, localhost-only discovery (in os.environ too).  The
    per-test ids [20, 219] are split between the xdist workers, so that two tests running at
    once never share a domain (a twin's lifecycle services by the same names would)."""
    from sim_node_helpers import xdist_worker

    w, n = xdist_worker()
    span = 200 // n
    domain = 20 + w * span + (os.getpid() * 13 + next(_domains)) % span
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    yield domain
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture
def ros_env(ros_domain):
    """Environment for child processes: the workspace's, this test's domain, localhost only."""
    env = dict(ROS_ENV or os.environ)
    env["ROS_DOMAIN_ID"] = str(ros_domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(HERE), env.get("PYTHONPATH", "")) if p)
    return env
