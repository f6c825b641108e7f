"""Inspections in the phase machine (SPEC sections 5 and 8): a request is planned on the lane in
progress and scheduled in mission time (the transition's start, the area's near and far edge),
so it holds while paused and completes on mission time; a cancel returns the formation to
surveillance from where its transition is. A request that cannot be met raises
InspectionRejected with its rule; nothing changes then but ``last_rejection``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon
from shapely.ops import unary_union

from ...errors import (
    AboveMaxAltitude,
    AboveMaxGsd,
    BelowMinAltitude,
    CommandRefused,
    InspectionRejected,
    Refusal,
    Rejection,
)
from ..formation.inspection import InspectionArea, InspectionRequest, inspection_area
from ..formation.law import Layout, expand_layout, inspection_layout
from ..formation.progress import along_crossing, formation_yaw, lane_frame, lane_span
from ..formation.transition import LayoutTransition, Pace, Profile
from . import slowdown
from .line import pace_over
from .reference import ground_breach, no_fly_breach
from .schedule import EPS_TAU
from .snapshot import Inspection
from .state import Draft, SupervisorSettings
from .view import progress

WINDOW_MIN = 1e-6  # [s] a window shorter than this along the lane is empty


@dataclass(frozen=True)
class Acceptance:
    """An accepted inspection and the predictions the caller gets back."""

    inspection: Inspection
    altitudes: np.ndarray
    gsd: np.ndarray
    message: str
    time_rate: float = 1.0  # the mission clock's rate through the window (< 1: photo mode's slow-down)


def request(d: Draft, s: SupervisorSettings, now: float, req: InspectionRequest) -> Acceptance:
    """Plan the inspection ``req`` (mode INSPECTION) or raise InspectionRejected with the rule."""
    if d.inspection is not None:
        raise InspectionRejected(
            f"inspection {d.inspection.id} is still running: one at a time, cancel it "
            "(mission/cancel_inspection) or wait until it is covered",
            Rejection.BUSY,
        )
    plan = d.plan
    photo = plan.geometry.photo is not None
    if photo and s.paper:
        raise InspectionRejected(
            "the plan images in photo mode and formation.transition is paper: the paper's first-order layout "
            "changes have no end in mission time to slow the clock for the lower UAVs' frames (SPEC section 13); "
            "use formation.transition smooth",
            Rejection.PHOTO_MODE,
        )
    tau = d.tau(now + s.clock_lead)  # planned from where the stream will be when it hears of it
    slowed = slowdown.running(d.slowdowns, tau) if photo else None
    if slowed is not None:
        raise InspectionRejected(
            f"the mission clock runs slow for the last inspection's frames until tau = {slowed.end:.1f} s: "
            "request again then",
            Rejection.BUSY,
        )
    transition = d.transition
    _, lam_rate = transition.lam(tau)
    if abs(lam_rate) > 0.0 or (transition.profile.end > tau and not transition.profile.is_step):
        raise InspectionRejected(
            f"the formation is still changing layout until tau = {transition.profile.end:.1f} s: request again then",
            Rejection.BUSY,
        )
    geo = plan.geometry
    prog = progress(d, now)
    if prog.finished:
        raise InspectionRejected("the leader is at the end of the plan: nothing left to inspect", Rejection.NO_MISSION)
    sweep = d.frames.sweep
    frame = lane_frame(plan.reference, prog.lane, sweep)
    area = inspection_area(req, geo.polygon, frame, prog, geo.swath)
    _check_imaged(d, area, frame)
    layout = expand_layout(
        inspection_layout(
            area.offset,
            area.length,
            int(d.active.sum()),
            geo.swath,
            _line_ids(d, req.agent_ids),
            req.count,
            s.gap_rule,
        ),
        d.active,
    )
    try:
        geo.envelope.check_layout(layout.targets, geo.line, "the inspection layout", d.active)
    except AboveMaxAltitude as exc:
        raise InspectionRejected(str(exc), Rejection.ABOVE_MAX_ALTITUDE) from exc
    except BelowMinAltitude as exc:
        raise InspectionRejected(str(exc), Rejection.BELOW_MIN_ALTITUDE) from exc
    except AboveMaxGsd as exc:
        raise InspectionRejected(str(exc), Rejection.ABOVE_MAX_GSD) from exc
    current = transition.lengths(tau)
    near_time = along_crossing(plan.reference, sweep, area.lane, area.near_edge, tau)
    far_time = along_crossing(plan.reference, sweep, area.lane, area.far_edge, tau)
    lane_end = min(lane_span(plan.reference, area.lane)[1], plan.duration)
    near_time, far_time = min(near_time, lane_end), min(far_time, lane_end)
    if far_time - near_time <= WINDOW_MIN:
        raise InspectionRejected(
            f"lane {area.lane} ends at the area's near edge (tau {near_time:.1f} s): the square is never flown over "
            "(a no-fly margin or the area's edge stops the lane there)",
            Rejection.EMPTY_WINDOW,
        )
    if d.schedule is not None and d.sortie > 0 and far_time > d.schedule.end_after(tau) + EPS_TAU:
        raise InspectionRejected(
            f"the area is flown over until tau = {far_time:.1f} s, after sortie {d.sortie} ends at tau = "
            f"{d.schedule.end_after(tau):.1f} s (the fleet returns home first): ask again in the sortie that flies it",
            Rejection.BEYOND_SORTIE,
        )
    if s.paper:
        start, end = _paper_start(d, s, area, tau, near_time), None
        back_rate = back_accel = math.inf
        rate = accel = math.inf
        fwd = back = None
    else:
        start, end, fwd, back = _timed_start(d, s, area, current, layout, tau, near_time, far_time)
        rate, accel = fwd.max_rate, fwd.max_accel
        back_rate, back_accel = back.max_rate, back.max_accel
    profile = Profile(start, 0.0, 0.0, 1.0, rate, accel)
    # the return starts once the far edge is passed and announced (supervisor.clock_lead)
    window_end = min(far_time + s.clock_lead + max(profile.end - start, 0.0) + 1.0, plan.duration)
    slow = clock = None
    if photo:
        back_end = (
            far_time + s.clock_lead + slowdown.RETURN_ROOM + Profile(0.0, 0.0, 0.0, 1.0, back_rate, back_accel).duration
        )
        times = [
            slowdown.as_flown(t, d.slowdowns, plan.geometry.photo.trigger_interval)[0] for t in d.frames.frame_times
        ]
        slow, clock = slowdown.plan_slowdown(
            d, s, now, tau, current, layout, (start, min(back_end, plan.duration)), (fwd, back), times
        )
        window_end = max(window_end, min(slow.end, plan.duration))
    _check_window(d, tau, window_end, current, layout, area)
    ids = tuple(int(i) + 1 for i in np.flatnonzero(layout.assigned))
    d.inspections += 1
    insp = Inspection(
        id=d.inspections,
        center=area.center,
        length=area.length,
        side=area.side,
        offset=area.offset,
        assigned_ids=ids,
        lane=area.lane,
        layout=layout,
        near_time=near_time,
        far_time=far_time,
        transition_start=start,
        transition_end=profile.end if end is None else end,
        back_rate=back_rate,
        back_accel=back_accel,
    )
    d.inspection = insp
    d.transition = LayoutTransition(current, layout.targets, layout.assigned, area.side, profile)
    time_rate = 1.0
    if slow is not None:
        d.slowdowns = (*d.slowdowns, slow)
        d.clock = d.clock if clock is None else clock
        time_rate = slow.rate
    d.last_rejection, d.last_rejection_code = "", 0
    d.changed = True
    altitudes = np.asarray(geo.line.altitude(layout.targets), dtype=float)
    gsd = np.asarray(geo.line.gsd(layout.targets), dtype=float)
    message = (
        f"inspection {insp.id} accepted on lane {insp.lane}: agents {list(ids)} at {altitudes[layout.assigned].min():.1f} m "
        f"({gsd[layout.assigned].min() * 1000:.2f} mm/px), side {insp.side:+d}; transition tau {start:.1f}-"
        f"{insp.transition_end:.1f} s, area {near_time:.1f}-{far_time:.1f} s"
    )
    if slow is not None:
        message += (
            f"; photo mode: the mission clock slows to r = {slow.rate:.3f} over tau {slow.start:.1f}-{slow.end:.1f} s "
            "so the lower UAVs' frames keep the front overlap"
        )
    return Acceptance(insp, altitudes, gsd, message, time_rate)


def _check_imaged(d: Draft, area: InspectionArea, frame) -> None:
    """IN_HOLE: the square (in the lane's frame) has no part outside the area's holes, so
    nothing of it is to be imaged (the holes are not required, a no-fly one is never entered)."""
    holes = d.plan.geometry.holes
    if not holes:
        return
    along, across = frame.to_local(area.center[None, :])
    h = 0.5 * area.length
    a, c = float(along[0]), float(across[0])
    corners = frame.to_map(np.array([a - h, a + h, a + h, a - h]), np.array([c - h, c - h, c + h, c + h]))
    square = Polygon(corners)
    left = square.difference(unary_union([hole.shape for hole in holes]))
    if left.area <= 1e-6 * square.area:
        kinds = sorted({"no-fly" if hole.no_fly else "no-care" for hole in holes if hole.shape.intersects(square)})
        raise InspectionRejected(
            f"the square of {area.length:.1f} m at ({area.center[0]:.1f}, {area.center[1]:.1f}) lies inside the "
            f"area's {' and '.join(kinds)} holes: nothing of it is to be imaged",
            Rejection.IN_HOLE,
        )


def _check_window(
    d: Draft, tau: float, window_end: float, current: np.ndarray, layout: Layout, area: InspectionArea
) -> None:
    """Refusals of what the inspection window flies through: a narrowed line, a turn of the
    line between cells, a no-fly margin (NARROWED, NO_FLY), a height above the ground out of
    the bounds (BELOW_MIN_ALTITUDE, ABOVE_MAX_ALTITUDE: over terrain, SPEC section 14)."""
    plan = d.plan
    geo = plan.geometry
    window = np.append(np.arange(tau, window_end, 0.5), window_end)
    scale = plan.reference.swath_scale(window, geo.swath)
    if np.abs(np.asarray(scale) - 1.0).max() > 1e-9:
        raise InspectionRejected(
            f"the inspection window (tau {tau:.1f}-{window_end:.1f} s) is flown by a line narrowed to "
            f"{geo.swath * float(np.min(scale)):.1f} m for a fitted cell (L = {geo.swath:g} m): request it on a "
            "lane flown at the full swath",
            Rejection.NARROWED,
        )
    yaw = np.asarray(formation_yaw(plan.reference, window, "lane_axis"))
    if np.ptp(yaw) > 1e-9:
        raise InspectionRejected(
            f"the inspection window (tau {tau:.1f}-{window_end:.1f} s) reaches a hold where the line turns by "
            f"{math.degrees(float(np.ptp(yaw))):.1f} deg to the next cell's direction: request it earlier on the "
            "lane, or on the next cell's",
            Rejection.NARROWED,
        )
    breach = no_fly_breach(plan, current, layout.targets, layout.assigned, area.side, tau, window_end)
    if breach is not None:
        at, agent, dist = breach
        raise InspectionRejected(
            f"the inspection layout would bring UAV {agent} within {dist:.1f} m of a no-fly hole at tau = "
            f"{at:.1f} s (area.hole_margin = {geo.hole_margin:g} m)",
            Rejection.NO_FLY,
        )
    low = ground_breach(plan, current, layout.targets, d.active, area.side, tau, window_end)
    if low is not None:
        env = geo.envelope
        bound = (
            f"below limits.min_altitude = {env.min_altitude:g} m"
            if low.below
            else (f"above limits.max_altitude = {env.max_altitude:g} m")
        )
        raise InspectionRejected(
            f"over the ground, the inspection layout puts UAV {low.agent} {low.height:.2f} m above it at tau = "
            f"{low.tau:.1f} s, {bound}",
            Rejection.BELOW_MIN_ALTITUDE if low.below else Rejection.ABOVE_MAX_ALTITUDE,
        )


def _line_ids(d: Draft, agent_ids: tuple[int, ...]) -> tuple[int, ...]:
    """Fleet ids as 1-based places in the line of active UAVs (an inspection is planned over
    them); a lost or not re-admitted UAV named is rejected with its code."""
    if not agent_ids or d.active.all():
        return tuple(agent_ids)
    n = len(d.active)
    if all(1 <= i <= n for i in agent_ids):
        out = [int(i) for i in agent_ids if not d.active[int(i) - 1]]
        if out:
            raise InspectionRejected(
                f"agent_ids name UAVs {out}, which are not in the line (lost or not re-admitted yet)",
                Rejection.AGENT_INACTIVE,
            )
        place = np.cumsum(d.active)
        return tuple(int(place[int(i) - 1]) for i in agent_ids)
    return tuple(agent_ids)  # unknown ids: inspection_layout says which


def _reach(d: Draft, s: SupervisorSettings, area: InspectionArea, tau: float, near_time: float) -> float:
    """When the layout must be reached: the near edge, less ``inspection.lead_distance``."""
    lead = s.lead_distance
    if lead <= 0.0:
        return near_time
    at = along_crossing(d.plan.reference, d.frames.sweep, area.lane, area.near_edge - area.direction * lead, tau)
    return min(near_time, at)


def _paper_start(d: Draft, s: SupervisorSettings, area: InspectionArea, tau: float, near_time: float) -> float:
    """The paper's transition starts on request, or at the lead distance before the area."""
    return tau if s.lead_distance <= 0.0 else _reach(d, s, area, tau, near_time)


def _timed_start(
    d: Draft,
    s: SupervisorSettings,
    area: InspectionArea,
    current: np.ndarray,
    layout: Layout,
    tau: float,
    near_time: float,
    far_time: float,
) -> tuple[float, float, Pace, Pace]:
    """Start of the transition so the assigned UAVs reach the layout at the near edge (less the
    lead distance), paced by the envelope over the window the leader flies through."""
    plan = d.plan
    reach = _reach(d, s, area, tau, near_time)
    window = 60.0
    fwd = None
    for _ in range(6):
        fwd = pace_over(d, current, layout, +1.0, max(0.0, reach - window), reach)
        window_new = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
        if window_new <= window:
            break
        window = window_new * 1.1
    duration = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
    start = reach - duration
    if start < tau - 1e-9:
        speed = float(np.linalg.norm(plan.reference.polynomial.evaluate(reach, 1)[:2]))
        raise InspectionRejected(
            f"too close ahead: the transition takes {duration:.1f} s ({duration * speed:.0f} m at {speed:.1f} m/s, "
            f"paced by {fwd.limited_by}) but the leader reaches the area in {reach - tau:.1f} s; "
            f"request it at least {(duration - (reach - tau)) * speed:.0f} m earlier",
            Rejection.TOO_CLOSE,
        )
    return start, reach, fwd, _return_pace(d, current, layout, far_time + s.clock_lead, duration)


def _return_pace(d: Draft, current: np.ndarray, layout: Layout, far_time: float, guess: float) -> Pace:
    """The return's pace over the window it flies through from ``far_time`` (the far edge, and
    the lead the return is announced with): the window grown until the return fits in it (a
    return paced by the agents' speed bound over a faster leader may take longer than the way in)."""
    window = 2.0 * guess
    back = pace_over(d, current, layout, -1.0, far_time, min(d.plan.duration, far_time + window))
    for _ in range(6):
        duration = Profile(0.0, 0.0, 0.0, 1.0, back.max_rate, back.max_accel).duration
        if duration <= window or far_time + window >= d.plan.duration:
            break
        window = duration * 1.1
        back = pace_over(d, current, layout, -1.0, far_time, min(d.plan.duration, far_time + window))
    return back


def cancel(d: Draft, s: SupervisorSettings, now: float) -> str:
    """End the running inspection: the formation returns to surveillance from where its
    transition is (decelerating first if it was moving)."""
    insp = d.inspection
    if insp is None:
        raise CommandRefused("no inspection is running", Refusal.NOT_APPLICABLE)
    rate = min(insp.back_rate, d.transition.profile.max_rate)
    accel = min(insp.back_accel, d.transition.profile.max_accel)
    # at rest, the return is announced ahead (supervisor.clock_lead); mid-transition it turns at once
    moving = d.transition.lam(d.tau(now))[1] != 0.0
    d.transition = d.transition.toward(d.tau(now if moving else now + s.clock_lead), 0.0, *s.limits(rate, accel))
    d.inspection = None
    d.changed = True
    return f"inspection {insp.id} cancelled, back to surveillance"
