"""The fleet's line (SPEC section 9): who shares the swath, re-forming after a loss, re-admission,
joins to the slots, and the pace of a layout change.

A UAV newly LOST leaves the line (its setpoint holds, the others re-spread over L through a
tiling transition, or the mission pauses when they cannot cover it); a recovered one rejoins
only through the join of the next start or resume; after a join, tau starts when every active
UAV reports in its slot (or the late ones are declared lost after ``join_timeout``).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import AboveMaxAltitude, AboveMaxGsd, BelowMinAltitude, CommandRefused, Refusal
from ..coverage.route import NoRoute
from ..formation.join import Join, plan_join
from ..formation.law import Layout, across_axis, surveillance_layout
from ..formation.progress import formation_yaw
from ..formation.transition import LayoutTransition, Pace, Profile, pace
from ..mission.geometry import MissionGeometry
from .health import FleetHealth, Health
from .ramps import begin_stop
from .reference import FlightPlan, join_breaches, surveillance_slots
from .snapshot import Phase
from .state import Draft, SupervisorSettings
from .view import positions


def targets(d: Draft) -> np.ndarray:
    """Surveillance lengths over the active UAVs: L / (number active) each, 0 elsewhere."""
    geo = d.plan.geometry
    return surveillance_layout(geo.fleet_size, geo.swath, 0, d.active).targets


def surveillance(d: Draft, side: int = 0) -> LayoutTransition:
    return LayoutTransition.steady(targets(d), side)


def check_line(d: Draft) -> None:
    """CommandRefused (NO_FLEET) when the active UAVs cannot cover L within the envelope."""
    geo = d.plan.geometry
    count = int(d.active.sum())
    if count == 0:
        raise CommandRefused("no UAV is active: every one is lost", Refusal.NO_FLEET)
    try:
        geo.envelope.check_layout(targets(d), geo.line, f"covering L with {count} UAVs", d.active)
    except (AboveMaxAltitude, BelowMinAltitude, AboveMaxGsd) as exc:
        raise CommandRefused(str(exc), Refusal.NO_FLEET) from exc


def line_fits(d: Draft) -> bool:
    try:
        check_line(d)
    except CommandRefused:
        return False
    return True


def readmit(d: Draft) -> list[int]:
    """Inactive UAVs whose health is OK again rejoin the line (re-admission rule, SPEC 9):
    only here, when a join is about to lead them to their slots (start or resume)."""
    h = d.health
    if h is None or not h.closed_loop or len(h.health) != len(d.active):
        return []
    back = ~d.active & (h.health == Health.OK)
    d.active = d.active | back
    return [int(i) + 1 for i in np.flatnonzero(back)]


def new_line(d: Draft) -> list[int]:
    """Re-admit the recovered UAVs and check that the line covers L; when it cannot, nothing
    changes (CommandRefused, NO_FLEET). Returns the ids re-admitted."""
    before = d.active
    back = readmit(d)
    try:
        check_line(d)
    except CommandRefused:
        d.active = before
        raise
    return back


def join_speed(plan: FlightPlan) -> float:
    """[m/s] the speed every join flies at most: the cruise speed, and no faster than the plan's
    continuity bound v_i of any agent (agent_max_speeds), since a join is part of the setpoint
    stream that bound promises to downstream controllers; a long level leg cruises at it."""
    return min(plan.cruise_speed, float(np.min(plan.agent_max_speeds)))


def join_to(d: Draft, s: SupervisorSettings, here: np.ndarray, tau: float) -> Join | None:
    """The join from ``here`` to the surveillance slots of the active UAVs at tau (an inactive UAV
    stays where it holds); CommandRefused (NO_FLY) when a UAV has no clear path."""
    slots = surveillance_slots(d.plan, tau, d.active)
    slots[~d.active] = here[~d.active]
    geo = d.plan.geometry
    try:
        join = plan_join(
            here,
            slots,
            geo.motion_envelope,
            join_speed(d.plan),
            s.join_layer_spacing,
            d.frames.join_router,
            cruise=True,
            ground=geo.terrain,
        )
    except NoRoute as exc:
        raise CommandRefused(
            f"{exc} (area.hole_margin = {geo.hole_margin:g} m): fly it clear of the hole first", Refusal.NO_FLY
        ) from None
    if join is not None:
        for agent, dist in join_breaches(geo, join.level_paths()):  # the router's promise, checked
            raise CommandRefused(
                f"the join of UAV {agent} to its slot passes {dist:.1f} m from a no-fly hole (area.hole_margin = "
                f"{geo.hole_margin:g} m)",
                Refusal.NO_FLY,
            )
    return join


def late(d: Draft, s: SupervisorSettings) -> list[int]:
    """1-based ids of the active UAVs not (known to be) within slot_tolerance of their join
    goal; none in open loop (the clock then starts on time, as it always did)."""
    h, poses = d.health, d.poses
    if h is None or not h.closed_loop or poses is None or d.join is None:
        return []
    dist = np.linalg.norm(poses - d.join.goal, axis=1)
    bad = d.active & ((h.health == Health.LOST) | ~(dist <= s.slot_tolerance))
    return [int(i) + 1 for i in np.flatnonzero(bad)]


def observe(d: Draft, s: SupervisorSettings, now: float, health: FleetHealth, poses: np.ndarray) -> list[str]:
    """Take the fleet's health and last reported camera centres (N, 3; NaN where none): the
    READY hold moves to where the fleet is when the loop first closes, a UAV newly LOST leaves
    the line (re-spread, or a pause when the rest cannot cover L)."""
    events: list[str] = []
    d.health, d.poses = health, np.asarray(poses, dtype=float)
    if d.plan is None or len(health.health) != len(d.active):
        return events
    known = np.isfinite(d.poses).all(axis=1)
    if len(d.posed_hold) != len(known):
        d.posed_hold = np.zeros(len(known), dtype=bool)
    fresh = known & ~d.posed_hold
    if health.closed_loop and d.phase is Phase.READY and fresh.any():
        # A UAV not near its held setpoint (on the ground, say) is held where it is, once per
        # plan: the goal's join then starts from the vehicles, and nothing moves before it.
        hold = positions(d, s, now).copy()
        away = fresh & ~(np.linalg.norm(d.poses - hold, axis=1) <= s.slot_tolerance)
        d.posed_hold = d.posed_hold | known
        if away.any():
            hold[away] = d.poses[away]
            d.hold = hold
            events.append(f"loop closed: holding where UAVs {[int(i) + 1 for i in np.flatnonzero(away)]} report")
    for i in np.flatnonzero((health.health == Health.LOST) & d.active):
        events.append(deactivate(d, s, now, int(i), health.reasons[int(i)]))
    d.changed = bool(events)  # the line changed; health alone changes no setpoint: no revision
    return events


def deactivate(d: Draft, s: SupervisorSettings, now: float, agent: int, why: str) -> str:
    """UAV ``agent`` (0-based) leaves the line: its setpoint holds where it is now, and the
    others re-spread over L (now if executing, else at the next start or resume)."""
    held = positions(d, s, now)
    d.lost_hold = d.lost_hold.copy()
    d.lost_hold[agent] = held[agent]
    d.active = d.active.copy()
    d.active[agent] = False
    line = f"UAV {agent + 1} lost ({why})"
    if d.inspection is not None:
        line += f"; inspection {d.inspection.id} ended (request it again for the UAVs left)"
        d.inspection = None
    d.respread_pending = True  # tried again at resume (refused there while it still fails)
    try:
        check_line(d)
    except CommandRefused as exc:
        line += f": the UAVs left cannot cover the swath ({exc})"
        if d.phase is Phase.EXECUTING:
            begin_stop(d, now, line, Phase.PAUSED, s.clock_lead)  # not a stream fault: no automatic resume
        else:
            d.reason = line
        return line
    d.loss_note = f"UAV {agent + 1} lost ({why}); "
    count = int(d.active.sum())
    if d.phase in (Phase.EXECUTING, Phase.PAUSING) and d.join is None:
        line += f"; re-forming with {count} UAVs"
    else:
        line += f"; the line of {count} re-spreads at the next start or resume"
    d.reason = line
    return line


def pace_over(d: Draft, current: np.ndarray, layout: Layout, direction: float, t0: float, t1: float) -> Pace:
    """How fast the layout change from ``current`` to ``layout`` may go over mission times
    [t0, t1]: paced by the slowest agent's climb or descent and its speed on top of the leader's,
    each agent within the plan's v_i (``pace``)."""
    plan = d.plan
    geo = plan.geometry
    ref = plan.reference
    taus = np.linspace(t0, max(t1, t0 + 1e-3), 64)
    vel = ref.polynomial.evaluate(taus, 1)[:, :2]
    acc = float(np.linalg.norm(ref.polynomial.evaluate(taus, 2)[:, :2], axis=1).max())
    yaw = np.atleast_1d(formation_yaw(ref, taus, plan.formation_frame))
    axes = np.stack([across_axis(float(y)) for y in yaw])
    return pace(
        current,
        layout.targets,
        layout.side,
        direction,
        geo.line,
        geo.swath,
        geo.motion_envelope,
        vel,
        acc,
        axes,
        d.active if not d.active.all() else None,
        plan.agent_max_speeds,
        _ground_slope(geo, ref.polynomial.evaluate(taus)[:, :2]),
    )


