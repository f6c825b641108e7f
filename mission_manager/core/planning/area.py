"""The lane direction and the start of the plan (SPEC section 11: coverage.sweep, coverage.start).

- ``longest_edge`` (the paper): lanes parallel to the area's longest edge.
- ``best``: the direction of least flight time. Candidates are the directions of every edge of
  the area and of its holes and every ``GRID_STEP`` degrees; each is sketched (with holes:
  without fill lanes, straight transits) and timed by a kinematic estimate (lanes at cruise
  speed, each turn of theta costing (v / a)(1 - cos theta) more); the ``SHORTLIST`` best by the
  estimate, and the longest edge always with them, are planned in full and timed by the
  trajectory optimiser itself. So ``best`` never flies longer than ``longest_edge``: it is the
  fastest of a set that holds it, unless ``longest_edge`` leaves part of the area outside the
  margin band unimaged (a corridor its lanes cross) and another direction images it: coverage
  comes first.
- ``coverage.start`` [x, y]: of the corners the boustrophedon can start from (the lane order
  and the first lane's direction, or for an area with holes the cell order), the one nearest
  the point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..coverage.cells import CellPlan, plan_cells
from ..coverage.lanes import CoveragePlan, SweepFrame, plan_coverage, sweep_frame
from ..coverage.size import MAX_LANES, MAX_WAYPOINTS, check_size, coverage_size
from ..mission.geometry import MissionGeometry
from ..trajectory.optimiser import LeaderTrajectory
from .config import MissionConfig

GRID_STEP = 10.0  # [deg] between candidate directions of coverage.sweep: best
SHORTLIST = 3  # candidates the optimiser times (beside the longest edge)


@dataclass(frozen=True)
class AreaPlan:
    """The coverage of the area and how it was chosen."""

    coverage: CoveragePlan
    cells: CellPlan | None  # the decomposition, when the area has holes
    sweep_yaw: float  # lane direction chosen [rad]
    candidates: tuple[tuple[float, float], ...] = ()  # (yaw, flight time [s]) timed by the optimiser (best)
    trajectory: LeaderTrajectory | None = None  # the chosen coverage's, when best timed it


def frame_at(polygon: np.ndarray, yaw: float) -> SweepFrame:
    """A sweep frame with lanes along ``yaw``: origin at the vertex farthest to its right, so
    the area lies across track at c >= 0 from the first lane's side."""
    along = np.array([math.cos(yaw), math.sin(yaw)])
    across = np.array([-along[1], along[0]])
    c = np.asarray(polygon, dtype=float) @ across
    return SweepFrame(np.asarray(polygon, dtype=float)[int(np.argmin(c))].copy(), along, across)


def variants(frame: SweepFrame, holes: bool) -> list[SweepFrame]:
    """The frames whose plans start at the other corners: along reversed and/or across reversed
    (an area with holes orders its cells from the start itself, so only along is flipped)."""
    out = [frame, SweepFrame(frame.origin, -frame.along, -frame.across)]
    if not holes:
        out += [
            SweepFrame(frame.origin, frame.along, -frame.across),
            SweepFrame(frame.origin, -frame.along, frame.across),
        ]
    return out


def cover(
    geometry: MissionGeometry,
    spacing: float,
    frame: SweepFrame,
    start: np.ndarray | None = None,
    quick: bool = False,
) -> tuple[CoveragePlan, CellPlan | None]:
    """The boustrophedon of the area in ``frame``: the paper's, or the cells' with holes."""
    if not geometry.holes:
        return plan_coverage(geometry.polygon, geometry.swath, spacing, frame), None
    return plan_cells(geometry, spacing, frame, start, quick=quick)


def oriented(
    geometry: MissionGeometry, spacing: float, frame: SweepFrame, start: np.ndarray | None, quick: bool = False
) -> tuple[CoveragePlan, CellPlan | None]:
    """The plan in ``frame`` starting at the corner nearest ``start`` (or as the frame gives);
    ``quick``: a sketch of it (see ``plan_cells``)."""
    if start is None:
        return cover(geometry, spacing, frame, quick=quick)
    plans = [cover(geometry, spacing, f, start, quick) for f in variants(frame, bool(geometry.holes))]
    return min(plans, key=lambda p: float(np.hypot(*(p[0].waypoints[0] - start))))


def estimated_time(coverage: CoveragePlan, cruise_speed: float, max_acceleration: float) -> float:
    """Path length at cruise speed plus (v / a)(1 - cos theta) for every turn theta."""
    d = np.diff(coverage.waypoints, axis=0)
    n = np.linalg.norm(d, axis=1)
    d = d[n > 1e-9] / n[n > 1e-9, None]
    cos = np.clip((d[1:] * d[:-1]).sum(axis=1), -1.0, 1.0)
    return float(n.sum() / cruise_speed + (cruise_speed / max_acceleration) * (1.0 - cos).sum())


