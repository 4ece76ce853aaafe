"""Parameter descriptors and validation shared by the twin's nodes (no physics here).

Each node lists its parameters as :class:`Param` specs.  :func:`declare` declares them
with a ``ParameterDescriptor`` (description with unit and allowed range, a
``FloatingPointRange``/``IntegerRange`` where the range is one interval, ``read_only``
for those that cannot change while running) and returns their values, checked.
:func:`on_set` installs an ``add_on_set_parameters_callback`` that rejects a bad value
with a reason naming the parameter and its allowed range (the node keeps its old
value), then hands the accepted changes to the node's ``apply`` function, which may
still reject them (e.g. a combination sim_core refuses) by returning a reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Sequence

if TYPE_CHECKING:
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.node import Node

__all__ = ["Param", "ParamError", "declare", "checked_values", "on_set", "check", "param_table"]


class ParamError(ValueError):
    """A parameter value is invalid; the message names it and its allowed range."""


@dataclass(frozen=True)
class Param:
    """One ROS parameter of a node.

    kind: "float", "int", "bool", "str"; lo/hi: closed range (None: unbounded);
    zero_ok: 0 is allowed besides [lo, hi], meaning ``zero_means`` ("off" unless said);
    choices: allowed strings;
    read_only: fixed once the node runs; unit: shown in the description and docs.
    """

    name: str
    kind: str
    default: bool | int | float | str
    description: str
    lo: float | None = None
    hi: float | None = None
    unit: str = ""
    zero_ok: bool = False
    choices: tuple = ()
    read_only: bool = False
    zero_means: str = "off"

    def allowed(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return " or ".join(repr(c) for c in self.choices) if self.choices else "a string"
        what = "an integer" if self.kind == "int" else "a finite number"
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        lo = "-inf" if self.lo is None else _fmt(self.lo)
        hi = "inf" if self.hi is None else _fmt(self.hi)
        rng = f"{what} in [{lo}, {hi}]{unit}"
        return f"0 ({self.zero_means}) or {rng}" if self.zero_ok else rng


def _fmt(v: float) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def check(spec: Param, value: Any) -> Any:
    """The value converted to the spec's kind, or ParamError with the reason."""
    bad = ParamError(f"{spec.name} = {value!r} is invalid: allowed {spec.allowed()}")
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise bad
        return value
    if spec.kind == "str":
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise bad
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    if spec.kind == "int":
        if isinstance(value, float):
            if not value.is_integer():
                raise bad
            value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise bad
    if spec.zero_ok and value == 0:
        return value
    if (spec.lo is not None and value < spec.lo) or (spec.hi is not None and value > spec.hi):
        raise bad
    return value


def _descriptor(spec: Param) -> ParameterDescriptor:
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType

    types = {"float": ParameterType.PARAMETER_DOUBLE, "int": ParameterType.PARAMETER_INTEGER,
             "bool": ParameterType.PARAMETER_BOOL, "str": ParameterType.PARAMETER_STRING}
    unit = f" [{spec.unit}]" if spec.unit else ""
    d = ParameterDescriptor(name=spec.name, type=types[spec.kind], description=spec.description + unit,
                            additional_constraints=f"allowed {spec.allowed()}", read_only=spec.read_only)
    # A one-interval range goes into the descriptor too (tools show it); "0 or [lo, hi]"
    # cannot be expressed there and is checked by the callback only.
    if not spec.zero_ok and spec.lo is not None and spec.hi is not None:
        if spec.kind == "float":
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
        elif spec.kind == "int":
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


def declare(node: Node, specs: Sequence[Param], overrides: Mapping[str, Any] | None = None,
            check_values: bool = True, errors: dict[str, str] | None = None) -> dict[str, Any]:
    """Declare every spec on ``node`` (values from --ros-args / params files win over
    ``overrides``, which win over the defaults); returns {name: checked value}.
    Raises ParamError naming the first invalid value.  With ``errors`` (a managed node), a
    value that cannot be declared (a wrong type, or out of the descriptor's range) is
    declared with the spec's default instead, ignoring the command line, and the reason goes
    into ``errors`` by name (the configure reports it; a later valid set clears it); with
    ``check_values`` False the values are returned as given, for the node to check when it
    is configured (:func:`checked_values`)."""
    overrides = dict(overrides or {})
    unknown = set(overrides) - {s.name for s in specs}
    if unknown:
        raise ParamError(f"unknown parameter(s) {sorted(unknown)} of node {node.get_name()}: allowed "
                         f"{sorted(s.name for s in specs)}")
    out: dict[str, Any] = {}  # by parameter name
    for s in specs:
        default = overrides.get(s.name, s.default)
        if s.kind == "float" and isinstance(default, int) and not isinstance(default, bool):
            default = float(default)
        try:
            p = node.declare_parameter(s.name, default, _descriptor(s))
        except Exception as exc:  # noqa: BLE001 - wrong type from a params file / command line
            why = f"{s.name}: {exc}; allowed {s.allowed()}"
            if errors is None:
                raise ParamError(why) from None
            errors[s.name] = why
            fallback = float(s.default) if s.kind == "float" else s.default  # valid by construction
            p = node.declare_parameter(s.name, fallback, _descriptor(s), ignore_override=True)
        out[s.name] = check(s, p.value) if check_values else p.value
    return out


def checked_values(node: Node, specs: Sequence[Param]) -> dict[str, Any]:
    """The current values of the declared specs, checked (ParamError names the first bad one)."""
    return {s.name: check(s, node.get_parameter(s.name).value) for s in specs}


def on_set(node: Node, specs: Iterable[Param], apply: Callable[[dict[str, Any]], str | None]) -> None:
    """Install the set-parameters callback: per-value checks, then ``apply(changes)``,
    which returns None (accepted) or the reason for rejecting them."""
    from rcl_interfaces.msg import SetParametersResult

    by_name = {s.name: s for s in specs}

    def callback(params: list[Any]) -> SetParametersResult:
        changes: dict[str, Any] = {}  # by parameter name
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:  # use_sim_time and other parameters rclpy owns
                continue
            if spec.read_only:
                return SetParametersResult(successful=False, reason=f"{p.name} is read-only while the node runs")
            try:
                changes[p.name] = check(spec, p.value)
            except ParamError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if changes:
            try:
                why = apply(changes)
            except Exception as exc:  # noqa: BLE001 - any refusal becomes a reason
                why = f"{type(exc).__name__}: {exc}"
            if why:
                return SetParametersResult(successful=False, reason=str(why))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)


def param_table(specs: Sequence[Param]) -> str:
    """Markdown table of the specs (docs/twin.md)."""
    rows = ["| parameter | default | allowed | runtime | description |", "| --- | --- | --- | --- | --- |"]
    for s in specs:
        rows.append(f"| `{s.name}` | {s.default!r} | {s.allowed()} | {'no' if s.read_only else 'yes'} | {s.description} |")
    return "\n".join(rows)
