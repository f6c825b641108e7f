"""trajectory_optimiser: mission/waypoints -> mission/leader_trajectory and mission/leader_path.

Solves the constrained minimum-jerk trajectory of the virtual leader for every waypoint list
received. The trajectory's header stamp is the mission start (its time 0): the reception time
plus `trajectory.start_delay`. An infeasible or failed solve is logged and the previous
trajectory stays published.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from nav_msgs.msg import Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from formation_msgs.msg import PolynomialTrajectory

from ..core.config import TRAJECTORY, mission_config
from ..core.coverage import plan_from_waypoints
from ..core.errors import MissionError
from ..core.trajectory import TrajectorySettings, optimise_trajectory
from ..ros import params
from ..ros.conversions import leader_path, path_to_waypoints, trajectory_to_msg
from ..ros.qos import LATCHED
from ._main import run

START_DELAY = "trajectory.start_delay"
PATH_DT = "trajectory.path_dt"


class TrajectoryOptimiser(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(TRAJECTORY, **kwargs)
        params.declare(self, TRAJECTORY)
        self._settings = self._settings_from(params.current(self, TRAJECTORY))
        params.on_change(self, TRAJECTORY, self._update_settings)
        self._traj_pub = self.create_publisher(PolynomialTrajectory, "mission/leader_trajectory", LATCHED)
        self._path_pub = self.create_publisher(Path, "mission/leader_path", LATCHED)
        self._pending: Path | None = None
        self.create_subscription(Path, "mission/waypoints", self._on_waypoints, LATCHED)
        # With use_sim_time the clock reads 0 until /clock arrives; a mission must not start at
        # t0 = 0, so waypoints wait (on a wall-clock timer) until the clock is set.
        self.create_timer(0.1, self._retry, clock=Clock(clock_type=ClockType.STEADY_TIME))

    @staticmethod
    def _settings_from(values: dict[str, Any]) -> TrajectorySettings:
        return mission_config(values).trajectory

    def _update_settings(self, values: dict[str, Any]) -> None:
        self._settings = self._settings_from(values)

    def _retry(self) -> None:
        if self._pending is not None and self.get_clock().now().nanoseconds > 0:
            msg, self._pending = self._pending, None
            self._on_waypoints(msg)

    def _on_waypoints(self, msg: Path) -> None:
        log = self.get_logger()
        if self.get_clock().now().nanoseconds == 0:
            self._pending = msg
            return
        try:
            xy, headings, altitude = path_to_waypoints(msg)
            plan = plan_from_waypoints(xy, headings)
            settings = dataclasses.replace(self._settings, altitude=altitude)
            traj = optimise_trajectory(plan, settings)
        except (MissionError, ValueError) as exc:
            log.error(f"no new trajectory for the {len(msg.poses)} waypoints received, keeping the previous one: {exc}")
            return
        start = self.get_clock().now().nanoseconds * 1e-9 + float(self.get_parameter(START_DELAY).value)
        self._traj_pub.publish(
            trajectory_to_msg(traj, start, settings.max_speed, settings.max_acceleration, plan.swath)
        )
        self._path_pub.publish(leader_path(traj, start, float(self.get_parameter(PATH_DT).value)))
        t = traj.timings
        log.info(
            f"trajectory through {len(xy)} waypoints: {len(traj.polynomial.durations)} segments, "
            f"{traj.duration:.1f} s; solve {t['total'] * 1000:.1f} ms, {traj.cut_rounds} cut rounds, "
            f"{traj.stretch_rounds} stretching rounds; dense check max speed {traj.max_speed:.3f} m/s "
            f"(limit {settings.max_speed:g}), max acceleration {traj.max_acceleration:.3f} m/s^2 "
            f"(limit {settings.max_acceleration:g})"
        )


def main(args: list[str] | None = None) -> None:
    run(TrajectoryOptimiser, args)
