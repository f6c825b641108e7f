"""The actions of the phase machine's table (``machine``): what each accepted event does to the
supervisor's state (a ``Draft``), SPEC sections 5, 8, 9. The table decides which phase may take
which event and which phases it may lead to; these only carry it out (and refuse, with a code,
what the table cannot see: a plan id, a start time, a line that cannot cover L).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import CommandRefused, Refusal
from . import sorties
from .clock import MissionClock
from .line import check_line, deactivate, join_to, late, line_fits, new_line, respread, surveillance
from .ramps import begin_stop, cap, follow_slowdowns, join_clock, ramp, ramp_from_rest
from .reference import FlightPlan
from .snapshot import Phase
from .state import Draft, PlanFrames, SupervisorSettings
from .view import positions


def load_locked(d: Draft, s: SupervisorSettings, now: float, plan: FlightPlan) -> str:
    """A plan while a mission runs: the same plan again (a restarted planner or optimiser
    republishing it) changes nothing; any other is refused, the mission flies on."""
    if plan.plan_id == d.plan.plan_id:
        return f"plan {plan.plan_id[:12]} again: nothing changes, the mission flies on"
    raise CommandRefused(
        f"plan {plan.plan_id[:12]} ignored: mission {d.plan.plan_id[:12]} is {d.phase.name.lower()} "
        "(abort it or let it complete before changing the plan)",
        Refusal.BUSY,
    )


def load(d: Draft, s: SupervisorSettings, now: float, plan: FlightPlan) -> str:
    """Take a new plan (READY); the same plan again changes nothing."""
    d.replanning = False  # a re-fly being planned has arrived (or the planner sent the same plan)
    if d.plan is not None and plan.plan_id == d.plan.plan_id:
        return f"plan {plan.plan_id[:12]} again: nothing changes"
    held = positions(d, s, now)
    n = plan.geometry.fleet_size
    if len(d.active) != n:
        d.active, d.lost_hold = np.ones(n, dtype=bool), np.zeros((n, 3))
        held = None if held is None or len(held) != n else held
    d.plan, d.frames = plan, PlanFrames.of(plan)
    d.schedule, d.split_known = None, False  # the new plan's split comes with it (mission/sorties)
    d.respread_pending = not bool(d.active.all())
    d.waiting_since = None
    d.posed_hold = np.zeros(n, dtype=bool)
    d.phase = Phase.READY
    d.clock = MissionClock.hold(now, 0.0, plan.duration)
    d.hold = held
    d.join = None
    d.join_mission_time = 0.0
    d.transition = surveillance(d)
    d.inspection = None
    d.slowdowns = ()
    d.fault = ""
    d.reason = f"plan {plan.plan_id[:12]} ready: waiting for an ExecuteMission goal"
    d.changed = True
    return d.reason


def _check_plan_id(d: Draft, plan_id: str) -> None:
    if plan_id and plan_id != d.plan.plan_id:
        raise CommandRefused(
            f"plan_id {plan_id[:12]} is not the current plan {d.plan.plan_id[:12]}", Refusal.UNKNOWN_PLAN
        )


def start(
    d: Draft, s: SupervisorSettings, now: float, plan_id: str, start_time: float, goal_attached: bool = False
) -> str:
    """Start the mission at ``start_time``: join the slots (when the fleet is not in them), then
    run tau from rest."""
    _check_plan_id(d, plan_id)
    if d.replanning:
        raise CommandRefused(
            "a re-fly plan is on its way (mission/plan_refly): send the goal for it once it is READY", Refusal.BUSY
        )
    start_time = float(start_time)
    if not (math.isfinite(start_time) and 0.0 <= start_time < d.plan.duration):
        raise CommandRefused(
            f"start_time = {start_time} s is outside the plan [0, {d.plan.duration:.1f}) s", Refusal.BAD_START_TIME
        )
    if not d.split_known:
        raise CommandRefused(
            f"the split of plan {d.plan.plan_id[:12]} into sorties (mission/sorties) has not arrived from the "
            "trajectory optimiser yet",
            Refusal.NO_PLAN,
        )
    if d.schedule is not None:
        sorties.check_energy(d, now, start_time)
    here = positions(d, s, now)
    before = d.active
    back = new_line(d)
    try:
        join = join_to(d, s, here, start_time)
    except CommandRefused:
        d.active = before
        raise
    if d.schedule is not None:
        sorties.begin_sortie(d)
    d.respread_pending = False
    d.waiting_since = None
    d.hold = None
    d.inspection = None
    d.transition = surveillance(d)
    d.fault = ""
    d.phase = Phase.EXECUTING
    if join is not None:
        d.join = join
        d.join_mission_time = start_time
        d.clock = join_clock(now, join.duration, s.clock_lead)
        d.reason = (
            f"joining: {join.duration:.1f} s to the start slots at tau = {start_time:.1f} s "
            f"(layers {join.layers.min():.1f}-{join.layers.max():.1f} m)"
        )
    else:
        d.join = None
        d.clock = ramp_from_rest(d, now, start_time, s.clock_lead)
        d.reason = f"executing from tau = {start_time:.1f} s"
    if back:
        d.reason += f"; UAVs {back} re-admitted"
    d.changed = True
    return d.reason


def take_over(d: Draft, s: SupervisorSettings, now: float, plan_id: str, start_time: float, goal_attached: bool) -> str:
    """A goal for the mission running without one (its goal was lost with a supervisor restart):
    it is attached and the mission goes on as it is (paused: it resumes). start_time 0 or the
    mission time now; refused while another goal is attached."""
    _check_plan_id(d, plan_id)
    if goal_attached:
        raise CommandRefused(f"the mission is {d.phase.name.lower()} under another goal: cancel it first", Refusal.BUSY)
    tau = d.tau(now)
    if float(start_time) not in (0.0, tau):
        raise CommandRefused(
            f"the mission is {d.phase.name.lower()} at tau = {tau:.2f} s: send start_time 0 to take it over there, "
            "or abort it first",
            Refusal.BAD_START_TIME,
        )
    if d.phase is Phase.PAUSED:
        return resume(d, s, now)
    if d.phase is Phase.PAUSING and d.stop_target is Phase.ABORTED:
        raise CommandRefused("the mission is aborting: wait for it to end, then start it again", Refusal.BUSY)
    d.reason = f"goal attached to the mission {d.phase.name.lower()} at tau = {tau:.1f} s"
    d.changed = True
    return d.reason


def pause(d: Draft, s: SupervisorSettings, now: float, reason: str, fault: bool) -> str:
    d.changed = True
    return begin_stop(d, now, reason, Phase.PAUSED, s.clock_lead, reason if fault else "")


def resume(d: Draft, s: SupervisorSettings, now: float) -> str:
    if d.phase is Phase.PAUSING and d.stop_target is Phase.ABORTED:
        raise CommandRefused("the mission is aborting: it cannot be resumed", Refusal.NOT_APPLICABLE)
    if d.phase is Phase.PAUSING and d.stop_target is Phase.RETURNING:
        raise CommandRefused(f"{d.stop_reason}: the fleet returns home to land", Refusal.NOT_APPLICABLE)
    if d.phase is Phase.PAUSED and d.join is None:
        rejoin = _rejoin(d, s, now)  # re-admits the recovered, refuses a line that cannot cover L
        if rejoin:
            return rejoin
    if d.respread_pending:
        check_line(d)  # a line that cannot cover L (a loss paused it) stays paused
    d.clock = ramp(d, now, cap(d.slowdowns, d.tau(now)), s.clock_lead)
    d.phase = Phase.EXECUTING
    d.fault = ""
    d.reason = f"resumed at tau = {d.tau(now):.1f} s"
    d.changed = True
    return d.reason


def _rejoin(d: Draft, s: SupervisorSettings, now: float) -> str:
    """Resume with a changed line (UAVs re-admitted, or a re-spread the pause deferred): a join
    leads every UAV from its setpoint to its slot of the new line at the paused tau, then the
    clock starts from rest. Returns "" when the line is unchanged."""
    here = positions(d, s, now)  # the setpoints now (an inactive UAV at its hold)
    before = d.active
    back = new_line(d)
    if not back and not d.respread_pending and d.hold is None:
        return ""
    tau = d.tau(now)
    try:
        join = join_to(d, s, here, tau)
    except CommandRefused:
        d.active = before
        raise
    dropped = d.inspection
    d.inspection = None
    d.hold = None  # held after a restart without a record: the join leads from the hold to the slots
    d.transition = surveillance(d)
    d.respread_pending = False
    geo = d.plan.geometry
    d.phase = Phase.EXECUTING
    d.fault = ""
    d.waiting_since = None
    count = int(d.active.sum())
    what = f"{count} UAVs at {geo.swath / count:.1f} m each" + (f", UAVs {back} re-admitted" if back else "")
    if dropped is not None:
        what += f"; inspection {dropped.id} ended"
    if join is None:
        d.clock = ramp_from_rest(d, now, tau, s.clock_lead)
        d.reason = f"resumed at tau = {tau:.1f} s with {what}"
    else:
        d.join = join
        d.join_mission_time = tau
        d.clock = join_clock(now, join.duration, s.clock_lead)
        d.reason = f"resuming at tau = {tau:.1f} s: joining for {join.duration:.1f} s, {what}"
    d.changed = True
    return d.reason


def abort(d: Draft, s: SupervisorSettings, now: float, reason: str) -> str:
    """Stop for good: hold where the line stops, or, flying sorties, return home and land."""
    if d.schedule is not None and d.sortie > 0:
        return sorties.abort(d, s, now, reason)
    d.changed = True
    return begin_stop(d, now, reason, Phase.ABORTED, s.clock_lead)


def begin_refly(d: Draft, s: SupervisorSettings, now: float) -> str:
    """mission/plan_refly: from now until its plan arrives (or the planner refuses), no goal
    starts the plan in hand (decided here, where the phase is owned: no window in which a goal
    and a re-fly are both accepted)."""
    if d.replanning:
        raise CommandRefused("a re-fly is already being planned", Refusal.BUSY)
    d.replanning = True
    return f"re-fly asked for in phase {d.phase.name.lower()}"


def end_refly(d: Draft, s: SupervisorSettings, now: float, why: str) -> str:
    """The re-fly will not come (refused, or the planner did not answer): goals may start again."""
    d.replanning = False
    return why


# --- time ------------------------------------------------------------------------------------


def tick(d: Draft, s: SupervisorSettings, now: float) -> list[str]:
    """Advance to ``now``: the end of a join (and the wait for the slots), a re-spread the layout
    was busy for, the end of a stop ramp, the end of the plan, the inspection schedule."""
    events: list[str] = []
    if d.plan is None:
        return events
    if (
        d.join is not None
        and d.phase is Phase.EXECUTING
        and d.waiting_since is None
        and d.clock.tau(now) >= d.join.duration
    ):
        end = min(d.clock.time_of(d.join.duration), now)
        waiting = late(d, s)
        if waiting:
            d.waiting_since = end
            d.clock = MissionClock.hold(end, d.join.duration, d.join.duration)
            d.reason = f"joined: waiting for UAVs {waiting} to reach their slots (fleet.join_timeout)"
            events.append(d.reason)
        else:
            events.append(_start_after_join(d, s, now, "joined"))
    if d.waiting_since is not None and d.phase is Phase.EXECUTING:
        waiting = late(d, s)
        if not waiting:
            events.append(_start_after_join(d, s, now, "all UAVs in their slots"))
        elif now - d.waiting_since >= s.join_timeout:
            for i in waiting:
                events.append(deactivate(d, s, now, i - 1, "not in its slot at the end of the join"))
            if d.phase is Phase.EXECUTING and d.active.any():
                events.append(_start_after_join(d, s, now, f"join timeout: going on without UAVs {waiting}"))
    if d.respread_pending and d.phase in (Phase.EXECUTING, Phase.PAUSING) and d.join is None:
        tau = d.tau(now)
        _, lam_rate = d.transition.lam(tau)
        profile = d.transition.profile
        if lam_rate == 0.0 and (profile.is_step or tau >= profile.end) and line_fits(d):
            events.append(respread(d, s, now))
    if d.phase is Phase.PAUSING and now >= d.clock.ramp_end:
        if d.stop_target is Phase.RETURNING:
            events.append(sorties.after_stop(d, s, now))
        else:
            d.phase = d.stop_target
            d.reason = d.stop_reason
            events.append(f"{d.phase.name.lower()} at tau = {d.tau(now):.1f} s")
    if d.join is None and d.phase is Phase.EXECUTING and d.clock.tau(now) >= d.plan.duration:
        end = d.clock.time_of(d.plan.duration)
        d.clock = MissionClock.hold(min(end, now), d.plan.duration, d.plan.duration)
        if d.schedule is not None and d.sortie > 0:
            events.append(sorties.plan_end(d, s, now))
        else:
            d.phase = Phase.COMPLETE
            d.reason = "the end of the plan was reached"
            events.append("mission complete")
    insp = d.inspection
    if insp is not None and (d.tau(now) >= insp.far_time or d.phase is Phase.COMPLETE):
        # announced ahead, as every change (supervisor.clock_lead): the return starts once this
        # state has reached the stream, never in a past the stream has already flown (the layout
        # held the area's a little longer: the line still tiles)
        begin = d.tau(now + s.clock_lead)
        d.transition = d.transition.toward(begin, 0.0, *s.limits(insp.back_rate, insp.back_accel))
        d.inspection = None
        events.append(
            f"inspection {insp.id} covered at tau = {min(insp.far_time, d.tau(now)):.1f} s: "
            f"back to surveillance from tau = {begin:.1f} s"
        )
    sorties.tick(d, s, now, events)
    slowed = follow_slowdowns(d, now, s.clock_lead)
    if slowed:
        events.append(slowed)
    d.changed = bool(events)
    return events


def _start_after_join(d: Draft, s: SupervisorSettings, now: float, why: str) -> str:
    tau = d.join_mission_time
    d.join = None
    d.waiting_since = None
    d.clock = ramp_from_rest(d, now, tau, s.clock_lead)
    d.reason = f"{why}: executing from tau = {tau:.1f} s"
    return d.reason
