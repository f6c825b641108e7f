"""mode_supervisor: inspection requests by service, mission/state for everyone.

Serves mission/request_inspection (formation_msgs/srv/RequestInspection) and
mission/cancel_inspection (std_srvs/srv/Trigger). Requests are checked with the core's rules;
a bad one gets accepted=false and the reason, and nothing running is disturbed. One
inspection runs at a time: a second request is rejected until the first is covered or
cancelled. From the leader's progress it detects when the area has been passed and returns to
surveillance; at the end of the trajectory the mode is COMPLETE.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from std_srvs.srv import Trigger

from formation_msgs.msg import MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.config import SUPERVISOR, MissionConfig, mission_config
from ..core.errors import InspectionRejected
from ..core.modes import MissionContext, Supervisor
from ..core.progress import LeaderReference, leader_progress, mission_time, reference_frame
from ..ros import params
from ..ros.conversions import msg_to_reference, request_from_msg, state_to_msg
from ..ros.qos import LATCHED
from ._main import run


def context_of(config: MissionConfig, ref: LeaderReference | None) -> MissionContext:
    frame = reference_frame(ref) if ref is not None else None
    return MissionContext(
        polygon=config.polygon,
        frame=frame,
        camera=config.camera,
        fleet_size=config.fleet_size,
        swath=config.swath,
        min_altitude=config.min_altitude,
        max_altitude=config.max_altitude,
        gap_rule=config.gap_rule,
        lead_distance=config.lead_distance,
    )


class ModeSupervisor(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(SUPERVISOR, **kwargs)
        self._config = mission_config(params.declare(self, SUPERVISOR))
        params.on_change(self, SUPERVISOR, self._reconfigure)
        self._reference: LeaderReference | None = None
        self._start: float | None = None
        self._supervisor = Supervisor(context_of(self._config, None))
        self._lane = 0
        self._state_pub = self.create_publisher(MissionState, "mission/state", LATCHED)
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self.create_service(RequestInspection, "mission/request_inspection", self._on_request)
        self.create_service(Trigger, "mission/cancel_inspection", self._on_cancel)
        rate = float(self.get_parameter("supervisor.rate").value)
        self.create_timer(1.0 / rate, self._tick)
        self._publish()

    def _reconfigure(self, values: dict[str, Any]) -> None:
        config = mission_config(values)
        if self._supervisor.inspection is not None:
            raise ValueError("an inspection is running: change the mission parameters after it")
        self._config = config
        self._supervisor.context = context_of(config, self._reference)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _progress(self):
        t = mission_time(self._reference, self._now(), self._start)
        return leader_progress(self._reference, t, self._config.formation_frame, self._supervisor.context.frame)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        try:
            ref, start = msg_to_reference(msg)
        except ValueError as exc:
            self.get_logger().error(f"ignored leader trajectory: {exc}")
            return
        self._reference, self._start = ref, start
        self._supervisor.context = context_of(self._config, ref)
        self._supervisor.start()
        self.get_logger().info(f"mission started: {ref.duration:.1f} s from t0 = {start:.3f}")
        self._publish()

    def _on_request(self, request: RequestInspection.Request, response: RequestInspection.Response):
        try:
            progress = self._progress() if self._reference is not None else None
            insp = self._supervisor.request(request_from_msg(request), progress)
        except InspectionRejected as exc:
            response.accepted = False
            response.message = str(exc)
            self.get_logger().warning(f"inspection request rejected: {exc}")
            self._publish()
            return response
        response.accepted = True
        response.assigned_ids = list(insp.assigned_ids)
        response.altitudes = insp.altitudes(self._config.camera).tolist()
        response.gsd = insp.gsd(self._config.camera).tolist()
        response.message = (
            f"inspection {insp.id} accepted on lane {insp.lane}: agents {list(insp.assigned_ids)} at "
            f"{min(response.altitudes):.1f} m ({min(response.gsd) * 1000:.2f} mm/px), side {insp.side:+d}"
        )
        self.get_logger().info(response.message)
        self._publish()
        return response

    def _on_cancel(self, _request: Trigger.Request, response: Trigger.Response):
        response.success = self._supervisor.inspection is not None
        response.message = self._supervisor.cancel()
        self.get_logger().info(response.message)
        self._publish()
        return response

    def _tick(self) -> None:
        if self._reference is None:
            return
        progress = self._progress()
        self._lane = progress.lane
        before = (self._supervisor.mode, self._supervisor.inspection)
        self._supervisor.update(progress)
        if before != (self._supervisor.mode, self._supervisor.inspection):
            self.get_logger().info(f"mode {self._supervisor.mode.name.lower()} at mission time {progress.time:.1f} s")
        self._publish()

    def _publish(self) -> None:
        sup = self._supervisor
        duration = self._reference.duration if self._reference is not None else 0.0
        self._state_pub.publish(
            state_to_msg(
                sup.mode,
                self._now(),
                self._start,
                duration,
                self._lane,
                sup.inspection,
                sup.inspections,
                sup.layout,
                sup.last_rejection,
            )
        )


def main(args: list[str] | None = None) -> None:
    run(ModeSupervisor, args)
