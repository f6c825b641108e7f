"""coverage_monitor: measures what the simulated cameras imaged, independently of the planner.

From uav_<i>/pose and the camera parameters only it accumulates every camera's footprint over
the surveillance polygon (mission_manager.monitor, which imports nothing of the planning
core) and publishes a JSON summary on monitor/summary (std_msgs/String): fraction imaged, gap
area, simultaneous overlap, area imaged at or below the surveillance GSD, and the inspection
areas imaged at or below their GSD. When mission/state reports COMPLETE it writes the summary
(`monitor.output`.json) and the recorded tracks (`monitor.output`.npz).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from std_msgs.msg import String

from formation_msgs.msg import MissionState, PolynomialTrajectory

from ..monitor.grid import CameraModel, CoverageGrid, rectangle
from ..ros import params
from ..ros.conversions import from_time, quaternion_yaw
from ..ros.qos import LATCHED, POSES
from ._main import run

NAME = "coverage_monitor"
PARAMS: dict[str, tuple[Any, str]] = {
    "area.polygon": ([0.0, 0.0, 1.0, 0.0, 1.0, 1.0], "surveillance polygon, flat [x1, y1, ...] [m]"),
    "camera.horizontal_fov": (math.radians(42.0), "alpha [rad]"),
    "camera.vertical_fov": (0.42, "beta [rad]"),
    "camera.image_width_px": (1920, "image width [px]"),
    "fleet.size": (7, "number of UAVs"),
    "quality.coverage_length": (500.0, "formation coverage length L [m]; 0 = use quality.gsd"),
    "quality.gsd": (0.0, "surveillance GSD [m/px]; 0 = use quality.coverage_length"),
    "monitor.output": ("out/monitor", "path prefix of the summary (.json) and tracks (.npz)"),
    "monitor.cell": (0.0, "raster cell size [m]; 0 = about 4 million cells over the area"),
    "monitor.overlap_every": (5, "measure simultaneous overlap every this many instants"),
    "monitor.summary_period": (30.0, "simulated seconds between published summaries [s]"),
}


class CoverageMonitor(Node):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        p = params.declare_plain(self, PARAMS)
        self._n = int(p["fleet.size"])
        camera = CameraModel(
            float(p["camera.horizontal_fov"]), float(p["camera.vertical_fov"]), int(p["camera.image_width_px"])
        )
        coverage_length = (
            float(p["quality.coverage_length"]) or float(p["quality.gsd"]) * camera.image_width_px * self._n
        )
        self._required_gsd = coverage_length / self._n / camera.image_width_px
        polygon = np.asarray(p["area.polygon"], dtype=float).reshape(-1, 2)
        self._grid = CoverageGrid(polygon, camera, float(p["monitor.cell"]) or None)
        self._camera = camera
        self._output = Path(str(p["monitor.output"]))
        self._overlap_every = int(p["monitor.overlap_every"])
        self._tracks: list[list[tuple[float, float, float, float, float]]] = [[] for _ in range(self._n)]
        self._instant: dict[float, dict[int, tuple[float, float, float, float]]] = {}
        self._instants = 0
        self._lane_yaw = 0.0
        self._inspections: dict[int, dict] = {}
        self._written = False
        self._missed = 0
        self._summary_pub = self.create_publisher(String, "monitor/summary", LATCHED)
        for i in range(self._n):
            self.create_subscription(PoseStamped, f"uav_{i + 1}/pose", lambda m, i=i: self._on_pose(i, m), POSES)
        self.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self.create_timer(float(p["monitor.summary_period"]), self._publish)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        self._lane_yaw = msg.lane_axis_yaw

    def _on_pose(self, i: int, msg: PoseStamped) -> None:
        t = from_time(msg.header.stamp)
        p = msg.pose.position
        yaw = quaternion_yaw(msg.pose.orientation)
        track = self._tracks[i]
        if len(track) >= 2:
            period = track[1][0] - track[0][0]
            if period > 0 and t - track[-1][0] > 1.5 * period:
                self._missed += round((t - track[-1][0]) / period) - 1
        track.append((t, p.x, p.y, p.z, yaw))
        self._grid.add(i, p.x, p.y, p.z, yaw)
        slot = self._instant.setdefault(t, {})
        slot[i] = (p.x, p.y, p.z, yaw)
        if len(slot) == self._n:
            del self._instant[t]
            self._instants += 1
            if self._instants % self._overlap_every == 0:
                self._grid.add_instant(np.array([slot[k] for k in range(self._n)]))
        for stale in [s for s in self._instant if s < t - 10.0]:
            del self._instant[stale]

    def _on_state(self, msg: MissionState) -> None:
        if msg.mode == MissionState.MODE_INSPECTION and msg.inspection_id not in self._inspections and msg.assigned_ids:
            square = rectangle(
                msg.inspection_center.x,
                msg.inspection_center.y,
                self._lane_yaw,
                msg.inspection_length,
                msg.inspection_length,
            )
            gsd = msg.inspection_length / len(msg.assigned_ids) / self._camera.image_width_px
            self._inspections[msg.inspection_id] = {
                "mask": self._grid.area_mask(square),
                "gsd": gsd,
                "center": [msg.inspection_center.x, msg.inspection_center.y],
                "length": msg.inspection_length,
                "assigned_ids": list(msg.assigned_ids),
            }
            self.get_logger().info(
                f"watching inspection {msg.inspection_id}: {msg.inspection_length:.1f} m at {gsd * 1000:.2f} mm/px"
            )
        if msg.mode == MissionState.MODE_COMPLETE and not self._written:
            self._write()

    def summary(self) -> dict:
        out = self._grid.summary(self._required_gsd)
        out["inspections"] = []
        for k, insp in sorted(self._inspections.items()):
            s = self._grid.area_summary(insp["mask"], insp["gsd"])
            out["inspections"].append(
                {
                    "id": k,
                    "center": insp["center"],
                    "length": insp["length"],
                    "assigned_ids": insp["assigned_ids"],
                    **s,
                }
            )
        out["samples"] = int(sum(len(t) for t in self._tracks))
        out["missed_samples"] = int(self._missed)
        out["sim_time"] = max((t[-1][0] for t in self._tracks if t), default=0.0)
        return out

    def _publish(self) -> None:
        self._summary_pub.publish(String(data=json.dumps(self.summary())))

    def _write(self) -> None:
        summary = self.summary()
        self._output.parent.mkdir(parents=True, exist_ok=True)
        self._output.with_suffix(".json").write_text(json.dumps(summary, indent=2))
        np.savez_compressed(
            self._output.with_suffix(".npz"),
            polygon=self._grid.polygon,
            best_gsd=self._grid.best_gsd,
            origin=self._grid.origin,
            cell=self._grid.cell,
            **{f"uav_{i + 1}": np.asarray(track) for i, track in enumerate(self._tracks)},
        )
        self._summary_pub.publish(String(data=json.dumps({**summary, "final": True})))
        self._written = True
        self.get_logger().info(
            f"mission complete: {summary['imaged_fraction'] * 100:.3f} % imaged, gap {summary['gap_area_m2']:.1f} m^2; "
            f"written {self._output.with_suffix('.json')}"
        )


def main(args: list[str] | None = None) -> None:
    run(CoverageMonitor, args)
