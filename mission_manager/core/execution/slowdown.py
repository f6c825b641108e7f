"""The mission clock's slow-down for an inspection in photo mode (SPEC section 13).

An inspection's lower UAVs have shorter frames (footprint w along track), so their frames must
come closer along track than the plan's; the camera still takes one at most every
``trigger_interval`` T, so the clock slows: tau runs at r < 1 (SPEC section 8's ramps) over
[``start``, ``end``], mission times that hold the layout change in, the area and the change
back, with a planned frame of every UAV on either side.

Over it every UAV's frames are laid anew (``as_flown``, the same rule in the supervisor that
picks r and in the setpoint owner that triggers them): from its first planned frame at or after
``start`` to its last at or before ``end`` (X apart in mission time), n = floor(X / (r T)) equal
steps. Each step is at least r T of mission time, so at a rate <= r two frames are at least T
apart in time; and ``plan_slowdown`` picks r <= X / (ceil(X / (rho T)) T) for every UAV, so
n >= ceil(X / (rho T)) and a step is at most rho T: at the leader's speed (never above the
plan's camera bound v) frames are at most rho v T = (1 - f)(1 - room) w_min apart along track,
w_min the shortest footprint over the window. r also keeps the blur within bound at each UAV's
own speed (the leader's plus its move across in the layout change).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InspectionRejected, Rejection
from ..formation.law import Layout
from ..formation.transition import Pace, agent_centres
from .clock import MissionClock
from .ramps import gentle_ramp, ramp
from .snapshot import Phase, SlowDown
from .state import Draft, SupervisorSettings

#: [s] of mission time the return to surveillance may start after the far edge beyond the
#: announcement lead (the supervisor's tick sees the far edge up to a few periods late)
RETURN_ROOM = 2.0
#: [s] of mission time the clock has reached the slow rate before it must (a tick that starts
#: the ramp late, under load)
SLOW_ROOM = 5.0
#: r is taken this much (relative) below the exact bound: floor(X / (r T)) >= ceil(X / (rho T))
#: must hold in the node that lays the frames after rounding
RATE_ROOM = 1e-9


def running(slowdowns: tuple[SlowDown, ...], tau: float) -> SlowDown | None:
    """The slow-down still in effect at ``tau`` (its end not reached), if any."""
    return next((k for k in slowdowns if tau < k.end), None)


def bracket(times: np.ndarray, slow: SlowDown) -> tuple[int, int]:
    """Indices (a, b) of a UAV's first frame at or after ``slow.start`` and its last at or
    before ``slow.end``; b <= a: nothing to lay anew."""
    a = int(np.searchsorted(times, slow.start, side="left"))
    b = int(np.searchsorted(times, slow.end, side="right")) - 1
    return a, b


def as_flown(
    times: np.ndarray, slowdowns: tuple[SlowDown, ...], trigger_interval: float
) -> tuple[np.ndarray, np.ndarray]:
    """One UAV's frame times as flown with the slow-downs (see the module), and per frame its
    index in the plan's schedule, -1 for a frame a slow-down laid (its position is the
    formation's then, not the plan's)."""
    t = np.asarray(times, dtype=float)
    planned = np.arange(len(t))
    for slow in slowdowns:
        a, b = bracket(t, slow)
        if b <= a:
            continue
        span = float(t[b] - t[a])
        n = max(1, math.floor(span / (slow.rate * trigger_interval)))
        laid = t[a] + span * np.arange(1, n) / n
        t = np.concatenate([t[: a + 1], laid, t[b:]])
        planned = np.concatenate([planned[: a + 1], np.full(n - 1, -1), planned[b:]])
    return t, planned


def plan_slowdown(
    d: Draft,
    s: SupervisorSettings,
    now: float,
    tau: float,
    current: np.ndarray,
    layout: Layout,
    window: tuple[float, float],
    paces: tuple[Pace, Pace],
    frame_times: list[np.ndarray],
) -> tuple[SlowDown, MissionClock | None]:
    """The slow-down an inspection's frames need and the clock slowing to it now (None when it
    slows later, from ``ramp_from``, or the clock is not running: a resume or a start then
    ramps to the rate). ``window``: the mission times the layout change starts and the change
    back has surely ended; ``frame_times``: every UAV's frame times as flown so far. Raises
    InspectionRejected (TOO_CLOSE) when the clock cannot slow down before a UAV's last frame
    ahead of the change."""
    geo = d.plan.geometry
    photo = geo.photo
    period = photo.trigger_interval
    active = d.active if len(d.active) == len(current) else np.ones(len(current), dtype=bool)
    ends = np.array([current, layout.targets])[:, active]  # shares at either end of the change
    width = np.asarray(geo.line.footprint_width(ends), dtype=float)
    gsd = np.asarray(geo.line.gsd(ends), dtype=float).min(axis=0)
    v = geo.camera_speed_bound.speed  # no leader speed of the plan is above it
    rho_trigger = float(photo.trigger_distance(width.min())) / (v * period)
    across = np.abs(
        agent_centres(layout.targets, geo.swath, layout.side) - agent_centres(current, geo.swath, layout.side)
    )[active]
    lam_rate = max(p.max_rate for p in paces)
    lam_rate = lam_rate if math.isfinite(lam_rate) else 0.0
    blur = photo.max_blur_px * gsd / (photo.exposure_time * (v + across * lam_rate))
    rate = min(1.0, rho_trigger, float(blur.min()))
    running_now = d.phase is Phase.EXECUTING and d.join is None and d.clock.rate_to > 0.0
    clock = ramp(d, now, rate, s.clock_lead, gentle_ramp(d)) if running_now else None
    slowed = float(clock.tau(clock.ramp_end)) if clock is not None else tau
    first, last = window
    starts, ends_ = [first], [last]
    for i, t in enumerate(frame_times):
        if not active[i]:
            continue
        before = t[(t >= tau) & (t <= first)]
        if len(before):
            if before[-1] < slowed:
                speed = float(np.linalg.norm(d.plan.reference.polynomial.evaluate(first, 1)[:2]))
                raise InspectionRejected(
                    f"too close ahead for photo mode: the mission clock slows to r = {rate:.3f} for the lower UAVs' "
                    f"frames until tau = {slowed:.1f} s, after UAV {i + 1}'s last frame before the layout change "
                    f"(tau {before[-1]:.1f} s); request it at least {(slowed - before[-1]) * speed:.0f} m earlier",
                    Rejection.TOO_CLOSE,
                )
            starts.append(float(before[-1]))
        after = t[t >= last]
        if len(after):
            ends_.append(float(after[0]))
    slow = SlowDown(rate, tau, min(starts), max(ends_))
    exact = rate
    for i, t in enumerate(frame_times):
        a, b = bracket(t, slow)
        if active[i] and b > a:
            span = float(t[b] - t[a])
            exact = min(exact, span / (math.ceil(span / (rho_trigger * period)) * period))
    rate = exact * (1.0 - RATE_ROOM)
    if clock is None:
        # at rest (paused): the ramp a later tick starts lasts about gentle_ramp at most rate 1
        ramping = gentle_ramp(d) + s.clock_lead
    else:
        clock = ramp(d, now, rate, s.clock_lead, gentle_ramp(d))
        slowed = float(clock.tau(clock.ramp_end))
        if slowed > slow.start:
            raise InspectionRejected(
                f"too close ahead for photo mode: the mission clock slows to r = {rate:.3f} until tau = "
                f"{slowed:.1f} s, after the first frame it must be slow for (tau {slow.start:.1f} s)",
                Rejection.TOO_CLOSE,
            )
        ramping = slowed - float(d.clock.tau(now))
    # the clock slows shortly before it must (the tick starts the ramp at ``ramp_from``), with
    # SLOW_ROOM of mission time for a tick that sees it late; right now if that is already due
    ramp_from = slow.start - ramping - SLOW_ROOM
    if ramp_from > tau:
        return SlowDown(rate, ramp_from, slow.start, slow.end), None
    return SlowDown(rate, tau, slow.start, slow.end), clock
