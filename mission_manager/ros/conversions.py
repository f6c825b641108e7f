"""Conversions between core types and ROS messages, in both directions, in one place."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration as DurationMsg
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Point, PoseStamped, Quaternion, Vector3
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.coverage import CoveragePlan
from ..core.formation import Layout, Offsets
from ..core.modes import Inspection, InspectionRequest, Mode
from ..core.polynomial import PiecewisePolynomial
from ..core.progress import LeaderReference
from ..core.trajectory import LeaderTrajectory

FRAME = "map"


# --- time ------------------------------------------------------------------------------------


def to_time(seconds: float) -> TimeMsg:
    sec, nanosec = divmod(round(seconds * 1e9), 1_000_000_000)
    return TimeMsg(sec=sec, nanosec=nanosec)


def from_time(stamp: TimeMsg) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def header(seconds: float) -> Header:
    return Header(stamp=to_time(seconds), frame_id=FRAME)


def yaw_quaternion(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_yaw(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


# --- waypoints -------------------------------------------------------------------------------


def waypoints_to_path(plan: CoveragePlan, altitude: float, stamp: float) -> Path:
    """mission/waypoints: each pose at the leader altitude, oriented along its lane."""
    msg = Path(header=header(stamp))
    for (x, y), yaw in zip(plan.waypoints, plan.headings, strict=True):
        pose = PoseStamped(header=msg.header)
        pose.pose.position = Point(x=float(x), y=float(y), z=float(altitude))
        pose.pose.orientation = yaw_quaternion(float(yaw))
        msg.poses.append(pose)
    return msg


def path_to_waypoints(msg: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """Waypoints (M, 2), headings (M,) and the altitude of a received mission/waypoints."""
    if msg.header.frame_id not in ("", FRAME):
        raise ValueError(f"waypoints are in frame '{msg.header.frame_id}', expected '{FRAME}'")
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], dtype=float).reshape(-1, 2)
    yaw = np.array([quaternion_yaw(p.pose.orientation) for p in msg.poses], dtype=float)
    z = float(msg.poses[0].pose.position.z) if msg.poses else 0.0
    return xy, yaw, z


# --- leader trajectory -----------------------------------------------------------------------


def trajectory_to_msg(
    traj: LeaderTrajectory, start: float, speed_limit: float, accel_limit: float, lane_spacing: float
) -> PolynomialTrajectory:
    poly = traj.polynomial
    c = poly.coefficients
    return PolynomialTrajectory(
        header=header(start),
        degree=poly.degree,
        durations=poly.durations.tolist(),
        coefficients_x=c[:, :, 0].ravel().tolist(),
        coefficients_y=c[:, :, 1].ravel().tolist(),
        coefficients_z=c[:, :, 2].ravel().tolist(),
        coefficients_yaw=c[:, :, 3].ravel().tolist(),
        segment_lanes=[int(v) for v in traj.segment_lanes],
        lane_axis_yaw=traj.lane_axis_yaw,
        lane_spacing=lane_spacing,
        max_speed=traj.max_speed,
        max_acceleration=traj.max_acceleration,
        speed_limit=speed_limit,
        acceleration_limit=accel_limit,
        stretch_rounds=traj.stretch_rounds,
    )


def msg_to_reference(msg: PolynomialTrajectory) -> tuple[LeaderReference, float]:
    """The leader reference and its start time t0 (mission clock) from a received message."""
    n = msg.degree + 1
    m = len(msg.durations)
    axes = [
        np.asarray(a, dtype=float)
        for a in (msg.coefficients_x, msg.coefficients_y, msg.coefficients_z, msg.coefficients_yaw)
    ]
    if m == 0 or any(a.size != m * n for a in axes) or len(msg.segment_lanes) != m:
        raise ValueError(
            f"malformed PolynomialTrajectory: {m} segments, degree {msg.degree}, sizes {[a.size for a in axes]}"
        )
    coeffs = np.stack([a.reshape(m, n) for a in axes], axis=2)
    poly = PiecewisePolynomial(np.asarray(msg.durations, dtype=float), coeffs)
    ref = LeaderReference(poly, np.asarray(msg.segment_lanes, dtype=int), float(msg.lane_axis_yaw))
    return ref, from_time(msg.header.stamp)


def leader_path(traj: LeaderTrajectory, start: float, dt: float) -> Path:
    """mission/leader_path: the reference sampled every dt; each pose stamp is its time."""
    t = np.append(np.arange(0.0, traj.duration, dt), traj.duration)
    s = traj.sample(t)
    msg = Path(header=header(start))
    for ti, p, yaw in zip(t, s["position"], s["yaw"], strict=True):
        pose = PoseStamped(header=header(start + float(ti)))
        pose.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
        pose.pose.orientation = yaw_quaternion(float(yaw))
        msg.poses.append(pose)
    return msg


# --- formation -------------------------------------------------------------------------------


def offsets_to_msg(off: Offsets, mode: Mode, stamp: float, leader_velocity: np.ndarray) -> FormationOffsets:
    return FormationOffsets(
        header=header(stamp),
        mode=int(mode),
        formation_yaw=float(off.formation_yaw),
        leader_position=Point(x=float(off.leader[0]), y=float(off.leader[1]), z=float(off.leader[2])),
        leader_velocity=Vector3(x=float(leader_velocity[0]), y=float(leader_velocity[1]), z=float(leader_velocity[2])),
        length_unassigned=off.length_unassigned,
        length_assigned=off.length_assigned,
        length_surveillance=float(off.swath),
        chain_offsets=[Vector3(x=float(d[0]), y=float(d[1]), z=float(d[2])) for d in off.chain],
        coverage_lengths=off.lengths.tolist(),
        footprint_widths=off.widths.tolist(),
        altitudes=off.altitudes.tolist(),
        gsd=off.gsd.tolist(),
        assigned=[bool(a) for a in off.assigned],
        positions=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in off.positions],
    )


def setpoints(off: Offsets, stamp: float) -> list[PoseStamped]:
    """uav_<i>/setpoint: camera-centre position and the formation yaw, map frame."""
    out = []
    q = yaw_quaternion(off.formation_yaw)
    for p in off.positions:
        msg = PoseStamped(header=header(stamp))
        msg.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
        msg.pose.orientation = q
        out.append(msg)
    return out


ASSIGNED_COLOUR = ColorRGBA(r=1.0, g=0.55, b=0.0, a=0.45)
UNASSIGNED_COLOUR = ColorRGBA(r=0.1, g=0.45, b=0.95, a=0.35)


def footprints(off: Offsets, stamp: float, lifetime: float) -> MarkerArray:
    """formation/footprints: one flat box per camera footprint on the ground (l_i across track,
    w_i along it), orange when assigned to an inspection, blue otherwise."""
    out = MarkerArray()
    # The marker's x axis is F's +x (across track): its map angle is psi_f - pi/2.
    q = yaw_quaternion(off.formation_yaw - math.pi / 2.0)
    life = DurationMsg(sec=int(lifetime), nanosec=int((lifetime % 1.0) * 1e9))
    for i, (p, length, width, assigned) in enumerate(
        zip(off.positions, off.lengths, off.widths, off.assigned, strict=True)
    ):
        m = Marker(header=header(stamp), ns="footprints", id=i + 1, type=Marker.CUBE, action=Marker.ADD)
        m.pose.position = Point(x=float(p[0]), y=float(p[1]), z=0.0)
        m.pose.orientation = q
        m.scale = Vector3(x=float(length), y=float(width), z=0.2)
        m.color = ASSIGNED_COLOUR if assigned else UNASSIGNED_COLOUR
        m.lifetime = life
        out.markers.append(m)
    return out


# --- modes -----------------------------------------------------------------------------------


def request_from_msg(req: RequestInspection.Request) -> InspectionRequest:
    return InspectionRequest(
        center=(float(req.center.x), float(req.center.y)),
        length=float(req.length),
        agent_ids=tuple(int(i) for i in req.agent_ids),
        count=int(req.count),
    )


def state_to_msg(
    mode: Mode,
    stamp: float,
    start: float | None,
    duration: float,
    lane: int,
    inspection: Inspection | None,
    inspections: int,
    layout: Layout,
    last_rejection: str,
) -> MissionState:
    elapsed = max(0.0, stamp - start) if start is not None else 0.0
    msg = MissionState(
        header=header(stamp),
        mode=int(mode),
        mission_start=to_time(start if start is not None else 0.0),
        elapsed=elapsed,
        duration=duration,
        progress=min(1.0, elapsed / duration) if duration > 0 else 0.0,
        lane=lane,
        inspection_id=inspections,
        target_coverage_lengths=layout.targets.tolist(),
        target_assigned=[bool(a) for a in layout.assigned],
        formation_side=int(layout.side),
        last_rejection=last_rejection,
    )
    if inspection is not None:
        msg.inspection_center = Point(x=float(inspection.center[0]), y=float(inspection.center[1]), z=0.0)
        msg.inspection_length = inspection.length
        msg.assigned_ids = list(inspection.assigned_ids)
        msg.inspection_side = int(inspection.side)
    return msg


def layout_from_state(msg: MissionState) -> Layout | None:
    """The formation targets the supervisor asks for (None if the message carries none)."""
    if not msg.target_coverage_lengths:
        return None
    targets = np.asarray(msg.target_coverage_lengths, dtype=float)
    assigned = np.asarray(msg.target_assigned, dtype=bool)
    if assigned.shape != targets.shape:
        assigned = np.zeros(targets.shape, dtype=bool)
    return Layout(targets, assigned, int(msg.formation_side))
