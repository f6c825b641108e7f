"""coverage_monitor: the coverage ledger of the product, independent of the planner.

From uav_<i>/pose and its own camera and area parameters only (mission_manager.monitor, which
imports nothing of the planning core; a test checks the imports) it accumulates every camera's
footprint over the surveillance polygon, twice: as exact polygons (``monitor.ledger``, shapely)
for the live coverage/summary (formation_msgs/CoverageSummary) and coverage/gaps
(formation_msgs/CoverageGaps, the unimaged parts as polygons in map) every
`monitor.gaps_period` of pose time, and as a raster (``monitor.grid``) for the finest GSD per
point and the overlap, summarised as JSON on monitor/summary (std_msgs/String). When
mission/state reports the mission complete (its phase and plan id are all it reads there) it
writes the summary (`monitor.output`.json), the tracks and raster (.npz) and the gaps
(.gaps.json, the input of `mission-plan --refly`); a re-fly completing writes them again, for
both flights. In photo mode (`camera.mode`, SPEC section 13) the exact ledger is the frames'
(``monitor.frames``): each uav_<i>/camera_trigger is a frame taken at the UAV's pose at the
trigger's stamp (interpolated between its poses), its footprint imaged, nothing between
frames; coverage/summary and coverage/gaps are the frames', so a trigger that never came shows
as a gap, and the summaries carry the front and side overlaps measured from the frames.
"""

from __future__ import annotations

import bisect
import io
import json
import time
from collections import deque
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import Point32, Polygon, PoseStamped
from rclpy.clock import Clock, ClockType
from std_msgs.msg import String

from formation_msgs.msg import CameraTrigger, CoverageGaps, CoverageSummary, MissionState

from ..atomic import atomic_write
from ..dem import read_dem, terrain_reach
from ..errors import InvalidHoles, InvalidParameter
from ..geo import GeoOrigin, area_in_map, read_area
from ..monitor.frames import FrameLedger
from ..monitor.grid import CameraModel, CoverageGrid
from ..monitor.ground import Ground
from ..monitor.ledger import CoverageLedger, write_gaps
from ..monitor.zones import MonitoredHoles, NoFlyWatch
from ..parameters import MONITOR
from ..parameters.holes import file_hole_kinds, hole_rings
from ..ros import params
from ..ros.files import mission_home
from ..ros.lockstep import PoseAcknowledger
from ..ros.node import QuietNode
from ..ros.qos import LATCHED, POSES, TRIGGERS, uav_subscriptions
from ..ros.stamps import from_time, header, quaternion_yaw
from ._main import run

NAME = MONITOR
PHASE_COMPLETE = 5  # MissionState.PHASE_COMPLETE
SILENT = 30.0  # [s] of pose time: a camera silent this long is out (dropped) and not waited for
COMPLETE_WAIT = 10.0  # [s] of wall time to wait for the poses up to the end before writing anyway
# [s] of wall time photo mode waits after the end for the last triggers: the distance computer
# sends the frames at the plan's end in the tick that finds it complete, so they may come after
# mission/state says so (one a UAV was once missing from the summary that way)
TRIGGER_GRACE = 1.0


def required_gsd(
    coverage_length: float, gsd: float, fleet_size: int, width_px: int, side_overlap: float = 0.0
) -> float:
    """The surveillance GSD the area must be imaged at: from exactly one of L and the GSD (with
    L, every footprint is L / N / (1 - s) long: neighbours overlap by s)."""
    if (coverage_length > 0.0) == (gsd > 0.0):
        raise InvalidParameter(
            f"quality.coverage_length = {coverage_length}, quality.gsd = {gsd}: set exactly one of them > 0"
        )
    return gsd if gsd > 0.0 else coverage_length / fleet_size / (1.0 - side_overlap) / width_px


