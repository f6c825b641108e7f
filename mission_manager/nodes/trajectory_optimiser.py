"""trajectory_optimiser: mission/waypoints + mission/geometry -> mission/leader_trajectory and
mission/leader_path.

Solves the constrained minimum-jerk trajectory of the virtual leader for the latest waypoints,
paired with the geometry of the same digest, and publishes it as a timeless plan named by its
content hash (plan_id): the same waypoints and settings give a byte-identical message, so a
restart republishes the same plan and nothing changes downstream. The solve runs in a worker
thread, so the executor (and, in `bringup`, every other node) keeps its rate. An infeasible
solve is logged and the previous trajectory stays published; a new plan is held back while a
mission is executing or paused (the parameter lock) and published once it is not.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from nav_msgs.msg import Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from formation_msgs.msg import MissionGeometry, PolynomialTrajectory

from ..core.config import TRAJECTORY, trajectory_settings
from ..core.errors import MissionError
from ..core.plan import build_flight_plan, check_envelope, line_swing
from ..core.trajectory import optimise_trajectory
from ..ros import params
from ..ros.conversions import (
    leader_path,
    msg_to_geometry,
    msg_to_plan,
    msg_to_waypoints,
    plan_to_msg,
    waypoints_digest,
)
from ..ros.lock import PlanLock
from ..ros.qos import LATCHED
from ._main import run

NAME = TRAJECTORY
PATH_DT = "trajectory.path_dt"


def solve(path: Path, geometry_msg: MissionGeometry, values: dict[str, Any]) -> tuple[PolynomialTrajectory, Path, str]:
    """The trajectory and leader-path messages for these waypoints, geometry and settings, and
    a log line (pure: runs in the worker thread). Raises MissionError with the reason."""
    coverage, altitude = msg_to_waypoints(path)
    geometry = msg_to_geometry(geometry_msg)
    settings, frame = trajectory_settings(values, altitude)
    check_envelope(geometry, settings)
    traj = optimise_trajectory(coverage, settings, line_swing(geometry, frame))
    plan, _ = build_flight_plan(traj, geometry, settings, frame)
    msg = plan_to_msg(
        plan,
        coverage.swath,
        traj.max_speed,
        traj.max_acceleration,
        traj.stretch_rounds,
        traj.length,
        geometry_msg.waypoints_digest,
    )
    t = traj.timings
    line = (
        f"plan {plan.plan_id[:12]}: {len(coverage.waypoints)} waypoints, {len(traj.polynomial.durations)} segments, "
        f"{traj.duration:.1f} s, {traj.length / 1000:.2f} km flown; solve {t['total'] * 1000:.1f} ms, "
        f"{traj.cut_rounds} cut rounds, {traj.stretch_rounds} stretching rounds; dense check max speed "
        f"{traj.max_speed:.3f} m/s (limit {settings.max_speed:g}), max acceleration {traj.max_acceleration:.3f} m/s^2 "
        f"(limit {settings.max_acceleration:g})"
    )
    return msg, leader_path(plan, float(values[PATH_DT])), line


class TrajectoryOptimiser(Node):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        params.declare(self, NAME)
        self._lock = PlanLock(self)
        params.on_change(self, NAME, self._check_settings, self._lock.why, unlocked_names=(PATH_DT,))
        self.add_post_set_parameters_callback(lambda _p: self._request_solve())
        self._traj_pub = self.create_publisher(PolynomialTrajectory, "mission/leader_trajectory", LATCHED)
        self._path_pub = self.create_publisher(Path, "mission/leader_path", LATCHED)
        self._waypoints: Path | None = None
        self._geometries: dict[str, MissionGeometry] = {}
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="solve")
        self._running: Future | None = None
        self._queued = False
        self._held: tuple[PolynomialTrajectory, Path] | None = None  # a new plan waiting for the lock
        self._published: tuple[PolynomialTrajectory, Path] | None = None
        self._solved_key: tuple | None = None
        self._running_key: tuple | None = None
        self.create_subscription(Path, "mission/waypoints", self._on_waypoints, LATCHED)
        self.create_subscription(MissionGeometry, "mission/geometry", self._on_geometry, LATCHED)
        self.create_timer(0.05, self._poll, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _check_settings(self, values: dict[str, Any]) -> None:
        trajectory_settings(values)

    def _on_geometry(self, msg: MissionGeometry) -> None:
        self._geometries[msg.waypoints_digest] = msg
        while len(self._geometries) > 8:
            self._geometries.pop(next(iter(self._geometries)))
        self._request_solve()

    def _on_waypoints(self, msg: Path) -> None:
        self._waypoints = msg
        self._request_solve()

    def _request_solve(self) -> None:
        if self._running is not None:
            self._queued = True  # solve again with the newest inputs when this one is done
            return
        if self._waypoints is None:
            return
        digest = waypoints_digest(self._waypoints)
        geometry = self._geometries.get(digest)
        if geometry is None:
            self.get_logger().info("waypoints received, waiting for the mission/geometry of their digest")
            return
        values = params.current(self, NAME)
        key = (digest, tuple(sorted((k, str(v)) for k, v in values.items() if k != PATH_DT)))
        if key == self._solved_key and self._published is not None:
            # The same inputs give the same plan: only the leader path's sampling may differ.
            traj = self._published[0]
            self._publish(traj, leader_path(msg_to_plan(traj), float(values[PATH_DT])))
            return
        self._running = self._worker.submit(solve, self._waypoints, geometry, values)
        self._running_key = key

    def _poll(self) -> None:
        """Collect a finished solve (in the executor thread) and publish what the lock allows."""
        if self._running is not None and self._running.done():
            future, self._running = self._running, None
            try:
                msg, path, line = future.result()
            except MissionError as exc:
                self.get_logger().error(f"no new trajectory, keeping the previous one: {exc} [{exc.code}]")
                self._solved_key = None
            else:
                self._solved_key = self._running_key
                self.get_logger().info(line)
                self._offer(msg, path)
            if self._queued:
                self._queued = False
                self._request_solve()
        if self._held is not None and self._lock.why() is None:
            (msg, path), self._held = self._held, None
            self.get_logger().info(f"mission no longer locked: publishing the held plan {msg.plan_id[:12]}")
            self._publish(msg, path)

    def _offer(self, msg: PolynomialTrajectory, path: Path) -> None:
        """Publish a solved plan, unless it would replace the executing one."""
        why = self._lock.why()
        if why and msg.plan_id != self._lock.plan_id:
            self._held = (msg, path)
            self.get_logger().warning(f"new plan {msg.plan_id[:12]} held back: {why}")
            return
        self._publish(msg, path)

    def _publish(self, msg: PolynomialTrajectory, path: Path) -> None:
        self._published = (msg, path)
        self._traj_pub.publish(msg)
        self._path_pub.publish(path)

    def destroy_node(self) -> None:
        self._worker.shutdown(wait=False, cancel_futures=True)
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run(TrajectoryOptimiser, args)
