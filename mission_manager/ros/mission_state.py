"""The mission state's message: Snapshot <-> formation_msgs/MissionState (SPEC section 8: what
every consumer needs to compute the formation at any time, published by the supervisor).

The field list and the rules are the core's (``core.execution.fields``); this module only maps
each plain value onto the message's own type for that field (a point, a time, a header)."""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Point

from formation_msgs.msg import MissionState

from ..core.execution.fields import from_fields, to_fields
from ..core.execution.snapshot import Snapshot
from .stamps import from_time, header, to_time

_TYPES: dict[str, str] = MissionState.get_fields_and_field_types()


def _point(p: Any) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _xyz(p: Point) -> list[float]:
    return [p.x, p.y, p.z]


#: message type -> (plain value -> message value, message value -> plain value)
_CONVERT = {
    "std_msgs/Header": (header, lambda h: from_time(h.stamp)),
    "builtin_interfaces/Time": (to_time, from_time),
    "geometry_msgs/Point": (_point, _xyz),
    "sequence<geometry_msgs/Point>": (lambda ps: [_point(p) for p in ps], lambda ps: [_xyz(p) for p in ps]),
}


def _plain(value: Any) -> Any:
    return value if isinstance(value, (str, bytes, int, float, bool)) else list(value)


def snapshot_to_msg(s: Snapshot) -> MissionState:
    msg = MissionState()
    for name, value in to_fields(s).items():
        convert = _CONVERT.get(_TYPES[name])
        setattr(msg, name, value if convert is None else convert[0](value))
    return msg


def msg_fields(msg: MissionState) -> dict[str, Any]:
    """The plain fields of a received message (the core's form)."""
    out: dict[str, Any] = {}
    for name, kind in _TYPES.items():
        value = getattr(msg, name)
        convert = _CONVERT.get(kind)
        out[name] = _plain(value) if convert is None else convert[1](value)
    return out


def msg_to_snapshot(msg: MissionState) -> Snapshot:
    """What a consumer needs of mission/state: the phase, the clock, the join, the hold and the
    layout transition (the inspection's bookkeeping stays with the supervisor). Raises
    MalformedMessage for fields that do not fit together."""
    return from_fields(msg_fields(msg))
