"""The mission clock's ramps (SPEC section 8): from rest to cruise, to a stop, back to cruise —
each the shortest whose dense check keeps the leader (or, while joining, every agent) within its
acceleration limit (``clock.plan_ramp``)."""

from __future__ import annotations

from .clock import MissionClock, plan_ramp
from .snapshot import Phase, SlowDown
from .state import Draft


def ramp(d: Draft, now: float, target: float, lead: float, min_duration: float = 0.0) -> MissionClock:
    """The clock from its state now ramping to the rate ``target`` within the acceleration limit
    (and over at least ``min_duration`` seconds: a gentler ramp only lowers the acceleration).

    From a steady rate the ramp starts ``lead`` (supervisor.clock_lead) after ``now``: the setpoint
    stream extrapolates
    the state it last received, so a change taking effect at once would reach it after it had
    begun (its tau sent back, or forward, by the delivery latency's share); announced ahead, it
    arrives while the old and the new clock still agree (mid-ramp the change starts at once)."""
    steady = d.clock.rate_slope(now) == 0.0
    if steady:
        now += lead
    plan = d.plan
    if d.join is not None:
        derivatives = d.join.derivatives
        limit, a_max = d.join.duration, plan.geometry.envelope.max_agent_acceleration
    else:
        derivatives = plan.leader_derivatives()
        limit, a_max = plan.duration, plan.acceleration_limit
    delay, duration, _ = plan_ramp(
        derivatives, float(d.clock.tau(now)), float(d.clock.rate(now)), target, a_max, limit, steady
    )
    return d.clock.ramped(now, target, max(duration, min_duration), delay)


def ramp_from_rest(d: Draft, now: float, tau: float, lead: float) -> MissionClock:
    """The clock at rest at ``tau`` until ``lead`` after ``now``, then ramping to cruise (or to
    the slower rate of a photo-mode slow-down ``tau`` is in, ``slowdown``)."""
    plan = d.plan
    target = cap(d.slowdowns, tau)
    _, duration, _ = plan_ramp(
        plan.leader_derivatives(), tau, 0.0, target, plan.acceleration_limit, plan.duration, steady=False
    )
    return MissionClock(now + lead, tau, 0.0, target, duration, plan.duration)


def cap(slowdowns: tuple[SlowDown, ...], tau: float) -> float:
    """The rate the mission clock runs at, at mission time ``tau``: 1, or the r of a photo-mode
    slow-down (``slowdown``) from its ``ramp_from`` (shortly before its window) to its end."""
    return min((k.rate for k in slowdowns if k.ramp_from <= tau < k.end), default=1.0)


#: A slow-down's ramp lasts at least this many trigger intervals: a vehicle lags its setpoints by
#: a distance that shrinks as the clock slows, which lengthens the step between the two frames
#: the ramp falls between; spread over several, each step stays within the frames' tracking room
SLOW_RAMP_FRAMES = 5.0


def gentle_ramp(d: Draft) -> float:
    """[s] the least duration of a photo-mode slow-down's ramp (``SLOW_RAMP_FRAMES``)."""
    photo = d.plan.geometry.photo
    return 0.0 if photo is None else SLOW_RAMP_FRAMES * photo.trigger_interval


def follow_slowdowns(d: Draft, now: float, lead: float) -> str:
    """While the clock runs, keep it at the rate ``cap`` allows where a new ramp would start:
    slow to a slow-down's rate (a start or resume in it ramped from rest), back to 1 once its end
    is passed. Returns what changed ("" when nothing did)."""
    if not d.slowdowns or d.phase is not Phase.EXECUTING or d.join is not None or d.waiting_since is not None:
        return ""
    if d.clock.rate_to <= 0.0:
        return ""
    target = cap(d.slowdowns, float(d.clock.tau(now + lead)))
    if abs(d.clock.rate_to - target) <= 1e-12 or float(d.clock.tau(now)) >= d.plan.duration:
        return ""
    down = target < d.clock.rate_to
    d.clock = ramp(d, now, target, lead, gentle_ramp(d) if down else 0.0)
    return f"the mission clock ramps to r = {target:.3f} at tau = {d.clock.tau(d.clock.start):.1f} s"


def join_clock(now: float, duration: float, lead: float) -> MissionClock:
    """The join's clock: at 0 (every agent where it is) until ``lead`` after ``now``, then
    running at rate 1 to ``duration``."""
    return MissionClock(now + lead, 0.0, 1.0, 1.0, 0.0, duration)


def begin_stop(d: Draft, now: float, reason: str, target: Phase, lead: float, fault: str = "") -> str:
    """Decelerate to a stop that ends in ``target`` (PAUSED or ABORTED) with ``reason``; already
    at rest, the stop is immediate. Returns the reason now said."""
    d.stop_target, d.stop_reason = target, reason
    # An abort ends a fault's pause too: nothing resumes by itself once the stream is back.
    d.fault = fault if target is Phase.PAUSED else ""
    if target is Phase.ABORTED and not (d.clock.rate(now) > 0.0 or d.clock.rate_to > 0.0):
        d.phase = Phase.ABORTED
        d.reason = reason
        return reason
    d.clock = ramp(d, now, 0.0, lead)
    d.phase = Phase.PAUSING
    d.reason = f"{reason}: decelerating for {d.clock.ramp_end - now:.1f} s" if target is Phase.PAUSED else reason
    return d.reason
