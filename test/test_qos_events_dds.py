"""QoS-event handlers only where a mismatch is the operator's to hear of (``ros.node.QuietNode``):
the first member of a per-UAV family keeps rclpy's two (incompatible QoS, incompatible type),
every other publisher and subscription of the package's nodes has none, rclpy's own included."""

import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node

from formation_msgs.msg import MissionState
from mission_manager.ros.node import QuietNode
from mission_manager.ros.qos import LATCHED, POSES, STREAM, family_publisher, uav_subscriptions

pytestmark = pytest.mark.dds


def test_a_quiet_node_has_event_handlers_only_on_each_familys_first_topic(rclpy_context):
    quiet, plain = QuietNode("quiet_events"), Node("plain_events")
    try:
        own = [
            quiet.create_publisher(MissionState, "mission/state", LATCHED),
            quiet.create_subscription(MissionState, "mission/state", lambda _m: None, LATCHED),
        ]
        poses = uav_subscriptions(quiet, PoseStamped, "pose", lambda _i, _m: None, POSES, range(3))
        setpoints = [
            quiet.create_publisher(PoseStamped, f"uav_{i + 1}/setpoint", STREAM, event_callbacks=family_publisher(i))
            for i in range(3)
        ]
        assert [len(e.event_handlers) for e in own] == [0, 0]
        assert [len(s.event_handlers) for s in poses] == [2, 0, 0]
        assert [len(p.event_handlers) for p in setpoints] == [2, 0, 0]
        # rclpy's own publisher (/parameter_events) has none either: the node's only waitables
        # are the four handlers of the two families' first members
        assert sum(len(p.event_handlers) for p in quiet.publishers) == 2
        assert len(list(quiet.waitables)) == 4
        # the reference: rclpy's Node gives every topic its two
        assert (
            len(plain.create_subscription(MissionState, "mission/state", lambda _m: None, LATCHED).event_handlers) == 2
        )
    finally:
        quiet.destroy_node()
        plain.destroy_node()
