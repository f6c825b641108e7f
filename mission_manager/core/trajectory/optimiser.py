"""Minimum-jerk, time-parametrised leader trajectory under speed and acceleration limits
(SPEC section 3, paper IV.C): the top-level optimiser over the stages ``timing`` (time
allocation, knot selection), ``knots`` (the knot-state problem), ``qp`` (banded / dual QP) and
``feasibility`` (the dense check).

Formulation. The trajectory is a piecewise polynomial of odd degree 2r + 1 written through
its knot states (position and derivatives 1..r, Hermite form, see ``hermite``): C^r by
construction, positions pinned to the waypoints, start and end at rest (derivatives 1..r
zero). The unknowns are the free knot derivatives; the jerk cost sum_j int ||x'''||^2 is a
banded quadratic in them, so the unconstrained optimum is one banded Cholesky solve.

Limits. ||v(t)|| <= v_max and ||a(t)|| <= a_max are imposed as cutting planes: wherever a dense
check (>= ``samples_per_segment`` samples per segment) finds a violation, the linear cut
n . v(t) <= (1 - margin) v_max with n = v(t)/||v(t)|| is added at that instant, and the sparse
QP is solved again with Clarabel (through qpsolvers). Cuts are inner constraints of the norm
ball's supporting half-planes, so the loop ends exactly when the dense check holds on the
norms. If the QP turns infeasible or the cuts do not settle, the offending segments are
stretched in time and the loop restarts (bounded rounds, reported).

Collinear merge (optional, default on). The interior of a straight lane needs no knot at each
waypoint: the lane's middle becomes one segment whose cross-track derivatives are zero at both
ends, so it is exactly straight and passes through every dropped waypoint. The turns keep
``keep_segments`` waypoint segments at each lane end, where the optimiser has its freedom.
The problem then scales with the number of lanes, not waypoints.

Line swing. In the paper's ``heading`` formation frame the line rotates with the leader's
heading, so the outer agents sweep round the leader in every U-turn. Given a ``LineSwing``, the
optimiser checks the line's two ends against the agents' speed and acceleration bound and
stretches the turns that break it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from ...errors import TrajectoryInfeasible
from ..coverage.lanes import CoveragePlan
from .allocation import allocate
from .feasibility import dense_check, dense_samples, worst_per_segment
from .ground import (
    GroundFollowing,
    GroundSlowdown,
    climb_excess,
    ground_caps,
    ground_slowdowns,
    segment_slopes,
    steep_segments,
)
from .knots import KnotProblem
from .polynomial import PiecewisePolynomial
from .qp import BandedQP
from .respace import Respacing, blend_at, insert_holds, line_yaw, segment_values
from .settings import TrajectorySettings

__all__ = ["Clearance", "LeaderTrajectory", "LineSwing", "TrajectorySettings", "optimise_trajectory"]

MAX_CLEARANCE_ROUNDS = 8


@dataclass(frozen=True)
class LineSwing:
    """The formation line that rotates with the heading: its half width (L / 2 plus the widest
    inspection overhang) and the agents' speed and acceleration bounds."""

    half_width: float
    max_speed: float
    max_acceleration: float


