"""MAVLink bridge benchmark over real DDS and loopback UDP: the SET_POSITION_TARGET_LOCAL_NED
rate every vehicle receives against `mavlink.rate`, its largest gap, and the bridge's CPU.

    python bench/bench_bridge.py [--sizes 3 7 20] [--rates 20 50] [--seconds 10]

For every combination the benchmark plays N vehicles (pymavlink `udpin` sockets sending HEARTBEAT
and LOCAL_POSITION_NED at 10 Hz), publishes every uav_<i>/setpoint and formation/offsets at
20 Hz over DDS, and counts what each vehicle decodes over --seconds of wall time.
"""

from __future__ import annotations

import argparse
import itertools
import os
import random
import socket
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(10, 99)))
os.environ.setdefault("MAVLINK20", "1")

import rclpy
from geometry_msgs.msg import PoseStamped, Vector3
from pymavlink import mavutil
from rclpy.node import Node

from formation_msgs.msg import FormationOffsets
from mission_manager.demo.processes import ProcessGroup
from mission_manager.ros.qos import STREAM
from mission_manager.ros.stamps import header

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def measure(n: int, rate: float, seconds: float) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="bench_bridge_"))
    ports = [free_port() for _ in range(n)]
    vehicles = [
        mavutil.mavlink_connection(f"udpin:127.0.0.1:{p}", source_system=i + 1, source_component=1, dialect="common")
        for i, p in enumerate(ports)
    ]
    group = ProcessGroup(tmp / "logs")
    urls = ", ".join(f"'udpout:127.0.0.1:{p}'" for p in ports)
    group.start("mavlink_bridge", None, [f"mavlink.urls:=[{urls}]", f"mavlink.rate:={rate}"])
    node = Node(f"bench_bridge_{n}_{int(rate)}")
    pubs = [node.create_publisher(PoseStamped, f"uav_{i}/setpoint", STREAM) for i in range(1, n + 1)]
    offsets = node.create_publisher(FormationOffsets, "formation/offsets", STREAM)

    def publish() -> None:
        for k, pub in enumerate(pubs):
            msg = PoseStamped(header=header(time.time()))
            msg.pose.position.x, msg.pose.position.z = float(k), 50.0
            msg.pose.orientation.w = 1.0
            pub.publish(msg)
        offsets.publish(FormationOffsets(leader_velocity=Vector3(x=10.0)))

    def telemetry() -> None:
        for v in vehicles:
            v.mav.heartbeat_send(2, 12, 0, 0, 4)
            v.mav.local_position_ned_send(0, 1.0, 2.0, -3.0, 0.0, 0.0, 0.0)

    arrivals: list[list[float]] = [[] for _ in range(n)]

    def pump() -> None:
        now = time.monotonic()
        for i, v in enumerate(vehicles):
            while (m := v.recv_match(blocking=False)) is not None:
                if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
                    arrivals[i].append(now)

    node.create_timer(0.05, publish)
    node.create_timer(0.1, telemetry)

    def spin(duration: float) -> None:
        end = time.monotonic() + duration
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.002)
            pump()

    try:
        deadline = time.monotonic() + 60
        while not all(arrivals) and time.monotonic() < deadline:
            spin(0.1)
        assert all(arrivals), "the bridge never streamed to every vehicle"
        spin(2.0)
        for a in arrivals:
            a.clear()
        pid = group.get("mavlink_bridge").pid
        cpu0, t0 = cpu_seconds(pid), time.monotonic()
        spin(seconds)
        wall = time.monotonic() - t0
        achieved = [len(a) / wall for a in arrivals]
        gaps = [max(b - a for a, b in itertools.pairwise(arr)) for arr in arrivals]
        return {
            "n": n,
            "rate": rate,
            "min": min(achieved),
            "mean": sum(achieved) / n,
            "gap": max(gaps),
            "cpu": 100.0 * (cpu_seconds(pid) - cpu0) / wall,
        }
    finally:
        node.destroy_node()
        group.stop()
        for v in vehicles:
            v.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 7, 20])
    parser.add_argument("--rates", type=float, nargs="+", default=[20.0, 50.0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    rclpy.init()
    rows = [measure(n, rate, args.seconds) for n in args.sizes for rate in args.rates]
    rclpy.shutdown()
    print(f"\nROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, localhost DDS + loopback UDP, {args.seconds:g} s windows")
    print(
        "| N | mavlink.rate (Hz) | received per vehicle, min / mean (Hz) | ratio (min) | largest gap (ms) | bridge CPU % |"
    )
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['n']} | {r['rate']:g} | {r['min']:.2f} / {r['mean']:.2f} | {r['min'] / r['rate']:.3f} | "
            f"{r['gap'] * 1000:.0f} | {r['cpu']:.0f} |"
        )
    sys.stdout.flush()


if __name__ == "__main__":
    main()
