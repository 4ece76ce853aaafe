"""Resolution through MOVED, canonical bit-exact hashing, the case registry and fixtures' Lazy.

Part of the behaviour harness (bench/behaviour_harness.py; the package docstring says what it checks)."""


from __future__ import annotations

import array
import contextlib
import dataclasses
import enum
import hashlib
import importlib
import inspect
import io
import struct
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

# This checkout first: the venv's editable install may point at another worktree.
ROOT = Path(__file__).resolve().parents[2]
ROOT_STR = str(ROOT)
for _p in (ROOT / "ros_ws" / "src" / "wear_reducer", ROOT):
    if str(_p) not in sys.path[:2]:
        sys.path.insert(0, str(_p))

import numpy as np  # noqa: E402

# ---------------------------------------------------------------------------------------------
# The import map
# ---------------------------------------------------------------------------------------------

#: Old module path -> new module path.  Empty before the issue-21 restructure; the restructure
#: fills it (one entry per moved module or package, e.g. ``"sim_core.stiffness":
#: "sim_core.mesh.stiffness"``, ``"sim_core.analysis": "sim_core.analysis"`` needs no entry).
#: The resolver maps a case's module through the longest matching key (a key also maps its
#: submodules: ``"sim_core.models"`` maps ``"sim_core.models.base"`` to ``<new>.base`` unless
#: ``"sim_core.models.base"`` has its own entry), so the case ids, which keep today's paths,
#: resolve after the move.  Attribute names are not mapped: a renamed function is a change of
#: behaviour the check reports (``missing``).
MOVED: dict[str, str] = {}


class Missing(Exception):
    """A case's object (or one its inputs need) cannot be resolved."""


def map_module(name: str, moved: Mapping[str, str] | None = None) -> str:
    """The module path ``name`` has now, through ``moved`` (default :data:`MOVED`)."""
    moved = MOVED if moved is None else moved
    best = None
    for old in moved:
        if (name == old or name.startswith(old + ".")) and (best is None or len(old) > len(best)):
            best = old
    return name if best is None else moved[best] + name[len(best):]


OWN_PACKAGES = ("sim_core", "wear_reducer")


def import_here(name: str) -> Any:
    """``importlib.import_module(name)``, refusing a module of this project's packages that
    comes from another checkout: the venv's editable install finds a submodule that this
    checkout lacks in the checkout it was installed from (a module moved away here would
    still import from there)."""
    mod = importlib.import_module(name)
    f = getattr(mod, "__file__", None)
    if f and name.split(".")[0] in OWN_PACKAGES:
        try:
            Path(f).resolve().relative_to(ROOT)
        except ValueError:
            raise ImportError(f"{name} comes from {f}, outside this checkout {ROOT}") from None
    return mod


def resolve(path: str, moved: Mapping[str, str] | None = None) -> Any:
    """The object at ``"package.module:Qual.name"`` (or ``"package.module"``), through MOVED."""
    mod_name, _, qual = path.partition(":")
    new = map_module(mod_name, moved)
    try:
        obj: Any = import_here(new)
    except ImportError as exc:
        raise Missing(f"{path}: module {new} does not import ({exc})") from exc
    for part in qual.split(".") if qual else ():
        try:
            obj = getattr(obj, part)
        except AttributeError as exc:
            raise Missing(f"{path}: {new} has no {qual}") from exc
    return obj


A = resolve  # short name for the case bodies: every API object they use goes through MOVED


# ---------------------------------------------------------------------------------------------
# Canonical, bit-exact hashing
# ---------------------------------------------------------------------------------------------

#: Field / attribute / key names never hashed: wall times and object identities (none in
#: sim_core's outputs today; the list is here for the restructure's additions).
SKIP_NAMES = frozenset({"wall_s", "wall_time_s", "elapsed_s", "elapsed_wall_s", "runtime_s", "timestamp_wall",
                        "created", "pid", "id"})


