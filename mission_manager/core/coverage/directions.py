"""Each cell in its own direction (SPEC section 11): the frames a plan's lanes are swept in, a
cell's own longest edge, the choice of a cell's direction, and the turning points where the line
turns about the still leader between two of them (core/respace.py times the turn).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import box
from shapely.ops import unary_union

from ...errors import InvalidPolygon
from ..mission.geometry import MissionGeometry
from .lanes import SweepFrame
from .line_region import CLEARANCE, Cell, CellLane, LineRegion, LineRegions, fitted_cell_lanes, flown, local, to_map
from .route import NoRoute, densify, parts

TURN_MIN = math.radians(2.0)  # a cell whose longest edge is within this of the plan's direction is swept along it
TURN_STEP = 5.0  # [m] spacing of the candidate points where the line may turn between two cells
TURN_TRIES = 16  # candidate turning points routed (nearest the straight transit first)


def cell_axis(shape) -> float:
    """Map-frame direction of a cell's longest edge [rad] (the paper's rule, per cell)."""
    xy = np.asarray(shape.exterior.coords)
    d = np.diff(xy, axis=0)
    k = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
    return math.atan2(float(d[k, 1]), float(d[k, 0]))


def turned_frame(frame: SweepFrame, yaw: float) -> tuple[SweepFrame, float]:
    """``frame`` turned about its origin to sweep along ``yaw`` or its reverse, whichever is
    nearer its own direction (|turn| <= pi / 2: the line turns the short way), and the turn."""
    turn = (yaw - frame.yaw + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    return SweepFrame(frame.origin.copy(), rot @ frame.along, rot @ frame.across), float(turn)


class CellFrames:
    """The sweep frames of one plan: key 0 the plan's own, then one per cell swept along its own
    longest edge; each with its line regions (one per swath) and its turn from the plan's direction."""

    def __init__(self, geometry: MissionGeometry, frame: SweepFrame, region) -> None:
        self._geometry, self._region = geometry, region
        self.sweeps: list[LineRegions] = [LineRegions(geometry, frame, region)]
        self.turns: list[float] = [0.0]

    def add(self, yaw: float) -> int:
        """The key of the frame along ``yaw`` (0, the plan's own, within ``TURN_MIN`` of it)."""
        frame, turn = turned_frame(self.sweeps[0].nominal.frame, yaw)
        if abs(turn) < TURN_MIN:
            return 0
        for k, t in enumerate(self.turns):
            if abs(t - turn) < 1e-9:
                return k
        self.sweeps.append(LineRegions(self._geometry, frame, self._region, key=len(self.sweeps)))
        self.turns.append(turn)
        return len(self.turns) - 1

    def __getitem__(self, key: tuple[int, float]) -> LineRegion:
        k, swath = key
        return self.sweeps[k][swath]

    def sweep_of(self, lane: CellLane) -> LineRegion:
        """The line (frame and swath) that flies ``lane``."""
        return self.sweeps[lane.frame][lane.swath]

    def imaged(self, lane: CellLane):
        """What ``lane`` images, in the plan frame."""
        return self.shape_common(lane.frame, self.sweep_of(lane).imaged(lane.centre, lane.pieces))

    def to_common(self, k: int) -> np.ndarray | None:
        """The affine map (2, 3) of frame k's (a, c) into the plan frame's (None for k = 0)."""
        if k == 0:
            return None
        f0, fk = self.sweeps[0].nominal.frame, self.sweeps[k].nominal.frame
        m = np.array([[fk.along @ f0.along, fk.across @ f0.along], [fk.along @ f0.across, fk.across @ f0.across]])
        t = np.array([(fk.origin - f0.origin) @ f0.along, (fk.origin - f0.origin) @ f0.across])
        return np.column_stack([m, t])

    def common(self, k: int, pts: np.ndarray) -> np.ndarray:
        """Points (n, 2) of frame k in the plan frame."""
        m = self.to_common(k)
        return pts if m is None else pts @ m[:, :2].T + m[:, 2]

    def own(self, k: int, pts: np.ndarray) -> np.ndarray:
        """Points (n, 2) of the plan frame in frame k."""
        m = self.to_common(k)
        return pts if m is None else (pts - m[:, 2]) @ m[:, :2]

    def shape_common(self, k: int, geom):
        """A geometry of frame k in the plan frame."""
        return geom if k == 0 else local(to_map(geom, self.sweeps[k].nominal.frame), self.sweeps[0].nominal.frame)

    def shape_own(self, k: int, geom):
        """A geometry of the plan frame in frame k."""
        return geom if k == 0 else local(to_map(geom, self.sweeps[0].nominal.frame), self.sweeps[k].nominal.frame)


def turned_cell(cell: Cell, frames: CellFrames, k_from: int, k: int) -> Cell:
    """A cell of frame ``k_from`` in frame ``k``, with which of its new sides lie at a no-fly hole."""
    sw = frames.sweeps[k].nominal
    shape = local(to_map(cell.shape, frames.sweeps[k_from].nominal.frame), sw.frame)
    if not shape.is_valid:  # rounding in the two affine maps can leave a sliver ring invalid
        shape = shape.buffer(0)
    _, lo, _, hi = shape.bounds
    kept = sw.zone.buffer(CLEARANCE, quad_segs=2) if not sw.zone.is_empty else sw.zone

    def at_hole(c: float) -> bool:
        if kept.is_empty:
            return False
        edge = shape.intersection(box(sw.a_lo, c - 1e-3, sw.a_hi, c + 1e-3))
        return not edge.is_empty and edge.distance(kept) < 1e-2

    return Cell(shape, lo, hi, at_hole(lo), at_hole(hi))


