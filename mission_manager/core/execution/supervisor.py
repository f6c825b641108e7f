"""The mission supervisor (SPEC sections 5, 8, 9): owner of the execution phase, the mission
clock tau, the join, the mode and the fleet's line.

``MissionSupervisor`` holds one immutable ``SupervisorState`` and moves it through the phase
machine's table (``machine``): one method per event, each replacing the state with the one the
transition returns (or raising the refusal, with its code, and changing nothing). Every read is
a view of the current state (``view``). All times are node-clock seconds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...errors import InspectionRejected, Refusal
from ..formation.inspection import InspectionRequest
from ..formation.progress import LeaderProgress
from . import view
from .clock import MissionClock
from .health import FleetHealth
from .inspections import Acceptance
from .machine import Event, step
from .reference import FlightPlan
from .restore import LiveSetpoints
from .schedule import SortieSchedule
from .snapshot import Mode, Snapshot
from .state import SupervisorSettings, SupervisorState

__all__ = ["Acceptance", "MissionSupervisor", "Refusal", "SupervisorSettings"]


class MissionSupervisor:
    """The phase machine with its current state (``state``, immutable; read it, never set it)."""

    def __init__(self, settings: SupervisorSettings, now: float = 0.0) -> None:
        self.settings = settings
        self.state = SupervisorState(clock=MissionClock.hold(now, 0.0))
        self.health_changed = False  # health changed since the node last published the state

    def _step(self, event: Event, now: float, *args):
        self.state, answer = step(self.state, self.settings, event, now, *args)
        return answer

    # --- reading ------------------------------------------------------------------------------

    def __getattr__(self, name: str):
        """Every field of the state reads through (phase, clock, join, active, revision, ...)."""
        if name != "state" and name in SupervisorState.__dataclass_fields__:
            return getattr(self.state, name)
        raise AttributeError(name)

    @property
    def mode(self) -> Mode:
        return view.mode(self.state)

    def tau(self, now: float) -> float:
        return self.state.tau(now)

    def rate(self, now: float) -> float:
        return self.state.rate(now)

    def progress(self, now: float) -> LeaderProgress | None:
        return view.progress(self.state, now)

    def snapshot(self, now: float) -> Snapshot:
        return view.snapshot(self.state, self.settings, now)

    def positions(self, now: float) -> np.ndarray | None:
        """Where the formation law puts every agent now (None without a plan)."""
        return view.positions(self.state, self.settings, now)

    # --- events -------------------------------------------------------------------------------

    def load(self, plan: FlightPlan, now: float) -> str:
        """Take a new plan (READY); the same plan again changes nothing. Refused while a mission
        is executing or paused: the parameter lock's last line of defence."""
        return self._step(Event.LOAD, now, plan)

    def execute(self, now: float, plan_id: str = "", start_time: float = 0.0, goal_attached: bool = False) -> str:
        """Start the mission; or, when it runs with no goal attached (its goal was lost with a
        restart of this node), take it over (a paused one resumes)."""
        return self._step(Event.EXECUTE, now, plan_id, start_time, goal_attached)

    def pause(self, now: float, reason: str = "paused by the operator", fault: bool = False) -> str:
        return self._step(Event.PAUSE, now, reason, fault)

    def resume(self, now: float) -> str:
        return self._step(Event.RESUME, now)

    def abort(self, now: float, reason: str = "aborted by the operator") -> str:
        return self._step(Event.ABORT, now, reason)

    def update(self, now: float) -> list[str]:
        """Advance to ``now``: end of a join, of a ramp, of the plan, and the inspection schedule.
        Returns what changed, for the log."""
        return self._step(Event.TICK, now)

    def observe(self, now: float, health: FleetHealth, poses: np.ndarray) -> list[str]:
        """Take the fleet's health and last reported camera centres (N, 3; NaN where none)."""
        before = self.state.health
        events = self._step(Event.OBSERVE, now, health, poses)
        self.health_changed = (
            before is None
            or before.closed_loop != health.closed_loop
            or not np.array_equal(before.health, health.health)
        )
        return events

    def request(self, request: InspectionRequest, now: float) -> Acceptance:
        """Accept an inspection (mode INSPECTION) or raise InspectionRejected with the rule;
        nothing changes on rejection but ``last_rejection``."""
        try:
            return self._step(Event.INSPECT, now, request)
        except InspectionRejected as exc:
            self.state = replace(self.state, last_rejection=str(exc), last_rejection_code=int(exc.rule))
            raise

    def cancel(self, now: float) -> str:
        """End the running inspection: the formation returns to surveillance."""
        return self._step(Event.CANCEL, now)

    def begin_refly(self, now: float) -> str:
        """mission/plan_refly was asked for: refused while a mission runs; until the re-fly plan
        arrives (``load``) or ``end_refly``, no goal starts the plan in hand."""
        return self._step(Event.REFLY, now)

    def sorties(self, now: float, schedule: SortieSchedule | None, plan_id: str) -> str:
        """The optimiser's split of plan ``plan_id`` (None: an unlimited battery, one flight)."""
        return self._step(Event.SORTIES, now, schedule, plan_id)

    def meter(self, now: float, setpoints: np.ndarray | None, battery: np.ndarray) -> None:
        """Integrate the energy over the setpoints up to ``now`` and take the batteries' reports
        ((N,) [J] left, NaN where none is fresh); changes no revision."""
        self._step(Event.METER, now, setpoints, battery)

    def end_refly(self, now: float, why: str) -> str:
        return self._step(Event.REFLY_ENDED, now, why)

    def adopt(self, plan: FlightPlan, now: float, live: LiveSetpoints, why: str) -> str:
        """A restart without a usable state file: ``plan`` loaded with the fleet held at its live
        setpoints (PAUSED at the stream's tau when a mission of that plan was under way)."""
        return self._step(Event.ADOPT, now, plan, live, why)

    def restore(self, record: Snapshot, plan: FlightPlan, now: float, live: bool, ahead: float = 0.0) -> str:
        """Take back a recorded state for the same plan after a restart (see ``restore``); a
        record of another plan is discarded and the plan loaded READY."""
        if record.plan_id != plan.plan_id:
            self.load(plan, now)
            return (
                f"recorded state is for plan {record.plan_id[:12]}, the current plan is {plan.plan_id[:12]}: "
                "starting READY"
            )
        return self._step(Event.RESTORE, now, record, plan, live, ahead)
