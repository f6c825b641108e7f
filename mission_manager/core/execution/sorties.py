"""Flying a mission in sorties (SPEC section 12): the phase machine's actions for the end of a
sortie, the return home, the landing, the wait on the ground and the next take-off, and the
energy every UAV has used and has left.

In: the split the trajectory optimiser owns (its mission/sorties document, read once into a
``SortieSchedule``: the planned sortie ends, the landing spots, the energy model and, per
sortie, every UAV's energy to join at and to finish from each grid time), the battery reports.
Out: the phases RETURNING (a join to 1 m above the spots, then the last metre) and LANDED
(held on the spots), and the ``SortieStatus`` mission/state carries.

The line leaves at a seam the way it pauses: the clock decelerates (announced ahead, the stop
ending at the seam's mission time) and the return starts from rest, so the setpoints stay
continuous. The next sortie takes off from the spots and joins the line where the last one
stopped, so the seams leave no gap whatever the exact stop. An early return (a battery that no
longer covers the rest of the sortie, the way home and the reserve) ends the sortie at the
mission time reached; the next one flies on from there to the planned end: one sortie more.
"""

from __future__ import annotations

import numpy as np

from ...errors import CommandRefused, Refusal
from ..formation.join import NoRoute, plan_join
from ..mission.energy import AIRBORNE
from .clock import MissionClock, plan_ramp
from .line import join_speed, join_to, new_line, surveillance
from .ramps import begin_stop, join_clock, ramp, ramp_from_rest
from .schedule import EPS_TAU, LAST_METRE, LAST_METRE_TIME, BatteryReports, SortieSchedule, last_metre
from .snapshot import Phase, SortieStatus
from .state import Draft, SupervisorSettings
from .view import batteries_now, positions

# --- energy -----------------------------------------------------------------------------------


def meter(d: Draft, s: SupervisorSettings, now: float, positions: np.ndarray, reports: np.ndarray) -> list[str]:
    """Integrate the model over every agent's setpoints since the last call (the velocity of
    the chord, while airborne at either end) and take the battery reports that came since (J
    left; NaN where none came)."""
    sch = d.schedule
    if sch is None or positions is None:
        return []
    n = len(sch.spots)
    if len(d.energy_used) != n:
        d.energy_used = np.zeros(n)
    last = d.metered
    d.metered = (now, np.asarray(positions, dtype=float).copy())
    if last is not None and now > last[0]:
        dt = now - last[0]
        v = (d.metered[1] - last[1]) / dt
        ground = sch.spots[:, 2]
        up = (last[1][:, 2] - ground > AIRBORNE) | (d.metered[1][:, 2] - ground > AIRBORNE)
        d.energy_used = d.energy_used + np.where(up, sch.model.power(v) * dt, 0.0)
    if d.batteries is None or len(d.batteries.left) != n:
        d.batteries = BatteryReports.none(n)
    if len(reports) == n:
        d.batteries = d.batteries.taken(np.asarray(reports, dtype=float), d.energy_used, now)
    return []


def short(d: Draft, now: float, tau: float, joining: bool) -> list[int]:
    """1-based ids of the active UAVs whose energy left does not cover what they need from
    ``tau`` (the take-off and join first when ``joining``) with the reserve."""
    sch = d.schedule
    _, left, ratio, _ = batteries_now(d, now)
    # at the pack's own drain: one that drains faster than the model needs that much more
    need = (sch.need_at(tau) + (sch.enter_at(tau) if joining else 0.0)) * ratio + sch.reserve
    return [int(i) + 1 for i in np.flatnonzero(d.active & (left < need))]


# --- the machine's actions --------------------------------------------------------------------


def begin_return(d: Draft, s: SupervisorSettings, now: float, why: str, then: Phase) -> str:
    """From rest: every agent from its setpoint to 1 m above its spot on its altitude layer
    (RETURNING), then the last metre; ``then`` is what the landing ends in."""
    sch = d.schedule
    here = positions(d, s, now)
    d.tau_reached = d.tau(now)
    d.landing_phase = then
    above = sch.spots + np.array([0.0, 0.0, LAST_METRE])
    geo = d.plan.geometry
    try:
        join = plan_join(
            here,
            above,
            geo.motion_envelope,
            join_speed(d.plan),
            s.join_layer_spacing,
            d.frames.join_router,
            cruise=True,
            ground=geo.terrain,
        )
    except NoRoute:  # a UAV inside a hole's margin: straight home on its layer (flying home comes first)
        join = plan_join(
            here,
            above,
            geo.motion_envelope,
            join_speed(d.plan),
            s.join_layer_spacing,
            None,
            cruise=True,
            ground=geo.terrain,
        )
        why += " (straight home: no path round the no-fly holes)"
    d.phase = Phase.RETURNING
    d.hold = None
    # a return planned from rest holds nothing: a stream fault before it (a fault pause, an
    # adopted hold) is not the return's to resume; a stream still silent holds it anew
    d.fault = ""
    if d.inspection is not None:  # the next sortie's line starts in surveillance: ask again then
        why += f"; inspection {d.inspection.id} ends with the sortie"
        d.inspection = None
    d.transition = surveillance(d)  # the next sortie's line starts in surveillance
    if join is None:
        return _touch_down(d, s, now, why)
    d.join = join
    d.join_mission_time = d.tau_reached
    d.clock = join_clock(now, join.duration, s.clock_lead)
    d.reason = f"{why}: returning home, {join.duration:.0f} s to above the spots, then landing"
    d.changed = True
    return d.reason


