"""The supervisor node's fleet half (SPEC section 9): the uav_<i>/pose subscriptions, and the
health check that compares each pose with the setpoint the stream published for its time (the
rules: ``core.execution.health`` and ``core.execution.restore.fleet_check_due``). A part of
``ModeSupervisor``, which holds the state these methods read and set."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message

from formation_msgs.msg import FormationOffsets

from ..core.execution.health import HealthMonitor
from ..core.execution.restore import fleet_check_due
from ..ros.qos import LATEST_POSE, uav_subscriptions
from ..ros.stamps import from_time

SETPOINT_MATCH = 0.5  # [s] a pose is compared with the setpoint published at most this long before it


class SupervisorFleet:
    """The fleet half of ``ModeSupervisor`` (a mixin: it uses the node's fields)."""

    def _listen_to_fleet(self, size: int) -> None:
        """uav_<i>/pose for i = 1..N (more subscriptions when a bigger fleet's plan arrives)."""
        if self._health is None or self._health.size != size:
            self._health = HealthMonitor(size, self._health_settings)
        self._pose_subs += uav_subscriptions(
            self, PoseStamped, "pose", self._on_pose, LATEST_POSE, range(len(self._pose_subs), size)
        )

    def _on_pose(self, agent: int, msg: PoseStamped) -> None:
        if self._health is not None:
            p = msg.pose.position
            stamp = from_time(msg.header.stamp)
            self._health.pose(agent, self._now(), np.array([p.x, p.y, p.z]), stamp)
            self._ack.seen(agent, stamp)

    def _watch_fleet(self, now: float) -> None:
        health, sup = self._health, self._sup
        if health is None or sup.plan is None or len(sup.active) != health.size:
            return
        since, self._fleet_tick = now - self._fleet_tick, now
        if not fleet_check_due(since, health.settings.pose_timeout, self._tick_period):
            return  # this node stalled: the poses that arrived meanwhile are queued behind the timer
        if health.updated:  # new poses: their distance to the setpoints of their time
            health.measure(now, self._setpoints_at)
        for line in sup.observe(now, health.classify(now), health.position.copy()):
            self.get_logger().warning(line)

    def _setpoints_at(self, t: float) -> np.ndarray:
        """Every agent's setpoint as distance_computer published it at node time t (the latest
        formation/offsets stamped at or before t, within SETPOINT_MATCH); the formation law
        evaluated here when the stream has none (it does, unless it is dead)."""
        best = None
        for stamp, raw in reversed(self._recent_offsets):
            if stamp <= t + 1e-6:
                best = (stamp, raw)
                break
        plan = self._sup.plan
        if best is not None and t - best[0] <= SETPOINT_MATCH:
            msg = deserialize_message(best[1], FormationOffsets)
            if plan is not None and msg.plan_id == plan.plan_id and len(msg.positions) == len(self._sup.active):
                return np.array([[p.x, p.y, p.z] for p in msg.positions])
        return self._sup.positions(t)
