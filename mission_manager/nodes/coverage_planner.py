"""coverage_planner: surveillance polygon, camera and quality parameters -> mission/waypoints.

Publishes the boustrophedon waypoints (nav_msgs/Path, transient local) at the surveillance
altitude, each pose oriented along its lane. `ros2 param set` of any of its parameters replans
and republishes; a value the planner cannot use is rejected with the reason, and the current
plan stays published.
"""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import Path
from rclpy.node import Node

from ..core.config import COVERAGE, mission_config
from ..core.coverage import CoveragePlan, plan_coverage
from ..ros import params
from ..ros.conversions import waypoints_to_path
from ..ros.qos import LATCHED
from ._main import run


class CoveragePlanner(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(COVERAGE, **kwargs)
        self._pending: tuple[CoveragePlan, float] | None = None
        values = params.declare(self, COVERAGE)
        self._publisher = self.create_publisher(Path, "mission/waypoints", LATCHED)
        params.on_change(self, COVERAGE, self._validate)
        self.add_post_set_parameters_callback(lambda _params: self._publish_pending())
        try:
            self._validate(values)
            self._publish_pending()
        except Exception as exc:
            self.get_logger().error(f"no plan from the start-up parameters: {exc}")

    def _validate(self, values: dict[str, Any]) -> None:
        """Plan with the candidate values; raises (rejecting the change) if that fails."""
        config = mission_config(values)
        plan = plan_coverage(config.polygon, config.swath, config.spacing)
        self._pending = (plan, config.surveillance_altitude)

    def _publish_pending(self) -> None:
        if self._pending is None:
            return
        plan, altitude = self._pending
        self._pending = None
        self._publisher.publish(waypoints_to_path(plan, altitude, self.get_clock().now().nanoseconds * 1e-9))
        self.get_logger().info(
            f"published {len(plan.waypoints)} waypoints on {len(plan.lanes)} lanes, "
            f"{plan.path_length / 1000:.2f} km, L = {plan.swath:.2f} m, altitude {altitude:.2f} m"
        )


def main(args: list[str] | None = None) -> None:
    run(CoveragePlanner, args)
