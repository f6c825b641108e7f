"""The one codec of the mission state: a ``Snapshot`` as the fields of formation_msgs/MissionState.

``to_fields`` gives a dict keyed by MissionState's field names, with plain values: floats, ints,
bools, strings and lists, a point as ``[x, y, z]``, a time (``header``, ``clock_start``) as float
seconds of the node clock. ``from_fields`` reads it back. Both copies of the state are this dict:

- the ROS shell maps it onto the message field by field by the message's own types
  (``ros/mission_state``);
- the state file (``persistence``) is the dict as JSON plus ``inspection_extra``, the active
  inspection's bookkeeping that only the supervisor needs (its layout, lane, offset, transition
  times and return bounds).

A field added to the Snapshot is added here once, and a test checks the dict covers the
message exactly.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ...errors import MalformedMessage
from ..formation.join import Join
from ..formation.law import Layout
from ..formation.transition import LayoutTransition, Profile
from .clock import MissionClock
from .snapshot import FleetStatus, Inspection, Mode, Phase, SlowDown, Snapshot, SortieStatus, TransitionMode

#: Inspection fields carried by MissionState (Inspection field -> message field); the others
#: are the supervisor's bookkeeping (``inspection_extra``).
INSPECTION_IN_MESSAGE = {
    "center": "inspection_center",
    "length": "inspection_length",
    "assigned_ids": "assigned_ids",
    "near_time": "inspection_near_time",
    "far_time": "inspection_far_time",
}


#: MissionClock field -> message field (the clock's limit is not sent: see ``from_fields``)
CLOCK_IN_MESSAGE = {
    "start": "clock_start",
    "mission_time": "clock_mission_time",
    "rate_from": "clock_rate_from",
    "rate_to": "clock_rate_to",
    "ramp": "clock_ramp_duration",
}
#: SlowDown field -> message field (an array each, the slow-downs in order)
SLOWDOWN_IN_MESSAGE = {
    "rate": "slowdown_rate",
    "ramp_from": "slowdown_from",
    "start": "slowdown_start",
    "end": "slowdown_end",
}
#: the layout transition's Profile field -> message field
PROFILE_IN_MESSAGE = {
    "start": "transition_start",
    "value": "transition_lambda",
    "rate": "transition_rate",
    "target": "transition_target",
    "max_rate": "transition_max_rate",
    "max_accel": "transition_max_accel",
}


def _points(a: np.ndarray | None) -> list[list[float]]:
    return [] if a is None else np.asarray(a, dtype=float).reshape(-1, 3).tolist()


def _floats(a: np.ndarray) -> list[float]:
    return np.asarray(a, dtype=float).reshape(-1).tolist()


def _bools(a: np.ndarray) -> list[bool]:
    return [bool(v) for v in np.asarray(a).reshape(-1)]


def _array(values: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a if shape is None else a.reshape(shape)


def _size(problem: bool, what: str) -> None:
    if problem:
        raise MalformedMessage(f"mission/state: {what}")


def to_fields(s: Snapshot) -> dict[str, Any]:
    """Every MissionState field of ``s``, as plain values (see the module docstring)."""
    tau = s.mission_time(s.stamp)
    n = 0 if s.fleet is None else len(s.fleet.active)
    f: dict[str, Any] = {
        "header": float(s.stamp),
        "phase": int(s.phase),
        "mode": int(s.mode),
        "reason": s.reason,
        "plan_id": s.plan_id,
        "revision": int(s.revision) % 2**32,
        "mission_time": float(tau),
        "time_rate": float(s.time_rate(s.stamp)),
        "duration": float(s.duration),
        "progress": min(1.0, tau / s.duration) if s.duration > 0 else 0.0,
        "lane": int(s.lane),
        **{message: float(getattr(s.clock, name)) for name, message in CLOCK_IN_MESSAGE.items()},
        "hold_positions": _points(s.hold),
        "joining": s.join is not None,
        "join_from": [],
        "join_to": [],
        "join_altitudes": [],
        "join_durations": [],
        "join_via": [],
        "join_ramps": [],
        "join_mission_time": float(s.join_mission_time),
        "transition_mode": int(s.transition_mode),
        "layout_from": [],
        "layout_to": [],
        "transition_assigned": [],
        **dict.fromkeys(PROFILE_IN_MESSAGE.values(), 0.0),
        "target_coverage_lengths": [],
        "target_assigned": [],
        "formation_side": 0,
        "inspection_id": int(s.inspections),
        "inspection_center": [0.0, 0.0, 0.0],
        "inspection_length": 0.0,
        "assigned_ids": [],
        "inspection_side": 0,
        "inspection_near_time": 0.0,
        "inspection_far_time": 0.0,
        "last_rejection": s.last_rejection,
        "last_rejection_code": int(s.last_rejection_code),
        "closed_loop": False,
        "health": [],
        "health_reasons": [],
        "active": [],
        "lost_positions": [],
        "sortie": 0,
        "sortie_count": 0,
        "landing_phase": 0,
        "leaving": False,
        "energy_used": [],
        "energy_remaining": [],
        "energy_measured": [],
        **{message: [float(getattr(k, name)) for k in s.slowdowns] for name, message in SLOWDOWN_IN_MESSAGE.items()},
    }
    so = s.sorties
    if so is not None:
        f.update(
            sortie=int(so.sortie),
            sortie_count=int(so.count),
            landing_phase=int(so.landing_phase),
            leaving=bool(so.leaving),
            energy_used=_floats(so.used),
            energy_remaining=_floats(so.remaining),
            energy_measured=_bools(so.measured),
        )
    if s.join is not None:
        j = s.join
        corners = j.corners.reshape(-1, 2)
        f.update(
            join_from=_points(j.start),
            join_to=_points(j.goal),
            join_altitudes=_floats(j.layers),
            join_durations=_floats(j.durations),
            join_via=np.column_stack([corners, np.zeros(len(corners))]).tolist(),
            join_ramps=_floats(j.ramps) if j.ramps is not None else [],
        )
    tr = s.transition
    if tr is not None:
        p = tr.profile
        f.update(
            layout_from=_floats(tr.lengths_from),
            layout_to=_floats(tr.lengths_to),
            transition_assigned=_bools(tr.assigned),
            **{message: float(getattr(p, name)) for name, message in PROFILE_IN_MESSAGE.items()},
            target_coverage_lengths=_floats(tr.target_lengths()),
            target_assigned=_bools(tr.assigned) if p.target > 0.0 else [False] * len(tr.assigned),
            formation_side=int(tr.side),
            inspection_side=int(tr.side) if s.inspection is not None else 0,
        )
    fl = s.fleet
    if fl is not None:
        f.update(
            closed_loop=bool(fl.closed_loop),
            health=[int(h) for h in fl.health],
            health_reasons=list(fl.reasons) if fl.reasons else [""] * n,
            active=_bools(fl.active),
            lost_positions=_points(fl.lost_hold),
        )
    i = s.inspection
    if i is not None:
        f.update(
            inspection_center=[float(i.center[0]), float(i.center[1]), 0.0],
            inspection_length=float(i.length),
            assigned_ids=[int(a) for a in i.assigned_ids],
            inspection_near_time=float(i.near_time),
            inspection_far_time=float(i.far_time),
        )
    return f


def inspection_extra(i: Inspection | None) -> dict[str, Any] | None:
    """The active inspection's fields that MissionState does not carry (None: no inspection)."""
    if i is None:
        return None
    out: dict[str, Any] = {}
    for field in dataclasses.fields(Inspection):
        if field.name in INSPECTION_IN_MESSAGE:
            continue
        value = getattr(i, field.name)
        if isinstance(value, Layout):
            out[field.name] = {
                "targets": _floats(value.targets),
                "assigned": _bools(value.assigned),
                "side": value.side,
            }
        else:
            out[field.name] = value.item() if isinstance(value, np.generic) else value
    return out