def _feed(h: Any, obj: Any, depth: int = 0, seen: set[int] | None = None) -> None:
    """Write a canonical, type-tagged encoding of ``obj`` into the hash ``h``."""
    if seen is None:
        seen = set()
    if depth > 40:
        raise ValueError("object nested more than 40 levels")

    def tag(t: str) -> None:
        b = t.encode()
        h.update(struct.pack("<I", len(b)) + b)

    def rec(x: Any) -> None:
        _feed(h, x, depth + 1, seen)

    if obj is None:
        tag("None")
    elif isinstance(obj, bool) or isinstance(obj, np.bool_):
        tag("bool"); tag(str(bool(obj)))  # noqa: E702
    elif isinstance(obj, enum.Enum):
        tag("enum:" + type(obj).__name__); tag(obj.name)  # noqa: E702
    elif isinstance(obj, int):
        tag("int"); tag(str(int(obj)))  # noqa: E702
    elif isinstance(obj, float) and not isinstance(obj, np.generic):
        tag("float"); h.update(struct.pack("<d", obj))  # noqa: E702  IEEE bytes, NaN payloads included
    elif isinstance(obj, complex) and not isinstance(obj, np.generic):
        tag("complex"); h.update(struct.pack("<dd", obj.real, obj.imag))  # noqa: E702
    elif isinstance(obj, np.generic):
        a = np.asarray(obj)
        tag("npscalar:" + a.dtype.str); h.update(a.tobytes())  # noqa: E702
    elif isinstance(obj, str):
        tag("str"); tag(obj.replace(ROOT_STR, "<root>"))  # noqa: E702  (the checkout's folder is not behaviour)
    elif isinstance(obj, array.array):
        b = obj.tobytes()
        tag("array:" + obj.typecode); h.update(struct.pack("<Q", len(b)) + b)  # noqa: E702
    elif hasattr(type(obj), "get_fields_and_field_types") and hasattr(type(obj), "__slots__"):  # a ROS message
        tag("msg:" + type(obj).__qualname__)
        for k in type(obj).get_fields_and_field_types():
            tag(k); rec(getattr(obj, k))  # noqa: E702
    elif isinstance(obj, (bytes, bytearray, memoryview)):
        b = bytes(obj)
        tag("bytes"); h.update(struct.pack("<Q", len(b)) + b)  # noqa: E702
    elif isinstance(obj, np.ndarray):
        tag("ndarray:" + obj.dtype.str + ":" + ",".join(map(str, obj.shape)))
        if obj.dtype.hasobject:
            for x in obj.ravel(order="C"):
                rec(x)
        else:
            b = np.ascontiguousarray(obj).tobytes()
            h.update(struct.pack("<Q", len(b)) + b)
    elif isinstance(obj, Path):
        tag("path"); tag(str(obj).replace(ROOT_STR, "<root>"))  # noqa: E702
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if id(obj) in seen:
            tag("cycle"); return  # noqa: E702
        seen.add(id(obj))
        tag("dc:" + type(obj).__qualname__)
        for f in dataclasses.fields(obj):
            if f.name in SKIP_NAMES:
                continue
            tag(f.name); rec(getattr(obj, f.name))  # noqa: E702
        seen.discard(id(obj))
    elif isinstance(obj, tuple) and hasattr(obj, "_fields"):
        tag("nt:" + type(obj).__qualname__)
        for k, v in zip(obj._fields, obj):
            if k not in SKIP_NAMES:
                tag(k); rec(v)  # noqa: E702
    elif isinstance(obj, (list, tuple)):
        tag(("list:" if isinstance(obj, list) else "tuple:") + str(len(obj)))
        for x in obj:
            rec(x)
    elif isinstance(obj, Mapping):
        items = [(k, v) for k, v in obj.items() if k not in SKIP_NAMES]
        tag("dict:" + str(len(items)))
        for k, v in sorted(items, key=lambda kv: (type(kv[0]).__name__, repr(kv[0]))):
            rec(k); rec(v)  # noqa: E702
    elif isinstance(obj, (set, frozenset)):
        parts = sorted(digest(x) for x in obj)
        tag("set:" + str(len(parts)))
        for p in parts:
            tag(p)
    elif isinstance(obj, type):
        tag("type:" + obj.__qualname__)
    elif inspect.isroutine(obj) or callable(obj) and not hasattr(obj, "__dict__"):
        tag("callable:" + getattr(obj, "__qualname__", type(obj).__qualname__))
    elif isinstance(obj, BaseException):
        tag("exc:" + type(obj).__qualname__); tag(str(obj))  # noqa: E702
    elif hasattr(obj, "__dict__") or hasattr(type(obj), "__slots__"):
        if id(obj) in seen:
            tag("cycle"); return  # noqa: E702
        seen.add(id(obj))
        tag("obj:" + type(obj).__qualname__)
        for k, v in sorted(public_attributes(obj).items()):
            tag(k); rec(v)  # noqa: E702
        seen.discard(id(obj))
    else:
        tag("repr:" + type(obj).__qualname__); tag(repr(obj))  # noqa: E702


def public_attributes(obj: Any) -> dict[str, Any]:
    """An object's public instance attributes (``__dict__`` and ``__slots__``), callables and
    SKIP_NAMES left out: the state a plain object is hashed by."""
    out: dict[str, Any] = {}
    names = list(getattr(obj, "__dict__", {}))
    for klass in type(obj).__mro__:
        s = klass.__dict__.get("__slots__", ())
        names += [s] if isinstance(s, str) else list(s)
    for k in names:
        if k.startswith("_") or k in SKIP_NAMES or k in out:
            continue
        try:
            v = getattr(obj, k)
        except AttributeError:
            continue
        if inspect.isroutine(v):
            continue
        out[k] = v
    return out


