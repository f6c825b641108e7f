"""The execution phase machine as one table (SPEC section 8): (phase, event) -> the phases the
event may lead to and the action that carries it out, or a refusal with its code.

    IDLE --load--> READY --execute--> EXECUTING --pause--> PAUSING --> PAUSED --resume--> EXECUTING
                                        |  ^                  \\--abort--> ABORTED
                                        |  '-- join ends (tau starts)
                                        '-- tau = T --> COMPLETE

    with sorties (SPEC section 12): EXECUTING --seam, battery, abort--> PAUSING --> RETURNING
    --landed--> LANDED --resume, auto_swap--> EXECUTING (the next take-off); the plan's end and an
    abort land too: RETURNING --> COMPLETE, ABORTED.

``step`` looks the pair up, runs the action on a ``Draft`` of the state, checks that the phase
it ends in is one the table allows, bumps the revision when the action changed what the
snapshot describes, and returns the new (immutable) state. A refusal — from the table or from
the action — raises with the reason and a code and changes nothing. ``test_supervisor`` walks
every pair of the table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum
from typing import Any

from ...errors import CommandRefused, ErrorCode, InspectionRejected, MissionError, Refusal, Rejection
from . import actions, inspections, line, restore, sorties
from .snapshot import LOCKED, Phase
from .state import Draft, SupervisorSettings, SupervisorState


class Event(Enum):
    LOAD = "load"  # a new plan arrived
    EXECUTE = "execute"  # an ExecuteMission goal
    PAUSE = "pause"
    RESUME = "resume"
    ABORT = "abort"
    TICK = "tick"  # time passes: joins end, ramps end, the plan ends, inspections end
    OBSERVE = "observe"  # the fleet's health and poses
    INSPECT = "inspect"  # mission/request_inspection
    CANCEL = "cancel"  # mission/cancel_inspection
    RESTORE = "restore"  # a recorded state after a restart
    ADOPT = "adopt"  # a restart without a usable record: hold where the live setpoints are
    REFLY = "refly"  # mission/plan_refly asks the planner for a re-fly plan
    REFLY_ENDED = "refly_ended"  # ... which will not come (refused, no answer)
    SORTIES = "sorties"  # the optimiser's split of a plan into sorties (mission/sorties)
    METER = "meter"  # the energy used over the setpoints, the batteries' reports


Action = Callable[..., Any]


class TransitionError(CommandRefused):
    """An action ended in a phase the table does not list for its event (a defect, never an
    operator's error): the transition is refused and the state is kept."""

    code = ErrorCode.TRANSITION_ERROR

    def __init__(self, message: str) -> None:
        super().__init__(message, Refusal.NONE)


@dataclass(frozen=True)
class Go:
    """The event is taken: ``action(draft, settings, now, *args)`` may end in ``targets``."""

    targets: frozenset[Phase]
    action: Action


@dataclass(frozen=True)
class Refuse:
    """The event does not apply in this phase: raise ``error(why, code)``; ``why`` is a text
    ({phase} is the phase) or a function of the state and the event's arguments."""

    why: str | Callable[..., str]
    code: int
    error: type[MissionError] = CommandRefused

    def raise_(self, state: SupervisorState, args: tuple) -> None:
        why = self.why(state, *args) if callable(self.why) else self.why.format(phase=state.phase.name.lower())
        if self.error is InspectionRejected:
            raise InspectionRejected(why, Rejection(self.code))
        raise self.error(why, self.code)


def _pausing(state: SupervisorState, *_args) -> str:
    return f"the mission is {'aborting' if state.stop_target is Phase.ABORTED else 'already pausing'}"


P = Phase
ALL = frozenset(Phase)
ENDED = (P.COMPLETE, P.ABORTED)
_NOTHING = Refuse("nothing is executing (phase {phase})", Refusal.NOT_APPLICABLE)


def _table() -> dict[tuple[Phase, Event], Go | Refuse]:
    t: dict[tuple[Phase, Event], Go | Refuse] = {}
    for phase in Phase:
        same = frozenset({phase})
        t[phase, Event.TICK] = Go(frozenset({phase}), actions.tick)
        t[phase, Event.OBSERVE] = Go(same, line.observe)
        t[phase, Event.CANCEL] = Go(same, inspections.cancel)
        t[phase, Event.PAUSE] = _NOTHING
        t[phase, Event.RESUME] = Refuse("the mission is not paused (phase {phase})", Refusal.NOT_APPLICABLE)
        t[phase, Event.ABORT] = Refuse("nothing to abort (phase {phase})", Refusal.NOT_APPLICABLE)
        t[phase, Event.RESTORE] = Refuse("a recorded state is taken only at start-up (phase {phase})", Refusal.BUSY)
        t[phase, Event.ADOPT] = Refuse("the live setpoints are adopted only at start-up (phase {phase})", Refusal.BUSY)
        t[phase, Event.REFLY_ENDED] = Go(same, actions.end_refly)
        t[phase, Event.SORTIES] = Go(same, sorties.attach)
        t[phase, Event.METER] = Go(same, sorties.meter)
        if phase in LOCKED:
            t[phase, Event.REFLY] = Refuse(
                "the mission is {phase}: a re-fly is planned once it has completed or been aborted", Refusal.BUSY
            )
            t[phase, Event.LOAD] = Go(same, actions.load_locked)  # the same plan only: no change
            t[phase, Event.INSPECT] = Go(same, inspections.request)
        else:
            t[phase, Event.LOAD] = Go(frozenset({P.READY, phase}), actions.load)  # the same plan: no change
            t[phase, Event.EXECUTE] = Go(frozenset({P.EXECUTING}), actions.start)
            t[phase, Event.INSPECT] = Go(same, inspections.request)
            t[phase, Event.REFLY] = Go(same, actions.begin_refly)
    idle = "no mission is running yet: no plan has arrived"
    t[P.IDLE, Event.EXECUTE] = Refuse("no plan has been received yet", Refusal.NO_PLAN)
    t[P.IDLE, Event.INSPECT] = Refuse(idle, Rejection.NO_MISSION, InspectionRejected)
    t[P.IDLE, Event.RESTORE] = Go(ALL - {P.IDLE}, restore.restore)
    t[P.IDLE, Event.ADOPT] = Go(frozenset({P.READY, P.PAUSING, P.PAUSED, P.RETURNING, P.LANDED}), restore.adopt)
    for phase in ENDED:
        t[phase, Event.INSPECT] = Refuse(
            "the mission has ended ({phase}): nothing left to inspect", Rejection.NO_MISSION, InspectionRejected
        )
    # Executing: pause, abort, end; a goal takes over a mission that lost its goal.
    t[P.EXECUTING, Event.EXECUTE] = Go(frozenset({P.EXECUTING}), actions.take_over)
    t[P.EXECUTING, Event.PAUSE] = Go(frozenset({P.PAUSING}), actions.pause)
    t[P.EXECUTING, Event.ABORT] = Go(frozenset({P.PAUSING, P.ABORTED, P.RETURNING}), actions.abort)
    t[P.EXECUTING, Event.TICK] = Go(frozenset({P.EXECUTING, P.PAUSING, P.COMPLETE, P.RETURNING}), actions.tick)
    t[P.EXECUTING, Event.OBSERVE] = Go(frozenset({P.EXECUTING, P.PAUSING}), line.observe)
    # Pausing (to PAUSED, or to ABORTED when aborting): resumed, aborted, or at rest.
    t[P.PAUSING, Event.EXECUTE] = Go(frozenset({P.PAUSING}), actions.take_over)
    t[P.PAUSING, Event.PAUSE] = Refuse(_pausing, Refusal.NOT_APPLICABLE)
    t[P.PAUSING, Event.RESUME] = Go(frozenset({P.EXECUTING}), actions.resume)
    t[P.PAUSING, Event.ABORT] = Go(frozenset({P.PAUSING, P.ABORTED, P.RETURNING}), actions.abort)
    t[P.PAUSING, Event.TICK] = Go(frozenset({P.PAUSING, P.PAUSED, P.ABORTED, P.RETURNING}), actions.tick)
    # Paused: resumed (also by a goal that takes it over) or aborted.
    t[P.PAUSED, Event.EXECUTE] = Go(frozenset({P.EXECUTING}), actions.take_over)
    t[P.PAUSED, Event.PAUSE] = Refuse("the mission is already paused", Refusal.NOT_APPLICABLE)
    t[P.PAUSED, Event.RESUME] = Go(frozenset({P.EXECUTING}), actions.resume)
    t[P.PAUSED, Event.ABORT] = Go(frozenset({P.ABORTED, P.RETURNING}), actions.abort)
    t[P.PAUSED, Event.TICK] = Go(frozenset({P.PAUSED, P.RETURNING}), actions.tick)  # a battery: home
    # Sorties (SPEC section 12): home and land, then on the ground until the next take-off.
    between = "the fleet is {phase} between sorties: an inspection waits for the next sortie's line"
    for phase in (P.RETURNING, P.LANDED):
        t[phase, Event.EXECUTE] = Go(frozenset({phase}), actions.take_over)
        t[phase, Event.INSPECT] = Refuse(between, Rejection.NO_MISSION, InspectionRejected)
    t[P.RETURNING, Event.TICK] = Go(frozenset({P.RETURNING, P.LANDED, P.COMPLETE, P.ABORTED}), actions.tick)
    t[P.RETURNING, Event.PAUSE] = Go(frozenset({P.RETURNING}), sorties.hold_return)  # a stream fault only
    t[P.RETURNING, Event.RESUME] = Go(frozenset({P.RETURNING}), sorties.resume_return)
    t[P.RETURNING, Event.ABORT] = Go(frozenset({P.RETURNING}), sorties.abort)
    t[P.LANDED, Event.TICK] = Go(frozenset({P.LANDED, P.EXECUTING}), actions.tick)  # mission.auto_swap
    t[P.LANDED, Event.PAUSE] = Refuse("the fleet is on the ground between sorties (landed)", Refusal.NOT_APPLICABLE)
    t[P.LANDED, Event.RESUME] = Go(frozenset({P.EXECUTING}), sorties.take_off)  # after the swap
    t[P.LANDED, Event.ABORT] = Go(frozenset({P.ABORTED}), sorties.abort)
    return t


TABLE = _table()


def step(
    state: SupervisorState, settings: SupervisorSettings, event: Event, now: float, *args
) -> tuple[SupervisorState, Any]:
    """The state after ``event`` at node time ``now`` and the action's answer (a reason, the
    events of a tick, an inspection's acceptance); raises the refusal (nothing changes)."""
    entry = TABLE[state.phase, event]
    if isinstance(entry, Refuse):
        entry.raise_(state, args)
    draft = Draft(state)
    answer = entry.action(draft, settings, now, *args)
    new = draft.freeze()
    if new.phase not in entry.targets:  # a defect of an action: refuse it, the state stays as it was
        raise TransitionError(
            f"{event.value} in {state.phase.name} would end in {new.phase.name}, which the phase table does not "
            "allow: nothing changed (a defect: please report it)"
        )
    if draft.changed:
        new = replace(new, revision=draft.revision + 1)
    return new, answer
