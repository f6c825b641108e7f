"""The formation law: every agent's reference at node time t from the plan and the last
snapshot of mission/state (SPEC sections 4, 8).

    joining:  the join path at join time u = clock(t)
    holding:  the held positions (READY with a new plan, while the fleet is elsewhere)
    inactive: an agent out of the line (lost, SPEC section 9) holds at its lost position, its
              coverage length on its way to 0 so its neighbours' footprints meet over its gap
    else:     sigma(tau), tau = clock(t), with the layout transition's lengths l(tau) and
              eqs. 10-13: p_0 = sigma + R(psi_f) p_shift, p_i = p_{i-1} + R(psi_f) delta_{i-1,i}

This is a pure function: the distance computer evaluates it every tick, the supervisor to know
where the fleet holds, the tests to check what the nodes publish. The paper's first-order
transition (``TransitionMode.PAPER``) integrates instead and lives in ``formation.step``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
import shapely

from ..coverage.route import Router
from ..formation import law as formation
from ..formation.progress import LeaderReference, formation_yaw
from ..formation.terrain import on_terrain
from ..mission.geometry import MissionGeometry, digest
from ..mission.holes import holes_to_flat, no_fly_union, no_fly_zone
from ..mission.placement import place
from ..trajectory.respace import blend_at, blend_derivatives
from .clock import Derivatives
from .snapshot import Mode, Phase, Snapshot

JOIN_CLEARANCE = 1.0  # [m] a join's level path keeps at least half of it beyond the margin


@dataclass(frozen=True)
class FlightPlan:
    """A plan as every node receives it (formation_msgs/PolynomialTrajectory): the leader
    reference in mission time, the geometry it was made for and the limits it was solved for."""

    plan_id: str
    reference: LeaderReference
    geometry: MissionGeometry
    formation_frame: str
    speed_limit: float
    acceleration_limit: float
    cruise_speed: float
    agent_max_speeds: np.ndarray  # v_i of the continuity bound [m/s]

    @property
    def duration(self) -> float:
        return self.reference.duration

    def leader_derivatives(self) -> Derivatives:
        """tau -> (sigma', sigma'') on x, y, z: what a ramp of the mission clock must respect;
        where the line re-spaces or turns (core/respace.py), of its end camera, which moves
        across track, round the leader and in altitude while the leader holds still."""
        poly, ref, geo = self.reference.polynomial, self.reference, self.geometry
        if ref.segment_swaths is None and ref.segment_axes is None:
            return lambda tau: (poly.evaluate(tau, 1)[:, :3], poly.evaluate(tau, 2)[:, :3])
        n = geo.fleet_size
        end = 0.5 * (n - 1) / n  # the end camera's offset per metre of L
        swaths = ref.segment_swaths if ref.segment_swaths is not None else np.full(len(poly.durations), geo.swath)
        axes = ref.segment_axes if self.formation_frame != "heading" else None

        def derivatives(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            v, a = poly.evaluate(tau, 1)[:, :3], poly.evaluate(tau, 2)[:, :3]
            length = np.asarray(blend_at(poly, swaths, tau), dtype=float)
            dl, ddl = blend_derivatives(poly, swaths, tau)
            yaw = np.broadcast_to(np.asarray(formation_yaw(ref, tau, self.formation_frame), dtype=float), dl.shape)
            # The turn on the holds (the heading frame's swing is the leader's own, not counted here).
            w, dw = blend_derivatives(poly, axes, tau) if axes is not None else (np.zeros_like(dl), np.zeros_like(dl))
            # The end camera at rho e(psi) from the leader, e = (sin, -cos), e' = t = (cos, sin):
            # rho' e + rho psi' t, and rho'' e + (2 rho' psi' + rho psi'') t - rho psi'^2 e.
            rho, drho, ddrho = end * length, end * dl, end * ddl
            e = np.stack([np.sin(yaw), -np.cos(yaw), np.zeros_like(yaw)], -1)
            t = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], -1)
            up = np.zeros_like(e)
            up[:, 2] = geo.line.altitude(1.0 / n)
            v = v + (drho[:, None] * e + (rho * w)[:, None] * t) + dl[:, None] * up
            a = a + (ddrho - rho * w * w)[:, None] * e + (2.0 * drho * w + rho * dw)[:, None] * t + ddl[:, None] * up
            return v, a

        return derivatives


def plan_digest(
    reference: LeaderReference,
    geometry: MissionGeometry,
    formation_frame: str,
    speed_limit: float,
    acceleration_limit: float,
    cruise_speed: float,
    agent_max_speeds: np.ndarray,
) -> str:
    """The content hash that names a plan: same inputs, same id, on any machine."""
    poly = reference.polynomial
    cam, env, photo = geometry.camera, geometry.envelope, geometry.photo
    o = geometry.origin
    origin = np.array([o.latitude, o.longitude, o.altitude]) if o is not None else np.zeros(0)
    return digest(
        poly.durations,
        poly.coefficients,
        np.asarray(reference.segment_lanes, dtype=float),
        reference.lane_axis_yaw,
        geometry.polygon,
        np.array(
            [
                geometry.fleet_size,
                geometry.swath,
                *(getattr(cam, f.name) for f in fields(cam)),  # every field: one added is named too
                *(getattr(env, f.name) for f in fields(env)),
                speed_limit,
                acceleration_limit,
                cruise_speed,
                # s only when set, the frames' settings only in photo mode: a plan of the paper's
                # camera keeps the id it always had
                *([geometry.side_overlap] if geometry.side_overlap else []),
                *([1.0, *(getattr(photo, f.name) for f in fields(photo))] if photo is not None else []),
            ]
        ),
        np.asarray(agent_max_speeds, dtype=float),
        formation_frame,
        origin,
        *_holes_digest(geometry),
        *(() if reference.segment_swaths is None else (np.asarray(reference.segment_swaths),)),
        *(() if reference.segment_axes is None else ("axes", np.asarray(reference.segment_axes))),
        *(() if geometry.terrain.flat else ("terrain", geometry.terrain.digest)),
    )


def _holes_digest(geometry: MissionGeometry) -> tuple:
    """The holes' part of the plan id (nothing without holes: ids of hole-free plans unchanged)."""
    if not geometry.holes:
        return ()
    flat, counts, kinds = holes_to_flat(geometry.holes)
    out = (np.asarray(flat), np.asarray(counts, dtype=float), ",".join(kinds), geometry.hole_margin)
    if geometry.lane_swaths:
        out += (np.asarray(geometry.lane_swaths), np.asarray(geometry.respace, dtype=float))
    if geometry.lane_axes:
        out += ("lane axes", np.asarray(geometry.lane_axes), np.asarray(geometry.respace, dtype=float))
    return out


@dataclass(frozen=True)
class Formation:
    """Everything the distance computer publishes for one instant."""

    offsets: formation.Offsets
    leader_velocity: np.ndarray  # d/dt of the leader reference as flown (3,)
    mode: Mode
    phase: Phase
    mission_time: float
    time_rate: float
    active: np.ndarray | None = None  # (N,) agents sharing the swath; None: all


def line_scale(plan: FlightPlan, tau: float) -> tuple[float, float]:
    """(L(tau) / L, L(tau)): how a layout in the plan's swath L is scaled at tau (1 but where a
    fitted cell's narrower line flies, core/respace.py)."""
    scale = float(plan.reference.swath_scale(tau, plan.geometry.swath))
    return scale, plan.geometry.swath * scale


def formation_offsets(
    plan: FlightPlan, tau: float, lengths: np.ndarray, assigned: np.ndarray, side: int
) -> formation.Offsets:
    """Offsets of the layout ``lengths`` with the leader reference at mission time tau.

    Layouts are in the plan's swath L; where a fitted cell is flown by a narrower line
    (core/respace.py) every length is scaled by L(tau) / L, which is 1 elsewhere."""
    geo = plan.geometry
    ref = plan.reference
    scale, swath = line_scale(plan, tau)
    lengths = np.asarray(lengths, dtype=float) * scale
    sigma = ref.polynomial.evaluate(tau)[:3]
    yaw = float(formation_yaw(ref, tau, plan.formation_frame))
    leader = formation.desired_leader(sigma, lengths, swath, side, yaw)
    state = formation.FormationState(tau, leader, lengths)
    layout = formation.Layout(lengths, np.asarray(assigned, dtype=bool), side)
    return on_terrain(formation.offsets(state, layout, geo.line, yaw, swath), geo.terrain, geo.line)


def surveillance_slots(plan: FlightPlan, tau: float, active: np.ndarray | None = None) -> np.ndarray:
    """Camera centres (N, 3) of the surveillance layout (of the ``active`` agents) at tau."""
    geo = plan.geometry
    layout = formation.surveillance_layout(geo.fleet_size, geo.swath, 0, active)
    return formation_offsets(plan, tau, layout.targets, layout.assigned, 0).positions


def formation_at(plan: FlightPlan, snap: Snapshot, t: float) -> Formation:
    """The formation at node time t (smooth transitions; see the module docstring)."""
    geo = plan.geometry
    tau = snap.mission_time(t)
    rate = snap.time_rate(t)
    transition = snap.transition
    if transition is not None:
        lengths = transition.lengths(tau)
        assigned = transition.assigned_at(tau)
        side = transition.side
    else:
        layout = formation.surveillance_layout(geo.fleet_size, geo.swath)
        lengths, assigned, side = layout.targets, layout.assigned, 0
    off = formation_offsets(plan, tau, lengths, assigned, side)
    velocity = plan.reference.polynomial.evaluate(tau, 1)[:3] * rate
    if snap.join is not None:
        off = _with_positions(off, snap.join.positions(float(snap.clock.tau(t))))
        velocity = np.zeros(3)
    elif snap.hold is not None:
        off = _with_positions(off, snap.hold)
        velocity = np.zeros(3)
    return with_fleet(Formation(off, velocity, snap.mode, snap.phase, tau, rate), snap)


def with_fleet(f: Formation, snap: Snapshot) -> Formation:
    """An inactive agent (SPEC section 9) holds at its lost position, whatever the law says."""
    fleet = snap.fleet
    if fleet is None or fleet.all_active:
        return f
    held = f.offsets.positions.copy()
    held[~fleet.active] = fleet.lost_hold[~fleet.active]
    return replace(f, offsets=_with_positions(f.offsets, held), active=fleet.active.copy())


def slew_held(f: Formation, previous: np.ndarray | None, speeds: np.ndarray, dt: float) -> Formation:
    """An inactive agent's setpoint on its way to its lost position (``with_fleet``) at no more
    than its v_i, from ``previous`` (the agents' setpoints sent ``dt`` seconds before): SPEC
    section 8's continuity bound kept where a loss arrives late. The supervisor fixes the hold
    where the law had the agent at its tick; the stream went on with the law until that state
    arrived, so a hold taken at once would step back by v_i times the delivery's latency (1.3 m,
    0.13 s late at 10 m/s, on a loaded machine). Active agents, and everything with no previous
    setpoints of the same shape, are as given."""
    if f.active is None or previous is None:
        return f
    positions = f.offsets.positions
    idle = ~np.asarray(f.active, dtype=bool)
    if previous.shape != positions.shape or not idle.any() or not np.isfinite(previous[idle]).all():
        return f
    step = positions[idle] - previous[idle]
    length = np.linalg.norm(step, axis=1)
    reach = np.asarray(speeds, dtype=float)[idle] * max(dt, 0.0)
    far = length > reach
    if not far.any():
        return f
    slewed = positions.copy()
    rows = np.flatnonzero(idle)[far]
    slewed[rows] = previous[rows] + step[far] * (reach[far] / length[far])[:, None]
    return replace(f, offsets=_with_positions(f.offsets, slewed))


def _with_positions(off: formation.Offsets, positions: np.ndarray) -> formation.Offsets:
    """The offsets of the slots, with the camera centres where the agents actually are sent
    (join or hold): the chain offsets then describe the layout to be flown."""
    return replace(off, positions=np.asarray(positions, dtype=float).copy())


def no_fly_breach(
    plan: FlightPlan,
    start: np.ndarray,
    target: np.ndarray,
    assigned: np.ndarray,
    side: int,
    t0: float,
    t1: float,
    dt: float = 0.5,
) -> tuple[float, int, float] | None:
    """The first (tau, agent, distance) in [t0, t1] at which a layout between ``start`` and
    ``target`` lengths (either end, or a quarter, half, three quarters of the way: where a
    tiling transition passes) brings a camera centre within the plan's margin of a no-fly
    hole (SPEC section 11); None when clear or without no-fly holes. Over terrain the cameras
    are placed over the ground first (SPEC section 14: the slope across a footprint moves its
    camera towards the higher edge)."""
    geo = plan.geometry
    holes = no_fly_union(geo.holes)
    if holes is None or t1 < t0:
        return None
    taus = np.append(np.arange(t0, t1, dt), t1)
    for lam in (1.0, 0.5, 0.0, 0.25, 0.75):
        lengths = (1.0 - lam) * np.asarray(start, float) + lam * np.asarray(target, float)
        pos = camera_centres_xy(plan, taus, lengths, side)  # (k, N, 2), every instant at once
        if not geo.terrain.flat:
            pos = _placed(plan, taus, lengths, pos)[0][..., :2]
        near = shapely.dwithin(holes, shapely.points(pos.reshape(-1, 2)), geo.hole_margin * (1.0 - 1e-9))
        if near.any():
            k, i = divmod(int(np.flatnonzero(near)[0]), pos.shape[1])  # the first instant, then agent
            return float(taus[k]), i + 1, float(shapely.distance(holes, shapely.Point(pos[k, i])))
    return None


@dataclass(frozen=True)
class GroundBreach:
    """Where a layout change over terrain first takes a UAV's height above the ground out of
    limits.min_altitude / max_altitude (SPEC section 14): the mission time, the agent (1-based),
    its height above the ground there [m] and the bound it breaks."""

    tau: float
    agent: int
    height: float
    below: bool


def ground_breach(
    plan: FlightPlan,
    start: np.ndarray,
    target: np.ndarray,
    active: np.ndarray,
    side: int,
    t0: float,
    t1: float,
    dt: float = 0.5,
) -> GroundBreach | None:
    """The first instant in [t0, t1] at which a layout between ``start`` and ``target`` lengths
    (either end, or a quarter, half, three quarters of the way, as ``no_fly_breach``) puts an
    active camera, placed over the ground as the distance computer places it
    (``mission.placement``), below limits.min_altitude or above limits.max_altitude above the
    ground under it; None on flat ground (the flat law's heights are checked by the envelope)."""
    geo = plan.geometry
    env = geo.envelope
    if geo.terrain.flat or t1 < t0 or (env.min_altitude <= 0.0 and env.max_altitude <= 0.0):
        return None
    taus = np.append(np.arange(t0, t1, dt), t1)
    active = np.asarray(active, dtype=bool)
    for lam in (1.0, 0.5, 0.0, 0.25, 0.75):
        lengths = (1.0 - lam) * np.asarray(start, float) + lam * np.asarray(target, float)
        _, agl = _placed(plan, taus, lengths, camera_centres_xy(plan, taus, lengths, side))
        low = active & (env.min_altitude > 0.0) & (agl < env.min_altitude * (1.0 - 1e-9))
        high = active & (env.max_altitude > 0.0) & (agl > env.max_altitude * (1.0 + 1e-9))
        bad = low | high
        if bad.any():
            k, i = divmod(int(np.flatnonzero(bad)[0]), bad.shape[1])  # the first instant, then agent
            return GroundBreach(float(taus[k]), i + 1, float(agl[k, i]), bool(low[k, i]))
    return None


def _placed(
    plan: FlightPlan, taus: np.ndarray, lengths: np.ndarray, centres: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cameras (k, N, 3) of the layout ``lengths`` (the UAVs' shares of the line) with
    footprint centres ``centres`` (k, N, 2) at ``taus``, placed over the ground as the distance computer places them
    (``mission.placement``), and their heights above the ground under them (k, N)."""
    geo = plan.geometry
    ref = plan.reference
    scale = np.asarray(ref.swath_scale(taus, geo.swath), dtype=float).reshape(-1, 1)
    yaw = np.asarray(formation_yaw(ref, taus, plan.formation_frame), dtype=float).reshape(-1, 1)
    heights = np.asarray(geo.line.altitude(lengths), dtype=float)
    footprints = np.asarray(geo.line.footprint(lengths), dtype=float)  # the shares' footprints (overlap s)
    a = 0.5 * geo.camera.length_per_altitude
    return place(geo.terrain, centres, yaw, footprints * scale, heights * scale, a)


def camera_centres_xy(plan: FlightPlan, taus: np.ndarray, lengths: np.ndarray, side: int) -> np.ndarray:
    """The camera centres (k, N, 2) of the layout ``lengths`` at the mission times ``taus``, in
    one vectorised evaluation: the horizontal positions of ``formation_offsets`` are the
    reference plus, across track, each camera's offset in F, which is linear in the lengths
    (and so scales with a fitted cell's narrower line)."""
    ref = plan.reference
    taus = np.asarray(taus, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    swath = plan.geometry.swath
    chain = np.empty(len(lengths))
    chain[0] = -(float(lengths.sum()) - lengths[0]) / 2.0
    chain[1:] = (lengths[:-1] + lengths[1:]) / 2.0
    x = formation.shift(lengths, swath, side) + np.cumsum(chain)  # (N,) at scale 1
    scale = np.asarray(ref.swath_scale(taus, swath), dtype=float).reshape(-1)
    yaw = np.asarray(formation_yaw(ref, taus, plan.formation_frame), dtype=float).reshape(-1)
    sigma = np.asarray(ref.polynomial.evaluate(taus), dtype=float).reshape(len(taus), -1)[:, :2]
    across = np.stack([np.sin(yaw), -np.cos(yaw)], axis=-1)  # (k, 2): F's +x in the map
    return sigma[:, None, :] + (scale[:, None] * x[None, :])[:, :, None] * across[:, None, :]


def join_breaches(geometry: MissionGeometry, paths: np.ndarray) -> list[tuple[int, float]]:
    """(agent, distance) of every join whose level path ``paths`` (N, k, 2; from above its
    start to above its slot) passes within the margin of a no-fly hole (SPEC section 11)."""
    holes = no_fly_union(geometry.holes)
    if holes is None:
        return []
    legs = shapely.linestrings(np.asarray(paths, dtype=float))
    dist = shapely.distance(holes, legs)
    return [(int(i) + 1, float(dist[i])) for i in np.flatnonzero(dist < geometry.hole_margin * (1.0 - 1e-9))]


def join_router(geometry: MissionGeometry) -> Router | None:
    """The router of the joins' level paths: round the no-fly holes grown by their margin
    (None without no-fly holes)."""
    zone = no_fly_zone(geometry.holes, geometry.hole_margin)
    return None if zone.is_empty else Router(zone, JOIN_CLEARANCE)
