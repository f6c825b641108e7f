"""Conversions between core types and ROS messages: one symmetric pair per core type
(``x_to_msg`` / ``msg_to_x``), so every round trip is tested without DDS."""

from __future__ import annotations

from dataclasses import asdict, fields

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path

from formation_msgs.msg import MissionGeometry, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.coverage.lanes import CoveragePlan, plan_from_waypoints
from ..core.execution.reference import FlightPlan
from ..core.execution.supervisor import Acceptance
from ..core.formation.inspection import InspectionRequest
from ..core.formation.progress import LeaderReference
from ..core.mission import geometry as geo
from ..core.mission.camera import Camera
from ..core.mission.envelope import Envelope
from ..core.mission.holes import NO_CARE, NO_FLY, holes_from_flat, holes_to_flat
from ..core.mission.photo import PhotoSettings
from ..core.mission.polygon import polygon_from_flat
from ..core.mission.terrain import FLAT, GridTerrain, Terrain
from ..core.trajectory.polynomial import PiecewisePolynomial
from ..dem import dem_of_plan, terrain_reach
from ..errors import InvalidPolygon, InvalidQuality, MalformedMessage
from ..geo import GeoOrigin
from . import path_cdr
from .stamps import FRAME, header, yaw_quaternion


def to_points(a: np.ndarray) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in np.asarray(a, dtype=float)]


def from_points(points: list[Point]) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in points], dtype=float).reshape(-1, 3)


def _check_frame(frame_id: str, what: str) -> None:
    if frame_id not in ("", FRAME):
        raise MalformedMessage(f"{what} is in frame '{frame_id}', expected '{FRAME}'")


# --- waypoints (CoveragePlan <-> nav_msgs/Path) ----------------------------------------------


def waypoints_to_msg(plan: CoveragePlan, altitude: float) -> Path:
    """mission/waypoints: each pose at the leader altitude, oriented along its lane. Plans are
    timeless (stamp 0), so a restarted planner publishes a byte-identical message."""
    msg = Path(header=header(0.0))
    for (x, y), yaw in zip(plan.waypoints, plan.headings, strict=True):
        pose = PoseStamped(header=msg.header)
        pose.pose.position = Point(x=float(x), y=float(y), z=float(altitude))
        pose.pose.orientation = yaw_quaternion(float(yaw))
        msg.poses.append(pose)
    return msg


def msg_to_waypoints(msg: Path) -> tuple[CoveragePlan, float]:
    """The lane structure of a received Path (any boustrophedon) and its altitude."""
    return waypoints_from_arrays(path_cdr.from_message(msg))


def waypoints_from_arrays(path: path_cdr.PathArrays) -> tuple[CoveragePlan, float]:
    """``msg_to_waypoints`` on a Path read as arrays (``path_cdr.read_path`` of the raw bytes)."""
    _check_frame(path.frame_id, "mission/waypoints")
    if not len(path.positions):
        raise InvalidPolygon("mission/waypoints is empty")
    q = path.orientations
    yaw = np.arctan2(2.0 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]), 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2))
    return plan_from_waypoints(path.positions[:, :2].copy(), yaw), float(path.positions[0, 2])


def waypoints_digest(msg: Path | path_cdr.PathArrays) -> str:
    """sha256 of the Path's content (positions, orientations), stamps and frame excluded."""
    path = msg if isinstance(msg, path_cdr.PathArrays) else path_cdr.from_message(msg)
    return geo.digest(np.hstack([path.positions, path.orientations]))


# --- mission geometry ------------------------------------------------------------------------


def geometry_to_msg(g: geo.MissionGeometry, waypoints_digest: str = "") -> MissionGeometry:
    cam, env = g.camera, g.envelope
    o = g.origin
    flat, counts, kinds = holes_to_flat(g.holes)
    return MissionGeometry(
        waypoints_digest=waypoints_digest,
        polygon=np.asarray(g.polygon, dtype=float).ravel().tolist(),
        origin_set=o is not None,
        origin_latitude=o.latitude if o else 0.0,
        origin_longitude=o.longitude if o else 0.0,
        origin_altitude=o.altitude if o else 0.0,
        fleet_size=int(g.fleet_size),
        coverage_length=float(g.swath),
        side_overlap=float(g.side_overlap),
        **photo_fields(g),
        surveillance_altitude=g.surveillance_altitude,
        surveillance_gsd=g.surveillance_gsd,
        **asdict(cam),  # the message names every camera and envelope field as the core types do
        **asdict(env),
        holes=flat,
        hole_vertex_counts=counts,
        hole_kinds=[HOLE_KIND_CODES[k] for k in kinds],
        hole_margin=float(g.hole_margin),
        lane_coverage_lengths=[float(v) for v in g.lane_swaths],
        lane_axis_yaws=[float(v) for v in g.lane_axes],
        respace_waypoints=[int(i) for i in g.respace],
        terrain_file=getattr(g.terrain, "source", ""),
        terrain_digest=getattr(g.terrain, "file_digest", ""),
    )


