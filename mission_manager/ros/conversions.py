"""Conversions between core types and ROS messages: one symmetric pair per core type
(``x_to_msg`` / ``msg_to_x``), so every round trip is tested without DDS."""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point, PoseStamped, Vector3
from nav_msgs.msg import Path

from formation_msgs.msg import FormationOffsets, MissionGeometry, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.coverage.lanes import CoveragePlan, plan_from_waypoints
from ..core.execution.clock import MissionClock
from ..core.execution.reference import FlightPlan, Formation
from ..core.execution.snapshot import FleetStatus, Mode, Phase, Snapshot, TransitionMode
from ..core.execution.supervisor import Acceptance
from ..core.formation.inspection import InspectionRequest
from ..core.formation.join import Join
from ..core.formation.law import Offsets
from ..core.formation.progress import LeaderReference
from ..core.formation.transition import LayoutTransition, Profile
from ..core.mission import geometry as geo
from ..core.mission.camera import Camera
from ..core.mission.envelope import Envelope
from ..core.mission.holes import NO_CARE, NO_FLY, holes_from_flat, holes_to_flat
from ..core.mission.polygon import polygon_from_flat
from ..core.trajectory.polynomial import PiecewisePolynomial
from ..errors import InvalidPolygon, MissionError
from ..geo import GeoOrigin
from . import path_cdr
from .cdr import CdrWriter
from .stamps import FRAME, from_time, header, to_time, yaw_quaternion


class MalformedMessage(MissionError):
    """A received message whose fields do not fit together (sizes, frame, values)."""

    code = "MALFORMED_MESSAGE"


def _points(a: np.ndarray) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in np.asarray(a, dtype=float)]


def _array(points: list[Point]) -> np.ndarray:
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
        surveillance_altitude=g.surveillance_altitude,
        surveillance_gsd=g.surveillance_gsd,
        horizontal_fov=float(cam.horizontal_fov),
        vertical_fov=float(cam.vertical_fov),
        image_width_px=int(cam.image_width_px),
        image_height_px=int(cam.image_height_px),
        min_altitude=env.min_altitude,
        max_altitude=env.max_altitude,
        max_climb_rate=env.max_climb_rate,
        max_descent_rate=env.max_descent_rate,
        max_agent_speed=env.max_agent_speed,
        max_agent_acceleration=env.max_agent_acceleration,
        max_gsd=env.max_gsd,
        holes=flat,
        hole_vertex_counts=counts,
        hole_kinds=[HOLE_KIND_CODES[k] for k in kinds],
        hole_margin=float(g.hole_margin),
        lane_coverage_lengths=[float(v) for v in g.lane_swaths],
        lane_axis_yaws=[float(v) for v in g.lane_axes],
        respace_waypoints=[int(i) for i in g.respace],
    )


def msg_to_geometry(msg: MissionGeometry) -> geo.MissionGeometry:
    if msg.fleet_size < 1 or not (msg.coverage_length > 0.0):
        raise MalformedMessage(f"mission geometry with N = {msg.fleet_size}, L = {msg.coverage_length}")
    camera = Camera(msg.horizontal_fov, msg.vertical_fov, int(msg.image_width_px), int(msg.image_height_px))
    envelope = Envelope(
        msg.min_altitude,
        msg.max_altitude,
        msg.max_climb_rate,
        msg.max_descent_rate,
        msg.max_agent_speed,
        msg.max_agent_acceleration,
        msg.max_gsd,
    )
    origin = GeoOrigin(msg.origin_latitude, msg.origin_longitude, msg.origin_altitude) if msg.origin_set else None
    names = {code: kind for kind, code in HOLE_KIND_CODES.items()}
    try:
        kinds = [names[int(k)] for k in msg.hole_kinds]
    except KeyError as exc:
        raise MalformedMessage(f"mission geometry with an unknown hole kind {exc}") from exc
    holes = holes_from_flat(list(msg.holes), list(msg.hole_vertex_counts), kinds)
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
    )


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


# --- formation (Formation <-> FormationOffsets, setpoints) ------------------------------------


def formation_to_msg(f: Formation, stamp: float, plan_id: str, revision: int = 0) -> FormationOffsets:
    off = f.offsets
    lv = f.leader_velocity
    return FormationOffsets(
        header=header(stamp),
        mode=int(f.mode),
        phase=int(f.phase),
        plan_id=plan_id,
        state_revision=int(revision) % 2**32,
        mission_time=float(f.mission_time),
        time_rate=float(f.time_rate),
        formation_yaw=float(off.formation_yaw),
        leader_position=Point(x=float(off.leader[0]), y=float(off.leader[1]), z=float(off.leader[2])),
        leader_velocity=Vector3(x=float(lv[0]), y=float(lv[1]), z=float(lv[2])),
        length_unassigned=off.length_unassigned,
        length_assigned=off.length_assigned,
        length_surveillance=float(off.swath),
        chain_offsets=[Vector3(x=float(d[0]), y=float(d[1]), z=float(d[2])) for d in off.chain],
        coverage_lengths=off.lengths.tolist(),
        footprint_widths=off.widths.tolist(),
        altitudes=off.altitudes.tolist(),
        gsd=off.gsd.tolist(),
        assigned=[bool(a) for a in off.assigned],
        positions=_points(off.positions),
        active=[True] * len(off.lengths) if f.active is None else [bool(a) for a in f.active],
    )


