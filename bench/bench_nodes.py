"""Node benchmark over real DDS: inspection latency and formation/offsets rate, N = 7 and 50.

    python bench/bench_nodes.py [--sizes 7 50] [--seconds 10] [--rate 20]

For each fleet size it starts the four nodes as separate processes (real time, localhost DDS,
a domain of its own), then measures
- the offsets rate actually achieved against `formation.rate`, over --seconds of wall time;
- the CPU use of every node process over the same window (from /proc, % of one core);
- the latency from sending mission/request_inspection to the first formation/offsets message
  whose assigned agents have moved (median and max over --requests requests, each cancelled).
"""

from __future__ import annotations

import argparse
import math
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(10, 99)))

import rclpy
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import Point
from rclpy.node import Node
from std_srvs.srv import Trigger

from formation_msgs.msg import FormationOffsets
from formation_msgs.srv import RequestInspection
from mission_manager.ros.qos import STREAM

NODES = ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")
TICKS = os.sysconf("SC_CLK_TCK")


def config(n: int, rate: float, folder: Path) -> Path:
    path = folder / f"bench_{n}.yaml"
    path.write_text(
        f"""/**:
  ros__parameters:
    area: {{polygon: [0.0, 0.0, 20000.0, 0.0, 20000.0, 3000.0, 0.0, 3000.0]}}
    fleet: {{size: {n}}}
    quality: {{coverage_length: 500.0, gsd: 0.0}}
    formation: {{rate: {rate}}}
"""
    )
    return path


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def spin_until(node: Node, predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.01)
    return predicate()


def first_descent(node: Node, offsets: list, start: int, agent: int, altitude: float) -> float:
    """Arrival time of the first offsets message (from index ``start``) where ``agent`` is lower."""
    end = time.monotonic() + 10.0
    while time.monotonic() < end:
        for t, m in offsets[start:]:
            if m.altitudes[agent] < altitude - 1e-6:
                return t
        start = len(offsets)
        rclpy.spin_once(node, timeout_sec=0.01)
    raise TimeoutError(f"agent {agent + 1} did not descend within 10 s")


def measure(n: int, seconds: float, rate: float, requests: int) -> dict:
    lib = Path(get_package_prefix("mission_manager")) / "lib" / "mission_manager"
    tmp = Path(tempfile.mkdtemp(prefix="bench_nodes_"))
    cfg = config(n, rate, tmp)
    procs = {
        name: subprocess.Popen(
            [str(lib / name), "--ros-args", "--params-file", str(cfg)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        for name in NODES
    }
    node = Node(f"bench_{n}")
    offsets: list[tuple[float, FormationOffsets]] = []
    node.create_subscription(
        FormationOffsets, "formation/offsets", lambda m: offsets.append((time.monotonic(), m)), STREAM
    )
    request = node.create_client(RequestInspection, "mission/request_inspection")
    cancel = node.create_client(Trigger, "mission/cancel_inspection")
    try:
        assert spin_until(node, lambda: len(offsets) > 5, 60), "no offsets"
        offsets.clear()
        cpu0 = {k: cpu_seconds(p.pid) for k, p in procs.items()}
        t0 = time.monotonic()
        spin_until(node, lambda: False, seconds)
        wall = time.monotonic() - t0
        cpu = {k: 100.0 * (cpu_seconds(p.pid) - cpu0[k]) / wall for k, p in procs.items()}
        achieved = len(offsets) / wall
        latencies = []
        for _ in range(requests):
            last = offsets[-1][1]
            # Lane 0 runs along +x (the polygon's long bottom edge), so "right of travel" is -y.
            # The paper's case: an 80 m area reaching 10 m past the swath's right edge, 400 m ahead.
            d, length = 250.0 - 40.0 + 10.0, 80.0
            center = Point(x=last.leader_position.x + 400.0, y=last.leader_position.y - d)
            count = math.ceil(length * n / 500.0) + 1  # enough to fly lower than in surveillance
            req = RequestInspection.Request(center=center, length=length, count=count)
            before = len(offsets)
            sent = time.monotonic()
            future = request.call_async(req)
            assert spin_until(node, future.done, 10) and future.result().accepted, future.result().message
            agent = future.result().assigned_ids[0] - 1
            first = first_descent(node, offsets, before, agent, last.altitudes[agent])
            latencies.append(first - sent)
            done = cancel.call_async(Trigger.Request())
            spin_until(node, done.done, 10)
            # Back to surveillance spacing before the next request.
            spin_until(node, lambda: max(offsets[-1][1].altitudes) - min(offsets[-1][1].altitudes) < 1e-3, 30)
        return {
            "n": n,
            "rate": rate,
            "achieved": achieved,
            "cpu": cpu,
            "latency_med": statistics.median(latencies),
            "latency_max": max(latencies),
        }
    finally:
        node.destroy_node()
        for p in procs.values():
            p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[7, 50])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=20.0)
    parser.add_argument("--requests", type=int, default=5)
    args = parser.parse_args()
    rclpy.init()
    rows = [measure(n, args.seconds, args.rate, args.requests) for n in args.sizes]
    rclpy.shutdown()
    print(f"\nROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, localhost DDS, real time, {args.seconds:g} s windows")
    head = f"{'N':>4} {'rate Hz':>8} {'achieved':>9} {'ach/rate':>8} {'latency med ms':>15} {'max ms':>7} " + " ".join(
        f"{name[:12] + ' %CPU':>18}" for name in NODES
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['n']:>4d} {r['rate']:>8.1f} {r['achieved']:>9.2f} {r['achieved'] / r['rate']:>8.3f} "
            f"{r['latency_med'] * 1000:>15.1f} {r['latency_max'] * 1000:>7.1f} "
            + " ".join(f"{r['cpu'][name]:>18.1f}" for name in NODES)
        )
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        print(
            f"distance_computer CPU ratio N={b['n']} / N={a['n']}: "
            f"{b['cpu']['distance_computer'] / max(a['cpu']['distance_computer'], 1e-9):.2f}"
        )
    sys.stdout.flush()


if __name__ == "__main__":
    main()
