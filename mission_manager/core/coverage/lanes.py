"""Boustrophedon coverage path over the surveillance polygon (SPEC section 2, paper IV.B).

Lanes run parallel to the polygon's longest edge; their centre lines are spaced by the
formation coverage length L, the first L/2 inside that edge. Each lane spans the polygon's
along-track extent inside its whole strip of width L (not only where its centre line cuts
the polygon), so no corner inside a strip is missed. Lanes are flown in alternating
directions; this is the order the paper's sin(theta) successor rule produces on the grid.
On a non-convex polygon a strip may cut the polygon in several intervals: the lane visits
them in order and the leader flies over outside ground in between.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidPolygon, InvalidQuality
from ..mission.polygon import edges, signed_area, validate_polygon


@dataclass(frozen=True)
class SweepFrame:
    """Frame of the sweep: origin at the start vertex, ``along`` = sweep direction (unit),
    ``across`` = unit normal pointing into the polygon at the longest edge."""

    origin: np.ndarray
    along: np.ndarray
    across: np.ndarray

    @property
    def yaw(self) -> float:
        """Map-frame angle of the sweep direction (the lane axis) [rad]."""
        return math.atan2(float(self.along[1]), float(self.along[0]))

    def to_local(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Along-track and cross-track coordinates of map points (k, 2)."""
        rel = np.asarray(xy, dtype=float) - self.origin
        return rel @ self.along, rel @ self.across

    def to_map(self, along: np.ndarray, across: np.ndarray) -> np.ndarray:
        """Map points (k, 2) from along-track and cross-track coordinates."""
        along = np.asarray(along, dtype=float)[..., None]
        across = np.asarray(across, dtype=float)[..., None]
        return self.origin + along * self.along + across * self.across


@dataclass(frozen=True)
class Lane:
    """One pass of the boustrophedon: a strip of width L centred ``offset`` across track."""

    index: int
    offset: float  # centre line, cross-track coordinate in the sweep frame [m]
    direction: int  # +1 flown along the sweep direction, -1 against it
    intervals: tuple[tuple[float, float], ...]  # along-track extents of polygon ∩ strip [m]
    first: int  # index of the lane's first waypoint
    count: int  # number of waypoints on the lane


@dataclass(frozen=True)
class CoveragePlan:
    """The ordered waypoints W = (w_1 ... w_M) and what they were planned for."""

    polygon: np.ndarray | None  # None when rebuilt from received waypoints
    frame: SweepFrame
    swath: float  # L, lane spacing [m]
    spacing: float  # Delta, waypoint spacing along lanes [m]
    lanes: tuple[Lane, ...]
    waypoints: np.ndarray  # (M, 2) map frame [m]
    headings: np.ndarray  # (M,) direction of travel of each waypoint's lane [rad]
    lane_of: np.ndarray  # (M,) lane index of each waypoint
    lane_swaths: tuple[float, ...] = ()  # per lane where cells fit their own swath (core/respace.py)
    respace: tuple[int, ...] = ()  # waypoints where the line re-spaces (or turns) between lanes
    lane_axes: tuple[float, ...] = ()  # per lane where cells turn the line (core/respace.py) [rad]; () = frame.yaw

    @property
    def lane_directions(self) -> list[float]:
        """The distinct axes the lanes are swept along [deg, map frame], lane 0's first."""
        axes = self.lane_axes or (self.frame.yaw,)
        return list(dict.fromkeys(round(math.degrees(v), 1) + 0.0 for v in axes))  # + 0.0: no -0

    @property
    def turns(self) -> int:
        """How many times the line turns at rest between cells of different directions."""
        return int(sum(a != b for a, b in itertools.pairwise(self.lane_axes)))

    @property
    def path_length(self) -> float:
        """Length of the polyline through the waypoints [m] (the paper's sum of distances)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def duration_at(self, cruise_speed: float) -> float:
        """The paper's mission time: path length over cruise speed [s]."""
        return self.path_length / cruise_speed


def sweep_frame(polygon: np.ndarray) -> SweepFrame:
    """Sweep direction and start vertex from the longest edge (closing edge included)."""
    a, b = edges(polygon)
    lengths = np.linalg.norm(b - a, axis=1)
    k = int(np.argmax(lengths))
    along = (b[k] - a[k]) / lengths[k]
    left = np.array([-along[1], along[0]])
    across = left if signed_area(polygon) > 0 else -left
    return SweepFrame(origin=a[k].copy(), along=along, across=across)