@dataclass(frozen=True)
class LeaderTrajectory:
    """The virtual leader's reference sigma(t) = [x, y, z, psi](t) and how it was obtained."""

    polynomial: PiecewisePolynomial  # axes x, y, z, psi (map frame)
    segment_lanes: np.ndarray  # (m,) lane each segment is on or leads to
    waypoint_times: np.ndarray  # (M,) time the leader passes each waypoint [s]
    lane_axis_yaw: float  # map-frame angle of the sweep direction [rad]
    max_speed: float  # dense check maxima [m/s], [m/s^2]
    max_acceleration: float
    length: float  # length of the path the reference flies (dense) [m]
    jerk_cost: float  # sum_j int ||x'''||^2 dt over the plane [m^2/s^5]
    stretch_rounds: int
    cut_rounds: int
    cuts: int
    timings: dict[str, float] = field(default_factory=dict)
    segment_swaths: np.ndarray | None = None  # L at the end of each segment (core/respace.py); None: uniform
    segment_axes: np.ndarray | None = None  # the line's axis at the end of each segment [rad]; None: lane_axis_yaw
    ground_slowdowns: tuple[GroundSlowdown, ...] = ()  # where steep ground slows the leader (SPEC section 14)

    @property
    def duration(self) -> float:
        return self.polynomial.duration

    def sample(self, t: np.ndarray | float) -> dict[str, np.ndarray]:
        """Position (k, 3), velocity (k, 3), acceleration (k, 3), jerk (k, 3) and yaw (k,)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        pose = self.polynomial.evaluate(t, 0)
        out = {"position": pose[:, :3], "yaw": pose[:, 3]}
        for q, name in enumerate(("velocity", "acceleration", "jerk"), start=1):
            out[name] = self.polynomial.evaluate(t, q)[:, :3]
        return out


def _solve_with_cuts(
    problem: KnotProblem, settings: TrajectorySettings, tol: float, clock: dict[str, float]
) -> tuple[np.ndarray | None, np.ndarray, int, int]:
    """Cutting-plane loop; returns (z or None, offending segments, rounds, cuts). The time spent
    in its dense checks is added to ``clock["loop_checks"]``."""
    import scipy.sparse as sp  # here: a fifth of a second of start-up, for the nodes that solve

    qp = BandedQP(problem)
    z0 = z = qp.solve_unconstrained()
    g_blocks: list[sp.csr_matrix] = []
    h_blocks: list[np.ndarray] = []
    cut_segments: list[np.ndarray] = []
    offending = np.zeros(0, dtype=int)
    n_cuts = 0
    # A speed cut below the cruise speed would make straight runs infeasible: keep the margin
    # within half the gap between cruise and the limit.
    gap = 0.5 * (settings.max_speed - settings.cruise_speed) / settings.max_speed
    v_bound = settings.max_speed * (1.0 - min(settings.cut_margin, gap))
    a_bound = settings.max_acceleration * (1.0 - settings.cut_margin)
    for rounds in range(settings.max_cut_rounds + 1):
        t_check = time.perf_counter()
        poly = PiecewisePolynomial(problem.durations, problem.coefficients(problem.states(z)))
        seg, s, vel, acc = dense_check(poly, settings)
        clock["loop_checks"] = clock.get("loop_checks", 0.0) + time.perf_counter() - t_check
        speed = np.linalg.norm(vel, axis=1)
        accel = np.linalg.norm(acc, axis=1)
        iv = worst_per_segment(seg, speed - settings.max_speed * (1.0 + tol))
        ia = worst_per_segment(seg, accel - settings.max_acceleration * (1.0 + tol))
        if iv.size == 0 and ia.size == 0:
            return z, offending, rounds, n_cuts
        offending = np.union1d(seg[iv], seg[ia])
        if rounds == settings.max_cut_rounds:
            break
        c_seg = np.concatenate([seg[iv], seg[ia]])
        c_s = np.concatenate([s[iv], s[ia]])
        c_q = np.concatenate([np.ones(iv.size, int), np.full(ia.size, 2)])
        vec = np.concatenate([vel[iv], acc[ia]])
        normal = vec / np.linalg.norm(vec, axis=1)[:, None]
        bound = np.concatenate([np.full(iv.size, v_bound), np.full(ia.size, a_bound)])
        g, h = problem.cut_matrix(c_seg, c_s, c_q, normal, bound)
        g_blocks.append(g)
        h_blocks.append(h)
        cut_segments.append(c_seg)
        n_cuts += len(h)
        g_all, h_all = sp.vstack(g_blocks).tocsr(), np.concatenate(h_blocks)
        z = qp.solve_with_cuts(g_all, h_all, z0)
        if z is None:
            # The cuts cannot hold together: the segments that need time are those of the
            # infeasibility's core, not necessarily where the last check found violations.
            return None, np.unique(np.concatenate(cut_segments)[qp.conflict(g_all, h_all)]), rounds + 1, n_cuts
    return None, offending, settings.max_cut_rounds, n_cuts


def _headings(plan: CoveragePlan, knots: np.ndarray) -> np.ndarray:
    """Knot headings: the lane direction, unwrapped so each lane change turns by +-pi towards
    the next lane (left if the next lane lies to the left of the direction of travel)."""
    psi = plan.headings[knots]
    xy = plan.waypoints[knots]
    out = np.empty_like(psi)
    out[0] = psi[0]
    step = np.diff(psi)
    step = (step + math.pi) % (2.0 * math.pi) - math.pi
    travel = np.stack([np.cos(psi[:-1]), np.sin(psi[:-1])], axis=1)
    move = np.diff(xy, axis=0)
    left = travel[:, 0] * move[:, 1] - travel[:, 1] * move[:, 0] > 0.0
    reversal = np.abs(np.abs(step) - math.pi) < 1e-6
    step = np.where(reversal, np.where(left, math.pi, -math.pi), step)
    out[1:] = psi[0] + np.cumsum(step)
    return out


def _assemble(
    problem: KnotProblem, states: np.ndarray, plan: CoveragePlan, knots: np.ndarray, altitude: float
) -> PiecewisePolynomial:
    """The map-frame polynomial [x, y, z, psi] of solved knot states."""
    plane = problem.coefficients(states)  # (m, n, 2) along / across
    # Heading: the lane direction at every knot with zero derivatives, same Hermite form.
    psi_states = np.zeros((len(knots), 1, problem.r + 1))
    psi_states[:, 0, 0] = _headings(plan, knots)
    psi_coeffs = problem.coefficients(psi_states)[:, :, 0]
    coeffs = np.zeros((len(problem.durations), problem.n_local, 4))
    frame = plan.frame
    for axis in range(2):
        coeffs[:, :, axis] = plane[:, :, 0] * frame.along[axis] + plane[:, :, 1] * frame.across[axis]
        coeffs[:, 0, axis] += frame.origin[axis]
    coeffs[:, 0, 2] = altitude
    coeffs[:, :, 3] = psi_coeffs
    return PiecewisePolynomial(problem.durations, coeffs)


def swing_excess(poly: PiecewisePolynomial, swing: LineSwing, settings: TrajectorySettings) -> np.ndarray:
    """Segments where an end of the line rotating with the heading breaks the agents' speed or
    acceleration bound (dense check)."""
    seg, s = dense_samples(poly.durations, settings)
    tau = s * poly.durations[seg]
    v, a = poly.evaluate_derivatives(seg, tau, (1, 2))
    psi = poly.evaluate_local(seg, tau, 0)[:, 3]
    w, dw = v[:, 3], a[:, 3]
    bad = np.zeros(len(seg), dtype=bool)
    for x in (-swing.half_width, swing.half_width):
        # p = sigma + x (sin psi, -cos psi): p' = sigma' + x w (cos, sin), p'' adds x (dw (cos, sin) + w^2 (-sin, cos)).
        c, sn = np.cos(psi), np.sin(psi)
        vel = v[:, :2] + x * w[:, None] * np.stack([c, sn], axis=1)
        acc = a[:, :2] + x * (dw[:, None] * np.stack([c, sn], axis=1) + (w * w)[:, None] * np.stack([-sn, c], axis=1))
        bad |= np.linalg.norm(vel, axis=1) > swing.max_speed * (1 + 1e-9)
        bad |= np.linalg.norm(acc, axis=1) > swing.max_acceleration * (1 + 1e-9)
    return np.unique(seg[bad])


@dataclass(frozen=True)
class Clearance:
    """The no-fly holes the line must keep clear of (SPEC section 11): the holes (shapely, map
    frame), the margin, the camera centres' offsets across the formation frame and the frame."""

    zone: object  # shapely geometry of the no-fly holes
    margin: float
    offsets_x: np.ndarray  # (N,) camera centres in F in surveillance [m]
    frame: str  # formation frame: lane_axis or heading
    swath: float = 0.0  # the L offsets_x are for (scaled where the line re-spaces) [m]


