"""The whole offline pipeline: parameters -> coverage -> trajectory -> formation (paper Fig. 2)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .config import MissionConfig
from .coverage import CoveragePlan, plan_coverage
from .formation import footprint_intervals, rotate, surveillance_layout
from .progress import formation_yaw
from .trajectory import LeaderTrajectory, optimise_trajectory


@dataclass(frozen=True)
class AgentFlight:
    """The ideal surveillance flight of one camera centre, sampled."""

    id: int
    coverage_length: float
    footprint_width: float
    altitude: float
    gsd: float
    samples: np.ndarray  # (k, 5): t, x, y, z, yaw


@dataclass(frozen=True)
class MissionPlan:
    config: MissionConfig
    coverage: CoveragePlan
    trajectory: LeaderTrajectory
    agents: tuple[AgentFlight, ...]
    solve_time: float  # wall time of coverage + trajectory + formation [s]


def surveillance_flights(config: MissionConfig, trajectory: LeaderTrajectory, dt: float) -> tuple[AgentFlight, ...]:
    """Every agent's camera-centre track in surveillance (formation settled at L / N each)."""
    t = np.arange(0.0, trajectory.duration + 0.5 * dt, dt)
    t[-1] = min(t[-1], trajectory.duration)
    sigma = trajectory.polynomial.evaluate(t)
    yaw = np.asarray(formation_yaw(trajectory, t, config.formation_frame), dtype=float)
    layout = surveillance_layout(config.fleet_size, config.swath)
    lengths = layout.targets
    x = footprint_intervals(lengths, config.swath, layout.side).mean(axis=1)  # centres in F
    h = np.asarray(config.camera.altitude(lengths), dtype=float)
    flights = []
    for i in range(config.fleet_size):
        offset = np.array([x[i], 0.0, 0.0])
        xy = sigma[:, :2] + rotate(yaw, np.broadcast_to(offset, (len(t), 3)))[:, :2]
        samples = np.column_stack([t, xy, np.full(len(t), h[i]), yaw])
        flights.append(
            AgentFlight(
                i + 1,
                float(lengths[i]),
                float(config.camera.footprint_width(lengths[i])),
                float(h[i]),
                float(config.camera.gsd(lengths[i])),
                samples,
            )
        )
    return tuple(flights)


def plan_mission(config: MissionConfig, sample_dt: float = 1.0) -> MissionPlan:
    """Coverage path, leader trajectory and the formation's surveillance flight."""
    start = time.perf_counter()
    coverage = plan_coverage(config.polygon, config.swath, config.spacing)
    trajectory = optimise_trajectory(coverage, config.trajectory)
    agents = surveillance_flights(config, trajectory, sample_dt)
    return MissionPlan(config, coverage, trajectory, agents, time.perf_counter() - start)