def formation_cdr(f: Formation, stamp: float, plan_id: str, revision: int = 0) -> bytes:
    """``formation_to_msg`` serialised, written straight from the arrays (``ros.cdr``): what the
    distance computer publishes every tick (rclpy reads back the same message, a test checks)."""
    off, lv = f.offsets, f.leader_velocity
    n = len(off.lengths)
    w = CdrWriter()
    w.stamp(stamp, FRAME)
    w.u8(int(f.mode))
    w.u8(int(f.phase))
    w.string(plan_id)
    w.f64(float(f.mission_time), float(f.time_rate))
    w.u32(int(revision) % 2**32)
    w.f64(float(off.formation_yaw), *(float(v) for v in off.leader[:3]), *(float(v) for v in lv[:3]))
    w.f64(float(off.length_unassigned), float(off.length_assigned), float(off.swath))
    w.f64_array(np.asarray(off.chain, dtype=float).reshape(-1, 3), 3)
    w.f64_array(off.lengths)
    w.f64_array(off.widths)
    w.f64_array(off.altitudes)
    w.f64_array(off.gsd)
    w.bool_array(off.assigned)
    w.f64_array(np.asarray(off.positions, dtype=float).reshape(-1, 3), 3)
    w.bool_array(np.ones(n, dtype=bool) if f.active is None else f.active)
    return w.bytes()


def msg_to_formation(msg: FormationOffsets) -> tuple[Formation, float, str]:
    """The formation of a received message, its stamp and plan id."""
    lp = msg.leader_position
    off = Offsets(
        formation_yaw=float(msg.formation_yaw),
        leader=np.array([lp.x, lp.y, lp.z]),
        lengths=np.asarray(msg.coverage_lengths, dtype=float),
        widths=np.asarray(msg.footprint_widths, dtype=float),
        altitudes=np.asarray(msg.altitudes, dtype=float),
        gsd=np.asarray(msg.gsd, dtype=float),
        assigned=np.asarray(msg.assigned, dtype=bool),
        chain=np.array([[d.x, d.y, d.z] for d in msg.chain_offsets], dtype=float).reshape(-1, 3),
        positions=_array(msg.positions),
        swath=float(msg.length_surveillance),
    )
    v = msg.leader_velocity
    active = np.asarray(msg.active, dtype=bool) if len(msg.active) else None
    f = Formation(
        off, np.array([v.x, v.y, v.z]), Mode(msg.mode), Phase(msg.phase), msg.mission_time, msg.time_rate, active
    )
    return f, from_time(msg.header.stamp), msg.plan_id


def setpoints(off: Offsets, stamp: float) -> list[bytes]:
    """uav_<i>/setpoint: camera-centre position and the formation yaw, map frame, serialised
    (geometry_msgs/PoseStamped CDR, written from the positions array in one go: rclpy publishes
    bytes as they are)."""
    q = yaw_quaternion(off.formation_yaw)
    return path_cdr.pose_stamped_cdr(off.positions, (q.x, q.y, q.z, q.w), stamp, FRAME)


# --- mission state (Snapshot <-> MissionState) -----------------------------------------------