def digest(obj: Any) -> str:
    """sha256 hex of the canonical encoding of ``obj``."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def summarize(obj: Any, width: int = 90) -> str:
    """A short readable view of an output, for people reading a difference."""
    def one(x: Any) -> str:
        if isinstance(x, (float, np.floating)):
            return repr(float(x))
        if isinstance(x, np.ndarray):
            if x.dtype.kind in "fc" and x.size:
                f = x.ravel()
                return f"{x.dtype}{list(x.shape)} first={f[0]!r} sum={np.nansum(f)!r}"
            return f"{x.dtype}{list(x.shape)}" + (f" first={x.ravel()[0]!r}" if x.size else "")
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            parts = []
            for f in dataclasses.fields(x)[:3]:
                v = getattr(x, f.name)
                parts.append(f"{f.name}={one(v) if not dataclasses.is_dataclass(v) else type(v).__name__}")
            return f"{type(x).__name__}({', '.join(parts)})"
        if isinstance(x, Mapping):
            return "{" + ", ".join(f"{k}: ..." for k in list(x)[:4]) + ("}" if len(x) <= 4 else ", ...}")
        if isinstance(x, (list, tuple)):
            return f"{type(x).__name__}[{len(x)}]" + (f" first={one(x[0])}" if x else "")
        return repr(x)
    s = one(obj)
    return s if len(s) <= width else s[: width - 3] + "..."


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Case:
    """One hashed call: ``id`` is ``target`` plus a label; ``run(obj)`` gets the resolved target."""

    id: str
    target: str
    run: Callable[[Any], Any]


CASES: dict[str, Case] = {}


def case(target: str, label: str = "", run: Callable[[Any], Any] | None = None) -> Any:
    """Register a case (as a call or, without ``run``, as a decorator)."""
    def add(fn: Callable[[Any], Any]) -> Callable[[Any], Any]:
        cid = f"{target}[{label}]" if label else target
        if cid in CASES:
            raise ValueError(f"duplicate case id {cid}")
        CASES[cid] = Case(cid, target, fn)
        return fn
    return add(run) if run is not None else add


def call(target: str, label: str = "", *args: Any, **kwargs: Any) -> None:
    """A case that calls the target with arguments; an argument that is a zero-argument
    function of :class:`Lazy` is evaluated at run time (fixtures are not built at registration)."""
    def run(f: Any) -> Any:
        a = [x() if isinstance(x, Lazy) else x for x in args]
        k = {n: (v() if isinstance(v, Lazy) else v) for n, v in kwargs.items()}
        return f(*a, **k)
    case(target, label, run)


FIXTURES: list[Lazy] = []  # every fixture made, for reset_fixtures


class Lazy:
    """A fixture: built on first use, then shared by every case (the harness never mutates one)."""

    def __init__(self, fn: Callable[[], Any]) -> None:
        self.fn = fn
        self.done = False
        self.value: Any = None
        FIXTURES.append(self)

    def __call__(self) -> Any:
        if not self.done:
            self.value = self.fn()
            self.done = True
        return self.value


def lazy(fn: Callable[[], Any]) -> Lazy:
    return Lazy(fn)


def reset_fixtures() -> None:
    """Forget every built fixture (the next case builds its inputs again): for a second run in one process."""
    for v in FIXTURES:
        v.done, v.value = False, None


def surface(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """An object's public surface: its dataclass fields / attributes, every property and every
    public method that needs no argument, each evaluated (an exception is recorded as its output)."""
    out: dict[str, Any] = {}
    if dataclasses.is_dataclass(obj):
        out.update({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)})
    for name, member in inspect.getmembers(type(obj)):
        if name.startswith("_") or name in skip or name in out:
            continue
        try:
            if isinstance(member, property):
                out[name] = getattr(obj, name)
            elif inspect.isfunction(member):
                sig = inspect.signature(member)
                params = list(sig.parameters.values())[1:]
                if all(p.default is not p.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params):
                    out[name + "()"] = getattr(obj, name)()
        except Missing:
            raise
        except Exception as exc:  # noqa: BLE001 - an exception is this member's output
            out[name] = exc
    return out


def err(fn: Callable[[], Any]) -> Any:
    """The exception ``fn`` raises (type and message), or its value: for the validation cases."""
    try:
        return fn()
    except Missing:
        raise
    except Exception as exc:  # noqa: BLE001 - the exception is the output
        return exc


def quiet(fn: Callable[[], Any]) -> Any:
    """``fn()`` with stdout and stderr captured; returns (value, stdout)."""
    out, errb = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(errb):
        v = fn()
    return v, out.getvalue()
