"""After a restart (SPEC section 8): taking back a recorded state, and the supervisor node's
timing rules — when to decide the restore, when the setpoint stream counts as silent, when a
fleet check would judge stale poses — as plain functions of the times the node measures.

With the setpoint stream still live (only the supervisor restarted) a recorded mission goes on
exactly; otherwise an executing one comes back PAUSED at the recorded mission time.
"""

from __future__ import annotations

import numpy as np

from .clock import MissionClock
from .line import surveillance
from .reference import FlightPlan
from .snapshot import Phase, Snapshot
from .state import Draft, PlanFrames, SupervisorSettings

RESUME_DELAY = 1.0  # [s] of a healthy stream before resuming after a stream fault


def restore(d: Draft, s: SupervisorSettings, now: float, record: Snapshot, plan: FlightPlan, live: bool) -> str:
    """Take back ``record`` for the same ``plan`` (the machine loads another plan instead)."""
    d.plan, d.frames = plan, PlanFrames.of(plan)
    n = plan.geometry.fleet_size
    fleet = record.fleet
    if fleet is not None and len(fleet.active) == n:
        d.active, d.lost_hold = fleet.active.copy(), fleet.lost_hold.copy()
    else:
        d.active, d.lost_hold = np.ones(n, dtype=bool), np.zeros((n, 3))
    d.hold = record.hold
    d.join = record.join
    d.join_mission_time = record.join_mission_time
    d.transition = record.transition or surveillance(d)
    d.inspection = record.inspection
    d.inspections = record.inspections
    d.phase = record.phase
    d.stop_target = Phase.PAUSED
    d.revision = record.revision
    d.changed = True
    if record.phase in (Phase.EXECUTING, Phase.PAUSING) and live:
        d.clock = record.clock
        d.reason = f"restored after a restart, mission goes on at tau = {d.tau(now):.1f} s"
        return d.reason
    recorded = float(record.clock.tau(record.stamp))
    limit = record.join.duration if record.join is not None else plan.duration
    d.clock = MissionClock.hold(now, recorded, limit)
    if record.phase in (Phase.EXECUTING, Phase.PAUSING):
        d.phase = Phase.PAUSED
        d.reason = (
            f"restored after a restart of the graph: paused at the recorded "
            f"{'join time' if record.join is not None else 'tau'} = {recorded:.1f} s; mission/resume continues"
        )
    else:
        d.reason = f"restored after a restart: {record.phase.name.lower()}"
    return d.reason


def restore_decision(
    record_plan: str, stream_plan: str, silent: float, waited: float, stream_timeout: float, restore_wait: float
) -> bool | None:
    """Whether to restore now with the stream live (True), now with it dead (False), or to wait
    for it (None): the stream of the recorded plan heard within ``stream_timeout`` is live;
    otherwise wait up to ``restore_wait`` for it (it may still be starting)."""
    live = stream_plan == record_plan and silent < stream_timeout
    if live:
        return True
    return False if waited >= restore_wait else None


def watch_stream(
    phase: Phase,
    fault: str,
    silent: float,
    back_since: float | None,
    wall: float,
    timeout: float,
    resume: bool,
    late: bool = False,
) -> tuple[str | None, float | None]:
    """The setpoint-stream watchdog: ("pause", _) when an executing mission's stream has been
    silent for ``timeout``; ("resume", _) once a stream fault's pause has seen the stream healthy
    for RESUME_DELAY (with ``resume``, supervisor.resume_after_fault); else (None, _). The second
    value is the new ``back_since`` (when the stream came back).

    ``late``: this watchdog run itself came late (``watchdog_due`` false): the node was stalled,
    and the stream's messages that arrived meanwhile are still queued behind the timer, so a
    silence is not judged now but at the next run, once they are taken."""
    if late:
        return None, back_since
    if phase is Phase.EXECUTING and silent > timeout:
        return "pause", None
    if fault and phase in (Phase.PAUSED, Phase.PAUSING) and resume:
        if silent > timeout:
            return None, None
        if back_since is None:
            return None, wall
        if wall - back_since >= RESUME_DELAY:
            return "resume", None
    return None, back_since


def fleet_check_due(since_last: float, pose_timeout: float, tick_period: float) -> bool:
    """Whether a fleet check now judges fresh poses: after a stall of the node (or a jump of a
    simulated clock) longer than half the pose timeout or three ticks, the poses that arrived
    meanwhile are still queued behind the timer: judge at the next tick instead."""
    return since_last <= max(0.5 * pose_timeout, 3.0 * tick_period)


def watchdog_due(since_last: float, period: float, timeout: float) -> bool:
    """Whether a periodic watchdog run ``since_last`` seconds after the previous one may judge a
    silence: not after a stall of its own node longer than three periods or half the timeout
    (what it would call silence is the node's own delay, with the messages still queued)."""
    return since_last <= max(3.0 * period, 0.5 * timeout)
