"""Node benchmark over real DDS: the setpoint stream's rate, its largest gap, each process's CPU,
and how fast a command reaches the stream, for the four nodes as separate processes and for
`bringup` (all four and coverage_monitor in one process), N = 7 and 50, at 20 and 100 Hz.

    python bench/bench_nodes.py [--sizes 7 50] [--rates 20 100] [--modes processes bringup] [--seconds 10]
                                [--poses 0 10] [--readme]

--readme writes the table into README.md (between its `bench_nodes` markers, or with poses
played its `bench_nodes_poses` ones): the README's figures are this benchmark's output, never
typed in.

For every combination it starts the graph (real time, localhost DDS, a domain of its own),
starts the mission with an ExecuteMission goal, then measures over --seconds of wall time
- the formation/offsets rate achieved against `formation.rate`, and the largest gap between two;
- every uav_<i>/setpoint topic's rate (one subscriber per topic, as a fleet's bridges would
  be): the slowest topic's rate (messages delivered per second) against `formation.rate`, and
  the largest gap on any topic between the stamps of two delivered messages (the stream as the
  vehicle sees it: a late tick or a lost message both show; the benchmark's own stalls do not);
- the machine's load beside each figure: its CPU use over the window (from /proc/stat, % of all
  cores) and the 1-minute load average;
- the CPU of every process over the window (from /proc, % of one core);
- the latency from a mission/pause (mission/resume) call to the first offsets computed from the
  new phase (median and max over --commands pauses and resumes).
With --poses R > 0 the benchmark also plays the fleet: every UAV reports uav_<i>/pose at R Hz
where its last setpoint was (the closed loop of SPEC section 9: the supervisor's health check).
"""

from __future__ import annotations

import argparse
import itertools
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(10, 99)))

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.node import Node
from std_srvs.srv import Trigger

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import FormationOffsets, MissionState
from mission_manager.demo.processes import ProcessGroup
from mission_manager.ros.path_cdr import header_stamp
from mission_manager.ros.qos import POSES, STREAM

NODES = ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")
TICKS = os.sysconf("SC_CLK_TCK")


