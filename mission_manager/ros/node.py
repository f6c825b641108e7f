"""The base of this package's nodes: rclpy's Node, with QoS-event handlers only where asked for.

rclpy gives every publisher and subscription two QoS-event handlers (incompatible QoS,
incompatible type), and its wait-set executor polls each of them in Python on every wake-up:
with the twenty-odd topics of a flight node they were two thirds of its executor's time
(``bench/bench_events.py``). ``QuietNode`` creates them only where a caller passes
``event_callbacks`` (``qos.family_subscription`` / ``family_publisher``: a per-UAV family's first
member): the interface topics an outside bridge or controller publishes or reads, where a
mismatch is a configuration error to report. The package's own topics between its own nodes
have their QoS from one place (``qos``), and an outside tool that subscribes to one with an
incompatible QoS is told so by its own subscription's handler.
"""

from __future__ import annotations

from typing import Any

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription

from .qos import QUIET_PUBLISHER, QUIET_SUBSCRIPTION


class QuietNode(Node):
    """rclpy's Node whose publishers and subscriptions have no QoS-event handlers unless the
    caller passes ``event_callbacks`` (rclpy's own: /parameter_events, /clock, included)."""

    def create_publisher(
        self, *args: Any, event_callbacks: PublisherEventCallbacks | None = None, **kwargs: Any
    ) -> Publisher:
        return super().create_publisher(*args, event_callbacks=event_callbacks or QUIET_PUBLISHER, **kwargs)

    def create_subscription(
        self, *args: Any, event_callbacks: SubscriptionEventCallbacks | None = None, **kwargs: Any
    ) -> Subscription:
        return super().create_subscription(*args, event_callbacks=event_callbacks or QUIET_SUBSCRIPTION, **kwargs)
