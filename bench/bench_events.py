"""The wait-set executor's cost per wake-up with and without rclpy's QoS-event handlers.

    python bench/bench_events.py [--topics 22] [--spins 2000] [--rounds 3]

A node of ``--topics`` topics (half subscriptions, half publishers, as a flight node has) and 12
services is spun by a SingleThreadedExecutor on a 1 kHz timer; the CPU per ``spin_once`` (one
wake-up, one timer callback) is measured for rclpy's Node (two QoS-event handlers per topic) and
for ``ros.node.QuietNode`` (none), alternately, ``--rounds`` times each. The figure that matters
is the ratio within one run (the machine's speed cancels out).
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import time

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(10, 99)))

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from mission_manager.ros.node import QuietNode


def per_spin(cls: type[Node], topics: int, spins: int) -> tuple[float, int]:
    """CPU microseconds per spin_once of a node of class ``cls``, and its waitables."""
    node = cls(f"bench_events_{cls.__name__.lower()}")
    for i in range(topics // 2):
        node.create_subscription(PoseStamped, f"bench/in_{i}", lambda _m: None, 10)
    for i in range(topics - topics // 2):
        node.create_publisher(PoseStamped, f"bench/out_{i}", 10)
    for i in range(5):
        node.create_service(Trigger, f"bench/service_{i}", lambda _req, res: res)
    node.create_timer(0.001, lambda: None)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    for _ in range(200):  # warm-up
        executor.spin_once(timeout_sec=0.1)
    start = time.process_time()
    for _ in range(spins):
        executor.spin_once(timeout_sec=0.1)
    cost = (time.process_time() - start) / spins * 1e6
    waitables = len(list(node.waitables))
    executor.shutdown()
    node.destroy_node()
    return cost, waitables


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--topics", type=int, default=22)
    parser.add_argument("--spins", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    rclpy.init()
    costs: dict[str, list[float]] = {"Node": [], "QuietNode": []}
    handlers: dict[str, int] = {}
    for _ in range(args.rounds):
        for cls in (Node, QuietNode):
            cost, handlers[cls.__name__] = per_spin(cls, args.topics, args.spins)
            costs[cls.__name__].append(cost)
    rclpy.shutdown()
    print(f"a node of {args.topics} topics and 12 services, {args.spins} spins x {args.rounds} rounds (median)")
    for name, values in costs.items():
        print(f"  {name:10s} {statistics.median(values):7.0f} us CPU a spin, {handlers[name]} waitables")
    ratio = statistics.median(costs["Node"]) / statistics.median(costs["QuietNode"])
    print(f"  ratio {ratio:.2f}")


if __name__ == "__main__":
    main()
