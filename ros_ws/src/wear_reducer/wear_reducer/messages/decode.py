"""A numpy reader of the CDR bytes of the twin's bulk message types.

mcap_ros2 decodes float64[] element by element; :func:`fast_decoder` reads ReducerState,
MeshForces, PoincareSample and PoincareBatch with numpy views instead, when the schema
declares exactly the fields it knows, and :func:`make_decoder` falls back to mcap_ros2
for everything else.  The live nodes (analysis_node, rerun_sink) use the same reader on
their raw subscriptions.
"""

from __future__ import annotations

import struct
from typing import Any, Callable

import numpy as np

from wear_reducer.messages.topics import TYPE_FORCES, TYPE_POINCARE, TYPE_POINCARE_BATCH, TYPE_STATE

__all__ = ["Decoder", "fast_decoder", "make_decoder"]

Decoder = Callable[[bytes], Any]  # CDR bytes -> a message (any object with the message's attributes)
_Fields = tuple[tuple[str, str], ...]  # ((type, name), ...) of a message's fields, in order


# -- fast decoding of the bulk types (numpy views of the CDR arrays) ------------------
# mcap_ros2 decodes float64[] element by element (~2 us per value); ReducerState and
# MeshForces are nearly all float64[] and PoincareSample is the most frequent message, so
# they are read here with numpy, but only when the schema in the file declares exactly
# these fields (otherwise mcap_ros2 decodes them).
_STATE_FIELDS = (("std_msgs/Header", "header"), ("uint32", "num_planets"), ("uint32", "num_samples"),
                 ("float64[]", "time"), ("float64[]", "sun_planet_displacement"),
                 ("float64[]", "sun_planet_velocity"), ("float64[]", "planet_ring_displacement"),
                 ("float64[]", "planet_ring_velocity"), ("string[]", "shaft_names"),
                 ("float64[]", "shaft_displacement"), ("float64[]", "shaft_velocity"),
                 ("float64", "motor_speed"), ("float64", "mesh_frequency"))
FAST_FIELDS: dict[str, _Fields] = {
    TYPE_STATE: _STATE_FIELDS,
    TYPE_FORCES: (("std_msgs/Header", "header"), ("uint32", "num_planets"), ("uint32", "num_samples"),
               ("float64[]", "time"), ("float64[]", "sun_planet_force"), ("float64[]", "planet_ring_force"),
               ("float64[]", "sun_planet_stiffness"), ("float64[]", "planet_ring_stiffness")),
    TYPE_POINCARE: (("std_msgs/Header", "header"), ("uint64", "period_index"), ("float64", "excitation_period"),
                 ("float64", "section_phase"), (TYPE_STATE, "state")),
    TYPE_POINCARE_BATCH: (("std_msgs/Header", "header"), ("uint64", "first_period_index"), ("uint32", "period_stride"),
                       ("float64", "excitation_period"), ("float64", "section_phase"), (TYPE_STATE, "states"),
                       ("uint32", "model_revision"), ("uint64", "model_since_period")),
}
# Older layouts the numpy reader still takes (fields are only appended, docs/ros.md): the
# fields they lack are filled in by the readers' defaults (recording.fields).
_OLDER_FIELDS = {
    TYPE_POINCARE_BATCH: (FAST_FIELDS[TYPE_POINCARE_BATCH][:6],),  # format 2: no model revision
}
_ALIASES = {"Header": "std_msgs/Header", "std_msgs/msg/Header": "std_msgs/Header",
            "ReducerState": TYPE_STATE, "wear_reducer_interfaces/ReducerState": TYPE_STATE}


def _fields_of(section: str) -> _Fields:
    out = []
    for raw in section.splitlines():
        line = raw.split("#", 1)[0].strip()
        parts = line.split()
        if len(parts) >= 2 and "=" not in line:
            out.append((_ALIASES.get(parts[0], parts[0]), parts[1]))
    return tuple(out)


def _schema_sections(text: str) -> dict[str, _Fields]:
    """{"": top-level fields, "pkg/msg/Type": fields, ...} of a ros2msg schema text."""
    parts = text.split("=" * 80)
    out = {"": _fields_of(parts[0])}
    for part in parts[1:]:
        lines = part.strip("\n").splitlines()
        if lines and lines[0].startswith("MSG: "):
            name = lines[0][5:].strip()
            pkg, _, typ = name.rpartition("/")
            out[f"{pkg.split('/')[0]}/msg/{typ}"] = _fields_of("\n".join(lines[1:]))
    return out


class _Obj:
    def __init__(self, **kw: Any) -> None:
        self.__dict__.update(kw)


_U32 = struct.Struct("<I")
_I32U32 = struct.Struct("<iI")
_U64 = struct.Struct("<Q")
_F64 = struct.Struct("<d")


