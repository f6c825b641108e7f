"""What mission/state carries (formation_msgs/MissionState): the execution phase, the mode,
the mission clock, the hold, the join, the layout transition and the active inspection.

A ``Snapshot`` plus the plan describes the formation at every instant (``reference``), so a
consumer extrapolates between messages and a restarted node loses nothing; the same record is
what ``persistence`` writes to the state file.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from ..formation.join import Join
from ..formation.law import Layout
from ..formation.transition import LayoutTransition
from .clock import MissionClock


class Phase(IntEnum):
    """Values shared with formation_msgs MissionState.PHASE_*."""

    IDLE = 0
    READY = 1
    EXECUTING = 2
    PAUSING = 3
    PAUSED = 4
    COMPLETE = 5
    ABORTED = 6
    RETURNING = 7
    LANDED = 8


#: Phases in which the plan must not change (the parameter lock, SPEC section 8).
LOCKED = (Phase.EXECUTING, Phase.PAUSING, Phase.PAUSED, Phase.RETURNING, Phase.LANDED)


class Mode(IntEnum):
    """Values shared with formation_msgs MissionState.MODE_*."""

    IDLE = 0
    SURVEILLANCE = 1
    INSPECTION = 2
    COMPLETE = 3


class TransitionMode(IntEnum):
    """Values shared with formation_msgs MissionState.TRANSITION_*."""

    SMOOTH = 0
    PAPER = 1


@dataclass(frozen=True)
class Inspection:
    """An accepted request, where its area lies and when the formation serves it."""

    id: int
    center: np.ndarray  # (2,) map frame [m]
    length: float
    side: int  # eta
    offset: float  # d: signed cross-track distance lane centre -> area centre [m]
    assigned_ids: tuple[int, ...]
    lane: int
    layout: Layout
    near_time: float  # mission time the leader reaches the area's near edge [s]
    far_time: float  # ... and passes its far edge [s]
    transition_start: float  # mission time the transition into the layout starts [s]
    transition_end: float  # ... and ends [s]
    back_rate: float = 1.0  # lambda profile bounds of the return to surveillance
    back_accel: float = 1.0


@dataclass(frozen=True)
class SlowDown:
    """One inspection's slow-down in photo mode (``slowdown``): the clock ramps towards ``rate`` from mission time
    ``ramp_from`` (the acceptance) and runs at it over [``start``, ``end``]; then back to 1."""

    rate: float
    ramp_from: float
    start: float
    end: float


@dataclass(frozen=True)
class FleetStatus:
    """Which agents share the swath, where the others hold, and how healthy each is (SPEC 9)."""

    active: np.ndarray  # (N,) bool
    lost_hold: np.ndarray  # (N, 3) where an inactive agent holds (rows of active agents unused)
    health: np.ndarray  # (N,) Health values
    reasons: tuple[str, ...] = ()
    closed_loop: bool = False

    @property
    def all_active(self) -> bool:
        return bool(self.active.all())


@dataclass(frozen=True)
class SortieStatus:
    """Where the mission stands in its sorties and every agent's energy (SPEC section 12)."""

    sortie: int  # 1-based; 0 before the first take-off
    count: int  # sorties in all as it now stands
    landing_phase: Phase  # what RETURNING ends in
    leaving: bool  # PAUSING stops the line to return home
    used: np.ndarray  # (N,) [J] since the last take-off
    remaining: np.ndarray  # (N,) [J] left in the battery
    measured: np.ndarray  # (N,) bool: remaining from a battery report, else the model's prediction


@dataclass(frozen=True)
class Snapshot:
    """The supervisor's state at ``stamp`` (node clock)."""

    stamp: float
    phase: Phase
    mode: Mode
    reason: str
    plan_id: str
    duration: float
    lane: int
    clock: MissionClock  # mission time, or join time while joining
    hold: np.ndarray | None  # (N, 3) held positions when not at the slots
    join: Join | None
    join_mission_time: float
    transition: LayoutTransition | None
    transition_mode: TransitionMode
    inspection: Inspection | None
    inspections: int
    last_rejection: str = ""
    last_rejection_code: int = 0
    revision: int = 0
    fleet: FleetStatus | None = None  # None: open loop, every agent active
    sorties: SortieStatus | None = None  # None: an unlimited battery, one flight
    slowdowns: tuple[SlowDown, ...] = ()  # photo mode: the clock's slow-downs for inspections' frames

    @property
    def joining(self) -> bool:
        return self.join is not None

    def mission_time(self, t: float) -> float:
        """tau at node time t (the join's target mission time while joining)."""
        return self.join_mission_time if self.joining else float(self.clock.tau(t))

    def time_rate(self, t: float) -> float:
        """r at node time t (0 while joining: tau does not run yet)."""
        return 0.0 if self.joining else float(self.clock.rate(t))