def monitored_area(p: dict[str, Any]) -> tuple[np.ndarray, MonitoredHoles]:
    """The area to measure (k, 2) in map metres and its holes, from this node's own parameters:
    area.polygon and area.holes, or area.file (WGS84, its interior rings) about area.origin,
    read with the same geodesy as the planner's input."""
    flat, path, origin = list(p["area.polygon"]), str(p["area.file"]), list(p["area.origin"])
    margin = float(p["area.hole_margin"])
    if path and flat:
        raise InvalidParameter("area.file and area.polygon are both set: give the monitor one area")
    if path:
        area = read_area(path)
        ring, _, rings = area_in_map(area, GeoOrigin(*origin) if origin else None)
        try:
            kinds = file_hole_kinds(p["area.hole_kinds"], area.hole_kinds, len(rings), path)
        except InvalidHoles as exc:
            raise InvalidParameter(str(exc)) from exc
        return ring, MonitoredHoles(tuple(rings), kinds, margin)
    if len(flat) < 6:
        raise InvalidParameter("area.polygon (or area.file) is not set: the monitor needs the area to measure")
    try:
        rings, kinds = hole_rings(p["area.holes"], p["area.hole_vertex_counts"], p["area.hole_kinds"])
    except InvalidHoles as exc:
        raise InvalidParameter(str(exc)) from exc
    holes = MonitoredHoles(rings, kinds, margin)
    return np.asarray(flat, dtype=float).reshape(-1, 2), holes


def monitored_ground(p: dict[str, Any], polygon: np.ndarray, width_px: int) -> Ground | None:
    """The ground the footprints fall on, read by this node itself from area.terrain_file (SPEC
    section 14) over the area and the line's reach (L from its own quality parameters), so
    the ledger stays independent of the planner; None (flat) without a DEM."""
    path = str(p["area.terrain_file"])
    if not path:
        return None
    origin = list(p["area.origin"])
    geo_origin = GeoOrigin(*(float(v) for v in origin)) if origin else None
    if geo_origin is None and str(p["area.file"]):
        _, geo_origin, _ = area_in_map(read_area(str(p["area.file"])), None)
    gsd = required_gsd(
        float(p["quality.coverage_length"]),
        float(p["quality.gsd"]),
        int(p["fleet.size"]),
        width_px,
        float(p["quality.side_overlap"]),
    )
    swath = gsd * width_px * int(p["fleet.size"]) * (1.0 - float(p["quality.side_overlap"]))
    dem = read_dem(path, geo_origin, polygon, terrain_reach(swath))
    return Ground(dem.x0, dem.y0, dem.step, dem.heights)