class FastCdr:
    """Little-endian CDR reader of the messages in FAST_FIELDS (alignment counted from
    after the 4-byte encapsulation header, nested structs inline)."""

    def __init__(self, type_name: str, fields: _Fields | None = None) -> None:
        self.type_name = type_name
        self.fields = FAST_FIELDS[type_name] if fields is None else fields

    def __call__(self, data: bytes | bytearray | memoryview) -> _Obj:
        b = bytes(data) if not isinstance(data, bytes) else data
        if len(b) < 4 or b[1] != 1:  # encapsulation CDR_LE (0x0001) only
            raise ValueError("not little-endian CDR")
        obj, _ = self._read(b, 4, self.fields)
        return obj

    def _read(self, b: bytes, pos: int, fields: _Fields) -> tuple[_Obj, int]:
        out: dict[str, Any] = {}
        size = len(b)
        for ftype, name in fields:
            if ftype == "float64[]":
                pos += (-(pos - 4)) % 4
                (n,) = _U32.unpack_from(b, pos)
                pos += 4
                if n:
                    pos += (-(pos - 4)) % 8
                    if pos + 8 * n > size:
                        raise ValueError(f"{name}: {n} values past the end of the message")
                    out[name] = np.frombuffer(b, dtype="<f8", count=n, offset=pos)
                    pos += 8 * n
                else:
                    out[name] = ()
            elif ftype == "uint32":
                pos += (-(pos - 4)) % 4
                (out[name],) = _U32.unpack_from(b, pos)
                pos += 4
            elif ftype == "float64":
                pos += (-(pos - 4)) % 8
                (out[name],) = _F64.unpack_from(b, pos)
                pos += 8
            elif ftype == "std_msgs/Header":
                pos += (-(pos - 4)) % 4
                sec, nsec = _I32U32.unpack_from(b, pos)
                (n,) = _U32.unpack_from(b, pos + 8)
                frame = b[pos + 12:pos + 12 + n].rstrip(b"\0").decode("utf-8", "replace")
                pos += 12 + n
                out[name] = _Obj(stamp=_Obj(sec=sec, nanosec=nsec), frame_id=frame)
            elif ftype == "uint64":
                pos += (-(pos - 4)) % 8
                (out[name],) = _U64.unpack_from(b, pos)
                pos += 8
            elif ftype == "string[]":
                pos += (-(pos - 4)) % 4
                (count,) = _U32.unpack_from(b, pos)
                pos += 4
                names = []
                for _ in range(count):
                    pos += (-(pos - 4)) % 4
                    (n,) = _U32.unpack_from(b, pos)
                    names.append(b[pos + 4:pos + 4 + n].rstrip(b"\0").decode("utf-8", "replace"))
                    pos += 4 + n
                out[name] = names
            elif ftype in FAST_FIELDS:
                out[name], pos = self._read(b, pos, FAST_FIELDS[ftype])
            else:  # pragma: no cover - FAST_FIELDS holds only the types above
                raise ValueError(ftype)
        return _Obj(**out), pos


def fast_decoder(schema: Any) -> FastCdr | None:
    """A numpy decoder for a ReducerState / MeshForces / PoincareSample schema (an object
    with name and data) whose fields match, else None."""
    if schema is None or schema.name not in FAST_FIELDS:
        return None
    try:
        sections = _schema_sections(bytes(schema.data).decode("utf-8"))
    except UnicodeDecodeError:
        return None
    top = sections[""]
    if top != FAST_FIELDS[schema.name] and top not in _OLDER_FIELDS.get(schema.name, ()):
        return None
    for ftype, _ in top:
        if ftype in FAST_FIELDS and sections.get(ftype) != FAST_FIELDS[ftype]:
            return None
    return FastCdr(schema.name, top)


def make_decoder(schema: Any, factory: Any = None) -> Decoder:
    """A cdr decoder for a schema: numpy for matching ReducerState / MeshForces, mcap_ros2 otherwise
    (and for any message the fast path cannot read)."""
    if factory is None:
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
    slow = factory.decoder_for("cdr", schema)
    fast = fast_decoder(schema)
    if fast is None:
        return slow
    def decode(data: bytes) -> Any:
        # Lengths are checked against the counts where the fields are read (state_fields ...).
        try:
            return fast(data)
        except Exception:  # noqa: BLE001 - let mcap_ros2 read it (and raise its own error)
            return slow(data)

    return decode



class _SchemaText:
    def __init__(self, name: str, data: bytes) -> None:
        self.name, self.data = name, data


def live_decoder(type_name: str, cls: type) -> Decoder:
    """Decoder of the raw CDR bytes of a live subscription: the numpy reader above for the
    bulk types (when the installed .msg matches it), rclpy's deserializer otherwise (the
    Rerun sink and analysis_node).  Needs rclpy; the rest of this module does not."""
    from rclpy.serialization import deserialize_message

    from wear_reducer.messages.ros2msg import schema_text

    try:
        fast = fast_decoder(_SchemaText(type_name, schema_text(type_name).encode("utf-8")))
    except Exception:  # noqa: BLE001 - no .msg text found: rclpy decodes everything
        fast = None

    def decode(data: bytes) -> Any:
        if fast is not None:
            try:
                return fast(data)
            except Exception:  # noqa: BLE001 - rclpy reads it (or raises its own error)
                pass
        return deserialize_message(data, cls)

    return decode
