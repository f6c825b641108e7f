"""Entry-point boilerplate shared by every executable: init, spin, shut down cleanly."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def run(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Spin one node until Ctrl-C or shutdown (what `ros2 run` expects of an executable)."""
    rclpy.init(args=sys.argv if args is None else args)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