def lane_stations(pieces, spacing: float, direction: int, tol: float = -math.inf) -> np.ndarray:
    """The along-track stations of a lane's waypoints over ``pieces`` (low to high): each piece
    cut into the fewest equal steps of at most ``spacing`` (a piece no longer than ``tol`` is one
    station), flown backwards when ``direction`` < 0. The one rule from lanes to waypoints (the
    area's strips, the cells, the re-fly's gaps)."""
    runs = []
    for lo, hi in pieces:
        n = max(1, math.ceil((hi - lo) / spacing - 1e-9)) if hi - lo > tol else 0
        runs.append(np.linspace(lo, hi, n + 1))
    a = np.concatenate(runs)
    return a[::-1] if direction < 0 else a


def strip_intervals(
    along: np.ndarray, across: np.ndarray, c0: float, c1: float, tol: float = 1e-9
) -> list[tuple[float, float]]:
    """Along-track extent of polygon ∩ {c0 <= cross-track <= c1}, as disjoint sorted intervals.

    A point a is in the projection iff the cross-track segment {a} x [c0, c1] meets the polygon:
    it either meets an edge (the edge's part inside the strip projects onto a) or lies wholly
    inside, in which case the centre line meets the polygon at a.
    """
    pa, qa = along, np.roll(along, -1)
    pc, qc = across, np.roll(across, -1)
    dc = qc - pc
    flat = np.abs(dc) < tol
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = np.where(flat, 0.0, (c0 - pc) / dc)
        t_hi = np.where(flat, 1.0, (c1 - pc) / dc)
    t_min, t_max = np.minimum(t_lo, t_hi), np.maximum(t_lo, t_hi)
    hit = np.where(flat, (pc >= c0 - tol) & (pc <= c1 + tol), (t_max >= 0.0) & (t_min <= 1.0))
    t0, t1 = np.clip(t_min, 0.0, 1.0), np.clip(t_max, 0.0, 1.0)
    a0 = pa + t0 * (qa - pa)
    a1 = pa + t1 * (qa - pa)
    lo = np.minimum(a0, a1)[hit]
    hi = np.maximum(a0, a1)[hit]

    cm = 0.5 * (c0 + c1)
    crosses = (pc <= cm) != (qc <= cm)
    with np.errstate(divide="ignore", invalid="ignore"):
        xa = pa + (cm - pc) / dc * (qa - pa)
    xs = np.sort(xa[crosses])
    lo = np.concatenate([lo, xs[0::2]])
    hi = np.concatenate([hi, xs[1::2]])
    if lo.size == 0:
        return []
    order = np.argsort(lo)
    lo, hi = lo[order], hi[order]
    merged: list[list[float]] = [[float(lo[0]), float(hi[0])]]
    for s, e in zip(lo[1:], hi[1:], strict=True):
        if s <= merged[-1][1] + tol:
            merged[-1][1] = max(merged[-1][1], float(e))
        else:
            merged.append([float(s), float(e)])
    return [(s, e) for s, e in merged]


def plan_coverage(polygon: np.ndarray, swath: float, spacing: float, frame: SweepFrame | None = None) -> CoveragePlan:
    """Boustrophedon waypoints covering ``polygon`` with lanes ``swath`` = L apart, points
    at most ``spacing`` = Delta apart along each lane; in ``frame`` (default: the longest
    edge's, the paper's), whose across-track origin the strips are laid from."""
    poly = validate_polygon(polygon)
    for name, value in (("coverage length L", swath), ("waypoint spacing", spacing)):
        if not (math.isfinite(value) and value > 0.0):
            raise InvalidQuality(f"{name} = {value!r}: must be finite and > 0")
    frame = frame or sweep_frame(poly)
    along, across = frame.to_local(poly)
    c_min, c_max = float(across.min()), float(across.max())
    tol = 1e-9 * max(1.0, float(np.abs(along).max()), float(np.abs(across).max()))
    k_first = math.floor((c_min + tol) / swath)
    k_last = max(math.ceil((c_max - tol) / swath) - 1, k_first)
    if k_last - k_first > 1_000_000:
        raise InvalidQuality(f"coverage length L = {swath} m gives over a million lanes")

    lanes: list[Lane] = []
    pts_a: list[np.ndarray] = []
    pts_c: list[np.ndarray] = []
    lane_ids: list[np.ndarray] = []
    first = 0
    for k in range(k_first, k_last + 1):
        c0, c1 = k * swath, (k + 1) * swath
        intervals = strip_intervals(along, across, c0, c1, tol)
        if not intervals:
            continue
        index = len(lanes)
        direction = 1 if index % 2 == 0 else -1
        offset = c0 + 0.5 * swath
        a = lane_stations(intervals, spacing, direction, tol)
        if direction < 0:
            intervals = intervals[::-1]
        pts_a.append(a)
        pts_c.append(np.full(a.size, offset))
        lane_ids.append(np.full(a.size, index))
        lanes.append(Lane(index, offset, direction, tuple(intervals), first, a.size))
        first += a.size
    if not lanes:
        raise InvalidPolygon("polygon produced no lanes")
    a = np.concatenate(pts_a)
    c = np.concatenate(pts_c)
    lane_of = np.concatenate(lane_ids)
    xy = frame.to_map(a, c)
    headings = lane_headings(frame, lanes, lane_of)
    return CoveragePlan(poly, frame, float(swath), float(spacing), tuple(lanes), xy, headings, lane_of)


