"""Small factories of real plans and supervisors for the core tests (no ROS)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mission_manager.core.execution.schedule import SortieSchedule
from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
from mission_manager.core.mission.camera import Camera
from mission_manager.core.planning.config import mission_config
from mission_manager.core.planning.plan import MissionPlan, plan_mission

SMALL = {
    "area.polygon": [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0],
    "fleet.size": 5,
    "quality.coverage_length": 200.0,
}
PAPER = {
    "area.polygon": [0.0, 0.0, 6200.0, 0.0, 6600.0, 5400.0, 2800.0, 6400.0, -300.0, 4800.0],
    "fleet.size": 7,
    "quality.coverage_length": 500.0,
    "limits.max_altitude": 260.0,
    "camera.horizontal_fov": math.radians(42.0),
}


@lru_cache(maxsize=8)
def _plan(items: tuple) -> MissionPlan:
    return plan_mission(mission_config(dict(items)))


def mission(**overrides) -> MissionPlan:
    """The small test mission (1.5 km x 0.6 km, L = 200 m, 5 UAVs), planned once per settings."""
    values = {**SMALL, **overrides}
    return _plan(tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in values.items())))


def paper_mission(**overrides) -> MissionPlan:
    values = {**PAPER, **overrides}
    return _plan(tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in values.items())))


def supervisor(
    plan: MissionPlan | None = None, now: float = 10.0, schedule: SortieSchedule | None = None, **settings
) -> MissionSupervisor:
    """A supervisor with ``plan`` loaded (READY) at node time ``now`` and its split into sorties
    (``schedule``; None: an unlimited battery, one flight) in."""
    sup = MissionSupervisor(SupervisorSettings(**settings), now - 1.0)
    load(sup, (plan or mission()).flight, now, schedule)
    return sup


def load(sup: MissionSupervisor, flight, now: float, schedule: SortieSchedule | None = None) -> str:
    """``flight`` arrives (READY) with its split (``schedule``; None: one flight), as the
    trajectory optimiser publishes both."""
    line = sup.load(flight, now)
    sup.sorties(now, schedule, flight.plan_id)
    return line


def run(sup: MissionSupervisor, t0: float, t1: float, dt: float = 0.05) -> float:
    """Advance the supervisor's clock from t0 to t1 in steps of dt; returns t1."""
    for t in np.arange(t0 + dt, t1 + 1e-9, dt):
        sup.update(float(t))
    return t1


def camera() -> Camera:
    return mission().config.camera
