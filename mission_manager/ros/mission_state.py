"""The mission state's message: Snapshot <-> formation_msgs/MissionState (SPEC section 8: what
every consumer needs to compute the formation at any time, published by the supervisor)."""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point

from formation_msgs.msg import MissionState

from ..core.execution.clock import MissionClock
from ..core.execution.snapshot import FleetStatus, Mode, Phase, Snapshot, TransitionMode
from ..core.formation.join import Join
from ..core.formation.transition import LayoutTransition, Profile
from .conversions import MalformedMessage, from_points, to_points
from .stamps import from_time, header, to_time

# --- mission state (Snapshot <-> MissionState) -----------------------------------------------


def snapshot_to_msg(s: Snapshot) -> MissionState:
    c = s.clock
    tau = s.mission_time(s.stamp)
    msg = MissionState(
        header=header(s.stamp),
        phase=int(s.phase),
        mode=int(s.mode),
        reason=s.reason,
        plan_id=s.plan_id,
        revision=int(s.revision) % 2**32,
        mission_time=tau,
        time_rate=s.time_rate(s.stamp),
        duration=s.duration,
        progress=min(1.0, tau / s.duration) if s.duration > 0 else 0.0,
        lane=int(s.lane),
        clock_start=to_time(c.start),
        clock_mission_time=float(c.mission_time),
        clock_rate_from=float(c.rate_from),
        clock_rate_to=float(c.rate_to),
        clock_ramp_duration=float(c.ramp),
        hold_positions=to_points(s.hold) if s.hold is not None else [],
        joining=s.join is not None,
        join_mission_time=float(s.join_mission_time),
        transition_mode=int(s.transition_mode),
        inspection_id=int(s.inspections),
        last_rejection=s.last_rejection,
        last_rejection_code=int(s.last_rejection_code),
    )
    if s.join is not None:
        msg.join_from = to_points(s.join.start)
        msg.join_to = to_points(s.join.goal)
        msg.join_altitudes = s.join.layers.tolist()
        msg.join_durations = s.join.durations.tolist()
        corners = s.join.corners
        msg.join_via = [Point(x=float(x), y=float(y), z=0.0) for x, y in corners.reshape(-1, 2)]
    tr = s.transition
    if tr is not None:
        p = tr.profile
        msg.layout_from = tr.lengths_from.tolist()
        msg.layout_to = tr.lengths_to.tolist()
        msg.transition_start = float(p.start)
        msg.transition_lambda = float(p.value)
        msg.transition_rate = float(p.rate)
        msg.transition_target = float(p.target)
        msg.transition_max_rate = float(p.max_rate)
        msg.transition_max_accel = float(p.max_accel)
        msg.transition_assigned = [bool(a) for a in tr.assigned]
        msg.target_coverage_lengths = tr.target_lengths().tolist()
        msg.target_assigned = [bool(a) for a in (tr.assigned if p.target > 0.0 else np.zeros(len(tr.assigned), bool))]
        msg.formation_side = int(tr.side)
        msg.inspection_side = int(tr.side) if s.inspection is not None else 0
    fl = s.fleet
    if fl is not None:
        msg.closed_loop = bool(fl.closed_loop)
        msg.health = [int(h) for h in fl.health]
        msg.health_reasons = list(fl.reasons) if fl.reasons else [""] * len(fl.active)
        msg.active = [bool(a) for a in fl.active]
        msg.lost_positions = to_points(fl.lost_hold)
    i = s.inspection
    if i is not None:
        msg.inspection_center = Point(x=float(i.center[0]), y=float(i.center[1]), z=0.0)
        msg.inspection_length = float(i.length)
        msg.assigned_ids = list(i.assigned_ids)
        msg.inspection_near_time = float(i.near_time)
        msg.inspection_far_time = float(i.far_time)
    return msg


def msg_to_snapshot(msg: MissionState) -> Snapshot:
    """What a consumer needs of mission/state: the phase, the clock, the join, the hold and the
    layout transition (the inspection's bookkeeping stays with the supervisor)."""
    clock_limit = sum(msg.join_durations) if msg.joining else (msg.duration if msg.duration > 0 else math.inf)
    clock = MissionClock(
        from_time(msg.clock_start),
        msg.clock_mission_time,
        msg.clock_rate_from,
        msg.clock_rate_to,
        msg.clock_ramp_duration,
        clock_limit,
    )
    join = None
    if msg.joining:
        n, k = len(msg.join_from), len(msg.join_durations) - 3
        if not (n == len(msg.join_to) == len(msg.join_altitudes)) or k < 0 or len(msg.join_via) != k * n:
            raise MalformedMessage("mission/state: join fields of different sizes")
        via = from_points(msg.join_via)[:, :2].reshape(k, n, 2) if k else None
        join = Join(
            from_points(msg.join_from),
            from_points(msg.join_to),
            np.asarray(msg.join_altitudes),
            np.asarray(msg.join_durations),
            via,
        )
    transition = None
    if msg.layout_from:
        if len(msg.layout_to) != len(msg.layout_from):
            raise MalformedMessage("mission/state: layout_from and layout_to differ in size")
        assigned = np.asarray(msg.transition_assigned, dtype=bool)
        if len(assigned) != len(msg.layout_from):
            raise MalformedMessage("mission/state: transition_assigned and layout_from differ in size")
        profile = Profile(
            msg.transition_start,
            msg.transition_lambda,
            msg.transition_rate,
            msg.transition_target,
            msg.transition_max_rate,
            msg.transition_max_accel,
        )
        transition = LayoutTransition(
            np.asarray(msg.layout_from, dtype=float),
            np.asarray(msg.layout_to, dtype=float),
            assigned,
            int(msg.formation_side),
            profile,
        )
    return Snapshot(
        stamp=from_time(msg.header.stamp),
        phase=Phase(msg.phase),
        mode=Mode(msg.mode),
        reason=msg.reason,
        plan_id=msg.plan_id,
        duration=msg.duration,
        lane=int(msg.lane),
        clock=clock,
        hold=from_points(msg.hold_positions) if msg.hold_positions else None,
        join=join,
        join_mission_time=msg.join_mission_time,
        transition=transition,
        transition_mode=TransitionMode(msg.transition_mode),
        inspection=None,
        inspections=int(msg.inspection_id),
        last_rejection=msg.last_rejection,
        last_rejection_code=int(msg.last_rejection_code),
        revision=int(msg.revision),
        fleet=_msg_fleet(msg),
    )


def _msg_fleet(msg: MissionState) -> FleetStatus | None:
    if not msg.active:
        return None
    n = len(msg.active)
    if len(msg.lost_positions) != n or len(msg.health) not in (0, n):
        raise MalformedMessage("mission/state: active, lost_positions and health differ in size")
    health = np.asarray(msg.health, dtype=np.uint8) if len(msg.health) else np.zeros(n, np.uint8)
    reasons = tuple(msg.health_reasons) if len(msg.health_reasons) == n else ("",) * n
    return FleetStatus(
        np.asarray(msg.active, dtype=bool), from_points(msg.lost_positions), health, reasons, msg.closed_loop
    )
