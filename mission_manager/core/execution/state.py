"""The supervisor's state as one immutable value (SPEC sections 5, 8, 9).

``SupervisorState`` holds everything the mission supervisor knows: the plan (with the frames
derived from it once), the phase, the mission clock, the join, the layout transition, the
inspection and the fleet (who shares the swath, where the others hold, their health). Every
transition of the phase machine (``machine``) takes one and returns a new one; nothing changes
one in place. An action works on a ``Draft`` — a mutable copy of the fields — which the machine
freezes into the next state, checks against the phase table and numbers (``revision``).

Arrays inside are never mutated: an action that changes one assigns a new array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np

from ...parameters import default
from ..coverage.lanes import SweepFrame
from ..coverage.route import Router
from ..formation.join import Join
from ..formation.progress import reference_frame
from ..formation.transition import LayoutTransition
from .clock import MissionClock
from .health import FleetHealth
from .reference import FlightPlan, join_router
from .schedule import BatteryReports, SortieSchedule
from .snapshot import Inspection, Phase, SlowDown


@dataclass(frozen=True)
class SupervisorSettings:
    """The supervisor's own parameters (everything else comes with the plan)."""

    gap_rule: bool = default("formation.gap_rule")
    transition: str = default("formation.transition")  # or "paper"
    lead_distance: float = default("inspection.lead_distance")
    join_layer_spacing: float = default("mission.join_layer_spacing")
    slot_tolerance: float = default("fleet.slot_tolerance")  # a joined UAV is in its slot within this [m]
    join_timeout: float = default(
        "fleet.join_timeout"
    )  # wait this long for the slots, then go without the late ones [s]
    clock_lead: float = default("supervisor.clock_lead")  # a change takes effect this long after it is decided [s]
    auto_swap: bool = default("mission.auto_swap")  # LANDED: the next sortie takes off after energy.swap_time

    @property
    def paper(self) -> bool:
        """The paper's first-order layout changes (formation.transition: paper): no rate bound."""
        return self.transition == "paper"

    def limits(self, rate: float, accel: float) -> tuple[float, float]:
        """The bounds of a layout change's lambda profile: ``rate`` and ``accel`` when smooth, none
        in the paper's transitions (the one place the two kinds differ)."""
        return (math.inf, math.inf) if self.paper else (rate, accel)


@dataclass(frozen=True)
class PlanFrames:
    """What the supervisor derives from a plan once: the sweep frame of its lane 0 (lanes, along-
    track positions) and the router of the joins' level paths round the no-fly holes."""

    sweep: SweepFrame
    join_router: Router | None
    plan: FlightPlan | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, plan: FlightPlan) -> PlanFrames:
        return cls(reference_frame(plan.reference), join_router(plan.geometry), plan)

    @cached_property
    def frame_times(self) -> list[np.ndarray]:
        """Photo mode: every UAV's planned frame times (``planning.frames``), laid the first
        time an inspection needs them (a slow-down is planned over them)."""
        from ..planning.frames import frame_schedule  # the planning stage builds on this one

        return [e.samples[:, 0] for e in frame_schedule(self.plan.geometry, self.plan)]


@dataclass(frozen=True)
class SupervisorState:
    """Everything the supervisor knows; all times are node-clock seconds."""

    plan: FlightPlan | None = None
    frames: PlanFrames | None = None
    phase: Phase = Phase.IDLE
    reason: str = "no plan received yet"
    clock: MissionClock = field(default_factory=lambda: MissionClock.hold(0.0, 0.0))
    hold: np.ndarray | None = None  # (N, 3) where the agents hold when not at their slots
    join: Join | None = None
    join_mission_time: float = 0.0  # tau the join leads to
    transition: LayoutTransition | None = None
    inspection: Inspection | None = None
    inspections: int = 0  # inspections accepted so far (their ids)
    last_rejection: str = ""
    last_rejection_code: int = 0
    stop_target: Phase = Phase.PAUSED  # what PAUSING ends in: PAUSED, or ABORTED
    stop_reason: str = ""  # the reason PAUSING ends with
    fault: str = ""  # reason of a pause the supervisor made for a fault (cleared on resume)
    revision: int = 0  # bumped by every transition that changes what the snapshot describes
    # The fleet (SPEC section 9): who shares the swath, where the others hold, their health.
    active: np.ndarray = field(default_factory=lambda: np.ones(0, dtype=bool))
    lost_hold: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    health: FleetHealth | None = None
    poses: np.ndarray | None = None  # (N, 3) last reported camera centres (NaN where none)
    respread_pending: bool = False  # re-spread the line over the active UAVs when the layout rests
    waiting_since: float | None = None  # the join has ended, waiting for the UAVs in their slots
    # READY: the agents whose hold was checked against a pose
    posed_hold: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    loss_note: str = ""  # the last loss, said again in the reason of the re-spread it causes
    # mission/plan_refly was accepted and its plan has not arrived yet: no goal starts the old one
    replanning: bool = False
    # Sorties (SPEC section 12, ``sorties``): the optimiser's split of the plan (None: one flight)
    schedule: SortieSchedule | None = None
    split_known: bool = False  # the split of this plan has arrived (a goal waits for it)
    sortie: int = 0  # 1-based sortie flying or last flown; 0 before the first take-off
    landing_phase: Phase = Phase.LANDED  # what RETURNING ends in
    tau_reached: float = 0.0  # mission time at which the last sortie left the line
    landed_since: float | None = None  # node time of the touch-down (energy.swap_time counts from it)
    energy_used: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,) [J] since the take-off
    batteries: BatteryReports | None = None  # the latest reports since the take-off
    metered: tuple[float, np.ndarray] | None = None  # (node time, setpoints) the energy was last integrated to
    # Photo mode (SPEC section 13, ``slowdown``): the clock's slow-downs for inspections' frames, in order
    slowdowns: tuple[SlowDown, ...] = ()

    def tau(self, now: float) -> float:
        """Mission time at node time ``now`` (the join's target while joining)."""
        return self.join_mission_time if self.join is not None else float(self.clock.tau(now))

    def rate(self, now: float) -> float:
        return 0.0 if self.join is not None else float(self.clock.rate(now))


FIELDS = tuple(f.name for f in fields(SupervisorState))


class Draft:
    """A mutable copy of a ``SupervisorState`` for one action (the same fields by name);
    ``freeze`` gives the next state. ``changed``: the action changed what the snapshot
    describes (the machine then bumps the revision)."""

    def __init__(self, state: SupervisorState) -> None:
        for name in FIELDS:
            setattr(self, name, getattr(state, name))
        self.changed = False

    def freeze(self) -> SupervisorState:
        return SupervisorState(**{name: getattr(self, name) for name in FIELDS})

    tau = SupervisorState.tau
    rate = SupervisorState.rate
