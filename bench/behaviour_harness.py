"""Behaviour harness: the public API of sim_core and wear_reducer, its outputs hashed bit for bit, before and after a restructure.

The entry point; the cases and the machinery are the package ``bench/harness`` (its docstring
says what is checked, how the issue-21 restructure uses it and what it does not cover):

    python bench/behaviour_harness.py --save before.json | --check before.json | --list | --suggest-moved
    python bench/behaviour_harness.py --recording A.mcap B.mcap

==================  ===========================================================================
harness.core        resolution through MOVED (the old -> new import map), bit-exact hashing, cases
harness.api         today's public names, one [api] case each
harness.fixtures    the cases' inputs, built on first use
harness.cases_*     the cases, by layer: mesh, dynamics, vehicle and monitoring, analysis, ROS
harness.run         --save / --check / --list, MOVED suggestions, two twin recordings
==================  ===========================================================================
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import core  # noqa: E402, F401  (its ROOT: the checkout the harness belongs to)
from harness.core import (  # noqa: E402, F401  (the harness's API, as the test and a user call it)
    CASES,
    MOVED,
    Case,
    Missing,
    digest,
    import_here,
    map_module,
    reset_fixtures,
    resolve,
)
from harness.run import main, run_case, suggest_moved  # noqa: E402, F401

if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