def _land(d: Draft, s: SupervisorSettings, now: float) -> str:
    """Above the spots: the last metre, straight down at no more than 0.5 m/s."""
    d.join = last_metre(d.schedule.spots)
    d.clock = join_clock(now, d.join.duration, 0.0)
    d.reason = f"landing: the last metre in {LAST_METRE_TIME:.2f} s"
    d.changed = True
    return d.reason


def _touch_down(d: Draft, s: SupervisorSettings, now: float, why: str = "") -> str:
    sch = d.schedule
    d.join = None
    d.hold = sch.spots.copy()
    d.clock = MissionClock.hold(now, d.tau_reached, d.plan.duration)
    d.join_mission_time = d.tau_reached
    d.phase = d.landing_phase
    d.landed_since = now
    d.changed = True
    if d.phase is Phase.LANDED:
        left = sch.left_after(d.tau_reached)
        d.reason = (
            f"landed after sortie {d.sortie} at tau = {d.tau_reached:.1f} s: {left} sortie(s) to go; swap the "
            "batteries, then mission/resume" + (" (or wait for mission.auto_swap)" if s.auto_swap else "")
        )
    elif d.phase is Phase.COMPLETE:
        d.reason = f"the end of the plan was reached; landed after sortie {d.sortie}"
    else:
        d.reason = d.stop_reason or "aborted: landed"
    return (why + ": " if why else "") + d.reason


def check_energy(d: Draft, now: float, tau: float) -> None:
    """Refuse (BATTERY_LOW) a take-off to join the line at ``tau`` while a battery does not
    cover the join, the sortie from there, the way home and the reserve."""
    low = short(d, now, tau, joining=True)
    if low:
        raise CommandRefused(
            f"sortie {d.sortie + 1} cannot take off: UAVs {low} lack the energy to fly it from tau = {tau:.1f} s "
            "and land with the reserve (swap their batteries)",
            Refusal.BATTERY_LOW,
        )


def begin_sortie(d: Draft) -> None:
    """The bookkeeping of a take-off: the next sortie, a fresh battery's count."""
    d.sortie += 1
    d.energy_used = np.zeros(len(d.schedule.spots))
    d.metered = None
    d.batteries = None  # a fresh pack: its reports and its drain start afresh
    d.landed_since = None
    d.landing_phase = Phase.LANDED


def take_off(d: Draft, s: SupervisorSettings, now: float, why: str = "resumed") -> str:
    """LANDED -> EXECUTING: the next sortie takes off and joins the line where the last one
    stopped; refused (BATTERY_LOW) while a battery does not cover it with the reserve."""
    if d.schedule is None:  # restored LANDED before the split has come again with the plan
        raise CommandRefused(
            "the split of the plan into sorties (mission/sorties) has not arrived yet", Refusal.NO_PLAN
        )
    tau = d.tau_reached
    # a fresh battery is assumed (the swap mission/resume and mission.auto_swap stand for); a
    # battery report, where one is fresh, says otherwise
    d.energy_used = np.zeros(len(d.schedule.spots))
    if d.batteries is not None:  # a report since the landing is the pack the UAV takes off with
        b = d.batteries
        d.batteries = BatteryReports(b.left, np.zeros_like(b.used_then), b.time)
    check_energy(d, now, tau)
    here = positions(d, s, now)
    before = d.active
    back = new_line(d)  # the UAVs recovered meanwhile fly again
    try:
        join = join_to(d, s, here, tau)
    except CommandRefused:
        d.active = before
        raise
    begin_sortie(d)
    d.transition = surveillance(d)
    d.respread_pending = False
    d.hold = None
    d.phase = Phase.EXECUTING
    d.fault = ""
    d.stop_target = Phase.PAUSED
    d.join_mission_time = tau
    if join is None:
        d.clock = ramp_from_rest(d, now, tau, s.clock_lead)
    else:
        d.join = join
        d.clock = join_clock(now, join.duration, s.clock_lead)
    d.reason = f"{why}: sortie {d.sortie} takes off to fly tau = {tau:.1f}-{d.schedule.end_after(tau):.1f} s"
    if back:
        d.reason += f"; UAVs {back} re-admitted"
    d.changed = True
    return d.reason