class CoverageMonitor(QuietNode):
    NAME = NAME
    EVENTS_EXECUTOR = True  # subscriptions, services, steady timers only (nodes/_main._executor)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        p = params.declare(self, NAME)
        params.on_change(self, NAME)  # read at start-up: a change while running is refused
        self._n = int(p["fleet.size"])
        camera = CameraModel(
            float(p["camera.horizontal_fov"]), float(p["camera.vertical_fov"]), int(p["camera.image_width_px"])
        )
        self._required_gsd = required_gsd(
            float(p["quality.coverage_length"]),
            float(p["quality.gsd"]),
            self._n,
            camera.image_width_px,
            float(p["quality.side_overlap"]),
        )
        polygon, holes = monitored_area(p)
        camera = replace(camera, ground=monitored_ground(p, polygon, camera.image_width_px))
        self._grid = CoverageGrid(polygon, camera, float(p["monitor.cell"]) or None, holes=holes.rings)
        # the sweep's ledger and, in photo mode, the frames': one area, camera and gap rules
        ledger_args = (
            polygon,
            camera,
            self._required_gsd,
            float(p["monitor.min_gap_area"]),
            float(p["monitor.min_gap_width"]),
            holes.rings,
        )
        self._ledger = CoverageLedger(*ledger_args)
        self._no_fly = NoFlyWatch(holes)
        self._photo = str(p["camera.mode"]) == "photo"
        self._frames = FrameLedger(*ledger_args)
        self._triggers: list[deque[float]] = [deque() for _ in range(self._n)]  # stamps waiting for a pose
        self._unposed = 0  # triggers older than the UAV's first pose: no frame to place
        self._gaps_period = float(p["monitor.gaps_period"])
        self._next_gaps: float | None = None
        self._gaps_wall = -1e9
        self._last_stamp = 0.0
        self._coverage_pub = self.create_publisher(CoverageSummary, "coverage/summary", LATCHED)
        self._gaps_pub = self.create_publisher(CoverageGaps, "coverage/gaps", LATCHED)
        self._camera = camera
        self._output = (
            Path(str(p["monitor.output"])).expanduser() if p["monitor.output"] else mission_home() / "monitor"
        )
        self._overlap_every = int(p["monitor.overlap_every"])
        self._tracks: list[list[tuple[float, float, float, float, float]]] = [[] for _ in range(self._n)]
        self._instant: dict[float, dict[int, tuple[float, float, float, float]]] = {}
        self._instants = 0
        self._written = False
        self._completed_plan = ""  # plan id of the last mission/state that said COMPLETE
        self._complete_at: float | None = None
        self._complete_wall = 0.0
        self._missed = 0  # poses of an instant that never arrived while the others did
        self._all_since: float | None = None  # stamp from which every camera reports
        self._summary_pub = self.create_publisher(String, "monitor/summary", LATCHED)
        self._ack = PoseAcknowledger(self, self._n, bool(p["sim.ack"]))
        uav_subscriptions(self, PoseStamped, "pose", self._on_pose, POSES, range(self._n))
        if self._photo:
            uav_subscriptions(self, CameraTrigger, "camera_trigger", self._on_trigger, TRIGGERS, range(self._n))
        self.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        # Summaries follow the poses' own stamps (simulated or real time alike): this node needs
        # no clock of the mission's.
        self._summary_period = float(p["monitor.summary_period"])
        self._next_summary = None
        self.create_timer(0.5, self._maybe_write, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_pose(self, i: int, msg: PoseStamped) -> None:
        t = from_time(msg.header.stamp)
        p = msg.pose.position
        yaw = quaternion_yaw(msg.pose.orientation)
        track = self._tracks[i]
        track.append((t, p.x, p.y, p.z, yaw))
        if self._all_since is None and all(self._tracks):
            self._all_since = max(tr[0][0] for tr in self._tracks)
        self._grid.add(i, p.x, p.y, p.z, yaw)
        self._ledger.add(i, p.x, p.y, p.z, yaw)
        if self._triggers[i]:
            self._take_frames(i)
        entries = self._no_fly.entries
        self._no_fly.add(i, t, p.x, p.y)
        if self._no_fly.entries > entries and entries == 0:
            self.get_logger().error(f"UAV {i + 1} at ({p.x:.1f}, {p.y:.1f}) is inside a no-fly hole")
        self._last_stamp = max(self._last_stamp, t)
        if self._next_gaps is None:
            self._next_gaps = t + self._gaps_period
        elif t >= self._next_gaps and time.monotonic() - self._gaps_wall >= 1.0:
            self._next_gaps = t + self._gaps_period
            self._publish_coverage()
        slot = self._instant.setdefault(t, {})
        slot[i] = (p.x, p.y, p.z, yaw)
        if len(slot) == self._n:
            del self._instant[t]
            self._instants += 1
            if self._instants % self._overlap_every == 0:
                self._grid.add_instant(np.array([slot[k] for k in range(self._n)]))
        for stale in [s for s in self._instant if s < t - 10.0]:
            # An instant some cameras reported and others never did: their poses were lost.
            if self._all_since is not None and stale > self._all_since:
                self._missed += self._n - len(self._instant[stale])
            del self._instant[stale]
        self._ack.seen(i, t)
        if self._complete_at is not None:
            self._maybe_write()
        if self._next_summary is None:
            self._next_summary = t + self._summary_period
        elif t >= self._next_summary:
            self._next_summary = t + self._summary_period
            self._publish()

    def _on_trigger(self, i: int, msg: CameraTrigger) -> None:
        stamp = from_time(msg.header.stamp)
        self._triggers[i].append(stamp)
        self._take_frames(i)
        if self._written and self._complete_at is not None and stamp <= self._complete_at + 1e-6:
            self._written = False  # a frame of the finished mission came after the summary: again
            self._maybe_write()

    def _take_frames(self, i: int) -> None:
        """The frames of UAV i's triggers its poses have reached: where it was at each stamp."""
        track, waiting = self._tracks[i], self._triggers[i]
        while waiting and track and track[-1][0] >= waiting[0]:
            t = waiting.popleft()
            k = bisect.bisect_left(track, t, key=lambda row: row[0])
            if k == 0 and track[0][0] > t:
                self._unposed += 1
                continue
            a, b = track[max(k - 1, 0)], track[k]
            u = 0.0 if b[0] <= a[0] else (t - a[0]) / (b[0] - a[0])
            x, y, z = (a[j] + u * (b[j] - a[j]) for j in (1, 2, 3))
            self._frames.add(i, t, x, y, z, a[4] if u < 0.5 else b[4])

    def _on_state(self, msg: MissionState) -> None:
        # A mission that completes after another (a re-fly) writes again: the ledger holds both.
        if msg.phase == PHASE_COMPLETE and msg.plan_id != self._completed_plan:
            # Poses up to the end may still be queued: write once every track has reached it.
            self._completed_plan = msg.plan_id
            self._written = False
            self._complete_at = from_time(msg.header.stamp)
            self._complete_wall = time.monotonic()
            self._maybe_write()

    def _maybe_write(self) -> None:
        if self._written or self._complete_at is None:
            return
        if self._photo and time.monotonic() - self._complete_wall < TRIGGER_GRACE:
            return  # the timer asks again
        newest = max((t[-1][0] for t in self._tracks if t), default=0.0)
        live = [t for t in self._tracks if t and t[-1][0] > newest - SILENT]  # a dropped camera never catches up
        caught_up = bool(live) and all(track[-1][0] >= self._complete_at - 1e-6 for track in live)
        if caught_up or time.monotonic() - self._complete_wall > COMPLETE_WAIT:
            self._write()

    def summary(self) -> dict:
        out = self._grid.summary(self._required_gsd)
        out["samples"] = int(sum(len(t) for t in self._tracks))
        out["missed_samples"] = int(self._missed)
        out["sim_time"] = max((t[-1][0] for t in self._tracks if t), default=0.0)
        out["no_fly"] = self._no_fly.summary()
        if self._photo:
            out["frames"] = {**self._frames.summary(), "triggers_without_pose": self._unposed}
        return out

    def _publish(self) -> None:
        self._summary_pub.publish(String(data=json.dumps(self.summary())))

    def _publish_coverage(self, final: bool = False) -> list:
        """coverage/summary and coverage/gaps from the exact ledger; returns the gap polygons."""
        self._gaps_wall = time.monotonic()
        ledger = self._frames if self._photo else self._ledger  # photo mode: what the frames imaged
        s = ledger.summary()
        gaps = ledger.gaps()
        stamp = header(self._last_stamp)
        self._coverage_pub.publish(
            CoverageSummary(
                header=stamp,
                polygon_area=s["polygon_area_m2"],
                imaged_fraction=s["imaged_fraction"],
                gap_area=s["gap_area_m2"],
                gap_count=len(gaps),
                fraction_at_required_gsd=s["fraction_at_required_gsd"],
                required_gsd=float(self._required_gsd),
                samples=int(s["samples"]),
                final=final,
                no_fly_entries=int(self._no_fly.entries),
                min_no_fly_distance=float(self._no_fly.min_distance),
            )
        )
        msg = CoverageGaps(header=stamp, areas=[float(g.area) for g in gaps], total_area=s["gap_area_m2"])
        msg.polygons = [
            Polygon(points=[Point32(x=float(x), y=float(y), z=0.0) for x, y in list(g.exterior.coords)[:-1]])
            for g in gaps
        ]
        self._gaps_pub.publish(msg)
        return gaps

    def _write(self) -> None:
        write_gaps(self._output.with_suffix(".gaps.json"), (self._frames if self._photo else self._ledger).gaps())
        self._publish_coverage(final=True)
        summary = self.summary()
        summary["ledger"] = self._ledger.summary()
        # each file whole or not there (a reader may poll for it), the record before the summary
        record = io.BytesIO()
        np.savez_compressed(
            record,
            polygon=self._grid.polygon,
            best_gsd=self._grid.best_gsd,
            origin=self._grid.origin,
            cell=self._grid.cell,
            **{f"uav_{i + 1}": np.asarray(track) for i, track in enumerate(self._tracks)},
            **({f"frames_uav_{i + 1}": self._frames.rows(i) for i in range(self._n)} if self._photo else {}),
        )
        atomic_write(self._output.with_suffix(".npz"), record.getvalue(), sync=False)
        atomic_write(self._output.with_suffix(".json"), json.dumps(summary, indent=2), sync=False)
        self._summary_pub.publish(String(data=json.dumps({**summary, "final": True, "plan_id": self._completed_plan})))
        self._written = True
        self.get_logger().info(
            f"mission complete: {summary['imaged_fraction'] * 100:.3f} % imaged, gap {summary['gap_area_m2']:.1f} m^2; "
            f"written {self._output.with_suffix('.json')}"
        )


def main(args: list[str] | None = None) -> None:
    run(CoverageMonitor, args)