def clearance_breaches(
    poly: PiecewisePolynomial,
    lane_axis_yaw: float,
    clearance: Clearance,
    settings: TrajectorySettings,
    swaths: np.ndarray | None = None,
    axes: np.ndarray | None = None,
) -> np.ndarray:
    """Segments on which some camera centre comes within the margin of a no-fly hole (dense);
    with ``swaths`` / ``axes`` (per segment, core/respace.py) the line at each sample is scaled
    to L(t) and turned to psi_f(t)."""
    seg, s = dense_samples(poly.durations, settings)
    t = poly.starts[seg] + s * poly.durations[seg]
    pose = poly.evaluate_local(seg, s * poly.durations[seg], 0)
    yaw, _ = line_yaw(poly, clearance.frame, axes, lane_axis_yaw, t)
    right = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
    scale = np.ones(len(seg))
    if swaths is not None:
        scale = blend_at(poly, swaths, t) / clearance.swath
    bad = np.zeros(len(seg), dtype=bool)
    for x in clearance.offsets_x:
        pts = pose[:, :2] + (x * scale)[:, None] * right
        bad |= shapely.dwithin(clearance.zone, shapely.points(pts), clearance.margin * (1.0 - 1e-9))
    return np.unique(seg[bad])


def optimise_trajectory(
    plan: CoveragePlan,
    settings: TrajectorySettings,
    swing: LineSwing | None = None,
    clearance: Clearance | None = None,
    respacing: Respacing | None = None,
    ground: GroundFollowing | None = None,
) -> LeaderTrajectory:
    """Constrained minimum-jerk leader trajectory through every waypoint of ``plan``; with a
    ``swing``, also within the agents' bounds for a line rotating with the heading; with a
    ``ground``, slow enough that no UAV following the terrain climbs or descends faster than
    it allows (``ground``); with a
    ``clearance``, no camera centre within the margin of a no-fly hole: a segment whose curve
    breaks it is flown from rest to rest, so exactly along the planned straight line (the
    planner keeps those clear), and the trajectory is solved again. With a ``respacing``, the
    leader holds at its waypoints while the line re-spaces (core/respace.py)."""
    # Waypoints where the leader stops: the re-space points (core/respace.py), then the ends of
    # the segments whose curve breaks the no-fly margin.
    rest = np.zeros(0, dtype=int) if respacing is None else np.asarray(respacing.waypoints, dtype=int)
    for _ in range(MAX_CLEARANCE_ROUNDS + 1):
        trajectory, knots = _optimise(plan, settings, swing, rest, ground)
        hold = np.full(len(trajectory.polynomial.durations), -1)
        if respacing is not None:
            trajectory, hold = _with_holds(trajectory, knots, respacing)
        if clearance is None or clearance.zone is None or clearance.zone.is_empty:
            return trajectory
        breach = clearance_breaches(
            trajectory.polynomial,
            plan.frame.yaw,
            clearance,
            settings,
            trajectory.segment_swaths,
            trajectory.segment_axes,
        )
        if breach.size == 0:
            return trajectory
        if (hold[breach] >= 0).any():
            raise TrajectoryInfeasible(
                f"no-fly clearance: the line re-spacing at waypoint "
                f"{int(respacing.waypoints[hold[breach][hold[breach] >= 0][0]])} comes within {clearance.margin:g} m "
                "of a no-fly hole (the planner places re-space points clear of them: a path from elsewhere?)"
            )
        breach = breach - np.cumsum(hold >= 0)[breach]  # segment indices of the solve without holds
        rest = np.union1d(rest, knots[np.concatenate([breach, breach + 1])])
    raise TrajectoryInfeasible(
        f"no-fly clearance: {breach.size} segment(s) still bring a camera within {clearance.margin:g} m of a no-fly "
        f"hole after {MAX_CLEARANCE_ROUNDS} rounds of flying them from rest to rest (first at segment "
        f"{int(breach[0])}); in the heading frame the line swings into the margin: use formation.frame lane_axis"
    )