def hold_return(d: Draft, s: SupervisorSettings, now: float, reason: str, fault: bool) -> str:
    """A pause in RETURNING: refused to the operator (the fleet waits on the ground); for a
    setpoint stream gone silent (``fault``) the return's clock ramps to rest, so the stream's
    successor starts where the UAVs were last told to be, whatever the silence lasts, instead of
    where the return would have flown meanwhile (mission/resume, or supervisor.resume_after_fault
    once the stream is back, flies it on: ``resume_return``)."""
    if not fault:
        raise CommandRefused(
            "the fleet is flying home to land (returning): it waits on the ground, LANDED", Refusal.NOT_APPLICABLE
        )
    d.fault = reason
    d.changed = True
    if d.join is not None and (d.clock.rate(now) > 0.0 or d.clock.rate_to > 0.0):
        d.clock = ramp(d, now, 0.0, s.clock_lead)
    d.reason = f"{reason}: the return home holds until the stream is back"
    return d.reason


def resume_return(d: Draft, s: SupervisorSettings, now: float) -> str:
    """mission/resume in RETURNING held (after a restart of the graph, or a silent stream): the
    return goes on."""
    if d.join is None:  # adopted on the way home: the return is planned when the split is in
        raise CommandRefused(
            "the return home is planned again once the split (mission/sorties) has arrived", Refusal.NO_PLAN
        )
    if d.clock.rate(now) > 0.0 or d.clock.rate_to > 0.0:
        raise CommandRefused("the fleet is already returning home", Refusal.NOT_APPLICABLE)
    d.clock = ramp(d, now, 1.0, s.clock_lead)
    d.fault = ""
    d.reason = f"the return goes on at join time {d.clock.tau(now):.1f} s"
    d.changed = True
    return d.reason


def abort(d: Draft, s: SupervisorSettings, now: float, reason: str) -> str:
    """An abort with a home to go to: stop (when moving), return and land, then ABORTED."""
    d.changed = True
    if d.phase is Phase.LANDED:
        d.phase = Phase.ABORTED
        d.reason = f"{reason}: on the ground after sortie {d.sortie}"
        return d.reason
    if d.phase is Phase.RETURNING:
        d.landing_phase = Phase.ABORTED
        d.stop_reason = reason
        d.reason = f"{reason}: already returning home, lands, then ends"
        return d.reason
    if d.phase is Phase.PAUSED or not (d.clock.rate(now) > 0.0 or d.clock.rate_to > 0.0):
        d.stop_reason = reason
        return begin_return(d, s, now, reason, Phase.ABORTED)
    d.landing_phase = Phase.ABORTED
    return begin_stop(d, now, reason, Phase.RETURNING, s.clock_lead)


# --- time -------------------------------------------------------------------------------------


def stop_ahead(d: Draft, s: SupervisorSettings, now: float, end: float) -> MissionClock | None:
    """The clock that brings the line to rest at mission time ``end`` (the sortie's seam),
    once it is time to announce it (within two clock leads of the ramp's start); None before."""
    plan = d.plan
    clock = d.clock
    if clock.rate_slope(now) != 0.0 or clock.rate(now) <= 0.0:
        return None  # mid-ramp (the take-off's ramp up): decided once the rate is steady
    rate = float(clock.rate(now))
    derivatives = plan.leader_derivatives()
    begin = end
    for _ in range(3):  # the stop ending at ``end`` starts r D / 2 of mission time before it
        _, duration, _ = plan_ramp(derivatives, begin, rate, 0.0, plan.acceleration_limit, plan.duration, False)
        begin = max(end - rate * duration / 2.0, 0.0)
    start = clock.time_of(begin)
    if start - now > 2.0 * s.clock_lead:
        return None
    start = max(start, now + s.clock_lead)
    return clock.ramped(start, 0.0, duration)


