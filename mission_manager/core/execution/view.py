"""What a supervisor state says at a time: its ``Snapshot`` (what mission/state carries), the
mode, the leader's progress and where the formation law puts every agent."""

from __future__ import annotations

import numpy as np

from ..formation.progress import LeaderProgress, lane_at, leader_progress
from .reference import formation_at
from .schedule import BatteryReports
from .snapshot import FleetStatus, Mode, Phase, Snapshot, SortieStatus, TransitionMode
from .state import Draft, SupervisorSettings, SupervisorState

State = SupervisorState | Draft


def mode(state: State) -> Mode:
    if state.plan is None:
        return Mode.IDLE
    if state.phase is Phase.COMPLETE:
        return Mode.COMPLETE
    return Mode.INSPECTION if state.inspection is not None else Mode.SURVEILLANCE


def fleet_status(state: State) -> FleetStatus | None:
    if state.plan is None:
        return None
    n = len(state.active)
    h = state.health
    if h is None or len(h.health) != n:
        return FleetStatus(state.active.copy(), state.lost_hold.copy(), np.zeros(n, np.uint8), ("",) * n, False)
    return FleetStatus(state.active.copy(), state.lost_hold.copy(), h.health.copy(), h.reasons, h.closed_loop)


def snapshot(state: State, settings: SupervisorSettings, now: float) -> Snapshot:
    plan = state.plan
    return Snapshot(
        stamp=now,
        phase=state.phase,
        mode=mode(state),
        reason=state.reason,
        plan_id=plan.plan_id if plan else "",
        duration=plan.duration if plan else 0.0,
        lane=lane_at(plan.reference, state.tau(now)) if plan is not None else 0,
        clock=state.clock,
        hold=state.hold,
        join=state.join,
        join_mission_time=state.join_mission_time,
        transition=state.transition,
        transition_mode=TransitionMode.PAPER if settings.paper else TransitionMode.SMOOTH,
        inspection=state.inspection,
        inspections=state.inspections,
        last_rejection=state.last_rejection,
        last_rejection_code=state.last_rejection_code,
        revision=state.revision,
        fleet=fleet_status(state),
        sorties=sortie_status(state, now),
        slowdowns=state.slowdowns,
    )


def progress(state: State, now: float) -> LeaderProgress | None:
    if state.plan is None:
        return None
    return leader_progress(state.plan.reference, state.tau(now), state.plan.formation_frame, state.frames.sweep)


def positions(state: State, settings: SupervisorSettings, now: float) -> np.ndarray | None:
    """Where the formation law puts every agent now (None without a plan)."""
    if state.plan is None:
        return None
    return formation_at(state.plan, snapshot(state, settings, now), now).offsets.positions


def batteries_now(d: State, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every UAV's battery now (a schedule in hand): the model's energy used since the take-off,
    the energy left, the pack's drain ratio and whether a fresh report measured it
    (``BatteryReports.estimate``)."""
    n = len(d.schedule.spots)
    used = d.energy_used if len(d.energy_used) == n else np.zeros(n)
    reports = d.batteries if d.batteries is not None and len(d.batteries.left) == n else BatteryReports.none(n)
    return (used, *reports.estimate(d.schedule.capacity, used, now))


def sortie_status(d: State, now: float) -> SortieStatus | None:
    """The sortie flying (or last flown), the sorties in all as it now stands (those flown and
    flying, and the planned ones after the mission time reached) and every battery."""
    sch = d.schedule
    if sch is None:
        return None
    used, left, _, measured = batteries_now(d, now)
    if d.phase in (Phase.IDLE, Phase.READY) or d.sortie == 0:
        count = sch.left_after(d.tau(now))
    elif d.phase in (Phase.EXECUTING, Phase.PAUSING, Phase.PAUSED):
        count = d.sortie + sch.left_after(d.tau(now)) - 1
    else:  # RETURNING, LANDED, COMPLETE, ABORTED: from the mission time reached
        count = d.sortie + sch.left_after(d.tau_reached)
    leaving = d.phase is Phase.PAUSING and d.stop_target is Phase.RETURNING
    return SortieStatus(d.sortie, max(count, d.sortie), d.landing_phase, leaving, used, left, measured)