def snapshot_to_msg(s: Snapshot) -> MissionState:
    c = s.clock
    tau = s.mission_time(s.stamp)
    msg = MissionState(
        header=header(s.stamp),
        phase=int(s.phase),
        mode=int(s.mode),
        reason=s.reason,
        plan_id=s.plan_id,
        revision=int(s.revision) % 2**32,
        mission_time=tau,
        time_rate=s.time_rate(s.stamp),
        duration=s.duration,
        progress=min(1.0, tau / s.duration) if s.duration > 0 else 0.0,
        lane=int(s.lane),
        clock_start=to_time(c.start),
        clock_mission_time=float(c.mission_time),
        clock_rate_from=float(c.rate_from),
        clock_rate_to=float(c.rate_to),
        clock_ramp_duration=float(c.ramp),
        hold_positions=_points(s.hold) if s.hold is not None else [],
        joining=s.join is not None,
        join_mission_time=float(s.join_mission_time),
        transition_mode=int(s.transition_mode),
        inspection_id=int(s.inspections),
        last_rejection=s.last_rejection,
        last_rejection_code=int(s.last_rejection_code),
    )
    if s.join is not None:
        msg.join_from = _points(s.join.start)
        msg.join_to = _points(s.join.goal)
        msg.join_altitudes = s.join.layers.tolist()
        msg.join_durations = s.join.durations.tolist()
        corners = s.join.corners
        msg.join_via = [Point(x=float(x), y=float(y), z=0.0) for x, y in corners.reshape(-1, 2)]
    tr = s.transition
    if tr is not None:
        p = tr.profile
        msg.layout_from = tr.lengths_from.tolist()
        msg.layout_to = tr.lengths_to.tolist()
        msg.transition_start = float(p.start)
        msg.transition_lambda = float(p.value)
        msg.transition_rate = float(p.rate)
        msg.transition_target = float(p.target)
        msg.transition_max_rate = float(p.max_rate)
        msg.transition_max_accel = float(p.max_accel)
        msg.transition_assigned = [bool(a) for a in tr.assigned]
        msg.target_coverage_lengths = tr.target_lengths().tolist()
        msg.target_assigned = [bool(a) for a in (tr.assigned if p.target > 0.0 else np.zeros(len(tr.assigned), bool))]
        msg.formation_side = int(tr.side)
        msg.inspection_side = int(tr.side) if s.inspection is not None else 0
    fl = s.fleet
    if fl is not None:
        msg.closed_loop = bool(fl.closed_loop)
        msg.health = [int(h) for h in fl.health]
        msg.health_reasons = list(fl.reasons) if fl.reasons else [""] * len(fl.active)
        msg.active = [bool(a) for a in fl.active]
        msg.lost_positions = _points(fl.lost_hold)
    i = s.inspection
    if i is not None:
        msg.inspection_center = Point(x=float(i.center[0]), y=float(i.center[1]), z=0.0)
        msg.inspection_length = float(i.length)
        msg.assigned_ids = list(i.assigned_ids)
        msg.inspection_near_time = float(i.near_time)
        msg.inspection_far_time = float(i.far_time)
    return msg


def msg_to_snapshot(msg: MissionState) -> Snapshot:
    """What a consumer needs of mission/state: the phase, the clock, the join, the hold and the
    layout transition (the inspection's bookkeeping stays with the supervisor)."""
    clock_limit = sum(msg.join_durations) if msg.joining else (msg.duration if msg.duration > 0 else math.inf)
    clock = MissionClock(
        from_time(msg.clock_start),
        msg.clock_mission_time,
        msg.clock_rate_from,
        msg.clock_rate_to,
        msg.clock_ramp_duration,
        clock_limit,
    )
    join = None
    if msg.joining:
        n, k = len(msg.join_from), len(msg.join_durations) - 3
        if not (n == len(msg.join_to) == len(msg.join_altitudes)) or k < 0 or len(msg.join_via) != k * n:
            raise MalformedMessage("mission/state: join fields of different sizes")
        via = _array(msg.join_via)[:, :2].reshape(k, n, 2) if k else None
        join = Join(
            _array(msg.join_from),
            _array(msg.join_to),
            np.asarray(msg.join_altitudes),
            np.asarray(msg.join_durations),
            via,
        )
    transition = None
    if msg.layout_from:
        if len(msg.layout_to) != len(msg.layout_from):
            raise MalformedMessage("mission/state: layout_from and layout_to differ in size")
        assigned = np.asarray(msg.transition_assigned, dtype=bool)
        if len(assigned) != len(msg.layout_from):
            raise MalformedMessage("mission/state: transition_assigned and layout_from differ in size")
        profile = Profile(
            msg.transition_start,
            msg.transition_lambda,
            msg.transition_rate,
            msg.transition_target,
            msg.transition_max_rate,
            msg.transition_max_accel,
        )
        transition = LayoutTransition(
            np.asarray(msg.layout_from, dtype=float),
            np.asarray(msg.layout_to, dtype=float),
            assigned,
            int(msg.formation_side),
            profile,
        )
    return Snapshot(
        stamp=from_time(msg.header.stamp),
        phase=Phase(msg.phase),
        mode=Mode(msg.mode),
        reason=msg.reason,
        plan_id=msg.plan_id,
        duration=msg.duration,
        lane=int(msg.lane),
        clock=clock,
        hold=_array(msg.hold_positions) if msg.hold_positions else None,
        join=join,
        join_mission_time=msg.join_mission_time,
        transition=transition,
        transition_mode=TransitionMode(msg.transition_mode),
        inspection=None,
        inspections=int(msg.inspection_id),
        last_rejection=msg.last_rejection,
        last_rejection_code=int(msg.last_rejection_code),
        revision=int(msg.revision),
        fleet=_msg_fleet(msg),
    )


def _msg_fleet(msg: MissionState) -> FleetStatus | None:
    if not msg.active:
        return None
    n = len(msg.active)
    if len(msg.lost_positions) != n or len(msg.health) not in (0, n):
        raise MalformedMessage("mission/state: active, lost_positions and health differ in size")
    health = np.asarray(msg.health, dtype=np.uint8) if len(msg.health) else np.zeros(n, np.uint8)
    reasons = tuple(msg.health_reasons) if len(msg.health_reasons) == n else ("",) * n
    return FleetStatus(np.asarray(msg.active, dtype=bool), _array(msg.lost_positions), health, reasons, msg.closed_loop)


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
    return response