def config(n: int, rate: float, folder: Path) -> Path:
    path = folder / f"bench_{n}_{rate:g}.yaml"
    path.write_text(
        f"""/**:
  ros__parameters:
    area: {{polygon: [0.0, 0.0, 20000.0, 0.0, 20000.0, 3000.0, 0.0, 3000.0]}}
    fleet: {{size: {n}}}
    quality: {{coverage_length: 500.0, gsd: 0.0}}
    formation: {{rate: {rate}, footprints: true}}
    mission: {{state_file: {folder / f"state_{n}_{rate:g}.json"}}}
"""
    )
    return path


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def machine_busy() -> tuple[float, float]:
    """(busy, total) jiffies of all cores so far, from /proc/stat."""
    fields = [float(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    idle = fields[3] + fields[4]
    return sum(fields) - idle, sum(fields)


def spin_until(node: Node, predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.005)
    return predicate()


def measure(mode: str, n: int, rate: float, seconds: float, commands: int, poses: float = 0.0) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="bench_nodes_"))
    cfg = config(n, rate, tmp)
    group = ProcessGroup(tmp / "logs")
    for name in ("bringup",) if mode == "bringup" else NODES:
        group.start(name, cfg)
    node = Node(f"bench_{mode}_{n}_{int(rate)}")
    offsets: list[tuple[float, FormationOffsets]] = []
    state: dict[str, MissionState] = {}
    node.create_subscription(
        FormationOffsets, "formation/offsets", lambda m: offsets.append((time.monotonic(), m)), POSES
    )
    node.create_subscription(MissionState, "mission/state", lambda m: state.__setitem__("s", m), POSES)
    arrivals_of: dict[int, list[float]] = {i: [] for i in range(1, n + 1)}
    for i in range(1, n + 1):  # taken serialised: the benchmark must not be what limits the rate
        node.create_subscription(
            PoseStamped,
            f"uav_{i}/setpoint",
            lambda raw, i=i: arrivals_of[i].append(header_stamp(raw)),
            STREAM,
            raw=True,
        )
    if poses > 0.0:
        pubs = [node.create_publisher(PoseStamped, f"uav_{i}/pose", POSES) for i in range(1, n + 1)]

        def report() -> None:
            if not offsets:
                return
            m = offsets[-1][1]
            for pub, p in zip(pubs, m.positions, strict=False):
                msg = PoseStamped()
                msg.header = m.header
                msg.pose.position = p
                pub.publish(msg)

        node.create_timer(1.0 / poses, report)
    action = ActionClient(node, ExecuteMission, "mission/execute")
    pause = node.create_client(Trigger, "mission/pause")
    resume = node.create_client(Trigger, "mission/resume")
    try:
        assert spin_until(node, lambda: "s" in state and state["s"].phase == MissionState.PHASE_READY, 90), "no plan"
        assert action.wait_for_server(timeout_sec=20)
        goal = action.send_goal_async(ExecuteMission.Goal())
        assert spin_until(node, goal.done, 20) and goal.result().accepted
        assert spin_until(node, lambda: offsets and offsets[-1][1].phase == MissionState.PHASE_EXECUTING, 20)
        spin_until(node, lambda: False, 2.0)
        offsets.clear()
        for log in arrivals_of.values():
            log.clear()
        procs = {name: p.pid for name, p in group.procs}
        cpu0 = {k: cpu_seconds(pid) for k, pid in procs.items()}
        busy0, total0 = machine_busy()
        t0 = time.monotonic()
        spin_until(node, lambda: False, seconds)
        wall = time.monotonic() - t0
        busy1, total1 = machine_busy()
        cpu = {k: 100.0 * (cpu_seconds(pid) - cpu0[k]) / wall for k, pid in procs.items()}
        arrivals = [t for t, _ in offsets]
        achieved = len(arrivals) / wall
        gap = max(b - a for a, b in itertools.pairwise(arrivals))
        per_topic = [len(log) / wall for log in arrivals_of.values()]
        topic_gap = max(max((b - a for a, b in itertools.pairwise(log)), default=wall) for log in arrivals_of.values())
        latencies = []
        for k in range(2 * commands):
            client, target = (
                (pause, MissionState.PHASE_PAUSING) if k % 2 == 0 else (resume, MissionState.PHASE_EXECUTING)
            )
            if k % 2 == 0:  # let the resume settle before pausing again
                spin_until(node, lambda: False, 1.0)
            else:
                spin_until(node, lambda: state["s"].phase == MissionState.PHASE_PAUSED, 20)
            before = len(offsets)
            sent = time.monotonic()
            future = client.call_async(Trigger.Request())
            assert spin_until(node, future.done, 10) and future.result().success, future.result().message
            assert spin_until(node, lambda t=target, b=before: any(m.phase == t for _, m in offsets[b:]), 10)
            first = next(t for t, m in offsets[before:] if m.phase == target)
            latencies.append(first - sent)
        return {
            "mode": mode,
            "n": n,
            "rate": rate,
            "achieved": achieved,
            "gap": gap,
            "topic_min": min(per_topic),
            "topic_gap": topic_gap,
            "machine": 100.0 * (busy1 - busy0) / max(total1 - total0, 1.0),
            "load": os.getloadavg()[0],
            "cpu": cpu,
            "latency_med": statistics.median(latencies),
            "latency_max": max(latencies),
            "poses": poses,
            "closed_loop": bool(state["s"].closed_loop),
            "lost": int(sum(h == MissionState.HEALTH_LOST for h in state["s"].health)),
        }
    finally:
        node.destroy_node()
        group.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[7, 50])
    parser.add_argument("--rates", type=float, nargs="+", default=[20.0, 100.0])
    parser.add_argument("--modes", nargs="+", default=["processes", "bringup"])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--commands", type=int, default=3)
    parser.add_argument("--poses", type=float, nargs="+", default=[0.0], help="pose rates to play (0 = none)")
    parser.add_argument("--readme", action="store_true", help="write the table into README.md")
    args = parser.parse_args()
    rclpy.init()
    rows = [
        measure(mode, n, rate, args.seconds, args.commands, poses)
        for mode in args.modes
        for n in args.sizes
        for rate in args.rates
        for poses in args.poses
    ]
    rclpy.shutdown()
    table = markdown(rows, args.seconds)
    print(table)
    if args.readme:
        readme = Path(__file__).resolve().parents[1] / "README.md"
        text = readme.read_text()
        name = "bench_nodes_poses" if any(args.poses) else "bench_nodes"  # the closed loop's table apart
        start, end = f"<!-- {name}: generated -->\n", f"<!-- /{name} -->"
        head, rest = text.split(start, 1)
        readme.write_text(head + start + table + "\n" + end + rest.split(end, 1)[1])
        print(f"wrote the table into {readme}")
    sys.stdout.flush()


def markdown(rows: list[dict], seconds: float) -> str:
    """The benchmark's table, as the README shows it."""
    out = [
        f"`python bench/bench_nodes.py` ({seconds:g} s windows, real time, localhost DDS; machine: "
        f"{os.cpu_count()} cores)",
        "",
        "| graph | N | rate (Hz) | poses (Hz) | offsets (Hz) | slowest uav_i/setpoint (Hz, % of rate) | "
        "largest gap on any topic (ms, periods) | command -> stream median / max (ms) | CPU % of one core | "
        "machine CPU % / load | lost |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cpu = ", ".join(f"{k.split('_')[0]} {v:.0f}" for k, v in r["cpu"].items())
        out.append(
            f"| {r['mode']} | {r['n']} | {r['rate']:g} | {r['poses']:g} | {r['achieved']:.2f} | "
            f"{r['topic_min']:.2f} ({100 * r['topic_min'] / r['rate']:.1f} %) | "
            f"{r['topic_gap'] * 1000:.0f} ({r['topic_gap'] * r['rate']:.1f}) | "
            f"{r['latency_med'] * 1000:.1f} / {r['latency_max'] * 1000:.1f} | {cpu} | "
            f"{r['machine']:.0f} / {r['load']:.2f} | {r['lost']} |"
        )
    return "\n".join(out)


if __name__ == "__main__":
    main()