def _optimise(
    plan: CoveragePlan,
    settings: TrajectorySettings,
    swing: LineSwing | None,
    rest: np.ndarray,
    ground: GroundFollowing | None = None,
) -> tuple[LeaderTrajectory, np.ndarray]:
    """One solve of ``optimise_trajectory`` with the leader at rest at the waypoints ``rest``
    (they stay knots); returns the trajectory and its knots (waypoint indices)."""
    if len(plan.waypoints) < 2:
        raise TrajectoryInfeasible(
            "the coverage plan has a single waypoint: the polygon fits in one footprint, no "
            "trajectory is needed (lower the coverage length or enlarge the area)"
        )
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    # Stretching state: a speed cap per waypoint (the allocation slows where the optimiser found
    # it too fast) and a factor per waypoint segment on a rest-to-rest duration (no speed to lower).
    caps = np.full(len(plan.waypoints), np.inf)
    slowdowns: tuple[GroundSlowdown, ...] = ()
    slopes = np.zeros(len(plan.waypoints) - 1)
    if ground is not None and not ground.terrain.flat:
        slopes = segment_slopes(plan.waypoints, ground)
        caps = ground_caps(slopes, ground, settings)
        slowdowns = ground_slowdowns(plan.waypoints, slopes, caps, settings.cruise_speed)
    longer = np.ones(len(plan.waypoints) - 1)
    tol = settings.check_tolerance
    assembly = solve = 0.0
    cut_rounds = n_cuts = 0
    for stretch in range(settings.max_stretch_rounds + 1):
        ta = time.perf_counter()
        allocation = allocate(plan, settings, rest, caps, longer)
        problem, knots = allocation.problem, allocation.knots
        if stretch == 0:
            timings["allocation"] = time.perf_counter() - t0
        tb = time.perf_counter()
        z, offending, rounds, cuts = _solve_with_cuts(problem, settings, tol, timings)
        tc = time.perf_counter()
        assembly += tb - ta
        solve += tc - tb
        cut_rounds += rounds
        n_cuts += cuts
        if z is not None:
            states = problem.states(z)
            poly = _assemble(problem, states, plan, knots, settings.altitude)
            offending = swing_excess(poly, swing, settings) if swing is not None else offending[:0]
            if ground is not None:
                steep = steep_segments(knots, slopes, ground, allocation.agent_speeds(ground.speed_bound))
                offending = np.union1d(offending, climb_excess(poly, plan.frame.yaw, ground, settings, segments=steep))
            if offending.size == 0:
                break
        if stretch == settings.max_stretch_rounds:
            what = "the line's swing (agent bounds) or the ground's climbs" if z is not None else "limits"
            raise TrajectoryInfeasible(
                f"{what}: v_max = {settings.max_speed} m/s, a_max = {settings.max_acceleration} m/s^2 "
                f"still violated on {offending.size} segment(s) after {stretch} stretching rounds "
                f"(first at segment {int(offending[0]) if offending.size else -1}); raise the limits, "
                "lower the cruise speed or allow more rounds"
            )
        allocation.slow_down(offending, settings.stretch_factor, caps, longer)
    timings["assembly"] = assembly
    timings["solve"] = solve  # includes the loop's dense checks, timings["loop_checks"]

    tc = time.perf_counter()
    seg, s, vel, acc = dense_check(poly, settings)
    speed = np.linalg.norm(vel, axis=1)
    # Path length: trapezoid rule on the dense speed samples, segment by segment.
    dt = np.diff(s * poly.durations[seg])
    same = seg[1:] == seg[:-1]
    length = float((0.5 * (speed[1:] + speed[:-1]) * dt)[same].sum())
    lanes = plan.lane_of[knots[1:]]
    times = _passage_times(plan, knots, poly)
    timings["check"] = time.perf_counter() - tc
    timings["total"] = time.perf_counter() - t0
    trajectory = LeaderTrajectory(
        polynomial=poly,
        segment_lanes=lanes,
        waypoint_times=times,
        lane_axis_yaw=plan.frame.yaw,
        max_speed=float(speed.max()),
        max_acceleration=float(np.linalg.norm(acc, axis=1).max()),
        length=length,
        jerk_cost=problem.cost(states),
        stretch_rounds=stretch,
        cut_rounds=cut_rounds,
        cuts=n_cuts,
        timings=timings,
        ground_slowdowns=slowdowns,
    )
    return trajectory, knots


