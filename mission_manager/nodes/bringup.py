"""bringup: the four mission_manager nodes in one process on a multi-threaded executor.

For machines without `ros2 launch` (and as the embedded default). Parameters come from the
usual `--ros-args --params-file config/mission.yaml`; `/**` sections reach every node.
"""

from __future__ import annotations

import sys

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from .coverage_planner import CoveragePlanner
from .distance_computer import DistanceComputer
from .mode_supervisor import ModeSupervisor
from .trajectory_optimiser import TrajectoryOptimiser


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=sys.argv if args is None else args)
    nodes = []
    executor = MultiThreadedExecutor(num_threads=4)
    try:
        for factory in (CoveragePlanner, TrajectoryOptimiser, DistanceComputer, ModeSupervisor):
            nodes.append(factory())
            executor.add_node(nodes[-1])
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
