"""fleet_simulator: N point-mass quadcopters tracking uav_<i>/setpoint; owns simulated time.

Publishes /clock (every other node runs with use_sim_time) and uav_<i>/pose (map frame). Until
every UAV has received its first setpoint (it spawns there), and every pose topic has
`sim.pose_subscribers` subscribers, time runs at real speed; then it
advances by `sim.period` per wall tick of `sim.period / sim.speed_up`, in physics steps of
`sim.step`, in lock-step: it waits for the setpoints of the last tick before advancing, so a
slow machine slows the simulation instead of degrading it.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from ..ros import params
from ..ros.conversions import from_time, header, quaternion_yaw, to_time, yaw_quaternion
from ..ros.qos import POSES, STREAM
from ..sim.fleet import Fleet, TrackingGains
from ._main import run

NAME = "fleet_simulator"
PARAMS: dict[str, tuple[Any, str]] = {
    "fleet.size": (7, "number of simulated UAVs"),
    "sim.speed_up": (100.0, "simulated seconds per wall second (at most)"),
    "sim.period": (1.0, "simulated seconds per /clock tick [s]"),
    "sim.step": (0.05, "physics integration step [s]"),
    "sim.start_time": (1.0, "simulated time of the first tick [s]"),
    "sim.omega": (1.5, "tracking natural frequency [rad/s]"),
    "sim.zeta": (1.0, "tracking damping ratio"),
    "sim.max_speed": (25.0, "UAV speed bound [m/s]"),
    "sim.max_acceleration": (8.0, "UAV acceleration bound [m/s^2]"),
    "sim.pose_subscribers": (0, "hold time at real speed until every uav_<i>/pose has this many subscribers"),
    "sim.stall_timeout": (2.0, "wall seconds to wait for setpoints before running on without them [s]"),
}


class FleetSimulator(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        p = params.declare_plain(self, PARAMS)
        self._n = int(p["fleet.size"])
        self._period, self._step = float(p["sim.period"]), float(p["sim.step"])
        self._stall = float(p["sim.stall_timeout"])
        self._pose_subscribers = int(p["sim.pose_subscribers"])
        gains = TrackingGains(
            float(p["sim.omega"]), float(p["sim.zeta"]), float(p["sim.max_speed"]), float(p["sim.max_acceleration"])
        )
        self._fleet = Fleet(self._n, gains)
        self._time = float(p["sim.start_time"])
        self._setpoint_stamp = np.full(self._n, -np.inf)
        self._last_progress = time.monotonic()
        self._clock_pub = self.create_publisher(Clock, "/clock", 10)
        self._pose_pubs = [self.create_publisher(PoseStamped, f"uav_{i}/pose", POSES) for i in range(1, self._n + 1)]
        for i in range(self._n):
            self.create_subscription(
                PoseStamped, f"uav_{i + 1}/setpoint", lambda m, i=i: self._on_setpoint(i, m), STREAM
            )
        self._wall_period = self._period / float(p["sim.speed_up"])
        self.create_timer(self._wall_period, self._tick)
        self.get_logger().info(f"simulating {self._n} UAVs at up to {p['sim.speed_up']:g}x real time")

    def _on_setpoint(self, i: int, msg: PoseStamped) -> None:
        p = msg.pose.position
        stamp = from_time(msg.header.stamp)
        self._fleet.set_setpoint(i, np.array([p.x, p.y, p.z]), quaternion_yaw(msg.pose.orientation), stamp)
        self._setpoint_stamp[i] = max(self._setpoint_stamp[i], stamp)

    def _tick(self) -> None:
        fleet = self._fleet
        ready = fleet.spawned.all() and all(
            pub.get_subscription_count() >= self._pose_subscribers for pub in self._pose_pubs
        )
        if ready:
            caught_up = np.all(self._setpoint_stamp >= self._time - 1e-6)
            if not caught_up and time.monotonic() - self._last_progress < self._stall:
                return  # lock-step: wait for the setpoints of the last tick
            advance = self._period
        else:
            # Until every UAV has its first setpoint (and its pose its subscribers) the graph is
            # still starting: real time, so the mission does not run away before all are there.
            advance = self._wall_period
        substeps = max(1, round(advance / self._step))
        for _ in range(substeps):
            fleet.step(advance / substeps)
        self._time += advance
        self._last_progress = time.monotonic()
        self._clock_pub.publish(Clock(clock=to_time(self._time)))
        for i, pub in enumerate(self._pose_pubs):
            if not fleet.spawned[i]:
                continue
            msg = PoseStamped(header=header(self._time))
            x, y, z = fleet.position[i]
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
            msg.pose.orientation = yaw_quaternion(float(fleet.yaw[i]))
            pub.publish(msg)


def main(args: list[str] | None = None) -> None:
    run(FleetSimulator, args)
