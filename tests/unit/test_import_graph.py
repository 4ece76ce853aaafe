"""The house stays in its rooms (issue 21; docs/architecture.md): the import graph of sim_core and
wear_reducer has no loop, no import runs back up a layer, no private name crosses a module,
every package's docstring lists its modules, and no product file exceeds 600 lines.

Every import counts, the ones inside a function body too (that is how a loop hides): so an import
placed in a function cannot dodge a loop or a layer; a lazy import is fine where it is only for
start-up time.  Read with ``ast`` (no import of the code under test).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = {"sim_core": ROOT / "sim_core", "wear_reducer": ROOT / "ros_ws/src/wear_reducer/wear_reducer"}

#: The layers, bottom up: a module may import its own layer and the layers below it only.
#: A module's layer is the longest prefix listed.  Within a layer, the graph must still be acyclic.
LAYERS: dict[str, list[tuple[str, ...]]] = {
    "sim_core": [
        ("sim_core.paper", "sim_core.validate"),
        ("sim_core.mesh",),
        ("sim_core.dynamics",),
        ("sim_core.analysis",),
        ("sim_core.vehicle",),
        ("sim_core.monitoring",),
        ("sim_core.figures",),
        ("sim_core.commands",),
        ("sim_core.cli", "sim_core"),
    ],
    "wear_reducer": [
        ("wear_reducer.messages",),
        ("wear_reducer.framework",),
        ("wear_reducer.sim",),
        ("wear_reducer.recorder",),
        ("wear_reducer.recording",),
        ("wear_reducer.viewing",),
        ("wear_reducer.orchestration",),
        ("wear_reducer",),  # the node executables, twin
    ],
}
#: wear_reducer sits above sim_core as a whole (nodes translate; sim_core never imports ROS).
MAX_LINES = 600


def modules() -> dict[str, Path]:
    out: dict[str, Path] = {}
    for pkg, root in PACKAGES.items():
        for f in root.rglob("*.py"):
            parts = [pkg, *f.relative_to(root).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


MODULES = modules()


def imports_of(name: str, path: Path) -> list[tuple[str, str, int]]:
    """(imported module, imported name or "", line) for every import of the project's packages."""
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, "", node.lineno) for a in node.names if a.name.split(".")[0] in PACKAGES]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] not in PACKAGES:
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.append((sub, "", node.lineno) if sub in MODULES else (target, a.name, node.lineno))
    return out


GRAPH = {m: imports_of(m, p) for m, p in MODULES.items()}


def layer(mod: str) -> tuple[str, int]:
    pkg = mod.split(".")[0]
    best, idx = "", -1
    for i, prefixes in enumerate(LAYERS[pkg]):
        for pre in prefixes:
            if (mod == pre or mod.startswith(pre + ".")) and len(pre) > len(best):
                best, idx = pre, i
    return pkg, idx


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer(m)[1] < 0] == []


def test_no_import_loops():
    """No strongly connected component of more than one module (scipy's csgraph finds them)."""
    names = sorted(MODULES)
    at = {m: i for i, m in enumerate(names)}
    edges = [(at[m], at[t]) for m in names for t, _, _ in GRAPH[m] if t in at and t != m]
    rows, cols = zip(*edges)
    adj = coo_matrix((np.ones(len(edges)), (rows, cols)), shape=(len(names), len(names)))
    _, label = connected_components(adj, directed=True, connection="strong")
    loops = [sorted(names[i] for i in np.flatnonzero(label == c)) for c in np.unique(label) if np.sum(label == c) > 1]
    assert loops == [], "import loops: " + "; ".join(" <-> ".join(c) for c in loops)


def test_imports_run_downhill():
    bad = []
    for m, imps in GRAPH.items():
        pkg, lm = layer(m)
        for t, _, line in imps:
            if t not in MODULES:
                continue
            tpkg, lt = layer(t)
            if tpkg != pkg:
                if pkg == "sim_core":  # sim_core never imports the ROS package
                    bad.append(f"{m}:{line} imports {t}")
                continue
            if lt > lm:
                bad.append(f"{m}:{line} ({LAYERS[pkg][lm][0]}) imports {t} ({LAYERS[pkg][lt][0]})")
    assert bad == []


def test_no_private_name_crosses_a_module():
    bad = [f"{m}:{line} imports {n} from {t}" for m, imps in GRAPH.items() for t, n, line in imps
           if n.startswith("_") and not n.startswith("__") and t != m]
    assert bad == []


def test_package_docstrings_list_their_modules():
    """Each package's ``__init__`` docstring is its table of contents: every module and
    subpackage named (as ``name`` or ``name/``)."""
    missing = []
    for m, p in MODULES.items():
        if p.name != "__init__.py":
            continue
        doc = ast.get_docstring(ast.parse(p.read_text())) or ""
        for child in sorted(p.parent.iterdir()):
            if child.name.startswith(("_", ".")) or child.name == "__pycache__":
                continue
            if child.suffix == ".py" or (child.is_dir() and (child / "__init__.py").exists()):
                stem = child.stem if child.suffix == ".py" else child.name
                if f"{stem}" not in doc:
                    missing.append(f"{m}: {stem}")
    assert missing == []


@pytest.mark.parametrize("pkg", sorted(PACKAGES))
def test_files_at_most_600_lines(pkg):
    long = {str(p.relative_to(ROOT)): n for m, p in MODULES.items() if m.split(".")[0] == pkg
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert long == {}