def msg_to_geometry(msg: MissionGeometry) -> geo.MissionGeometry:
    if msg.fleet_size < 1 or not (msg.coverage_length > 0.0):
        raise MalformedMessage(f"mission geometry with N = {msg.fleet_size}, L = {msg.coverage_length}")
    if not (0.0 <= msg.side_overlap < 0.95):
        raise MalformedMessage(f"mission geometry with side_overlap = {msg.side_overlap}: not a fraction in [0, 0.95)")
    camera = Camera(**{f.name: getattr(msg, f.name) for f in fields(Camera)})
    envelope = Envelope(**{f.name: getattr(msg, f.name) for f in fields(Envelope)})
    origin = GeoOrigin(msg.origin_latitude, msg.origin_longitude, msg.origin_altitude) if msg.origin_set else None
    names = {code: kind for kind, code in HOLE_KIND_CODES.items()}
    try:
        kinds = [names[int(k)] for k in msg.hole_kinds]
    except KeyError as exc:
        raise MalformedMessage(f"mission geometry with an unknown hole kind {exc}") from exc
    holes = holes_from_flat(list(msg.holes), list(msg.hole_vertex_counts), kinds)
    photo = None
    if msg.camera_mode == MissionGeometry.CAMERA_PHOTO:
        try:
            photo = PhotoSettings(msg.trigger_interval, msg.exposure_time, msg.front_overlap, msg.max_blur_px)
        except InvalidQuality as exc:
            raise MalformedMessage(f"mission geometry with unusable photo settings: {exc}") from exc
    elif msg.camera_mode != MissionGeometry.CAMERA_VIDEO:
        raise MalformedMessage(f"mission geometry with an unknown camera_mode {msg.camera_mode}")
    return geo.MissionGeometry(
        polygon_from_flat(list(msg.polygon)),
        camera,
        int(msg.fleet_size),
        float(msg.coverage_length),
        envelope,
        origin,
        holes,
        float(msg.hole_margin),
        lane_swaths=tuple(float(v) for v in msg.lane_coverage_lengths),
        lane_axes=tuple(float(v) for v in msg.lane_axis_yaws),
        respace=tuple(int(i) for i in msg.respace_waypoints),
        side_overlap=float(msg.side_overlap),
        photo=photo,
        terrain=_terrain_of(msg, origin),
    )


def _terrain_of(msg: MissionGeometry, origin: GeoOrigin | None) -> Terrain:
    """The ground a received plan was made over (its DEM read as the planner read it), FLAT
    without one; TerrainError when the file cannot be used or has changed."""
    if not msg.terrain_file:
        return FLAT
    polygon = polygon_from_flat(list(msg.polygon))
    grid = dem_of_plan(msg.terrain_file, msg.terrain_digest, origin, polygon, terrain_reach(float(msg.coverage_length)))
    return GridTerrain.of(grid)


def photo_fields(g: geo.MissionGeometry) -> dict:
    """The camera mode's fields of the message (zeros in video)."""
    p, bound = g.photo, g.camera_speed_bound
    if p is None:
        return {"camera_mode": MissionGeometry.CAMERA_VIDEO}
    return {
        "camera_mode": MissionGeometry.CAMERA_PHOTO,
        **asdict(p),  # the message names the settings as the core type does
        "camera_speed_bound": bound.speed,
    }


HOLE_KIND_CODES = {NO_FLY: MissionGeometry.HOLE_NO_FLY, NO_CARE: MissionGeometry.HOLE_NO_CARE}


# --- flight plan (FlightPlan <-> PolynomialTrajectory) ---------------------------------------


def plan_to_msg(
    plan: FlightPlan,
    lane_spacing: float,
    max_speed: float,
    max_acceleration: float,
    stretch_rounds: int,
    length: float,
    waypoints_digest: str = "",
) -> PolynomialTrajectory:
    poly = plan.reference.polynomial
    c = poly.coefficients
    return PolynomialTrajectory(
        header=header(0.0),
        plan_id=plan.plan_id,
        geometry=geometry_to_msg(plan.geometry, waypoints_digest),
        formation_frame=plan.formation_frame,
        degree=poly.degree,
        durations=poly.durations.tolist(),
        coefficients_x=c[:, :, 0].ravel().tolist(),
        coefficients_y=c[:, :, 1].ravel().tolist(),
        coefficients_z=c[:, :, 2].ravel().tolist(),
        coefficients_yaw=c[:, :, 3].ravel().tolist(),
        segment_lanes=[int(v) for v in plan.reference.segment_lanes],
        segment_coverage_lengths=[]
        if plan.reference.segment_swaths is None
        else [float(v) for v in plan.reference.segment_swaths],
        segment_axis_yaws=[]
        if plan.reference.segment_axes is None
        else [float(v) for v in plan.reference.segment_axes],
        lane_axis_yaw=float(plan.reference.lane_axis_yaw),
        lane_spacing=float(lane_spacing),
        max_speed=float(max_speed),
        max_acceleration=float(max_acceleration),
        speed_limit=float(plan.speed_limit),
        acceleration_limit=float(plan.acceleration_limit),
        stretch_rounds=int(stretch_rounds),
        cruise_speed=float(plan.cruise_speed),
        trajectory_length=float(length),
        agent_max_speeds=np.asarray(plan.agent_max_speeds, dtype=float).tolist(),
    )


