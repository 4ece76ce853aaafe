"""ROS 2 message types by name: import their Python class and build their MCAP schema.

MCAP ROS 2 profile (as rosbag2 writes it): schema encoding ``ros2msg``, schema name
``pkg/msg/Type``, schema data = the type's .msg text followed, for every nested type
(recursively, each once), by a line of 80 ``=``, a line ``MSG: pkg/Type`` (the short
spelling, which Rerun's converter needs) and that type's .msg text.

No rosidl_runtime_py here (it is not on PyPI): .msg files are read from the packages'
share folders through ament_index_python.
"""

from __future__ import annotations

import importlib
import re
from functools import lru_cache
from pathlib import Path

__all__ = ["TypeNameError", "normalize_type", "import_message", "msg_definition", "schema_text", "nested_types"]

PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
SEPARATOR = "=" * 80
_TYPE_RE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$")


class TypeNameError(ValueError):
    """A message type name is malformed or the type cannot be found."""


def normalize_type(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'; raise TypeNameError otherwise."""
    m = _TYPE_RE.match(type_name.strip())
    if not m:
        raise TypeNameError(f"message type {type_name!r} is invalid: allowed 'pkg/msg/Type' or 'pkg/Type'")
    return f"{m.group(1)}/msg/{m.group(2)}"


def import_message(type_name: str) -> type:
    """The Python class of a message type 'pkg/msg/Type'."""
    full = normalize_type(type_name)
    pkg, _, name = full.split("/")
    try:
        mod = importlib.import_module(f"{pkg}.msg")
        return getattr(mod, name)
    except (ImportError, AttributeError) as exc:
        raise TypeNameError(f"message type {type_name!r} not found ({exc}); is its package built and sourced?") from None


@lru_cache(maxsize=None)
def msg_definition(type_name: str) -> str:
    """The .msg text of a type, from <share>/<pkg>/msg/<Type>.msg."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    pkg, _, name = normalize_type(type_name).split("/")
    try:
        share = Path(get_package_share_directory(pkg))
    except (PackageNotFoundError, LookupError, ValueError):
        share = None
    candidates = [share / "msg" / f"{name}.msg"] if share else []
    # Fall back to the Python package's location (<prefix>/lib/pythonX/site-packages/pkg -> <prefix>/share/pkg).
    try:
        mod = importlib.import_module(pkg)
        if mod.__file__ is not None:  # (Path(None): the TypeError below)
            for parent in Path(mod.__file__).resolve().parents:
                candidates.append(parent / "share" / pkg / "msg" / f"{name}.msg")
    except (ImportError, TypeError):
        pass
    for c in candidates:
        if c.is_file():
            return c.read_text(encoding="utf-8")
    raise TypeNameError(f"no .msg definition found for {type_name!r} (looked in {[str(c) for c in candidates[:3]]})")


def _field_types(text: str, pkg: str) -> list[str]:
    """Nested (non-primitive) field types of a .msg text, as 'pkg/msg/Type', in order."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) < 2:
            continue
        ftype = parts[0]
        if "=" in line.split(None, 1)[1]:
            continue  # a constant (always of a primitive type)
        base = ftype.split("[", 1)[0].split("<=", 1)[0]
        if base in PRIMITIVES:
            continue
        if base == "Header":
            out.append("std_msgs/msg/Header")
        elif "/" in base:
            out.append(normalize_type(base))
        else:
            out.append(f"{pkg}/msg/{base}")
    return out


def nested_types(type_name: str) -> list[str]:
    """Every type nested in ``type_name``, depth first, each once (not the type itself)."""
    root = normalize_type(type_name)
    seen, order = {root}, []

    def visit(t: str) -> None:
        for dep in _field_types(msg_definition(t), t.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                order.append(dep)
                visit(dep)

    visit(root)
    return order


@lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """The ros2msg schema data of a type (its definition with nested definitions)."""
    root = normalize_type(type_name)
    parts = [msg_definition(root).rstrip("\n") + "\n"]
    for dep in nested_types(root):
        pkg, _, name = dep.split("/")
        parts.append(f"{SEPARATOR}\nMSG: {pkg}/{name}\n" + msg_definition(dep).rstrip("\n") + "\n")
    return "".join(parts)
