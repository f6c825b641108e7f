"""The pose consumers' side of the simulator's lock-step (``sim.ack``; ``sim.lockstep``): after
every processed uav_<i>/pose, say so on sim/ack when the step's wave is complete, else within
ACK_PERIOD. Disabled (the default, and always on real vehicles) it does nothing at all."""

from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from formation_msgs.msg import PoseAck

from ..sim.lockstep import AckWave
from .node import QuietNode
from .stamps import header

ACK_PERIOD = 0.02  # [s] steady: an incomplete wave (a silent UAV) is acknowledged this late at most
ACK_QOS = QoSProfile(
    depth=10,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


class PoseAcknowledger:
    """``seen(uav, stamp)`` after a pose is processed (0-based uav, stamp in seconds)."""

    def __init__(self, node: QuietNode, size: int, enabled: bool) -> None:
        self.enabled = bool(enabled)
        if not self.enabled:
            return
        self._node = node
        self._wave = AckWave(size)
        self._last_seen = 0.0
        self._pub = node.create_publisher(PoseAck, "sim/ack", ACK_QOS)  # no QoS-event handlers
        node.create_timer(ACK_PERIOD, self._flush, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def seen(self, uav: int, stamp: float) -> None:
        if not self.enabled:
            return
        self._last_seen = time.monotonic()
        if self._wave.seen(uav, stamp):
            self._publish()

    def _flush(self) -> None:
        """A wave left incomplete (a UAV went silent) for a whole period: say what there is."""
        if self._wave.dirty and time.monotonic() - self._last_seen >= ACK_PERIOD:
            self._publish()

    def _publish(self) -> None:
        now = self._node.get_clock().now().nanoseconds * 1e-9
        self._pub.publish(PoseAck(header=header(now), node=self._node.get_name(), pose_stamps=self._wave.taken()))
