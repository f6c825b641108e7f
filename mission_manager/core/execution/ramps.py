"""The mission clock's ramps (SPEC section 8): from rest to cruise, to a stop, back to cruise —
each the shortest whose dense check keeps the leader (or, while joining, every agent) within its
acceleration limit (``clock.plan_ramp``)."""

from __future__ import annotations

from .clock import MissionClock, plan_ramp
from .snapshot import Phase
from .state import Draft


def ramp(d: Draft, now: float, target: float, lead: float) -> MissionClock:
    """The clock from its state now ramping to the rate ``target`` within the acceleration limit.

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
    return d.clock.ramped(now, target, duration, delay)


def ramp_from_rest(d: Draft, now: float, tau: float, lead: float) -> MissionClock:
    """The clock at rest at ``tau`` until ``lead`` after ``now``, then ramping to cruise."""
    plan = d.plan
    _, duration, _ = plan_ramp(
        plan.leader_derivatives(), tau, 0.0, 1.0, plan.acceleration_limit, plan.duration, steady=False
    )
    return MissionClock(now + lead, tau, 0.0, 1.0, duration, plan.duration)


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
