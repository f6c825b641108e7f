"""coverage_planner: surveillance polygon, camera and quality parameters -> mission/waypoints.

Publishes the boustrophedon waypoints (nav_msgs/Path, transient local) at the surveillance
altitude, each pose oriented along its lane, and the mission geometry they were planned for
(mission/geometry: L, N, the camera, the envelope), which the trajectory carries on to every
other node. `ros2 param set` of any of its parameters replans and republishes; a value the
planner cannot use is refused with the reason, and so is any change while a mission is
executing or paused (the parameter lock); the current plan stays published. Building the
messages of a large plan runs in a worker thread, off the executor (in `bringup` the setpoint
stream shares it).

Service coverage_planner/plan_refly (std_srvs/Trigger, SPEC section 9; the operator's
mission/plan_refly is mode_supervisor's, which decides it against the phase and asks here):
plan a follow-up mission over the gap polygons of the last coverage/gaps (coverage_monitor's),
as `mission-plan --refly` does, and publish it in place of the area's plan (refused too while
a mission is executing or paused, as this node hears it). The gaps are kept in `coverage.refly_file` with the parameters they were planned
for, so a restarted planner republishes the same re-fly (the same plan id) until mission/state
says that plan completed or was aborted (the planner learns the re-fly's plan id from the
trajectory carrying its waypoints digest); a change of a parameter plans the whole area again.
Either drops the record.
"""

from __future__ import annotations

from concurrent.futures import Future
from typing import Any

import numpy as np
from nav_msgs.msg import Path
from rclpy.serialization import serialize_message
from std_srvs.srv import Trigger

from formation_msgs.msg import CoverageGaps, MissionGeometry, PolynomialTrajectory

from ..core.coverage.lanes import CoveragePlan
from ..core.execution.snapshot import Phase
from ..core.mission.geometry import MissionGeometry as Geometry
from ..core.planning.area import area_report, plan_area
from ..core.planning.config import COVERAGE, area_notes, mission_config
from ..core.planning.plan import solve_leader
from ..core.planning.refly import read_refly_record, refly_inputs, write_refly_record
from ..core.trajectory.respace import fitted_geometry
from ..errors import MissionError
from ..ros import params
from ..ros.background import Background
from ..ros.conversions import geometry_to_msg, waypoints_digest, waypoints_to_msg
from ..ros.files import mission_file
from ..ros.lock import PlanLock
from ..ros.node import QuietNode
from ..ros.qos import LATCHED
from ._main import run

NAME = COVERAGE


