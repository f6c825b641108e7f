"""QoS profiles of the public interface (SPEC section 7)."""

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Plans that late joiners must receive: waypoints, leader trajectory and path, mission state.
LATCHED = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Streams: offsets, setpoints, footprints.
STREAM = QoSProfile(
    depth=10,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: Simulated poses for the coverage monitor: a deep queue, so a busy moment loses no sample.
POSES = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: Camera triggers (photo mode): every one is a frame, so none may be replaced in a queue while
#: a consumer is busy (a lost trigger would show as a gap the camera never left).
TRIGGERS = QoSProfile(
    depth=1000,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: Poses for the supervisor's health check: only the newest matters, so a busy moment (or a
#: simulation at hundreds of times real time) never leaves it judging a queue of old poses.
LATEST_POSE = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


#: rclpy gives every publisher and subscription two QoS-event handlers (incompatible QoS, type)
#: that its executor polls on every wake-up (``node.QuietNode`` creates none unless asked). A
#: per-UAV family of topics keeps them on UAV 1's (a mismatched bridge or controller is reported
#: there; the family shares one configuration) and drops them on the others, as on the package's
#: own topics: at N = 7 they were most of the pose consumers' executor time.
QUIET_SUBSCRIPTION = SubscriptionEventCallbacks(use_default_callbacks=False)
QUIET_PUBLISHER = PublisherEventCallbacks(use_default_callbacks=False)
#: rclpy's default handlers (a warning on an incompatible QoS or type), asked for explicitly.
REPORTED_SUBSCRIPTION = SubscriptionEventCallbacks(use_default_callbacks=True)
REPORTED_PUBLISHER = PublisherEventCallbacks(use_default_callbacks=True)


def family_subscription(index: int) -> SubscriptionEventCallbacks:
    """Event callbacks of the subscription to UAV ``index`` (0-based) of a per-UAV family."""
    return REPORTED_SUBSCRIPTION if index == 0 else QUIET_SUBSCRIPTION


def family_publisher(index: int) -> PublisherEventCallbacks:
    """Event callbacks of the publisher of UAV ``index`` (0-based) of a per-UAV family."""
    return REPORTED_PUBLISHER if index == 0 else QUIET_PUBLISHER


def uav_subscriptions(node, msg_type, topic: str, callback, qos: QoSProfile, indices: range) -> list:
    """Subscriptions to ``uav_<i>/<topic>`` for the 0-based ``indices`` of a per-UAV family,
    ``callback(index, msg)``; the first reports QoS events, the others quietly
    (``family_subscription``)."""
    return [
        node.create_subscription(
            msg_type, f"uav_{i + 1}/{topic}", lambda m, i=i: callback(i, m), qos, event_callbacks=family_subscription(i)
        )
        for i in indices
    ]
