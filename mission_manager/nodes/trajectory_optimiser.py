"""trajectory_optimiser: mission/waypoints + mission/geometry -> mission/leader_trajectory,
mission/leader_path and mission/sorties.

Solves the constrained minimum-jerk trajectory of the virtual leader for the latest waypoints,
paired with the geometry of the same digest, and publishes it as a timeless plan named by its
content hash (plan_id): the same waypoints and settings give a byte-identical message, so a
restart republishes the same plan and nothing changes downstream. The solve runs in a worker
thread, so the executor (and, in `bringup`, every other node) keeps its rate. An infeasible
solve is logged and the previous trajectory stays published; a new plan is held back while a
mission is executing or paused (the parameter lock) and published once it is not.

It owns the split of the plan into sorties (SPEC section 12: energy.*, fleet.home*): with the
plan it publishes mission/sorties (std_msgs/String, transient local), the JSON of
``mission-plan``'s sorties for that plan id without the samples. A plan no sortie can fly (part
of the line beyond a battery's reach from home) is refused like an infeasible trajectory, with
its code [SORTIE_INFEASIBLE].
"""

from __future__ import annotations

import json
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any

import numpy as np
from nav_msgs.msg import Path
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from formation_msgs.msg import MissionGeometry, PolynomialTrajectory

from ..core.planning.config import TRAJECTORY, sortie_settings, trajectory_settings
from ..core.planning.plan import build_flight_plan, check_envelope, solve_received
from ..core.planning.sorties import sorties_document, split_plan
from ..errors import MissionError
from ..ros import params
from ..ros.background import Background
from ..ros.conversions import (
    leader_path,
    msg_to_geometry,
    msg_to_plan,
    plan_to_msg,
    waypoints_digest,
    waypoints_from_arrays,
)
from ..ros.lock import PlanLock
from ..ros.node import QuietNode
from ..ros.path_cdr import read_path
from ..ros.qos import LATCHED
from ._main import run

NAME = TRAJECTORY
PATH_DT = "trajectory.path_dt"


def settings_key(values: dict[str, Any]) -> tuple:
    """What a plan depends on besides the waypoints (the leader path's sampling excluded)."""
    return tuple(sorted((k, str(v)) for k, v in values.items() if k != PATH_DT))


@dataclass
class Solved:
    """What the worker gives back: the inputs it was solved for, the plan, its messages
    serialised, and a log line."""

    raw: bytes = b""
    settings: tuple = ()
    msg: PolynomialTrajectory | None = None
    trajectory: bytes = b""
    path: bytes = b""
    line: str = ""
    sorties: bytes = b""  # mission/sorties, serialised


def solve(raw_path: bytes, geometries: dict[str, MissionGeometry], values: dict[str, Any]) -> Solved:
    """Everything heavy, in the worker thread: deserialise the waypoints, pair them with the
    geometry of their digest, solve, serialise the trajectory and the leader path. Returns an
    ``Solved`` without a plan while the geometry is missing; raises MissionError with the
    reason when no trajectory can be made."""
    waypoints = read_path(raw_path)  # vectorised: deserialising 18 000 poses would hold the GIL 0.4 s
    digest = waypoints_digest(waypoints)
    geometry_msg = geometries.get(digest)
    if geometry_msg is None:
        return Solved(line="waypoints received, waiting for the mission/geometry of their digest")
    coverage, altitude = waypoints_from_arrays(waypoints)
    geometry = msg_to_geometry(geometry_msg)
    settings, frame = trajectory_settings(values, altitude)
    check_envelope(geometry, settings)
    traj = solve_received(coverage, geometry, settings, frame)
    plan, _ = build_flight_plan(traj, geometry, settings, frame)
    msg = plan_to_msg(
        plan, coverage.swath, traj.max_speed, traj.max_acceleration, traj.stretch_rounds, traj.length, digest
    )
    t = traj.timings
    line = (
        f"plan {plan.plan_id[:12]}: {len(coverage.waypoints)} waypoints, {len(traj.polynomial.durations)} segments, "
        f"{traj.duration:.1f} s, {traj.length / 1000:.2f} km flown; solve {t['total'] * 1000:.1f} ms, "
        f"{traj.cut_rounds} cut rounds, {traj.stretch_rounds} stretching rounds; dense check max speed "
        f"{traj.max_speed:.3f} m/s (limit {settings.max_speed:g}), max acceleration {traj.max_acceleration:.3f} m/s^2 "
        f"(limit {settings.max_acceleration:g})"
    )
    sorties = split_plan(plan, coverage.waypoints[0], sortie_settings(values))
    if np.isfinite(sorties.usable):
        line += f"; {len(sorties.sorties)} sortie(s), {sorties.total_time / 60:.1f} min in all"
    document = {"plan_id": plan.plan_id, **sorties_document(sorties, plan)}
    sorties_raw = serialize_message(String(data=json.dumps(document, allow_nan=False)))
    path = serialize_message(leader_path(plan, float(values[PATH_DT])))
    return Solved(raw_path, settings_key(values), msg, serialize_message(msg), path, line, sorties_raw)