def _with_holds(
    trajectory: LeaderTrajectory, knots: np.ndarray, respacing: Respacing
) -> tuple[LeaderTrajectory, np.ndarray]:
    """The trajectory with the re-spacing holds inserted at their waypoints (rest knots), its
    segment lanes, passage times, segment swaths and axes; and per segment the hold it is (-1)."""
    at = np.searchsorted(knots, respacing.waypoints)
    poly, hold = insert_holds(trajectory.polynomial, at, respacing.holds)
    lanes = np.empty(len(hold), dtype=trajectory.segment_lanes.dtype)
    original = hold < 0
    lanes[original] = trajectory.segment_lanes
    src = np.minimum(np.flatnonzero(~original) - np.arange(int((~original).sum())), len(trajectory.segment_lanes) - 1)
    lanes[~original] = trajectory.segment_lanes[src]
    times = trajectory.waypoint_times.copy()
    for w, d in zip(respacing.waypoints, respacing.holds, strict=True):
        times[w + 1 :] += d
    swaths = segment_values(respacing.first, hold, respacing.swaths)
    axes = None if respacing.axes is None else segment_values(respacing.first_axis, hold, respacing.axes)
    out = replace(
        trajectory, polynomial=poly, segment_lanes=lanes, waypoint_times=times, segment_swaths=swaths, segment_axes=axes
    )
    if axes is not None:
        out = replace(out, lane_axis_yaw=float(respacing.first_axis))
    return out, hold


def _passage_times(plan: CoveragePlan, knots: np.ndarray, poly: PiecewisePolynomial) -> np.ndarray:
    """Time the leader passes every waypoint: knot times, and for waypoints inside a merged
    straight run the time its along-track coordinate reaches theirs (the run is monotone)."""
    starts = np.concatenate([[0.0], np.cumsum(poly.durations)])
    times = np.empty(len(plan.waypoints))
    times[knots] = starts
    inner = np.setdiff1d(np.arange(len(plan.waypoints)), knots)
    if inner.size:
        seg = np.searchsorted(knots, inner) - 1
        target, _ = plan.frame.to_local(plan.waypoints[inner])
        times[inner] = poly.crossing_times(seg, plan.frame.along, target, origin=plan.frame.origin)
    return times
