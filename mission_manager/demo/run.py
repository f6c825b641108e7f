"""``mission-demo``: run a scenario end to end over DDS and write the report.

    mission-demo config/mission.yaml --out out/mission

Starts the four mission_manager nodes, the fleet simulator and the coverage monitor as separate
processes (the executables `ros2 run` would start), all on simulated time from the simulator;
starts the mission with a real ExecuteMission goal, pauses and resumes it once, requests the
scenario's inspection with a real call of mission/request_inspection, prints a progress line
until the goal completes (with `demo.refly`, then plans the re-fly over the monitor's gaps by
mission/plan_refly and flies it with a second goal), then writes ``report.md`` and the figures.

Exit status 0 only when the goal completed, no process died, the run finished within
`demo.timeout`, the monitor measured at least `demo.min_imaged` of the area imaged, no pose inside a no-fly
hole, and every
setpoint step kept within its continuity bound; otherwise 1 (2 for a configuration error).
Every process runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import math
import os
import sys
import time
from pathlib import Path

from ..core.mission.energy import WH
from ..core.planning.config import DEMO, energy_model, load_parameters, mission_config, specs_for
from ..errors import MissionError
from . import verdict
from .processes import ProcessGroup, environment

NODES = ("coverage_monitor", "coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")
# The pose consumers simulated time waits for (lock-step): the supervisor's health check and the
# monitor's ledger both judge poses in simulated time, so neither may fall behind it.
LOCKSTEP = ("mode_supervisor", "coverage_monitor")


def demo_settings(values: dict) -> dict:
    """The demo's own parameters with their schema defaults, and the battery the report
    compares the sorties with (``battery_j``, ``usable_j``; 0 and inf when unlimited)."""
    model = energy_model(values)
    out = {spec.name: values.get(spec.name, spec.default) for spec in specs_for(DEMO)}
    out["battery_j"] = model.battery_wh * WH
    out["usable_j"] = model.usable if math.isfinite(model.usable) else None
    return out


#: the nodes that read every uav_<i>/pose in the demo: coverage_monitor and mode_supervisor (the
#: simulator holds real time until each pose topic has them, sim.pose_subscribers; the session
#: starts the mission once they have)
POSE_READERS = 2


def start(config: Path, out: Path, group: ProcessGroup, speed_up: float, fleet: int, period: float) -> None:
    """The simulator first (it owns /clock), then the monitor and the four nodes. Only the nodes
        that keep time follow /clock (the supervisor owns tau, the distance computer streams on it);
        plans are timeless and the monitor reads the poses' stamps. Simulated time advances in
    lock-step with the setpoints and with the supervisor's and the monitor's processing of the
    poses (``LOCKSTEP``). The setpoint rate matches the
        simulated step (one setpoint per tick), the simulated fleet flies formation/offsets (every
        agent's setpoint in one message a tick) and no RViz markers are drawn. Simulated time runs
        fast only once both pose readers (the monitor and the supervisor) are matched."""
    group.start(
        "fleet_simulator",
        config,
        [
            f"sim.speed_up:={speed_up}",
            f"fleet.size:={fleet}",
            f"sim.pose_subscribers:={POSE_READERS}",
            "sim.input:=offsets",
            *([f"sim.lockstep:=[{', '.join(LOCKSTEP)}]"] if LOCKSTEP else []),
        ],
    )
    for name in NODES:
        extra = []
        if name in ("distance_computer", "mode_supervisor"):
            extra.append("use_sim_time:=true")
        if name in LOCKSTEP:
            extra.append("sim.ack:=true")
        if name == "distance_computer":
            extra += [f"formation.rate:={1.0 / period}", "formation.footprints:=false"]
        if name == "coverage_monitor":
            extra.append(f"monitor.output:={out / 'monitor'}")
        if name == "mode_supervisor":
            # a demo starts from nothing (no state file, a new graph): no live stream to wait for
            extra += [f"mission.state_file:={out / 'mission_state.json'}", "mission.restore_wait:=0.0"]
        if name == "coverage_planner":
            extra.append(f"coverage.refly_file:={out / 'refly.json'}")
        group.start(name, config, extra)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mission-demo", description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="output folder (default out/<config name>)")
    parser.add_argument("--speed-up", type=float, default=None, help="override demo.speed_up")
    args = parser.parse_args(argv)
    out = (args.out or Path("out") / args.config.stem).resolve()
    out.mkdir(parents=True, exist_ok=True)
    lock = (out / ".mission-demo.lock").open("w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # held until this process exits
    except BlockingIOError:
        print(f"mission-demo: another mission-demo is running in {out}: give this one another --out", file=sys.stderr)
        return 2
    try:
        values = load_parameters(args.config)
        cfg = mission_config(values)
    except (MissionError, OSError) as exc:
        print(f"mission-demo: {exc}", file=sys.stderr)
        return 2
    settings = demo_settings(values)
    env = environment(out)
    keys = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_DOMAIN_ID", "ROS_HOME")
    os.environ.update({k: env[k] for k in keys})
    (out / "mission_state.json").unlink(missing_ok=True)  # a demo starts from nothing
    (out / "refly.json").unlink(missing_ok=True)
    speed = float(args.speed_up or settings["demo.speed_up"])
    group = ProcessGroup(out / "logs", env)
    for stale in (out / "logs").glob("*.log"):
        stale.unlink()
    import rclpy  # only after the environment is set
    from rclpy.executors import SingleThreadedExecutor

    from ..ros.node import QuietNode
    from . import report
    from .session import DemoSession

    rclpy.init()
    node = QuietNode("mission_demo")  # its many subscriptions without QoS-event handlers
    # one executor for the whole run: rclpy.spin_once(node) adds and removes the node at every
    # call, so its wait set is rebuilt for each message
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    session = DemoSession(node, settings, cfg.fleet_size)
    session.out = out
    start(args.config.resolve(), out, group, speed, cfg.fleet_size, float(values.get("sim.period", 1.0)))
    wall0 = time.monotonic()
    last_line = 0.0
    stopped = verdict.RunFacts()  # why the run stopped early, if it did
    try:
        while not session.finished():
            executor.spin_once(timeout_sec=0.02)
            session.step()
            wall = time.monotonic() - wall0
            state = session.rec.state
            lost = None if state is None else verdict.fleet_lost(state.closed_loop, state.health, state.health_reasons)
            if wall > float(settings["demo.timeout"]):
                stopped = verdict.RunFacts(timed_out_after=wall)
            elif group.dead():
                stopped = verdict.RunFacts(dead=tuple(group.dead()))
            elif lost:
                stopped = verdict.RunFacts(lost=lost)
            if verdict.failures(stopped):
                break
            if state is not None and wall - last_line >= 2.0:
                last_line = wall
                print(session.progress_line(), flush=True)
    finally:
        wall = time.monotonic() - wall0
        group.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    rec = session.rec
    failures = verdict.failures(stopped)
    if stopped.dead:
        failures[-1] += f", see {out / 'logs'}"
    results = [r for r in [*session.results, session.result] if r is not None]
    facts = verdict.RunFacts(
        outcomes=tuple((int(r.outcome), r.message) for r in results),
        refly=dict(rec.refly),
        refly_asked=bool(settings["demo.refly"]),
    )
    failures += verdict.failures(facts)
    if not failures:
        run = report.collect(rec, cfg, settings, args.config, wall, speed, out)
        (out / "run.json").write_text(json.dumps(run, indent=2, default=float))
        report.write(out, run)
        print(f"demo: done in {wall:.0f} s wall; report {out / 'report.md'}", flush=True)
        # photo mode: what the frames imaged (the monitor's frame ledger), not the poses' sweep
        imaged = (run["monitor"].get("frames") or run["monitor"])["imaged_fraction"]
        print(
            f"demo: imaged {imaged * 100:.3f} % of the polygon, gap {run['monitor']['gap_area_m2']:.1f} m^2", flush=True
        )
        no_fly = run["monitor"].get("no_fly") or {}
        facts = verdict.RunFacts(
            imaged=imaged,
            min_imaged=float(settings["demo.min_imaged"]),
            no_fly_entries=int(no_fly.get("entries") or 0),
            first_no_fly_entry=no_fly.get("first_entry"),
            continuity_violations=tuple(
                (agent, step.length, step.bound, step.stamp) for agent, step in rec.continuity.violations
            ),
            overlaps=photo_overlaps(run["monitor"].get("frames"), cfg.geometry),
        )
        failures += verdict.failures(facts)
    for line in failures:
        print(f"demo: FAILED: {line}", flush=True)
    return 1 if failures else 0


def photo_overlaps(frames: dict | None, geometry) -> tuple:
    """Photo mode: the monitor's measured front and side overlaps (min) against the settings."""
    if not frames or geometry.photo is None:
        return ()
    return (
        ("front", frames["front_overlap"]["min"], float(geometry.photo.front_overlap)),
        ("side", frames["side_overlap"]["min"], float(geometry.side_overlap)),
    )


if __name__ == "__main__":
    sys.exit(main())