def resample(solved: Solved, values: dict[str, Any]) -> Solved:
    """The same plan with the leader path sampled anew (a trajectory.path_dt change)."""
    path = serialize_message(leader_path(msg_to_plan(solved.msg), float(values[PATH_DT])))
    return Solved(solved.raw, solved.settings, solved.msg, solved.trajectory, path, "", solved.sorties)


class TrajectoryOptimiser(QuietNode):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        params.declare(self, NAME)
        # A held plan goes out once mission/state opens the lock.
        self._lock = PlanLock(self, lambda _phase, _plan_id: self._poll())
        params.on_change(self, NAME, self._check_settings, self._lock.why)  # path_dt: resampled at once
        self.add_post_set_parameters_callback(lambda _p: self._request_solve())
        self._traj_pub = self.create_publisher(PolynomialTrajectory, "mission/leader_trajectory", LATCHED)
        self._path_pub = self.create_publisher(Path, "mission/leader_path", LATCHED)
        self._sorties_pub = self.create_publisher(String, "mission/sorties", LATCHED)
        self._waypoints: bytes | None = None
        self._geometries: dict[str, MissionGeometry] = {}
        self._worker = Background(self, "solve", self._poll)
        self._running: Future | None = None
        self._queued = False
        self._held: Solved | None = None  # a new plan waiting for the lock to open
        self._published: Solved | None = None
        self._waiting_logged = False
        # Waypoints arrive serialised: a large Path is turned into Python objects in the worker.
        self.create_subscription(Path, "mission/waypoints", self._on_waypoints, LATCHED, raw=True)
        self.create_subscription(MissionGeometry, "mission/geometry", self._on_geometry, LATCHED)

    def _check_settings(self, values: dict[str, Any]) -> None:
        trajectory_settings(values)
        sortie_settings(values)

    def _on_geometry(self, msg: MissionGeometry) -> None:
        self._geometries[msg.waypoints_digest] = msg
        while len(self._geometries) > 8:
            self._geometries.pop(next(iter(self._geometries)))
        self._request_solve()

    def _on_waypoints(self, raw: bytes) -> None:
        self._waypoints = raw
        self._waiting_logged = False
        self._request_solve()

    def _request_solve(self) -> None:
        if self._running is not None:
            self._queued = True  # solve again with the newest inputs when this one is done
            return
        if self._waypoints is None:
            return
        values = params.current(self, NAME)
        done = self._published
        if done is not None and done.raw == self._waypoints and done.settings == settings_key(values):
            # The same inputs give the same plan: only the leader path's sampling may differ.
            self._running = self._worker.submit(resample, done, values)
        else:
            self._running = self._worker.submit(solve, self._waypoints, dict(self._geometries), values)

    def _poll(self) -> None:
        """Collect a finished solve (in the executor thread) and publish what the lock allows."""
        if self._running is not None and self._running.done():
            future, self._running = self._running, None
            try:
                solved = future.result()
            except MissionError as exc:
                self.get_logger().error(f"no new trajectory, keeping the previous one: {exc} [{exc.code}]")
            else:
                if solved.msg is None:
                    if not self._waiting_logged:
                        self.get_logger().info(solved.line)
                        self._waiting_logged = True
                else:
                    if solved.line:
                        self.get_logger().info(solved.line)
                    self._offer(solved)
            if self._queued:
                self._queued = False
                self._request_solve()
        if self._held is not None and self._lock.why() is None:
            held, self._held = self._held, None
            self.get_logger().info(f"mission no longer locked: publishing the held plan {held.msg.plan_id[:12]}")
            self._publish(held)

    def _offer(self, solved: Solved) -> None:
        """Publish a solved plan, unless it would replace the executing one."""
        why = self._lock.why()
        if why and solved.msg.plan_id != self._lock.plan_id:
            self._held = solved
            self.get_logger().warning(f"new plan {solved.msg.plan_id[:12]} held back: {why}")
            return
        self._publish(solved)

    def _publish(self, solved: Solved) -> None:
        self._published = solved
        self._sorties_pub.publish(solved.sorties)  # first: the supervisor has the split when the plan comes
        self._traj_pub.publish(solved.trajectory)
        self._path_pub.publish(solved.path)

    def destroy_node(self) -> None:
        self._worker.shutdown()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run(TrajectoryOptimiser, args)
