"""The ROS 2 environment of this checkout: what ``scripts/ros-env.sh`` sets, for the commands
that re-execute themselves or start node processes from an unsourced shell
(``wear-reducer twin``, ``replay --play``, the benchmarks).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

__all__ = ["ENV_MARK", "repository_root", "ros_environment"]

#: Set in an environment made by :func:`ros_environment` (a child need not re-execute).
ENV_MARK = "WEAR_REDUCER_TWIN_ENV"


def repository_root() -> Path:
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
    root = root or repository_root()
    if not (root / "ros_ws" / "install" / "setup.bash").is_file():
        raise RuntimeError(f"{root}/ros_ws is not built: run scripts/setup.sh (or VENV=.venv bash scripts/build-ros.sh)")
    cmd = f'VENV="{sys.prefix}" source "{root}/scripts/ros-env.sh" >/dev/null 2>&1 && env -0'
    out = subprocess.run(["bash", "-c", cmd], capture_output=True, timeout=60, check=True).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # let the child bootstrap its own loader path
    env.setdefault("PYTHONUNBUFFERED", "1")
    env[ENV_MARK] = "1"
    return env