def _join(f: dict[str, Any]) -> Join | None:
    if not f["joining"]:
        return None
    n, k = len(f["join_from"]), len(f["join_durations"]) - 3
    ramps = f["join_ramps"]
    _size(
        not (n == len(f["join_to"]) == len(f["join_altitudes"]))
        or k < 0
        or len(f["join_via"]) != k * n
        or len(ramps) not in (0, k + 3),
        "join fields of different sizes",
    )
    via = _array(f["join_via"], (k * n, 3))[:, :2].reshape(k, n, 2) if k else None
    shares = _array(ramps) if len(ramps) else None
    if shares is not None and not np.all((shares >= 0.0) & (shares <= 0.5)):
        raise MalformedMessage("join_ramps must be shares of a leg's time in [0, 0.5]")
    return Join(
        _array(f["join_from"], (n, 3)),
        _array(f["join_to"], (n, 3)),
        _array(f["join_altitudes"]),
        _array(f["join_durations"]),
        via,
        shares,
    )


def _transition(f: dict[str, Any]) -> LayoutTransition | None:
    if not len(f["layout_from"]):
        return None
    n = len(f["layout_from"])
    _size(len(f["layout_to"]) != n, "layout_from and layout_to differ in size")
    _size(len(f["transition_assigned"]) != n, "transition_assigned and layout_from differ in size")
    profile = Profile(**{name: float(f[message]) for name, message in PROFILE_IN_MESSAGE.items()})
    return LayoutTransition(
        _array(f["layout_from"]),
        _array(f["layout_to"]),
        np.asarray(f["transition_assigned"], dtype=bool),
        int(f["formation_side"]),
        profile,
    )