def candidate_yaws(geometry: MissionGeometry) -> list[float]:
    """Edge directions of the area and the holes, and every GRID_STEP degrees, modulo pi."""
    rings = [geometry.polygon, *(h.ring for h in geometry.holes)]
    yaws = [float(math.atan2(*(np.roll(r, -1, axis=0) - r)[k, ::-1])) for r in rings for k in range(len(r))]
    yaws += [math.radians(d) for d in np.arange(0.0, 180.0, GRID_STEP)]
    out: list[float] = []
    for y in sorted(y % math.pi for y in yaws):
        if not out or y - out[-1] > math.radians(0.5):
            out.append(y)
    if len(out) > 1 and out[-1] - out[0] > math.pi - math.radians(0.5):
        out.pop()
    return out


def plan_area(config: MissionConfig, time_plan=None) -> AreaPlan:
    """The area's coverage for ``config.sweep`` and ``config.start``. ``time_plan`` times a
    coverage with the trajectory optimiser (coverage -> LeaderTrajectory); needed for best."""
    geometry, spacing, start = config.geometry, config.spacing, config.start
    longest = sweep_frame(geometry.polygon)
    rings = [h.ring for h in geometry.holes]
    check_size(coverage_size(geometry.polygon, rings, geometry.swath, spacing, longest), geometry.swath, spacing)
    if config.sweep != "best":
        coverage, cells = oriented(geometry, spacing, longest, start)
        return AreaPlan(coverage, cells, longest.yaw)
    settings = config.trajectory
    scored = []
    for yaw in candidate_yaws(geometry):
        frame = frame_at(geometry.polygon, yaw)
        size = coverage_size(geometry.polygon, rings, geometry.swath, spacing, frame)
        if size.waypoints > MAX_WAYPOINTS or size.lanes > MAX_LANES:
            continue  # a direction too large to plan is no candidate (the longest edge's is not one)
        sketch, _ = oriented(geometry, spacing, frame, start, quick=True)
        scored.append((estimated_time(sketch, settings.cruise_speed, settings.max_acceleration), yaw))
    scored.sort(key=lambda s: s[0])
    shortlist = [
        (yaw, *oriented(geometry, spacing, frame_at(geometry.polygon, yaw), start)) for _, yaw in scored[:SHORTLIST]
    ]
    if all(abs(math.remainder(yaw - longest.yaw, math.pi)) > 1e-9 for yaw, _, _ in shortlist):
        shortlist.append((longest.yaw, *oriented(geometry, spacing, longest, start)))
    timed = []
    for yaw, cov, cells in shortlist:
        trajectory: LeaderTrajectory = time_plan(cov)  # as the graph solves it (its own rebuild)
        timed.append((trajectory.polynomial.duration, yaw, cov, cells, trajectory))
    _, yaw, coverage, cells, trajectory = timed[fastest_complete([(t[0], t[3]) for t in timed])]
    return AreaPlan(coverage, cells, yaw, tuple((t[1], t[0]) for t in timed), trajectory)


def fastest_complete(timed: list[tuple[float, CellPlan | None]]) -> int:
    """Index of the plan ``best`` keeps among (flight time, cells): coverage first (one that
    leaves part of the area outside the no-fly margin band unimaged, a corridor its lanes cross,
    loses to one that images it), then the shortest flight."""
    leaves = [cells is not None and cells.residual.area > 1.0 for _, cells in timed]
    return min(range(len(timed)), key=lambda i: (leaves[i], timed[i][0]))


def area_report(area: AreaPlan) -> list[str]:
    """What the log says about the choice of sweep and the cells (one line each)."""
    lines = []
    if area.candidates:
        timed = ", ".join(f"{math.degrees(y) % 180:.1f} deg {t:.0f} s" for y, t in area.candidates)
        lines.append(f"coverage.sweep best: lanes at {math.degrees(area.sweep_yaw) % 180:.1f} deg (timed: {timed})")
    cells = area.cells
    if cells is not None:
        lines.append(
            f"holes: {len(cells.cells)} cells, {cells.fill_lanes} fill lanes; predicted unimaged: "
            f"{cells.unreachable.area:.1f} m^2 within the margin band of the no-fly holes (out of the cameras' reach), "
            f"{cells.residual.area:.1f} m^2 elsewhere"
        )
    fitted = sorted({v for v in area.coverage.lane_swaths if v != area.coverage.swath})
    if fitted:
        lanes = sum(v != area.coverage.swath for v in area.coverage.lane_swaths)
        lines.append(
            f"fitted cells: {lanes} lanes flown by a narrower line (L = {', '.join(f'{v:.1f}' for v in fitted)} m), "
            f"re-spacing at rest {len(area.coverage.respace)} times"
        )
    if area.coverage.turns:
        dirs = area.coverage.lane_directions
        lines.append(
            f"cells in their own directions: lanes along {', '.join(f'{v:g}' for v in dirs)} deg, the line turning at "
            f"rest {area.coverage.turns} times"
        )
    return lines
