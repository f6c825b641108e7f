"""distance_computer: leader trajectory + mission state -> formation offsets and setpoints.

On a timer on the node's clock (`formation.rate`, works with use_sim_time) it evaluates the
leader reference at the mission time, integrates the formation dynamics towards the layout the
mode supervisor asks for, and publishes formation/offsets, uav_<i>/setpoint (i = 1..N) and
formation/footprints. Before the trajectory starts the formation holds the start; after its
end it holds the last setpoints.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory

from ..core import formation
from ..core.config import DISTANCE, MissionConfig, mission_config
from ..core.modes import Mode
from ..core.progress import LeaderReference, formation_yaw, mission_time
from ..ros import params
from ..ros.conversions import footprints, layout_from_state, msg_to_reference, offsets_to_msg, setpoints
from ..ros.qos import LATCHED, STREAM
from ._main import run


class DistanceComputer(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(DISTANCE, **kwargs)
        self._config: MissionConfig = mission_config(params.declare(self, DISTANCE))
        params.on_change(self, DISTANCE, self._reconfigure)
        self._reference: LeaderReference | None = None
        self._start = 0.0
        self._mode = Mode.IDLE
        self._layout = formation.surveillance_layout(self._config.fleet_size, self._config.swath)
        self._state: formation.FormationState | None = None
        self._last: tuple[Any, float] | None = None  # reference and formation yaw of the last tick
        self._offsets_pub = self.create_publisher(FormationOffsets, "formation/offsets", STREAM)
        self._footprint_pub = self.create_publisher(MarkerArray, "formation/footprints", STREAM)
        self._setpoint_pubs = [
            self.create_publisher(PoseStamped, f"uav_{i}/setpoint", STREAM)
            for i in range(1, self._config.fleet_size + 1)
        ]
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        self._timer = self.create_timer(1.0 / self._config.rate, self._tick)

    def _reconfigure(self, values: dict[str, Any]) -> None:
        config = mission_config(values)
        if config.fleet_size != self._config.fleet_size:
            raise ValueError("fleet.size cannot change while the node runs (it fixes the setpoint topics): restart")
        self._config = config

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        try:
            self._reference, self._start = msg_to_reference(msg)
        except ValueError as exc:
            self.get_logger().error(f"ignored leader trajectory: {exc}")
            return
        self._state = None  # a new mission: the formation starts in place
        spacing = msg.lane_spacing
        if spacing > 0 and abs(spacing - self._config.swath) > 1e-6 * self._config.swath:
            self.get_logger().warning(
                f"the trajectory's lanes are {spacing:.2f} m apart but quality gives L = {self._config.swath:.2f} m: "
                "give every node the same parameters"
            )
        self.get_logger().info(
            f"leader trajectory received: {self._reference.duration:.1f} s, start t0 = {self._start:.3f}"
        )

    def _on_state(self, msg: MissionState) -> None:
        self._mode = Mode(msg.mode)
        layout = layout_from_state(msg)
        if layout is None:
            return
        if layout.size != self._config.fleet_size:
            self.get_logger().error(
                f"mission state for {layout.size} agents ignored: fleet.size is {self._config.fleet_size}"
            )
            return
        self._layout = layout

    def _tick(self) -> None:
        if self._reference is None:
            return
        cfg = self._config
        now = self.get_clock().now().nanoseconds * 1e-9
        t = mission_time(self._reference, now, self._start)
        poly = self._reference.polynomial
        ref = poly.evaluate(t)[:3]
        yaw = float(formation_yaw(self._reference, t, cfg.formation_frame))
        # The dynamics run on the node's clock; the reference is read at the mission time.
        if self._state is None:
            self._state = formation.initial_state(now, ref, self._layout, cfg.swath, yaw)
        else:
            ref_prev, yaw_prev = self._last
            self._state = formation.step(
                self._state, now, ref, ref_prev, yaw_prev, yaw, self._layout, cfg.gains, cfg.swath
            )
        self._last = (ref, yaw)
        off = formation.offsets(self._state, self._layout, cfg.camera, yaw, cfg.swath)
        # With a trajectory the formation flies: surveillance until the supervisor says otherwise.
        mode = Mode.COMPLETE if t >= self._reference.duration else max(self._mode, Mode.SURVEILLANCE)
        self._offsets_pub.publish(offsets_to_msg(off, mode, now, poly.evaluate(t, 1)[:3]))
        for pub, sp in zip(self._setpoint_pubs, setpoints(off, now), strict=True):
            pub.publish(sp)
        self._footprint_pub.publish(footprints(off, now, 3.0 / cfg.rate))


def main(args: list[str] | None = None) -> None:
    run(DistanceComputer, args)