def _fleet(f: dict[str, Any]) -> FleetStatus | None:
    n = len(f["active"])
    if not n:
        return None
    _size(
        len(f["lost_positions"]) != n or len(f["health"]) not in (0, n),
        "active, lost_positions and health differ in size",
    )
    health = np.asarray(f["health"], dtype=np.uint8) if len(f["health"]) else np.zeros(n, np.uint8)
    reasons = tuple(str(r) for r in f["health_reasons"]) if len(f["health_reasons"]) == n else ("",) * n
    return FleetStatus(
        np.asarray(f["active"], dtype=bool),
        _array(f["lost_positions"], (n, 3)),
        health,
        reasons,
        bool(f["closed_loop"]),
    )


def _inspection(f: dict[str, Any], extra: dict[str, Any] | None) -> Inspection | None:
    if extra is None:
        return None
    layout = extra["layout"]
    values = {name: f[message] for name, message in INSPECTION_IN_MESSAGE.items()}
    return Inspection(
        id=int(extra["id"]),
        center=_array(values["center"])[:2],
        length=float(values["length"]),
        side=int(extra["side"]),
        offset=float(extra["offset"]),
        assigned_ids=tuple(int(a) for a in values["assigned_ids"]),
        lane=int(extra["lane"]),
        layout=Layout(_array(layout["targets"]), np.asarray(layout["assigned"], dtype=bool), int(layout["side"])),
        near_time=float(values["near_time"]),
        far_time=float(values["far_time"]),
        transition_start=float(extra["transition_start"]),
        transition_end=float(extra["transition_end"]),
        back_rate=float(extra["back_rate"]),
        back_accel=float(extra["back_accel"]),
    )


def _sorties(f: dict[str, Any]) -> SortieStatus | None:
    if int(f["sortie_count"]) == 0:
        return None
    used = _array(f["energy_used"])
    _size(
        len(f["energy_remaining"]) != len(used) or len(f["energy_measured"]) != len(used),
        f"energy_used, energy_remaining and energy_measured have {len(used)}, {len(f['energy_remaining'])} and "
        f"{len(f['energy_measured'])} entries",
    )
    return SortieStatus(
        int(f["sortie"]),
        int(f["sortie_count"]),
        Phase(f["landing_phase"]),
        bool(f["leaving"]),
        used,
        _array(f["energy_remaining"]),
        np.asarray(f["energy_measured"], dtype=bool),
    )


def _slowdowns(f: dict[str, Any]) -> tuple[SlowDown, ...]:
    # a state file written before photo mode's slow-downs has none
    columns = {name: _array(f.get(message, [])) for name, message in SLOWDOWN_IN_MESSAGE.items()}
    sizes = {len(c) for c in columns.values()}
    _size(len(sizes) != 1, "slowdown_rate, slowdown_from, slowdown_start and slowdown_end differ in size")
    out = tuple(SlowDown(*(float(columns[name][k]) for name in SLOWDOWN_IN_MESSAGE)) for k in range(sizes.pop()))
    if not all(0.0 < k.rate <= 1.0 and k.ramp_from <= k.start <= k.end for k in out):
        raise MalformedMessage("a slow-down needs a rate in (0, 1] and slowdown_from <= slowdown_start <= slowdown_end")
    return out


def from_fields(f: dict[str, Any], extra: dict[str, Any] | None = None) -> Snapshot:
    """The Snapshot of MissionState's fields (with ``extra``, the inspection's bookkeeping;
    without it a consumer's view: no inspection). Raises MalformedMessage for fields that do not
    fit together, ValueError, KeyError or TypeError for values out of their domain."""
    join = _join(f)
    duration = float(f["duration"])
    # The clock's limit is not sent: the join's length while joining, else the plan's duration.
    limit = join.duration if join is not None else (duration if duration > 0 else math.inf)
    clock = MissionClock(**{name: float(f[message]) for name, message in CLOCK_IN_MESSAGE.items()}, limit=limit)
    hold = f["hold_positions"]
    return Snapshot(
        stamp=float(f["header"]),
        phase=Phase(f["phase"]),
        mode=Mode(f["mode"]),
        reason=str(f["reason"]),
        plan_id=str(f["plan_id"]),
        duration=duration,
        lane=int(f["lane"]),
        clock=clock,
        hold=_array(hold, (len(hold), 3)) if len(hold) else None,
        join=join,
        join_mission_time=float(f["join_mission_time"]),
        transition=_transition(f),
        transition_mode=TransitionMode(f["transition_mode"]),
        inspection=_inspection(f, extra),
        inspections=int(f["inspection_id"]),
        last_rejection=str(f["last_rejection"]),
        last_rejection_code=int(f["last_rejection_code"]),
        revision=int(f["revision"]),
        fleet=_fleet(f),
        sorties=_sorties(f),
        slowdowns=_slowdowns(f),
    )