def msg_to_plan(msg: PolynomialTrajectory) -> FlightPlan:
    """The flight plan of a received trajectory; MalformedMessage when its sizes disagree."""
    _check_frame(msg.header.frame_id, "mission/leader_trajectory")
    n = msg.degree + 1
    m = len(msg.durations)
    axes = [
        np.asarray(a, dtype=float)
        for a in (msg.coefficients_x, msg.coefficients_y, msg.coefficients_z, msg.coefficients_yaw)
    ]
    if m == 0 or any(a.size != m * n for a in axes) or len(msg.segment_lanes) != m:
        raise MalformedMessage(
            f"malformed PolynomialTrajectory: {m} segments, degree {msg.degree}, sizes {[a.size for a in axes]}"
        )
    if not msg.plan_id:
        raise MalformedMessage("PolynomialTrajectory without a plan_id")
    geometry = msg_to_geometry(msg.geometry)
    if len(msg.agent_max_speeds) != geometry.fleet_size:
        raise MalformedMessage(
            f"{len(msg.agent_max_speeds)} agent speeds for a fleet of {geometry.fleet_size} in PolynomialTrajectory"
        )
    try:
        poly = PiecewisePolynomial(
            np.asarray(msg.durations, dtype=float), np.stack([a.reshape(m, n) for a in axes], axis=2)
        )
    except ValueError as exc:
        raise MalformedMessage(f"malformed PolynomialTrajectory: {exc}") from exc
    swaths = None
    if len(msg.segment_coverage_lengths):
        swaths = np.asarray(msg.segment_coverage_lengths, dtype=float)
        if len(swaths) != m or not (np.isfinite(swaths).all() and (swaths > 0).all()):
            raise MalformedMessage(f"PolynomialTrajectory: {len(swaths)} segment coverage lengths for {m} segments")
    turns = None
    if len(msg.segment_axis_yaws):
        turns = np.asarray(msg.segment_axis_yaws, dtype=float)
        if len(turns) != m or not np.isfinite(turns).all():
            raise MalformedMessage(f"PolynomialTrajectory: {len(turns)} segment axis yaws for {m} segments")
    ref = LeaderReference(poly, np.asarray(msg.segment_lanes, dtype=int), float(msg.lane_axis_yaw), swaths, turns)
    return FlightPlan(
        msg.plan_id,
        ref,
        geometry,
        msg.formation_frame or "lane_axis",
        float(msg.speed_limit),
        float(msg.acceleration_limit),
        float(msg.cruise_speed),
        np.asarray(msg.agent_max_speeds, dtype=float),
    )


def leader_path(plan: FlightPlan, dt: float) -> Path:
    """mission/leader_path: the reference sampled every dt; each pose stamp is its mission time."""
    poly = plan.reference.polynomial
    t = np.append(np.arange(0.0, poly.duration, dt), poly.duration)
    pose = poly.evaluate(t)
    msg = Path(header=header(0.0))
    for ti, p in zip(t, pose, strict=True):
        ps = PoseStamped(header=header(float(ti)))
        ps.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
        ps.pose.orientation = yaw_quaternion(float(p[3]))
        msg.poses.append(ps)
    return msg


# --- inspection requests ---------------------------------------------------------------------


def msg_to_request(req: RequestInspection.Request) -> InspectionRequest:
    return InspectionRequest(
        center=(float(req.center.x), float(req.center.y)),
        length=float(req.length),
        agent_ids=tuple(int(i) for i in req.agent_ids),
        count=int(req.count),
    )


def request_to_msg(req: InspectionRequest) -> RequestInspection.Request:
    out = RequestInspection.Request(length=float(req.length), agent_ids=list(req.agent_ids), count=int(req.count))
    out.center.x, out.center.y = (float(v) for v in req.center)
    return out


def acceptance_to_response(a: Acceptance, response: RequestInspection.Response) -> RequestInspection.Response:
    i = a.inspection
    response.accepted = True
    response.code = RequestInspection.Response.CODE_ACCEPTED
    response.message = a.message
    response.assigned_ids = list(i.assigned_ids)
    response.altitudes = a.altitudes.tolist()
    response.gsd = a.gsd.tolist()
    response.transition_start = float(i.transition_start)
    response.transition_end = float(i.transition_end)
    response.near_edge_time = float(i.near_time)
    response.far_edge_time = float(i.far_time)
    response.time_rate = float(a.time_rate)
    return response