def tick(d: Draft, s: SupervisorSettings, now: float, events: list[str]) -> None:
    """The sortie's share of a tick: the seam's stop, the early return, the return's legs, the
    landing and the automatic swap."""
    sch = d.schedule
    if sch is None or d.plan is None:
        return
    if d.phase is Phase.EXECUTING and d.join is None:
        tau = d.tau(now)
        end = sch.end_after(tau)
        low = short(d, now, tau, joining=False)
        if low:
            events.append(_early(d, s, now, tau, low))
        elif end < d.plan.duration - EPS_TAU and d.clock.rate_to > 0.0:
            clock = stop_ahead(d, s, now, end)
            if clock is not None:
                d.clock = clock
                d.phase = Phase.PAUSING
                d.stop_target = Phase.RETURNING
                d.landing_phase = Phase.LANDED
                d.stop_reason = f"sortie {d.sortie} ends at tau = {end:.1f} s"
                d.reason = f"{d.stop_reason}: decelerating for {clock.ramp_end - now:.1f} s"
                events.append(d.reason)
    elif d.phase is Phase.PAUSED and d.join is None:
        low = short(d, now, d.tau(now), joining=False)
        if low:
            events.append(_early(d, s, now, d.tau(now), low))
    elif d.phase is Phase.RETURNING and d.join is not None and d.clock.tau(now) >= d.join.duration:
        if np.allclose(d.join.goal, sch.spots):
            events.append(_touch_down(d, s, now))
        else:
            events.append(_land(d, s, now))
    elif d.phase is Phase.LANDED and s.auto_swap and d.landed_since is not None:
        if now - d.landed_since >= sch.model.swap_time:
            try:
                events.append(take_off(d, s, now, "mission.auto_swap"))
            except CommandRefused as exc:
                if d.reason != str(exc):
                    d.reason = str(exc)
                    d.changed = True
                    events.append(d.reason)


def _early(d: Draft, s: SupervisorSettings, now: float, tau: float, low: list[int]) -> str:
    why = (
        f"early return at tau = {tau:.1f} s: UAVs {low} have no more energy than the rest of sortie {d.sortie}, "
        "the way home and the reserve need"
    )
    if d.phase is Phase.PAUSED:
        return begin_return(d, s, now, why, Phase.LANDED)
    d.landing_phase = Phase.LANDED
    return begin_stop(d, now, why, Phase.RETURNING, s.clock_lead)


def after_stop(d: Draft, s: SupervisorSettings, now: float) -> str:
    """PAUSING has come to rest with RETURNING as its target: the return starts."""
    return begin_return(d, s, now, d.stop_reason or "the line has stopped", d.landing_phase)


def plan_end(d: Draft, s: SupervisorSettings, now: float) -> str:
    """The end of the plan with a home: the fleet returns and lands (then COMPLETE)."""
    return begin_return(d, s, now, "the end of the plan was reached", Phase.COMPLETE)


def restored(d: Draft, now: float, sortie: SortieStatus | None) -> None:
    """Take back a record's sortie bookkeeping (the schedule arrives with mission/sorties)."""
    if sortie is None:
        return
    d.sortie = int(sortie.sortie)
    d.landing_phase = sortie.landing_phase
    d.energy_used = np.asarray(sortie.used, dtype=float).copy()
    d.metered = None
    d.landed_since = now if d.phase is Phase.LANDED else None
    d.tau_reached = d.join_mission_time


def _adopted_home(d: Draft, s: SupervisorSettings, now: float, schedule: SortieSchedule | None) -> str:
    """The split for a fleet adopted flying home or on the ground (``restore.adopt``): the
    sortie is the planned one that reached the mission time reached; a held return flies home
    from the hold and lands."""
    if schedule is None:
        d.reason = "the split says one flight (an unlimited battery), the stream said sorties: held; abort to end"
        d.changed = True
        return d.reason
    d.sortie = schedule.reached_in(d.tau_reached)
    d.changed = True
    if d.phase is Phase.RETURNING and d.join is None:
        return begin_return(d, s, now, f"sortie {d.sortie} (adopted on the way home)", d.landing_phase)
    d.reason = (
        f"on the ground after sortie {d.sortie} at tau = {d.tau_reached:.1f} s (adopted): swap the batteries, then "
        "mission/resume" + (" (or wait for mission.auto_swap)" if s.auto_swap else "")
    )
    return d.reason


def attach(d: Draft, s: SupervisorSettings, now: float, schedule: SortieSchedule | None, plan_id: str) -> str:
    """The split of plan ``plan_id`` arrived (None: an unlimited battery); a fresh READY then
    waits on the spots."""
    if d.plan is None or plan_id != d.plan.plan_id:
        return f"sorties of plan {plan_id[:12]} kept for when it arrives"
    d.schedule = schedule
    d.split_known = True
    if d.phase in (Phase.RETURNING, Phase.LANDED) and d.sortie == 0:
        return _adopted_home(d, s, now, schedule)
    if schedule is not None and d.phase is Phase.READY and d.hold is None:
        # a fresh READY (held at the plan's first slots) waits on the spots instead; a hold of
        # its own (the UAVs' reported poses, an adopted stream, the last landing) stays: the
        # take-off starts from it, and a held setpoint never jumps
        d.hold = schedule.spots.copy()
        d.changed = True
    return (
        "one flight (unlimited battery)" if schedule is None else f"{len(schedule.ends)} sortie(s) planned"
    ) + f" for plan {plan_id[:12]}"
