"""``mission-demo``: run a scenario end to end over DDS and write the report.

    mission-demo config/mission.yaml --out out/mission

Starts the four mission_manager nodes, the fleet simulator and the coverage monitor as separate
processes (the executables `ros2 run` would start), all on simulated time from the simulator;
triggers the scenario's inspection with a real call of mission/request_inspection; prints a
progress line until the mission is complete; then writes ``report.md`` and the figures.
Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

NODES = ("coverage_monitor", "coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")
DEMO_DEFAULTS: dict[str, Any] = {
    "demo.speed_up": 100.0,
    "demo.timeout": 900.0,
    "demo.inspection.time": 0.0,  # mission time of the request [s]; 0 = no inspection
    "demo.inspection.ahead": 400.0,  # centre this far ahead of the leader on its lane [m]
    "demo.inspection.offset": 0.0,  # centre this far right of the lane centre line [m]
    "demo.inspection.length": 135.0,
    "demo.inspection.count": 5,
}


def _environment(out: Path) -> dict[str, str]:
    env = os.environ.copy()
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(10, 99)))
    env["ROS_HOME"] = str(out / "ros")
    return env


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mission-demo", description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="output folder (default out/<config name>)")
    parser.add_argument("--speed-up", type=float, default=None, help="override demo.speed_up")
    args = parser.parse_args(argv)
    out = (args.out or Path("out") / args.config.stem).resolve()
    out.mkdir(parents=True, exist_ok=True)
    env = _environment(out)
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID", "ROS_HOME")})
    from . import session  # rclpy only after the environment is set

    return session.run(args.config.resolve(), out, env, args.speed_up)


def start_processes(
    config: Path, out: Path, env: dict[str, str], speed_up: float, fleet: int
) -> list[tuple[str, subprocess.Popen]]:
    from ament_index_python.packages import get_package_prefix

    lib = Path(get_package_prefix("mission_manager")) / "lib" / "mission_manager"
    procs = []
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    # The monitor must see every pose: the simulator holds real time until it has subscribed.
    sim_args = ["-p", f"sim.speed_up:={speed_up}", "-p", f"fleet.size:={fleet}", "-p", "sim.pose_subscribers:=1"]
    plan = [("fleet_simulator", sim_args)] + [
        (
            name,
            ["-p", "use_sim_time:=true"]
            + (["-p", f"monitor.output:={out / 'monitor'}"] if name == "coverage_monitor" else []),
        )
        for name in NODES
    ]
    for name, extra in plan:
        cmd = [str(lib / name), "--ros-args", "--params-file", str(config), *extra]
        log = open(logs / f"{name}.log", "w")  # closed when the process ends
        procs.append(
            (name, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True))
        )
    return procs


def stop_processes(procs: list[tuple[str, subprocess.Popen]]) -> None:
    for _, p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 5
    for _, p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)


def ahead_of(offsets, lane: int, distance: float, across: float) -> tuple[float, float]:
    """A point ``distance`` ahead of the leader on its lane, ``across`` right of the lane axis."""
    yaw = offsets.formation_yaw
    direction = 1 if lane % 2 == 0 else -1
    x, y = offsets.leader_position.x, offsets.leader_position.y
    return (
        x + direction * distance * math.cos(yaw) + across * math.sin(yaw),
        y + direction * distance * math.sin(yaw) - across * math.cos(yaw),
    )


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2, default=float))


if __name__ == "__main__":
    sys.exit(main())
