"""After a restart (SPEC section 8): taking back a recorded state, and the supervisor node's
timing rules — when to decide the restore, when the setpoint stream counts as silent, when a
fleet check would judge stale poses — as plain functions of the times the node measures.

With the setpoint stream still live (only the supervisor restarted) a recorded mission goes on
exactly; otherwise an executing one comes back PAUSED at the recorded mission time.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from . import sorties
from .clock import MissionClock
from .line import surveillance
from .ramps import begin_stop
from .reference import FlightPlan
from .snapshot import Phase, Snapshot
from .state import Draft, PlanFrames, SupervisorSettings
from .view import positions

CADENCE_SPAN = 4  # latest stream stamps whose spacing is the stream's period in its clock
RESUME_DELAY = 1.0  # [s] of a healthy stream before resuming after a stream fault
MOVING = (Phase.EXECUTING, Phase.PAUSING, Phase.PAUSED)  # a stream of these phases: a mission under way
CONTINUE_TOLERANCE = 1e-3  # [m] a rebuilt clock reproduces the stream within this, or the line holds


@dataclass(frozen=True)
class LiveSetpoints:
    """Where the fleet is told to be now, as the supervisor hears it after a restart: the last
    formation/offsets (plan, phase, tau, every agent's setpoint and who is in the line), or,
    with no stream, the poses on uav_<i>/pose (``plan_id`` empty, ``phase`` None)."""

    positions: np.ndarray  # (N, 3) map frame [m]
    plan_id: str = ""
    phase: Phase | None = None
    mission_time: float = 0.0
    active: np.ndarray | None = None  # (N,) bool
    stamp: float = math.nan  # node time of the message
    time_rate: float = math.nan  # r at that time

    def usable(self, n: int) -> bool:
        """Whether these are N finite positions (anything else is not a place to hold at)."""
        pos = np.asarray(self.positions, dtype=float)
        return pos.shape == (n, 3) and bool(np.isfinite(pos).all())


def restore(
    d: Draft, s: SupervisorSettings, now: float, record: Snapshot, plan: FlightPlan, live: bool, ahead: float = 0.0
) -> str:
    """Take back ``record`` for the same ``plan`` (the machine loads another plan instead). With
    the stream live the recorded clock goes on exactly; with it dead the mission comes back at
    the recorded clock ``ahead`` seconds past the record (at most now): the graph died at most
    that long after its last write, and the fleet flew the clock until then, so the restored tau
    is never behind the last setpoint (a clock that was stopping stops on its own ramp)."""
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
    d.slowdowns = record.slowdowns
    d.phase = record.phase
    d.stop_target = Phase.PAUSED
    d.revision = record.revision
    d.changed = True
    sorties.restored(d, now, record.sorties)
    if record.phase in (Phase.EXECUTING, Phase.PAUSING, Phase.RETURNING) and live:
        d.clock = record.clock
        if record.phase is Phase.PAUSING and record.sorties is not None and record.sorties.leaving:
            d.stop_target = Phase.RETURNING  # the line stops to go home: the return follows
        what = "the return goes on" if record.phase is Phase.RETURNING else "mission goes on"
        d.reason = f"restored after a restart, {what} at tau = {d.tau(now):.1f} s"
        return d.reason
    recorded = float(record.clock.tau(min(record.stamp + max(ahead, 0.0), max(now, record.stamp))))
    limit = record.join.duration if record.join is not None else plan.duration
    d.clock = MissionClock.hold(now, recorded, limit)
    if record.phase in (Phase.EXECUTING, Phase.PAUSING):
        d.phase = Phase.PAUSED
        d.reason = (
            f"restored after a restart of the graph: paused at the recorded "
            f"{'join time' if record.join is not None else 'tau'} = {recorded:.1f} s; mission/resume continues"
        )
    elif record.phase is Phase.RETURNING:
        d.reason = (
            f"restored after a restart of the graph: the return home holds at join time {recorded:.1f} s; "
            "mission/resume flies it on"
        )
    else:
        d.reason = f"restored after a restart: {record.phase.name.lower()}"
    return d.reason


def _finite(name: str, value, shape: tuple[int, ...] | None = None) -> str | None:
    """Why ``value`` is not finite numbers of ``shape`` (None when it is)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return f"{name} is not an array of numbers of shape {shape}"
    if shape is not None and a.shape != shape:
        return f"{name} has shape {a.shape}, expected {shape}"
    if not np.isfinite(a).all():
        return f"{name} is not finite"
    return None


def record_problem(record: Snapshot, plan: FlightPlan) -> str | None:
    """What makes ``record`` unusable for ``plan`` (None when nothing does): every number
    finite, every array of the fleet's shape, the clock within the plan (or the join) and its
    rates in [0, 1]. A record that fails is not taken back in part: the restart adopts the live
    setpoints instead (``adopt``)."""
    n = plan.geometry.fleet_size
    c = record.clock
    limit = record.join.duration if record.join is not None else plan.duration
    checks = [_finite("the clock", [c.start, c.mission_time, c.rate_from, c.rate_to, c.ramp], (5,))]
    if record.hold is not None:
        checks.append(_finite("the hold", record.hold, (n, 3)))
    if record.join is not None:
        j = record.join
        k = len(j.durations) - 3
        checks += [_finite("the join's start", j.start, (n, 3)), _finite("the join's goal", j.goal, (n, 3))]
        checks += [_finite("the join's layers", j.layers, (n,)), _finite("the join's durations", j.durations)]
        checks += [_finite("the join's corners", j.corners, (max(k, 0), n, 2)) if k >= 0 else "the join has no legs"]
        if k >= 0 and (np.asarray(j.durations) < 0.0).any():
            checks.append("the join's durations are negative")
    if record.transition is not None:
        tr, pr = record.transition, record.transition.profile
        checks += [_finite("the layout's lengths", [tr.lengths_from, tr.lengths_to], (2, n))]
        checks += [_finite("the layout's profile", [pr.start, pr.value, pr.rate, pr.target])]
        if np.asarray(tr.assigned).shape != (n,):
            checks.append(f"the layout's assignment is not {n} flags")
    if record.fleet is not None:
        if np.asarray(record.fleet.active).shape != (n,):
            checks.append(f"the fleet's line is not {n} flags")
        checks.append(_finite("the lost UAVs' holds", record.fleet.lost_hold, (n, 3)))
    if record.inspection is not None:
        i = record.inspection
        checks += [_finite("the inspection's layout", i.layout.targets, (n,)), _finite("its centre", i.center, (2,))]
        checks += [_finite("its times", [i.length, i.offset, i.near_time, i.far_time])]
    problem = next((c for c in checks if c), None)
    if problem is not None:
        return problem
    if not all(0.0 <= r <= 1.0 for r in (c.rate_from, c.rate_to)):
        return f"the clock's rates {c.rate_from}, {c.rate_to} are outside [0, 1]"
    tau = float(c.tau(record.stamp)) if math.isfinite(record.stamp) else math.nan
    raw = c.mission_time
    if not (math.isfinite(tau) and 0.0 <= raw <= limit + 1e-6):
        return f"the recorded tau = {raw} s is outside [0, {limit:.1f}] s"
    return None


def adopt(d: Draft, s: SupervisorSettings, now: float, plan: FlightPlan, live: LiveSetpoints, why: str) -> str:
    """A restart without a usable state file (``why``) while the fleet is told where to be
    (``live``): the first setpoints continue it, never a jump. A mission of that plan under way
    whose stream a clock rebuilt from its tau and rate reproduces (the whole line in surveillance)
    goes on from it and stops (PAUSING, then PAUSED; mission/resume continues); any other mission
    of that plan comes back PAUSED at the stream's tau with every agent held at its live setpoint
    (mission/resume joins the line from there to its slots at that tau, then runs the clock);
    anything else READY, held there (a goal joins from there)."""
    n = plan.geometry.fleet_size
    d.plan, d.frames = plan, PlanFrames.of(plan)
    d.active, d.lost_hold = np.ones(n, dtype=bool), np.zeros((n, 3))
    d.join, d.join_mission_time, d.inspection = None, 0.0, None
    d.transition = surveillance(d)
    d.fault, d.waiting_since = "", None
    d.posed_hold = np.zeros(n, dtype=bool)
    d.changed = True
    source = "the setpoint stream" if live.phase is not None else "the UAVs' poses"
    tau = float(live.mission_time)
    in_plan = live.plan_id == plan.plan_id and math.isfinite(tau) and 0.0 <= tau <= plan.duration
    if in_plan and live.phase in (Phase.RETURNING, Phase.LANDED):
        return _adopt_home(d, now, plan, live, why)
    ours = in_plan and live.phase in MOVING
    if ours and _continues(d, s, live):
        return begin_stop(
            d,
            now,
            f"restarted without a usable state file ({why}): the line went on from the setpoint stream at tau = "
            f"{tau:.1f} s and stops; mission/resume continues",
            Phase.PAUSED,
            s.clock_lead,
        )
    d.hold = np.asarray(live.positions, dtype=float).copy()
    if ours:
        d.phase = Phase.PAUSED
        d.stop_target = Phase.PAUSED
        d.clock = MissionClock.hold(now, tau, plan.duration)
        d.reason = (
            f"restarted without a usable state file ({why}): paused where {source} held the fleet at "
            f"tau = {tau:.1f} s; mission/resume joins the line there and continues"
        )
        return d.reason
    d.phase = Phase.READY
    d.clock = MissionClock.hold(now, 0.0, plan.duration)
    d.reason = (
        f"restarted without a usable state file ({why}): plan {plan.plan_id[:12]} ready, every UAV held where "
        f"{source} had it; an ExecuteMission goal joins from there"
    )
    return d.reason


def _adopt_home(d: Draft, now: float, plan: FlightPlan, live: LiveSetpoints, why: str) -> str:
    """The stream of a fleet flying home (RETURNING) or on the ground between sorties (LANDED):
    held where it is, at the mission time reached (the stream's tau then). The split
    (``sorties.attach``) says which sortie that was and plans the return again from the hold;
    the energy of that sortie is counted from here (the record that had it is lost)."""
    tau = float(live.mission_time)
    d.hold = np.asarray(live.positions, dtype=float).copy()
    d.clock = MissionClock.hold(now, tau, plan.duration)
    d.phase, d.stop_target, d.landing_phase = live.phase, Phase.PAUSED, Phase.LANDED
    d.tau_reached = d.join_mission_time = tau
    d.sortie = 0  # not known until the split is in
    d.metered, d.batteries = None, None
    d.landed_since = now if live.phase is Phase.LANDED else None
    head = f"restarted without a usable state file ({why}) at tau = {tau:.1f} s reached"
    if live.phase is Phase.LANDED:
        d.reason = f"{head}: on the ground between sorties where the setpoint stream held the fleet"
    else:
        d.reason = (
            f"{head}: the fleet was flying home; held where the setpoint stream had it until the split "
            "(mission/sorties) is in, then it returns and lands"
        )
    return d.reason


def _continues(d: Draft, s: SupervisorSettings, live: LiveSetpoints) -> bool:
    """Whether the stream is the whole line in surveillance at a steady rate, so that a clock
    rebuilt from its tau and rate gives its setpoints (within CONTINUE_TOLERANCE): then the line
    goes on from it and stops, instead of holding where one message said (which the stream,
    still running, has left by the time the hold reaches it). Sets that clock on ``d``."""
    r, t0 = float(live.time_rate), float(live.stamp)
    if not (math.isfinite(t0) and 0.0 <= r <= 1.0):
        return False
    if live.active is not None and not np.asarray(live.active, dtype=bool).all():
        return False
    d.clock = MissionClock(t0, float(live.mission_time), r, r, 0.0, d.plan.duration)
    d.phase, d.hold = Phase.EXECUTING, None
    here = positions(d, s, t0)
    if here is not None and float(np.abs(here - live.positions).max()) <= CONTINUE_TOLERANCE:
        return True
    d.phase = Phase.IDLE  # not reproduced: the caller holds instead
    return False


def adopt_decision(live: LiveSetpoints | None, plan_id: str, n: int, waited: bool, heard: bool) -> str:
    """What a restart without a usable record does now, from what the node has heard: "wait"
    (no live stream yet, or mission/state not yet matched to its readers, within
    mission.restore_wait), "adopt" (``adopt``: a live stream of anything but this plan READY),
    "load" (READY as a fresh start: no stream, the stream of this plan still READY), or
    "unusable" (a stream that is not N finite positions: loaded READY, with an error)."""
    if live is None:
        return "load" if waited else "wait"
    if not waited and not heard:
        return "wait"  # the hold would reach the stream only after discovery, the fleet moved on meanwhile
    if live.plan_id == plan_id and live.phase in (Phase.IDLE, Phase.READY):
        return "load"
    return "adopt" if live.usable(n) else "unusable"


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


def stream_heard_at(clock: float, stamp: float) -> float:
    """Where on the node's clock the setpoint stream was last heard, a message of it arriving
    at ``clock`` stamped ``stamp``: the later of the two. On simulated time the stream's message
    stamped T and the /clock message that moves this node to T come on two topics, in either
    order: counted from the node's clock alone (T minus one step), a lock-step clock standing
    at its next step (T plus one) while the stream's node is stopped read as two steps past the
    stream, one past its period, and as a silence of exactly the timeout at a step of 1 s (a
    pause seen under load)."""
    return max(clock, stamp)


def stream_silence(wall_silent: float, clock_silent: float | None, cadence: float) -> float:
    """How long the setpoint stream has been silent, as the watchdog judges it (seconds).

    On real time (``clock_silent`` None) it is the steady time since the stream's last message.
    On simulated time the vehicles live in the simulated clock, so the silence is also bounded by
    how far that clock ran past the stream's own period in it (``cadence``, the spacing of its
    latest stamps: 1 / formation.rate, or one clock step when the clock steps coarser): a clock
    that stands still (a lock-step simulator waiting for the stream) makes no silence, since
    nothing simulated moves, and a jump of one clock step is none either. The steady bound stays:
    a fast clock with the stream's messages still queued behind this node does not fake one."""
    if clock_silent is None:
        return wall_silent
    return min(wall_silent, max(0.0, clock_silent - cadence))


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
    """The setpoint-stream watchdog: ("pause", _) when an executing mission's stream, or a
    return home's, has been silent for ``timeout``; ("resume", _) once a stream fault's pause has seen the stream healthy
    for RESUME_DELAY (with ``resume``, supervisor.resume_after_fault); else (None, _). The second
    value is the new ``back_since`` (when the stream came back).

    ``late``: this watchdog run itself came late (``watchdog_due`` false): the node was stalled,
    and the stream's messages that arrived meanwhile are still queued behind the timer, so a
    silence is not judged now but at the next run, once they are taken."""
    if late:
        return None, back_since
    if silent > timeout and (phase is Phase.EXECUTING or (phase is Phase.RETURNING and not fault)):
        return "pause", None  # in RETURNING the return's clock holds (``sorties.hold_return``)
    if fault and phase in (Phase.PAUSED, Phase.PAUSING, Phase.RETURNING) and resume:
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


def stream_cadence(stamps: list[float]) -> float:
    """The setpoint stream's period in its own clock: the widest spacing of its latest
    ``CADENCE_SPAN`` distinct stamps (0 with fewer than two). The ticks the stream adds on a
    change of mission/state carry the clock time of the step they fall in (a lock-step clock
    stands between its steps): counted, a burst of them made the period 0, and the next step
    of the clock alone read as a silence (seen under load while the stream's node was stopped)."""
    distinct: list[float] = []
    for stamp in reversed(list(stamps)):
        if not distinct or stamp < distinct[-1]:
            distinct.append(stamp)
            if len(distinct) == CADENCE_SPAN:
                break
    return max((a - b for a, b in itertools.pairwise(distinct)), default=0.0)