def lane_headings(frame: SweepFrame, lanes: tuple[Lane, ...] | list[Lane], lane_of: np.ndarray) -> np.ndarray:
    """Every waypoint's heading: its lane's direction of travel along the lane axis [rad]."""
    return axis_headings(np.full(len(lanes), frame.yaw), np.array([lane.direction for lane in lanes]), lane_of)


def axis_headings(axes: np.ndarray, directions: np.ndarray, lane_of: np.ndarray) -> np.ndarray:
    """Every waypoint's heading [rad, in (-pi, pi]]: its lane's axis (``axes`` per lane), or its
    reverse where the lane is flown against it (``directions`` per lane, +1 / -1)."""
    headings = (np.asarray(axes, dtype=float) + np.where(np.asarray(directions) > 0, 0.0, math.pi))[lane_of]
    return np.arctan2(np.sin(headings), np.cos(headings))


def plan_from_waypoints(xy: np.ndarray, headings: np.ndarray, tol: float = 1e-6) -> CoveragePlan:
    """Rebuild the lane structure of a received waypoint list (e.g. a nav_msgs/Path).

    Lanes are the runs of consecutive waypoints with the same heading; the sweep direction is
    the first lane's direction, taken from its waypoints (the received headings only split and
    orient the lanes). So the rebuilt plan depends on the positions alone, exactly: the offline
    planner and the trajectory optimiser, given the same waypoints, build the same plan to the
    bit. Everything downstream of the coverage planner needs only this, so the trajectory
    optimiser works on any boustrophedon path, ours or a user's.
    """
    xy = np.asarray(xy, dtype=float)
    headings = np.asarray(headings, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) != len(headings):
        raise InvalidPolygon(f"waypoints must be (M, 2) with M headings, got {xy.shape} and {headings.shape}")
    if len(xy) == 0 or not (np.isfinite(xy).all() and np.isfinite(headings).all()):
        raise InvalidPolygon("waypoints must be a non-empty list of finite positions and headings")
    turn = np.abs(np.angle(np.exp(1j * np.diff(headings)))) > tol
    lane_of = np.concatenate([[0], np.cumsum(turn)])
    firsts = np.flatnonzero(np.concatenate([[True], turn]))
    counts = np.diff(np.concatenate([firsts, [len(xy)]]))
    lane0 = xy[int(counts[0]) - 1] - xy[0]
    if counts[0] > 1 and float(np.hypot(*lane0)) > 0.0:
        along_axis = lane0 / float(np.hypot(*lane0))
    else:
        along_axis = np.array([math.cos(float(headings[0])), math.sin(float(headings[0]))])
    yaw = math.atan2(float(along_axis[1]), float(along_axis[0]))
    frame = SweepFrame(xy[0].copy(), along_axis, np.array([-along_axis[1], along_axis[0]]))
    a, c = frame.to_local(xy)
    lanes = []
    canonical = np.empty(len(xy))
    for i, (first, count) in enumerate(zip(firsts, counts, strict=True)):
        seg = slice(first, first + count)
        turn = float(np.angle(np.exp(1j * (float(headings[first]) - float(headings[0])))))
        direction = 1 if math.cos(turn) > 0 else -1
        canonical[seg] = yaw if direction > 0 else math.atan2(-float(along_axis[1]), -float(along_axis[0]))
        if min(abs(turn), math.pi - abs(turn)) > 1e-6:  # a lane of a cell swept in its own direction
            canonical[seg] = headings[seg]  # (its lane axis in the geometry canonicalises it: core/respace.py)
        lo, hi = float(a[seg].min()), float(a[seg].max())
        # The lane's centre line is where it ends: a transit round a hole (SPEC section 11) runs
        # ahead of the lane under the lane's heading, so its first points may lie off the line.
        lanes.append(Lane(i, float(c[first + count - 1]), direction, ((lo, hi),), int(first), int(count)))
    spacing = float(np.median(np.linalg.norm(np.diff(xy, axis=0), axis=1))) if len(xy) > 1 else 0.0
    offsets = np.array([lane.offset for lane in lanes])
    swath = float(np.median(np.abs(np.diff(offsets)))) if len(lanes) > 1 else 0.0
    return CoveragePlan(None, frame, swath, spacing, tuple(lanes), xy, canonical, lane_of)
