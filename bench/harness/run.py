"""Running the cases, --save/--check/--list, MOVED suggestions, two twin recordings.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import argparse
import fnmatch
import importlib
import json
import platform
import sys
import time
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

import harness
from harness import cases_analysis, cases_dynamics, cases_mesh, cases_ros, cases_vehicle  # noqa: F401  (they register the cases)
from harness.api import API
from harness.core import CASES, ROOT, Case, Missing, digest, import_here, map_module, resolve, summarize

HARNESS_TITLE = (harness.__doc__ or '').split('\n')[0]


# ---------------------------------------------------------------------------------------------
# Filling MOVED after the move
# ---------------------------------------------------------------------------------------------

def suggest_moved(api: Mapping[str, tuple[str, ...]] | None = None, moved: Mapping[str, str] | None = None,
                  packages: tuple[str, ...] = ("sim_core", "wear_reducer")) -> dict[str, str]:
    """For each old module of ``api`` (default :data:`API`) that no longer imports (through
    ``moved``, default :data:`MOVED`): the module of today's packages that defines or exports the
    most of its names, {old: new}.  A proposal for MOVED, to read before pasting."""
    import pkgutil
    from collections import Counter

    api = API if api is None else api
    index: dict[str, set[str]] = {}  # public name -> the modules that define or export it now
    for pkg in packages:
        root = importlib.import_module(pkg)
        for m in [pkg] + [x.name for x in pkgutil.walk_packages(root.__path__, pkg + ".")]:
            try:
                mod = import_here(m)
            except Exception:  # noqa: BLE001 - a module that does not import defines nothing here
                continue
            names = set(getattr(mod, "__all__", ()) or ()) | {
                n for n, v in vars(mod).items() if not n.startswith("_") and getattr(v, "__module__", None) == m}
            for n in names:
                index.setdefault(n, set()).add(m)
    out = {}
    for old, names in api.items():
        try:
            import_here(map_module(old, moved))
            continue
        except ImportError:
            pass
        votes = Counter(m for n in names for m in index.get(n, ()))
        if votes:
            out[old] = sorted(votes.items(), key=lambda kv: (-kv[1], len(kv[0]), kv[0]))[0][0]
    return out


# ---------------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------------

def run_case(c: Case) -> dict[str, Any]:
    """{"sha256", "summary", "status"}: status ok, error (the exception is the output) or missing."""
    t0 = time.perf_counter()
    try:
        obj = resolve(c.target)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            np.random.seed(0)
            out = c.run(obj)
        status = "ok"
    except Missing as exc:
        return {"sha256": None, "summary": str(exc), "status": "missing", "s": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - an exception is the case's output, hashed
        out, status = exc, "error"
    return {"sha256": digest(out), "summary": (f"{type(out).__name__}: {out}"[:90] if status == "error"
                                               else summarize(out)),
            "status": status, "s": time.perf_counter() - t0}


def matches(pattern: str, cid: str) -> bool:
    """``--only``: a pattern with * or ? is a glob on the whole id (``[`` taken literally: ids
    hold ``[label]``), else a substring of the id."""
    if "*" in pattern or "?" in pattern:
        return fnmatch.fnmatchcase(cid, pattern.replace("[", "[[]"))
    return pattern in cid


def select(pattern: str | None) -> list[Case]:
    return [c for c in CASES.values() if not pattern or matches(pattern, c.id)]


def run_all(cases: list[Case], verbose: bool = False) -> dict[str, dict[str, Any]]:
    out = {}
    for i, c in enumerate(cases):
        r = run_case(c)
        out[c.id] = r
        if verbose:
            print(f"[{i + 1}/{len(cases)}] {r['s']:6.2f}s {r['status']:7s} {c.id}  {r['summary']}", flush=True)
    return out


def environment() -> dict[str, Any]:
    import numba
    import scipy

    try:
        import subprocess

        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10).stdout.strip()
    except Exception:  # noqa: BLE001 - informational only
        commit = ""
    return {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "machine": platform.machine(), "node": platform.node(),
            "processor": platform.processor(), "git_commit": commit}


def by_module(ids: list[str]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for cid in ids:
        m = cid.split(":")[0]
        counts[m] = counts.get(m, 0) + 1
    return dict(sorted(counts.items()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=HARNESS_TITLE)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", metavar="FILE.json", help="compute every case and write its hash")
    g.add_argument("--check", metavar="FILE.json", help="recompute and compare with FILE.json; exit 1 on a difference")
    g.add_argument("--list", action="store_true", help="list the case ids")
    g.add_argument("--recording", nargs=2, metavar=("A.mcap", "B.mcap"),
                   help="compare the physics of two twin recordings (files or folders), bit for bit")
    g.add_argument("--suggest-moved", action="store_true",
                   help="after a move: print MOVED entries for the old modules that no longer import")
    ap.add_argument("--only", metavar="PATTERN", help="only the cases whose id contains PATTERN (or matches it as a glob: * ?)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every case as it runs, with its time")
    a = ap.parse_args(argv)

    if a.recording:
        return compare_recordings(*a.recording)
    if a.suggest_moved:
        sug = suggest_moved()
        print("MOVED: dict[str, str] = {" if sug else "every old module imports (through MOVED): nothing to add")
        for old, new in sug.items():
            print(f'    "{old}": "{new}",')
        if sug:
            print("}")
        return 0
    import sim_core

    cases = select(a.only)
    if a.list:
        for c in cases:
            print(c.id)
        print(f"{len(cases)} cases", file=sys.stderr)
        return 0
    print(f"sim_core from {Path(sim_core.__file__).parent}; {len(cases)} cases", flush=True)
    t0 = time.perf_counter()
    res = run_all(cases, a.verbose)
    wall = time.perf_counter() - t0
    n_status = {s: sum(r["status"] == s for r in res.values()) for s in ("ok", "error", "missing")}
    slow = sorted(res.items(), key=lambda kv: -kv[1]["s"])[:5]
    print(f"{len(res)} cases in {wall:.1f} s ({n_status['ok']} ok, {n_status['error']} raise (hashed), "
          f"{n_status['missing']} missing); slowest: " + ", ".join(f"{k} {v['s']:.1f}s" for k, v in slow))
    if a.save:
        doc = {"harness": "bench/behaviour_harness.py", "environment": environment(), "wall_s": round(wall, 1),
               "only": a.only, "cases_by_module": by_module(list(res)),
               "cases": {k: {kk: v[kk] for kk in ("sha256", "summary", "status")} for k, v in res.items()}}
        Path(a.save).write_text(json.dumps(doc, indent=1) + "\n")
        for k, v in res.items():
            if v["status"] == "missing":
                print(f"missing  {k}: {v['summary']}")
        print(f"wrote {a.save}")
        return 1 if n_status["missing"] else 0

    ref = json.loads(Path(a.check).read_text())
    env_now, env_ref = environment(), ref.get("environment", {})
    for k in ("python", "numpy", "scipy", "numba", "machine", "node", "processor"):
        if env_ref.get(k) != env_now.get(k):
            print(f"warning: {k} differs: saved {env_ref.get(k)!r}, now {env_now.get(k)!r} (the harness compares "
                  f"one machine and one environment before and after)")
    saved = ref["cases"]
    if a.only:  # the saved cases this pattern selects (a file saved with --only checks as new the cases it lacks)
        saved = {k: v for k, v in saved.items() if matches(a.only, k)}
    bad = 0
    for k, v in res.items():
        s = saved.get(k)
        if v["status"] == "missing":
            print(f"missing  {k}: {v['summary']}"); bad += 1  # noqa: E702
        elif s is None:
            print(f"new      {k}: {v['summary']}")
        elif s["sha256"] != v["sha256"]:
            print(f"differs  {k}:\n    saved: [{s['status']}] {s['summary']}\n    now:   [{v['status']}] {v['summary']}")
            bad += 1
    for k in saved:
        if k not in res:
            print(f"absent   {k}: in {a.check}, not in this harness"); bad += 1  # noqa: E702
    same = sum(1 for k, v in res.items() if k in saved and saved[k]["sha256"] == v["sha256"])
    print(f"{same} of {len(saved)} saved cases bit-identical; {bad} differ, missing or absent")
    return 1 if bad else 0


# ---------------------------------------------------------------------------------------------
# Two twin recordings
# ---------------------------------------------------------------------------------------------

def compare_recordings(a: str, b: str) -> int:
    """The physics of two twin recordings (MCAP files or recording folders), bit for bit: the
    first differing topic/field, exit 1; exit 0 when identical (module docstring)."""
    try:
        from wear_reducer.recording.compare import first_difference, physics
        from wear_reducer.recording.read import decode_twin, read_recording
    except ImportError as exc:
        print(f"--recording needs wear_reducer (ros_ws/src/wear_reducer on sys.path) and mcap ({exc})", file=sys.stderr)
        return 2
    pa, pb = (physics(decode_twin(read_recording(p))) for p in (a, b))
    diff = first_difference(pa, pb)
    if diff is None:
        n = sum(int(np.size(v)) if isinstance(v, np.ndarray) else len(v) for v in pa.values())
        print(f"identical: {len(pa)} fields ({n} values) of {a} and {b}")
        return 0
    print(f"differs: {diff}")
    return 1