def own_direction_lanes(
    frames: CellFrames, cell: Cell, k_cell: int, lanes: list[CellLane], min_swath: float
) -> list[CellLane]:
    """The lanes of ``cell`` (of frame ``k_cell``, its lanes ``lanes`` along that frame's axis),
    or along the cell's own longest edge or the plan's direction (each with its own fitted line
    where that images more), whichever images the most of the cell and the band beside it, then
    flies the least (the line's two turns, into the cell's direction and out of it, counted as
    L |turn| each, from the plan's direction)."""
    sw_cell = frames.sweeps[k_cell].nominal
    swath = sw_cell.swath
    near = sw_cell.required.intersection(cell.shape.buffer(sw_cell.margin + 2.0 * CLEARANCE, quad_segs=2))
    near = frames.shape_common(k_cell, near)

    def gain(lns: list[CellLane]) -> float:
        shapes = [frames.imaged(ln) for ln in lns if ln.pieces]
        return near.intersection(unary_union(shapes)).area if shapes else 0.0

    def cost(lns: list[CellLane]) -> float:
        return flown(lns) + 2.0 * swath * abs(frames.turns[lns[0].frame] if lns else 0.0)

    options = [lanes]
    own = frames.add(cell_axis(to_map(cell.shape, sw_cell.frame)))
    for k in dict.fromkeys((own, 0)):
        if k == k_cell:
            continue
        turned = turned_cell(cell, frames, k_cell, k)
        whole = frames.sweeps[k].nominal.cell_lanes(turned)
        options.append(fitted_cell_lanes(frames.sweeps[k], turned, whole, min_swath))
    tol = max(1.0, 0.01 * cell.shape.area)
    scored = [(gain(o), cost(o), i) for i, o in enumerate(options)]
    top = max(g for g, _, _ in scored)
    return options[min((c, i) for g, c, i in scored if g >= top - tol)[1]]


def hole_axes(geometry: MissionGeometry) -> list[float]:
    """Map-frame directions of the no-fly holes' longest edges: the frames a decomposition may
    be cut in so that a corridor between holes is one cell."""
    out = []
    for hole in geometry.holes:
        if hole.no_fly:
            out.append(cell_axis(hole.shape))
    return out


def turn_route(
    frames: CellFrames, a: tuple[int, float], b: tuple[int, float], p: np.ndarray, q: np.ndarray
) -> tuple[list[np.ndarray], np.ndarray]:
    """A transit from ``p`` (line a: frame key and swath) to ``q`` (line b) whose axes differ,
    with the turning point X on it (plan frame): there the leader clears the no-fly zone by the
    larger line's half width, so every camera clears it whatever the axis and swath while the
    line turns and re-spaces about the still leader. X is the candidate (on either line's
    shortest path, ``TURN_STEP`` apart, more than 1 m past ``p``) nearest the straight transit
    that line a can reach and line b can leave. Returns the interior points and X."""
    line_a, line_b = frames[a], frames[b]
    f0 = frames.sweeps[0].nominal.frame
    p, q = np.asarray(p, float), np.asarray(q, float)
    paths = []
    for key, line in ((a, line_a), (b, line_b)):
        ends = frames.own(key[0], np.array([p, q]))
        try:
            inner = line.route(ends[0], ends[1])
        except InvalidPolygon:
            continue
        paths.append(densify(list(frames.common(key[0], np.array([ends[0], *inner, ends[1]]))), TURN_STEP))
    if not paths:
        raise InvalidPolygon("no transit between two cells of different directions keeps the line clear")
    zone = local(line_a.zone_map, f0)
    if not zone.is_empty:
        # Beside the paths, the nearest places the line can turn: just outside the zone grown
        # by the line's half width.
        reach = max(float(np.abs(line_a.offsets).max()), float(np.abs(line_b.offsets).max()))
        blocked = zone.buffer(reach + CLEARANCE, quad_segs=4)
        rim = zone.buffer(reach + 1.5 * CLEARANCE, quad_segs=4)
        for part in parts(rim):
            paths.append(densify(list(np.asarray(part.exterior.coords)), TURN_STEP))
    cands = np.unique(np.concatenate(paths), axis=0)
    cands = cands[np.hypot(*(cands - p).T) > 1.0]
    if not zone.is_empty:
        cands = cands[~shapely.intersects(blocked, shapely.points(cands))]
    order = np.argsort(np.hypot(*(cands - p).T) + np.hypot(*(cands - q).T))
    for x in cands[order[:TURN_TRIES]]:
        try:
            pa, xa = frames.own(a[0], np.array([p, x]))
            xb, qb = frames.own(b[0], np.array([x, q]))
            to_x = line_a.router.route(pa, xa)
            from_x = line_b.router.route(xb, qb)
        except NoRoute:
            continue
        at_q = float(np.hypot(*(x - q))) <= 1e-6
        via = [*frames.common(a[0], np.array(to_x).reshape(-1, 2)), *([] if at_q else [x])]
        via += list(frames.common(b[0], np.array(from_x).reshape(-1, 2)))
        return via, x
    raise InvalidPolygon(
        f"no point of the transit between cells swept {math.degrees(frames.turns[a[0]]):.1f} deg and "
        f"{math.degrees(frames.turns[b[0]]):.1f} deg off the plan's direction lets the line turn clear of the no-fly holes"
    )
