"""The demo's rclpy side: watch the mission, trigger the inspection, collect what the report needs."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import rclpy
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from std_msgs.msg import String

from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.config import load_parameters, mission_config
from ..ros.conversions import msg_to_reference
from ..ros.qos import LATCHED, STREAM
from . import report
from .run import DEMO_DEFAULTS, ahead_of, start_processes, stop_processes, write_json

MODES = {0: "idle", 1: "surveillance", 2: "inspection", 3: "complete"}


def run(config: Path, out: Path, env: dict[str, str], speed_up: float | None) -> int:
    values = load_parameters(config)
    demo = {k: values.get(k, v) for k, v in DEMO_DEFAULTS.items()}
    cfg = mission_config(values)
    speed = float(speed_up or demo["demo.speed_up"])
    wall0 = time.monotonic()
    procs = start_processes(config, out, env, speed, cfg.fleet_size)
    rclpy.init()
    node = Node("mission_demo")
    seen: dict[str, object] = {}
    inspection_offsets: list[FormationOffsets] = []
    altitude_log: list[tuple[float, int, list[float]]] = []

    def on_offsets(m: FormationOffsets) -> None:
        seen["offsets"] = m
        if m.mode == FormationOffsets.MODE_INSPECTION:
            inspection_offsets.append(m)

    node.create_subscription(FormationOffsets, "formation/offsets", on_offsets, STREAM)
    node.create_subscription(MissionState, "mission/state", lambda m: seen.__setitem__("state", m), LATCHED)
    node.create_subscription(
        String, "monitor/summary", lambda m: seen.__setitem__("summary", json.loads(m.data)), LATCHED
    )
    node.create_subscription(PathMsg, "mission/waypoints", lambda m: seen.__setitem__("waypoints", m), LATCHED)
    node.create_subscription(
        PolynomialTrajectory, "mission/leader_trajectory", lambda m: seen.__setitem__("trajectory", m), LATCHED
    )
    client = node.create_client(RequestInspection, "mission/request_inspection")
    request_at = float(demo["demo.inspection.time"])
    answer = None
    request_record: dict = {}
    last_line = 0.0
    status = 1
    try:
        while True:
            rclpy.spin_once(node, timeout_sec=0.05)
            elapsed_wall = time.monotonic() - wall0
            if elapsed_wall > float(demo["demo.timeout"]):
                print(f"demo: timed out after {elapsed_wall:.0f} s wall", flush=True)
                break
            dead = [name for name, p in procs if p.poll() is not None]
            if dead:
                print(f"demo: process(es) {dead} exited early, see {out / 'logs'}", flush=True)
                break
            state = seen.get("state")
            if state is None:
                continue
            if (
                request_at > 0
                and answer is None
                and state.mode == MissionState.MODE_SURVEILLANCE
                and state.elapsed >= request_at
                and "offsets" in seen
            ):
                cx, cy = ahead_of(
                    seen["offsets"],
                    state.lane,
                    float(demo["demo.inspection.ahead"]),
                    float(demo["demo.inspection.offset"]),
                )
                req = RequestInspection.Request(
                    length=float(demo["demo.inspection.length"]), count=int(demo["demo.inspection.count"])
                )
                req.center.x, req.center.y = cx, cy
                if client.wait_for_service(timeout_sec=5.0):
                    future = client.call_async(req)
                    while not future.done():
                        rclpy.spin_once(node, timeout_sec=0.05)
                    answer = future.result()
                    request_record = {
                        "mission_time_s": state.elapsed,
                        "lane": state.lane,
                        "center": [cx, cy],
                        "length": req.length,
                        "count": req.count,
                        "accepted": answer.accepted,
                        "message": answer.message,
                        "assigned_ids": list(answer.assigned_ids),
                        "altitudes": list(answer.altitudes),
                        "gsd": list(answer.gsd),
                    }
                    print(
                        f"demo: inspection request at mission time {state.elapsed:.0f} s -> {answer.message}",
                        flush=True,
                    )
            if "offsets" in seen and state.mode != MissionState.MODE_IDLE:
                off = seen["offsets"]
                if not altitude_log or state.elapsed - altitude_log[-1][0] >= 5.0:
                    altitude_log.append((state.elapsed, int(off.mode), list(off.altitudes)))
            summary = seen.get("summary", {})
            if elapsed_wall - last_line >= 2.0:
                last_line = elapsed_wall
                covered = summary.get("imaged_fraction", 0.0) * 100
                print(
                    f"sim {state.elapsed:8.0f} s / {state.duration:.0f} s | mode {MODES.get(state.mode, '?'):12s} | lane {state.lane:3d} "
                    f"| covered {covered:7.3f} % | wall {elapsed_wall:5.0f} s",
                    flush=True,
                )
            if state.mode == MissionState.MODE_COMPLETE and summary.get("final"):
                status = 0
                break
    finally:
        wall = time.monotonic() - wall0
        stop_processes(procs)
        node.destroy_node()
        rclpy.try_shutdown()
    if status != 0:
        return status
    ref, mission_start = msg_to_reference(seen["trajectory"])
    wp = np.array([[p.pose.position.x, p.pose.position.y] for p in seen["waypoints"].poses])
    path_length = float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum())
    steady = inspection_offsets[-1] if inspection_offsets else None
    run_info = {
        "config": str(config),
        "wall_time_s": wall,
        "speed_up": speed,
        "fleet_size": cfg.fleet_size,
        "camera": {
            "horizontal_fov": cfg.camera.horizontal_fov,
            "vertical_fov": cfg.camera.vertical_fov,
            "image_width_px": cfg.camera.image_width_px,
        },
        "coverage_length_m": cfg.swath,
        "per_agent_length_m": cfg.surveillance_length,
        "gsd_m": float(cfg.camera.gsd(cfg.surveillance_length)),
        "altitude_m": cfg.surveillance_altitude,
        "path_length_m": path_length,
        "paper_time_s": path_length / cfg.trajectory.cruise_speed,
        "trajectory_duration_s": ref.duration,
        "mission_start_s": mission_start,
        "max_speed_mps": seen["trajectory"].max_speed,
        "max_acceleration_mps2": seen["trajectory"].max_acceleration,
        "lane_axis_yaw": ref.lane_axis_yaw,
        "inspection": request_record,
        "inspection_offsets": None
        if steady is None
        else {
            "coverage_lengths": list(steady.coverage_lengths),
            "gsd": list(steady.gsd),
            "assigned": list(steady.assigned),
            "altitudes": list(steady.altitudes),
        },
        "altitude_log": altitude_log,
        "leader": ref.polynomial.evaluate(np.linspace(0.0, ref.duration, 4000))[:, :2].tolist(),
        "monitor": seen["summary"],
    }
    write_json(out / "run.json", run_info)
    report.write(out, run_info)
    print(f"demo: done in {wall:.0f} s wall; report {out / 'report.md'}", flush=True)
    mon = seen["summary"]
    print(
        f"demo: imaged {mon['imaged_fraction'] * 100:.3f} % of the polygon, gap {mon['gap_area_m2']:.1f} m^2",
        flush=True,
    )
    return 0 if math.isfinite(wall) else 1
