"""The whole offline pipeline: parameters -> coverage -> trajectory -> formation (paper Fig. 2),
and the flight plan every node receives (the trajectory with its geometry and its id)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import shapely

from ...errors import AboveMaxAltitude, BelowMinAltitude, InvalidLimits, TerrainError, TerrainProblem
from ..coverage.lanes import CoveragePlan, plan_from_waypoints
from ..execution.reference import FlightPlan, plan_digest
from ..formation.law import rotate, surveillance_layout
from ..formation.progress import LeaderReference, formation_yaw
from ..mission.geometry import MissionGeometry, line_centres
from ..mission.holes import no_fly_union
from ..mission.placement import occlusions, place
from ..trajectory.feasibility import dense_samples
from ..trajectory.ground import GroundFollowing
from ..trajectory.optimiser import Clearance, LeaderTrajectory, LineSwing, optimise_trajectory
from ..trajectory.polynomial import PiecewisePolynomial
from ..trajectory.respace import blend_at, blend_derivatives, fitted_geometry, line_yaw, respacing, with_lane_axes
from ..trajectory.settings import TrajectorySettings
from .area import AreaPlan, plan_area
from .config import MissionConfig


@dataclass(frozen=True)
class AgentFlight:
    """The ideal surveillance flight of one camera centre, sampled."""

    id: int
    coverage_length: float
    footprint_width: float
    altitude: float
    gsd: float
    max_speed: float  # v_i: the largest speed of its reference (dense) [m/s]
    length: float  # length of its path (dense) [m]
    samples: np.ndarray  # (k, 5): t, x, y, z, yaw; z in map (over terrain: the ground's plus the height above it)
    agl: np.ndarray  # (k,): height above the ground under the camera at the samples' times [m] (SPEC section 14)


@dataclass(frozen=True)
class MissionPlan:
    config: MissionConfig
    coverage: CoveragePlan
    trajectory: LeaderTrajectory
    flight: FlightPlan
    agents: tuple[AgentFlight, ...]
    solve_time: float  # wall time of coverage + trajectory + formation [s]
    area: AreaPlan | None = None  # how the area's coverage was chosen (None for a coverage given)


def line_swing(geometry: MissionGeometry, frame: str) -> LineSwing | None:
    """The check of the line rotating with the heading (only in the paper's ``heading`` frame):
    its ends sit L/2 either side of the leader in surveillance."""
    if frame != "heading":
        return None
    env = geometry.envelope
    return LineSwing(0.5 * geometry.swath, env.max_agent_speed, env.max_agent_acceleration)


def clearance(geometry: MissionGeometry, frame: str) -> Clearance | None:
    """The no-fly check of the trajectory (SPEC section 11), from the plan's own geometry."""
    zone = no_fly_union(geometry.holes)
    if zone is None:
        return None
    x = line_centres(geometry.fleet_size, geometry.swath)
    return Clearance(zone, geometry.hole_margin, x, frame, geometry.swath)


def ground_following(geometry: MissionGeometry, frame: str) -> GroundFollowing | None:
    """The trajectory's check of the line following the ground (SPEC section 14): the line in
    surveillance and the share of the climb and descent rates the ground may take (None on
    flat ground)."""
    if geometry.terrain.flat:
        return None
    layout = surveillance_layout(geometry.fleet_size, geometry.swath)
    lengths = np.asarray(geometry.line.footprint(layout.targets), dtype=float)
    climb, descent = geometry.ground_rates
    return GroundFollowing(
        geometry.terrain,
        line_centres(geometry.fleet_size, geometry.swath),
        lengths,
        np.asarray(geometry.line.altitude(layout.targets), dtype=float),
        0.5 * geometry.camera.length_per_altitude,
        frame,
        geometry.swath,
        climb,
        descent,
        0.5 * float(np.max(geometry.line.footprint_width(layout.targets))),
        geometry.envelope.max_agent_speed,
    )


def solve_leader(coverage: CoveragePlan, config: MissionConfig) -> LeaderTrajectory:
    """The optimiser's trajectory of a coverage plan, as the graph would solve it: over the
    waypoints as received (mission/waypoints) with the geometry published beside them, within
    the line's swing, the no-fly check and the re-spacing of fitted cells."""
    geometry, frame = fitted_geometry(config.geometry, coverage), config.formation_frame
    received = plan_from_waypoints(coverage.waypoints, coverage.headings)
    return solve_received(received, geometry, config.trajectory, frame)


def solve_received(
    received: CoveragePlan, geometry: MissionGeometry, settings: TrajectorySettings, frame: str
) -> LeaderTrajectory:
    """The trajectory optimiser's solve of received waypoints with their geometry (each lane
    headed along its own axis where cells turn the line; in photo mode no faster than the
    camera's frames allow)."""
    received = with_lane_axes(received, geometry)
    settings = within_camera_bound(settings, geometry)
    return optimise_trajectory(
        received,
        settings,
        line_swing(geometry, frame),
        clearance(geometry, frame),
        respacing(geometry, received.lane_of),
        ground_following(geometry, frame),
    )


def within_camera_bound(settings: TrajectorySettings, geometry: MissionGeometry) -> TrajectorySettings:
    """In photo mode the leader, and with it every camera of a line in surveillance, flies no
    faster than the frames allow (``MissionGeometry.camera_speed_bound``): the speed limit just
    below the bound (the dense check's tolerance ten times over, so an accepted sample is below
    it), the cruise where the optimiser's cuts sit below that. Video mode: as they are."""
    bound = geometry.camera_speed_bound
    limit = math.inf if bound is None else bound.speed * (1.0 - 10.0 * settings.check_tolerance)
    if limit >= settings.max_speed:
        return settings  # the camera does not bind
    cruise = min(settings.cruise_speed, limit * (1.0 - settings.cut_margin))
    return replace(settings, max_speed=limit, cruise_speed=cruise)


def check_envelope(geometry: MissionGeometry, settings: TrajectorySettings) -> None:
    """The agents fly the leader's motion plus the formation's: their bounds must exceed the
    leader's, or no formation change (nor a heading swing) fits."""
    env = geometry.envelope
    if env.max_agent_speed <= settings.max_speed:
        raise InvalidLimits(
            f"limits.max_agent_speed = {env.max_agent_speed:g} m/s must exceed the leader's limits.max_speed = "
            f"{settings.max_speed:g} m/s: the agents fly the leader's motion plus the formation's"
        )
    if env.max_agent_acceleration <= settings.max_acceleration:
        raise InvalidLimits(
            f"limits.max_agent_acceleration = {env.max_agent_acceleration:g} m/s^2 must exceed the leader's "
            f"limits.max_acceleration = {settings.max_acceleration:g} m/s^2"
        )


def agent_kinematics(
    poly: PiecewisePolynomial,
    offsets_x: np.ndarray,
    frame: str,
    settings: TrajectorySettings,
    swaths: np.ndarray | None = None,
    swath: float = 1.0,
    altitudes: np.ndarray | None = None,
    axis_yaw: float = 0.0,
    axes: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Largest speed and path length of every agent at across-track offsets ``offsets_x`` (in
    F) from the leader, on the dense check's samples: p_i = sigma + R(psi_f) [x_i s, 0, 0]
    with s = L(t) / L; with ``swaths`` (per segment, core/respace.py) the offsets and
    ``altitudes`` scale with it, with ``axes`` the axis psi_f turns on the holds, and the
    re-spacing's and the turn's motion count too."""
    seg, s = dense_samples(poly.durations, settings)
    tau = s * poly.durations[seg]
    v = poly.evaluate_local(seg, tau, 1)
    dt = np.diff(poly.starts[seg] + tau)
    same = seg[1:] == seg[:-1]
    t = poly.starts[seg] + tau
    scale = np.ones(len(t)) if swaths is None else blend_at(poly, swaths, t) / swath
    rate = np.zeros(len(t)) if swaths is None else blend_derivatives(poly, swaths, t)[0] / swath
    yaw, turn = line_yaw(poly, frame, axes, axis_yaw, t)
    right = np.stack([np.sin(yaw), -np.cos(yaw), np.zeros(len(t))], axis=1)  # R(psi_f) +x
    ahead = np.stack([np.cos(yaw), np.sin(yaw), np.zeros(len(t))], axis=1)  # d right / d psi_f
    speeds, lengths = [], []
    for i, x in enumerate(offsets_x):
        # p_i - sigma = x s right(psi_f): its rate is x s' right + x s psi_f' ahead.
        vel = v[:, :3] + (x * scale * turn)[:, None] * ahead + (x * rate)[:, None] * right
        if altitudes is not None:
            vel[:, 2] += altitudes[i] * rate
        speed = np.linalg.norm(vel, axis=1)
        speeds.append(float(speed.max()))
        lengths.append(float((0.5 * (speed[1:] + speed[:-1]) * dt)[same].sum()))
    return np.array(speeds), np.array(lengths)


def reference_kinematics(
    reference: LeaderReference, geometry: MissionGeometry, frame: str, settings: TrajectorySettings
) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's largest speed and path length in surveillance along a reference (the
    re-spacing of fitted cells included)."""
    x = line_centres(geometry.fleet_size, geometry.swath)
    h = np.asarray(geometry.line.altitude(surveillance_layout(geometry.fleet_size, geometry.swath).targets))
    return agent_kinematics(
        reference.polynomial,
        x,
        frame,
        settings,
        reference.segment_swaths,
        geometry.swath,
        h,
        reference.lane_axis_yaw,
        reference.segment_axes,
    )


def flight_kinematics(plan: FlightPlan, settings: TrajectorySettings) -> tuple[np.ndarray, np.ndarray]:
    """``reference_kinematics`` of a flight plan as received."""
    return reference_kinematics(plan.reference, plan.geometry, plan.formation_frame, settings)


#: Time between the instants ``check_ground`` checks the line over the ground at [s].
GROUND_CHECK_DT = 1.0
#: How far the ground may rise above a footprint's edge ray before the edge counts as hidden [m].
OCCLUSION_ROOM = 0.01


def sample_times(duration: float, dt: float) -> np.ndarray:
    """Every ``dt`` from 0, and the end: the instants the plan's surveillance is sampled at (the
    published agents' samples and the ground check share them)."""
    return np.append(np.arange(0.0, duration, dt), duration)


@dataclass(frozen=True)
class PlacedLine:
    """The line in surveillance at instants ``t``, laid by the flat law (footprint centres and
    across-track lengths, the formation yaw) and placed over the ground: the cameras' positions
    (N, k, 3) in map and their heights above the ground under them (N, k)."""

    t: np.ndarray
    centres: np.ndarray
    yaw: np.ndarray
    lengths: np.ndarray
    positions: np.ndarray
    agl: np.ndarray


def place_line(geometry: MissionGeometry, plan: FlightPlan, t: np.ndarray) -> PlacedLine:
    """``PlacedLine`` of a plan at mission times ``t`` (``mission.placement``)."""
    centres, yaw, lengths, heights = _surveillance_line(geometry, plan, t)
    a = 0.5 * geometry.camera.length_per_altitude
    positions, agl = place(geometry.terrain, centres, yaw[None, :], lengths, heights, a)
    return PlacedLine(t, centres, yaw, lengths, positions, agl)


def check_ground(geometry: MissionGeometry, reference: LeaderReference, frame: str) -> None:
    """Over terrain (SPEC section 14), the line in surveillance every GROUND_CHECK_DT of the
    plan (``check_placed``)."""
    if geometry.terrain.flat:
        return
    probe = FlightPlan("", reference, geometry, frame, 0.0, 0.0, 0.0, np.zeros(geometry.fleet_size))
    check_placed(geometry, place_line(geometry, probe, sample_times(reference.duration, GROUND_CHECK_DT)))


def check_placed(geometry: MissionGeometry, line: PlacedLine) -> None:
    """Every camera's height above the ground under it within limits.min_altitude /
    max_altitude, and both edge rays of every footprint reaching the ground at its edge (no
    rise of the ground in between, OCCLUSION_ROOM): else the footprints would not meet there.
    Raises BelowMinAltitude / AboveMaxAltitude / TerrainError (TOO_STEEP) with where."""
    if geometry.terrain.flat:
        return
    t, positions, agl = line.t, line.positions, line.agl
    a = 0.5 * geometry.camera.length_per_altitude
    env = geometry.envelope
    i, k = np.unravel_index(int(np.argmin(agl)), agl.shape)
    if env.min_altitude > 0.0 and agl[i, k] < env.min_altitude * (1.0 - 1e-9):
        raise BelowMinAltitude(
            f"over the ground, agent {i + 1} is {agl[i, k]:.2f} m above it at t = {t[k]:.1f} s "
            f"({positions[i, k, 0]:.0f}, {positions[i, k, 1]:.0f}), below limits.min_altitude = {env.min_altitude:g} m"
        )
    i, k = np.unravel_index(int(np.argmax(agl)), agl.shape)
    if env.max_altitude > 0.0 and agl[i, k] > env.max_altitude * (1.0 + 1e-9):
        raise AboveMaxAltitude(
            f"over the ground, agent {i + 1} is {agl[i, k]:.2f} m above it at t = {t[k]:.1f} s "
            f"({positions[i, k, 0]:.0f}, {positions[i, k, 1]:.0f}), above limits.max_altitude = {env.max_altitude:g} m"
        )
    breach = placed_no_fly(geometry, positions)
    if breach is not None:
        i, k, dist = breach
        raise TerrainError(
            f"over the ground, agent {i + 1}'s camera stands {dist:.2f} m from a no-fly hole at t = {t[k]:.1f} s "
            f"({positions[i, k, 0]:.0f}, {positions[i, k, 1]:.0f}), inside area.hole_margin = {geometry.hole_margin:g} m: "
            "the slope across its footprint moves it towards the higher edge; raise area.hole_margin by "
            f"{geometry.hole_margin - dist:.2f} m or more",
            TerrainProblem.NO_FLY_MARGIN,
        )
    # Moving from a footprint's edge towards its camera the edge ray rises 1/a per metre; ground
    # nowhere steeper than that cannot rise above it, and needs no check.
    reach = np.array([positions[..., 0].min(), positions[..., 1].min()]) - geometry.swath
    far = np.array([positions[..., 0].max(), positions[..., 1].max()]) + geometry.swath
    if geometry.terrain.max_slope(reach, far) < 1.0 / a:
        return
    hidden = occlusions(geometry.terrain, positions, line.centres, line.yaw[None, :], line.lengths)
    i, k = np.unravel_index(int(np.argmax(hidden)), hidden.shape)
    if hidden[i, k] > OCCLUSION_ROOM:
        raise TerrainError(
            f"the ground rises {hidden[i, k]:.2f} m into agent {i + 1}'s view of its footprint's edge at t = "
            f"{t[k]:.1f} s ({positions[i, k, 0]:.0f}, {positions[i, k, 1]:.0f}): its footprint would not meet its "
            "neighbour's there; fly higher (a longer coverage length) or lanes along the slope",
            TerrainProblem.TOO_STEEP,
        )


def placed_no_fly(geometry: MissionGeometry, positions: np.ndarray) -> tuple[int, int, float] | None:
    """(agent, instant, distance) of the camera, placed over the ground (N, k, 3), nearest to a
    no-fly hole where it is inside area.hole_margin; None when all are clear (the flat law keeps
    the footprints' centres clear, the placement's shift across track can take the camera in)."""
    holes = no_fly_union(geometry.holes)
    if holes is None:
        return None
    dist = shapely.distance(holes, shapely.points(positions[..., :2].reshape(-1, 2))).reshape(positions.shape[:-1])
    i, k = np.unravel_index(int(np.argmin(dist)), dist.shape)
    if dist[i, k] >= geometry.hole_margin * (1.0 - 1e-9):
        return None
    return int(i), int(k), float(dist[i, k])


def build_flight_plan(
    trajectory: LeaderTrajectory,
    geometry: MissionGeometry,
    settings: TrajectorySettings,
    frame: str,
    check: bool = True,
) -> tuple[FlightPlan, np.ndarray]:
    """The plan as published, and every agent's surveillance path length; over terrain checked
    (``check_ground``) unless the caller checks the line it places itself (``plan_mission``)."""
    reference = LeaderReference(
        trajectory.polynomial,
        trajectory.segment_lanes,
        trajectory.lane_axis_yaw,
        trajectory.segment_swaths,
        trajectory.segment_axes,
    )
    speeds, lengths = reference_kinematics(reference, geometry, frame, settings)
    if check:
        check_ground(geometry, reference, frame)
    plan_id = plan_digest(
        reference, geometry, frame, settings.max_speed, settings.max_acceleration, settings.cruise_speed, speeds
    )
    plan = FlightPlan(
        plan_id,
        reference,
        geometry,
        frame,
        settings.max_speed,
        settings.max_acceleration,
        settings.cruise_speed,
        speeds,
    )
    return plan, lengths


def surveillance_tracks(geometry: MissionGeometry, plan: FlightPlan, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's camera centre in surveillance at mission times ``t``: positions (N, k, 3)
    in map (over the terrain) and the formation yaw (k,) (``surveillance_placement``)."""
    positions, yaw, _ = surveillance_placement(geometry, plan, t)
    return positions, yaw


def surveillance_centres(geometry: MissionGeometry, plan: FlightPlan, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's footprint centre on the ground in surveillance (N, k, 2) at mission times
    ``t`` (the flat law's camera centres) and its across-track length (N, k)."""
    centres, _, lengths, _ = _surveillance_line(geometry, plan, t)
    return centres, lengths


def _surveillance_line(
    geometry: MissionGeometry, plan: FlightPlan, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The line in surveillance (formation settled at L / N each) at mission times ``t``, as the
    flat law lays it: the footprint centres (N, k, 2), the formation yaw (k,), the footprints'
    across-track lengths and the flat heights (N, k each), scaled where a fitted cell narrows
    the line."""
    ref = plan.reference
    sigma = ref.polynomial.evaluate(t)
    yaw = np.asarray(formation_yaw(ref, t, plan.formation_frame), dtype=float)
    layout = surveillance_layout(geometry.fleet_size, geometry.swath)
    x = line_centres(geometry.fleet_size, geometry.swath)
    lengths = np.asarray(geometry.line.footprint(layout.targets), dtype=float)
    heights = np.asarray(geometry.line.altitude(layout.targets), dtype=float)
    scale = np.asarray(ref.swath_scale(t, geometry.swath), dtype=float)  # 1 but in fitted cells
    centres = np.empty((geometry.fleet_size, len(t), 2))
    for i in range(geometry.fleet_size):
        offset = np.zeros((len(t), 3))
        offset[:, 0] = x[i] * scale
        centres[i] = sigma[:, :2] + rotate(yaw, offset)[:, :2]
    return centres, yaw, lengths[:, None] * scale, heights[:, None] * scale  # the heights as ever, to the bit


def surveillance_placement(
    geometry: MissionGeometry, plan: FlightPlan, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every agent's camera centre in surveillance (formation settled at L / N each) at mission
    times ``t``: positions (N, k, 3) in map, placed over the terrain (``mission.placement``),
    the formation yaw (k,) and the heights above the ground under the cameras (N, k)."""
    line = place_line(geometry, plan, t)
    return line.positions, line.yaw, line.agl


def surveillance_flights(
    geometry: MissionGeometry, plan: FlightPlan, lengths_flown: np.ndarray, line: PlacedLine
) -> tuple[AgentFlight, ...]:
    """Every agent's camera-centre track in surveillance, sampled at the placed line's instants."""
    t, tracks, yaw, agl = line.t, line.positions, line.yaw, line.agl
    lengths = surveillance_layout(geometry.fleet_size, geometry.swath).targets
    flights = []
    for i in range(geometry.fleet_size):
        samples = np.column_stack([t, tracks[i], yaw])
        flights.append(
            AgentFlight(
                i + 1,
                float(geometry.line.footprint(lengths[i])),
                float(geometry.line.footprint_width(lengths[i])),
                float(agl[i, 0]),
                float(geometry.line.gsd(lengths[i])),
                float(plan.agent_max_speeds[i]),
                float(lengths_flown[i]),
                samples,
                agl[i],
            )
        )
    return tuple(flights)


def plan_mission(config: MissionConfig, sample_dt: float = 1.0, coverage: CoveragePlan | None = None) -> MissionPlan:
    """Coverage path (the area's boustrophedon, or ``coverage`` given, e.g. a re-fly's),
    leader trajectory, flight plan and the formation's surveillance flight."""
    start = time.perf_counter()
    geometry = config.geometry
    check_envelope(geometry, config.trajectory)
    area = None
    if coverage is None:
        area = plan_area(config, lambda cov: solve_leader(cov, config))
        coverage = area.coverage
    # The optimiser flies the waypoints as the graph receives them (mission/waypoints): the same
    # rebuilt plan gives the same trajectory, to the bit, and so the same plan id (best has
    # solved it already, the same way).
    trajectory = area.trajectory if area is not None and area.trajectory is not None else solve_leader(coverage, config)
    geometry = fitted_geometry(geometry, coverage)
    # At the ground check's own instants the published line is the one checked: placed once.
    shared = sample_dt == GROUND_CHECK_DT
    flight, lengths = build_flight_plan(trajectory, geometry, config.trajectory, config.formation_frame, not shared)
    line = place_line(geometry, flight, sample_times(flight.reference.duration, sample_dt))
    if shared:
        check_placed(geometry, line)
    agents = surveillance_flights(geometry, flight, lengths, line)
    return MissionPlan(config, coverage, trajectory, flight, agents, time.perf_counter() - start, area)
