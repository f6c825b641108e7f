"""mavlink_bridge: uav_<i>/setpoint -> PX4 / ArduPilot over MAVLink, and their poses back.

Per UAV one pymavlink connection (``mavlink.urls[i-1]``, system id ``mavlink.system_ids[i-1]``).
At ``mavlink.rate`` it sends each vehicle the last uav_<i>/setpoint as SET_POSITION_TARGET_LOCAL_NED
(ENU -> NED, yaw from north, minus the vehicle's local origin ``mavlink.origin_offsets``) with a
velocity feed-forward (``mavlink.velocity_feedforward``), and a GCS HEARTBEAT at 1 Hz. Each
LOCAL_POSITION_NED it receives is published as uav_<i>/pose (map frame, yaw from ATTITUDE),
each BATTERY_STATUS (battery 0; SYS_STATUS while none comes) as uav_<i>/battery
(sensor_msgs/BatteryState, ``core.vehicle.battery``). Each uav_<i>/camera_trigger (photo mode,
SPEC section 13) becomes one MAV_CMD_IMAGE_START_CAPTURE (a single frame, its sequence number).
Link health goes to /diagnostics every second, and a lost vehicle (no HEARTBEAT for
``mavlink.heartbeat_timeout``) is logged. It arms or changes modes only with
``mavlink.auto_offboard`` (see core.vehicle for the rules, including never taking a vehicle
back from the operator).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import BatteryState

from formation_msgs.msg import CameraTrigger, FormationOffsets

from ..core.vehicle.battery import BatteryReading, from_battery_status, from_sys_status
from ..core.vehicle.ned import pose_in_map, position_target, yaw_ned_to_enu
from ..core.vehicle.offboard import Link, VehicleState, image_capture, vehicle_table
from ..mavlink_link import MAV_AUTOPILOT_INVALID, VehicleConnection
from ..parameters import BRIDGE
from ..ros import params
from ..ros.node import QuietNode
from ..ros.qos import POSES, STREAM, TRIGGERS, family_publisher, uav_subscriptions
from ..ros.stamps import from_time, header, quaternion_yaw, yaw_quaternion
from ._main import run

NAME = BRIDGE
LEVELS = {
    "OK": DiagnosticStatus.OK,
    "WARN": DiagnosticStatus.WARN,
    "ERROR": DiagnosticStatus.ERROR,
    "STALE": DiagnosticStatus.STALE,
}


class MavlinkBridge(QuietNode):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        p = params.declare(self, NAME)
        params.on_change(self, NAME)  # read at start-up: a change while running is refused
        self._vehicles = vehicle_table(
            list(p["mavlink.urls"]), list(p["mavlink.system_ids"]), list(p["mavlink.origin_offsets"])
        )
        self._feedforward = str(p["mavlink.velocity_feedforward"])
        self._links = [
            VehicleConnection(url, sysid, int(p["mavlink.source_system"]), int(p["mavlink.source_component"]))
            for url, sysid, _ in self._vehicles
        ]
        self._state = [
            VehicleState(
                float(p["mavlink.heartbeat_timeout"]),
                float(p["mavlink.setpoint_timeout"]),
                bool(p["mavlink.auto_offboard"]),
            )
            for _ in self._vehicles
        ]
        self._yaw = [math.nan] * len(self._vehicles)  # last ATTITUDE yaw, map frame
        self._reported: list[Link | None] = [None] * len(self._vehicles)
        self._errors = [""] * len(self._vehicles)
        self._sent = [0] * len(self._vehicles)
        self._leader_velocity: np.ndarray | None = None
        self._leader_received = -math.inf
        self._boot = time.monotonic()
        self._pose_pubs = [
            self.create_publisher(PoseStamped, f"uav_{i}/pose", POSES, event_callbacks=family_publisher(i - 1))
            for i in range(1, len(self._vehicles) + 1)
        ]
        self._battery_pubs = [
            self.create_publisher(BatteryState, f"uav_{i}/battery", STREAM, event_callbacks=family_publisher(i - 1))
            for i in range(1, len(self._vehicles) + 1)
        ]
        self._battery_status = [False] * len(self._vehicles)  # BATTERY_STATUS heard: SYS_STATUS ignored
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        uav_subscriptions(self, PoseStamped, "setpoint", self._on_setpoint, STREAM, range(len(self._vehicles)))
        uav_subscriptions(self, CameraTrigger, "camera_trigger", self._on_trigger, TRIGGERS, range(len(self._vehicles)))
        self.create_subscription(FormationOffsets, "formation/offsets", self._on_offsets, STREAM)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / float(p["mavlink.rate"]), self._tick, clock=steady)
        self.create_timer(1.0, self._heartbeat, clock=steady)
        self._heartbeat()
        mode = (
            "may arm and switch modes (mavlink.auto_offboard)"
            if p["mavlink.auto_offboard"]
            else "never arms or switches modes"
        )
        self.get_logger().info(
            f"bridging {len(self._vehicles)} UAVs at {p['mavlink.rate']:g} Hz "
            f"({', '.join(f'uav_{i + 1}: {u} sysid {s}' for i, (u, s, _) in enumerate(self._vehicles))}); {mode}"
        )

    # --- ROS inputs ---------------------------------------------------------------------------
    def _on_setpoint(self, i: int, msg: PoseStamped) -> None:
        q, p = msg.pose.orientation, msg.pose.position
        self._state[i].on_setpoint(
            time.monotonic(), np.array([p.x, p.y, p.z]), quaternion_yaw(q), from_time(msg.header.stamp)
        )

    def _on_trigger(self, i: int, msg: CameraTrigger) -> None:
        """A frame is due: the vehicle's camera takes it now (the trigger comes in the tick that
        passes the frame's time, so at most a setpoint period late)."""
        self._links[i].send_command(image_capture(int(msg.sequence)))

    def _on_offsets(self, msg: FormationOffsets) -> None:
        v = msg.leader_velocity
        self._leader_velocity = np.array([v.x, v.y, v.z])
        self._leader_received = time.monotonic()

    # --- MAVLink ------------------------------------------------------------------------------
    def _velocity(self, state: VehicleState, now: float) -> np.ndarray | None:
        if not state.fresh(now) or self._feedforward == "none":
            return None  # a hold, or position only
        if self._feedforward == "setpoint":
            return state.setpoint_velocity()
        if now - self._leader_received > state.setpoint_timeout:
            return None
        return self._leader_velocity

    def _tick(self) -> None:
        now = time.monotonic()
        boot_ms = int((now - self._boot) * 1000.0)
        for i, (link, state, (_url, _sysid, offset)) in enumerate(
            zip(self._links, self._state, self._vehicles, strict=True)
        ):
            self._receive(i, link, state, offset, now)
            if state.setpoint is not None:
                sp = state.setpoint
                link.send_target(boot_ms, position_target(sp.position, sp.yaw, offset, self._velocity(state, now)))
                self._sent[i] += 1
            command = state.next_command(now)
            if command is not None:
                self.get_logger().warning(
                    f"uav_{i + 1}: auto_offboard: sending command {command.command} {command.params[:2]}"
                )
                link.send_command(command)
            self._report_link(i, state.link(now), state, now)

    def _receive(self, i: int, link: VehicleConnection, state: VehicleState, offset: np.ndarray, now: float) -> None:
        for msg in link.received():
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.autopilot != MAV_AUTOPILOT_INVALID:
                state.on_heartbeat(now, msg.autopilot, msg.base_mode, msg.custom_mode)
            elif kind == "ATTITUDE":
                self._yaw[i] = yaw_ned_to_enu(msg.yaw)
            elif kind == "LOCAL_POSITION_NED":
                self._publish_pose(i, pose_in_map(np.array([msg.x, msg.y, msg.z]), offset))
            elif kind == "BATTERY_STATUS" and msg.id == 0:
                self._battery_status[i] = True
                reading = from_battery_status(
                    list(msg.voltages), msg.current_battery, msg.temperature, msg.battery_remaining
                )
                self._battery_pubs[i].publish(self._battery_msg(i, reading))
            elif kind == "SYS_STATUS" and not self._battery_status[i]:
                reading = from_sys_status(msg.voltage_battery, msg.current_battery, msg.battery_remaining)
                self._battery_pubs[i].publish(self._battery_msg(i, reading))
            elif kind == "STATUSTEXT":
                self.get_logger().info(f"uav_{i + 1} says: {msg.text}")
            elif kind == "COMMAND_ACK":
                self.get_logger().info(f"uav_{i + 1}: command {msg.command} acknowledged with result {msg.result}")

    def _battery_msg(self, i: int, r: BatteryReading) -> BatteryState:
        nan = float("nan")
        return BatteryState(
            header=header(self.get_clock().now().nanoseconds * 1e-9),
            voltage=r.voltage,
            temperature=r.temperature,
            current=r.current,
            charge=nan,
            capacity=nan,
            design_capacity=nan,
            percentage=r.percentage,
            power_supply_status=BatteryState.POWER_SUPPLY_STATUS_UNKNOWN,
            power_supply_health=BatteryState.POWER_SUPPLY_HEALTH_UNKNOWN,
            power_supply_technology=BatteryState.POWER_SUPPLY_TECHNOLOGY_UNKNOWN,
            present=True,
            cell_voltage=list(r.cells),
            location=f"uav_{i + 1}",
        )

    def _publish_pose(self, i: int, position: np.ndarray) -> None:
        msg = PoseStamped(header=header(self.get_clock().now().nanoseconds * 1e-9))
        msg.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
        if math.isfinite(self._yaw[i]):
            msg.pose.orientation = yaw_quaternion(self._yaw[i])
        self._pose_pubs[i].publish(msg)

    def _report_link(self, i: int, link: Link, state: VehicleState, now: float) -> None:
        error = self._links[i].error
        if error != self._errors[i]:
            if error:
                self.get_logger().error(f"uav_{i + 1}: {error} (retrying)")
            self._errors[i] = error
        if link is self._reported[i]:
            return
        if link is Link.LOST:
            self.get_logger().error(f"uav_{i + 1}: vehicle lost: no HEARTBEAT for {state.heartbeat_timeout:g} s")
        elif link is Link.ALIVE:
            self.get_logger().info(
                f"uav_{i + 1}: HEARTBEAT from system {self._vehicles[i][1]} (autopilot {state.autopilot})"
            )
        self._reported[i] = link

    def _heartbeat(self) -> None:
        now = time.monotonic()
        for link in self._links:
            link.send_heartbeat()
        out = DiagnosticArray()
        out.header.stamp = self.get_clock().now().to_msg()
        for i, (state, (url, sysid, _)) in enumerate(zip(self._state, self._vehicles, strict=True)):
            level, text = state.describe(now)
            if self._links[i].error and level != "OK":
                text += f"; {self._links[i].error}"
            age = "" if state.last_heartbeat is None else f"{now - state.last_heartbeat:.2f}"
            out.status.append(
                DiagnosticStatus(
                    level=LEVELS[level],
                    name=f"{NAME}: uav_{i + 1}",
                    message=text,
                    hardware_id=f"{url} sysid {sysid}",
                    values=[
                        KeyValue(key="link", value=state.link(now).value),
                        KeyValue(key="heartbeat_age_s", value=age),
                        KeyValue(key="autopilot", value=str(state.autopilot)),
                        KeyValue(key="armed", value=str(state.armed).lower()),
                        KeyValue(key="setpoints_sent", value=str(self._sent[i])),
                    ],
                )
            )
        self._diag_pub.publish(out)

    def destroy_node(self) -> None:
        for link in self._links:
            link.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run(MavlinkBridge, args)


if __name__ == "__main__":
    main()