class CoveragePlanner(QuietNode):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        self._pending: tuple[CoveragePlan, Geometry] | None = None
        self._worker = Background(self, "waypoints", self._publish_built)
        self._building: Future | None = None
        self._building_refly = False
        values = params.declare(self, NAME)
        self._refly_file = mission_file(str(values["coverage.refly_file"]), "refly.json")
        self._lock = PlanLock(self, self._on_phase)
        self._pending_refly = False  # the plan being built is a re-fly
        self._refly_digest = ""  # waypoints digest of the published re-fly ("" = the area's plan)
        self._refly_plan_id = ""  # its plan id, from the optimiser's trajectory
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self._path_pub = self.create_publisher(Path, "mission/waypoints", LATCHED)
        self._geometry_pub = self.create_publisher(MissionGeometry, "mission/geometry", LATCHED)
        self._values = dict(values)
        self._gaps: list[np.ndarray] | None = None
        self.create_subscription(CoverageGaps, "coverage/gaps", self._on_gaps, LATCHED)
        # The operator's mission/plan_refly is mode_supervisor's (it owns the phase); it asks here.
        self.create_service(Trigger, "~/plan_refly", self._on_plan_refly)
        params.on_change(self, NAME, self._replan, self._lock.why)
        self.add_post_set_parameters_callback(lambda _params: self._build_pending())
        try:
            for note in area_notes(values):
                self.get_logger().warning(note)
            if not self._restore_refly(values):
                self._plan(values)
            self._build_pending()
        except MissionError as exc:
            self.get_logger().error(f"no plan from the start-up parameters: {exc} [{exc.code}]")

    def _plan(self, values: dict[str, Any]) -> None:
        """Plan with the candidate values; raises (refusing the change) if that fails."""
        config = mission_config(values)
        area = plan_area(config, lambda coverage: solve_leader(coverage, config))
        self._pending = (area.coverage, fitted_geometry(config.geometry, area.coverage))
        self._pending_refly = False
        self._values = dict(values)
        for line in area_report(area):
            self.get_logger().info(line)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        if self._refly_digest and msg.geometry.waypoints_digest == self._refly_digest:
            self._refly_plan_id = msg.plan_id

    def _on_phase(self, phase: Phase, plan_id: str) -> None:
        """A recorded re-fly is over once its own plan has completed or been aborted."""
        if not self._refly_plan_id or plan_id != self._refly_plan_id:
            return
        if phase in (Phase.COMPLETE, Phase.ABORTED) and self._refly_file is not None and self._refly_file.exists():
            self._refly_file.unlink(missing_ok=True)
            self.get_logger().info(f"the re-fly has ended ({phase.name.lower()}): {self._refly_file} dropped")

    def _replan(self, values: dict[str, Any]) -> None:
        """A parameter change: the area again (a re-fly on record is over)."""
        self._plan(values)
        if self._refly_file is not None and self._refly_file.exists():
            self._refly_file.unlink(missing_ok=True)
            self.get_logger().info(f"parameters changed: the re-fly recorded in {self._refly_file} is dropped")

    def _restore_refly(self, values: dict[str, Any]) -> bool:
        """At start-up: the re-fly on record for these parameters, if any."""
        if self._refly_file is None:
            return False
        try:
            rings, why = read_refly_record(self._refly_file, values)
            if rings is None:
                self.get_logger().info(why)
                return False
            config, coverage = refly_inputs(values, rings)
        except MissionError as exc:
            self.get_logger().error(f"re-fly record not used: {exc} [{exc.code}]; planning the area")
            return False
        self._pending, self._pending_refly = (coverage, fitted_geometry(config.geometry, coverage)), True
        self._values = dict(values)
        self.get_logger().warning(why)
        return True

    def _on_gaps(self, msg: CoverageGaps) -> None:
        self._gaps = [np.array([[p.x, p.y] for p in poly.points], dtype=float) for poly in msg.polygons]

    def _on_plan_refly(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        why = self._lock.why()
        if why is None and self._gaps is None:
            why = "no coverage/gaps received yet (is coverage_monitor running?)"
        if why is None and not self._gaps:
            why = "the last coverage/gaps lists no gap: nothing to re-fly"
        if why is None:
            try:
                config, coverage = refly_inputs(self._values, self._gaps)
            except MissionError as exc:
                why = f"{exc} [{exc.code}]"
        if why is not None:
            response.success, response.message = False, f"re-fly refused: {why}"
            self.get_logger().warning(response.message)
            return response
        if self._refly_file is not None:
            try:
                write_refly_record(self._refly_file, self._values, self._gaps)
            except OSError as exc:
                self.get_logger().error(f"cannot record the re-fly in {self._refly_file}: {exc}")
        geometry = fitted_geometry(config.geometry, coverage)
        self._pending, self._pending_refly = (coverage, geometry), True
        self._build_pending()
        response.success = True
        response.message = (
            f"re-fly of {len(self._gaps)} gaps: {len(coverage.lanes)} lanes at L = {geometry.swath:.1f} m "
            f"({geometry.surveillance_altitude:.1f} m), {coverage.path_length / 1000:.2f} km; "
            "a new plan follows (READY, waiting for an ExecuteMission goal)"
        )
        self.get_logger().info(response.message)
        return response

    def _build_pending(self) -> None:
        if self._pending is None:
            return
        plan, geometry = self._pending
        self._pending = None
        self._building = self._worker.submit(build, plan, geometry)
        self._building_refly = self._pending_refly

    def _publish_built(self) -> None:
        if self._building is None or not self._building.done():
            return
        path, geometry, summary = self._building.result()
        self._building = None
        self._refly_digest = geometry.waypoints_digest if self._building_refly else ""
        self._refly_plan_id = ""
        # Geometry first: the optimiser pairs the waypoints with the geometry of their digest.
        self._geometry_pub.publish(geometry)
        self._path_pub.publish(path)
        self.get_logger().info(f"published {summary}")

    def destroy_node(self) -> None:
        self._worker.shutdown()
        super().destroy_node()


def build(plan: CoveragePlan, geometry: Geometry) -> tuple[bytes, MissionGeometry, str]:
    """The waypoint message (serialised) and the geometry message of a plan, in the worker
    thread: a large Path costs seconds to build and serialise in Python."""
    path = waypoints_to_msg(plan, geometry.surveillance_altitude)
    summary = (
        f"{len(plan.waypoints)} waypoints on {len(plan.lanes)} lanes, {plan.path_length / 1000:.2f} km, "
        f"L = {geometry.swath:.2f} m over {geometry.fleet_size} UAVs, altitude {geometry.surveillance_altitude:.2f} m"
    )
    return serialize_message(path), geometry_to_msg(geometry, waypoints_digest(path)), summary


def main(args: list[str] | None = None) -> None:
    run(CoveragePlanner, args)