def _ground_slope(geo: MissionGeometry, leader: np.ndarray) -> float:
    """The steepest ground under the line about the leader's track ``leader`` (k, 2): within
    twice the swath of it, wider than any layout reaches (0 on flat ground)."""
    if geo.terrain.flat:
        return 0.0
    reach = 2.0 * geo.swath
    return float(geo.terrain.max_slope(leader.min(axis=0) - reach, leader.max(axis=0) + reach))


def respread(d: Draft, s: SupervisorSettings, now: float) -> str:
    """Transition from the lengths now to L shared by the active UAVs, paced by the envelope of
    the agents that fly it (the footprints tile at every instant)."""
    tau = d.tau(now + s.clock_lead)  # announced ahead, as every change (supervisor.clock_lead)
    geo = d.plan.geometry
    current = d.transition.lengths(tau)
    layout = Layout(targets(d), np.zeros(len(d.active), dtype=bool), d.transition.side)
    rate = accel = math.inf
    if not s.paper:
        window = 60.0
        for _ in range(6):
            fwd = pace_over(d, current, layout, +1.0, tau, min(d.plan.duration, tau + window))
            duration = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
            if duration <= window:
                break
            window = duration * 1.1
        rate, accel = fwd.max_rate, fwd.max_accel
    profile = Profile(tau, 0.0, 0.0, 1.0, rate, accel)
    d.transition = LayoutTransition(current, layout.targets, layout.assigned, layout.side, profile)
    d.respread_pending = False
    count = int(d.active.sum())
    alt = float(geo.line.altitude(geo.swath / count))
    out = [int(i) + 1 for i in np.flatnonzero(~d.active)]
    d.reason = d.loss_note + (
        f"re-forming without UAVs {out}: {count} UAVs cover L = {geo.swath:.1f} m at {geo.swath / count:.1f} m "
        f"each ({alt:.1f} m), tau {tau:.1f}-{profile.end:.1f} s"
    )
    d.loss_note = ""
    return d.reason
