"""Coverage of an area with holes (SPEC section 11): cells, each in its own direction, lanes
that keep the line clear, fill lanes, and transits round the no-fly zones.

Everything is computed in sweep frames (along a, across c) with exact polygons (shapely): the
plan's, and one per other direction a cell is swept in; waypoints are assembled in the plan's.
This module chooses the layout and assembles the waypoints; ``line_region`` holds one line's
geometry in one frame (K', cells, lanes, fills, transits), ``directions`` the frames, the cells'
own directions and the turning points. Its nouns: a ``CellLane`` (a lane of a cell, cut where the
line would enter K'), a ``LanePiece`` (one piece flown in one go), a ``Variant`` (a layout tried),
its ``Objective`` (what layouts are ranked by) and the ``Candidate`` (the planned layout).

- **Where the leader may be.** In the ``lane_axis`` formation frame the line is a fixed row of
  camera centres at cross-track offsets c_i from the leader; no centre may come within the
  margin of a no-fly hole, so the leader must stay out of K' = union_i (K - c_i), K the no-fly
  holes grown by the margin (and a small ``CLEARANCE`` more, so the transits have room).
- **Cells** (boustrophedon decomposition, along the lane axis): the area minus the holes is cut
  at the cross-track extremes of every no-fly hole (with its margin) into slabs; each
  slab falls into pieces between the holes, and pieces that meet one-to-one across a cut are
  one cell again (so a hole splits only the cells it touches). Boustrophedon rather than
  trapezoidal: it cuts only at the holes' extremes, so cells are fewer and lanes longer.
- **No-care holes** only leave the required area: they cut no cell, a lane flies over them
  and ends where what must be imaged ends (so a lake at the edge shortens the lanes).
- **Lanes of a cell**: n = ceil(w / L) lanes over its cross-track width w, their strips of
  width L spread evenly over the cell (they overlap when w is not a whole number of swaths; a
  cell narrower than L gets one lane placed where the line keeps clearest), each lane flown
  over the cell's along-track extent in its strip, minus where the line would enter K'.
- **A line fitted to a cell** (``trajectory.respace`` times its holds): the cell's n lanes flown by a line narrowed
  to tile it (``fitted_swath``), lower, where that images more of the cell and its band than the
  whole line (a corridor between holes the whole line cannot enter); each lane then has its
  own swath and a transit between two swaths a re-space point (``_respace_route``) where the
  leader holds while the line re-spaces, clear of the holes for both lines and all between.
- **Each cell in its own direction.** Beside the decomposition in the plan's frame, full plans
  cut one in the frame of each no-fly hole's longest edge (``hole_axes``), so that a corridor
  between two holes is one cell whatever angle the plan's lanes cross it at. Each cell is swept
  along its decomposition's axis, its own longest edge (``cell_axis``) or the plan's, each with
  its own sweep (K' of the line turned to that axis) and fitted line, whichever images the most
  of it and its band, then flies least (``directions.own_direction_lanes``). Lanes keep alternating
  over the whole plan, each along its own axis (``directions.CellFrames`` holds the frames; a block's ends are
  mapped into the plan frame for the order). Between lanes of different axes a **turning point**
  (``directions.turn_route``) on the transit lets the line turn about the still leader: no camera can
  reach a margin there whatever the axis (the leader is farther than the line's half width).
- **Layouts** (``Variant``), all planned and the best kept (``Objective``: nothing left unimaged
  outside the margin band, then the least of the band, then the whole line over fitted ones,
  then the shorter path plus a U-turn per lane and L |turn| per turn): the cells above, with and without fitted lines and
  own directions, the cells of each hole-edge decomposition, and the paper's **strips** over
  the whole area cut where the line would enter K' (better when the holes are small against L).
- **Fill lanes.** A line of equal footprints flying across a slanted no-fly edge stops when its
  first camera reaches the margin, which leaves wedges unimaged beside the others. What is left
  is measured exactly (footprint rectangles) and filled greedily: a short lane placed so that
  one camera reaches the wedge while the rest of the line is clear; first everything outside the
  margin band, then the band where a camera on its edge still reaches a useful part of it.
  What no camera can image from outside the margin (the band within ``hole_margin`` of a no-fly
  hole, beyond the footprints' reach) is reported, and so is what even a fitted line cannot
  reach (a pocket, a corridor across the lanes: the re-fly's narrower line).
- **Order and transits**: cells and fill lanes are ordered by ``order.order_blocks`` (lanes
  alternate direction over the whole plan), from ``start`` when given; a transit whose straight
  line would bring the line into K' (of the line flying it) follows the shortest path round it
  (``route.Router``, a visibility graph).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.affinity import translate
from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union

from ...errors import InvalidPolygon
from ..mission.geometry import MissionGeometry
from .directions import CellFrames, hole_axes, own_direction_lanes, turn_route
from .lanes import CoveragePlan, Lane, SweepFrame, axis_headings, lane_stations
from .line_region import CLEARANCE, Cell, CellLane, LanePiece, LineRegion, fitted_cell_lanes, min_line_swath, to_map
from .order import LaneBlock, order_blocks
from .route import NoRoute, densify, filled, parts


@dataclass(frozen=True)
class CellPlan:
    """What the planner made of an area with holes (map frame), for the log, the report and
    the plots."""

    cells: tuple[Polygon, ...]  # the cells of the decomposition
    fill_lanes: int  # lanes added for wedges beside slanted no-fly edges
    unreachable: Polygon | MultiPolygon  # predicted unimaged area within the margin band
    residual: Polygon | MultiPolygon  # predicted unimaged area outside it (empty when complete)
    layout: str = "cells"  # "cells" (the decomposition) or "strips" (the area's strips, cut at the holes)


@dataclass(frozen=True)
class Variant:
    """One layout tried: the cells of the decomposition in sweep frame ``frame`` (or the
    area's ``strips``), with lines fitted to the cells (``fit``) and each cell along its own
    direction (``turn``)."""

    frame: int
    layout: str  # "cells" or "strips"
    fit: bool = False
    turn: bool = False


@dataclass(frozen=True, order=True)
class Objective:
    """What a layout is ranked by, in this order: anything left unimaged outside the margin
    band; the band left unimaged (in units of L x the footprint's half length, so that slivers
    do not decide); a line narrower than the whole one anywhere (holds to re-space: only where
    it images more); the flown cost (path, a U-turn of L per lane, L |turn| per turn)."""

    uncovered: bool
    band: int
    fitted: bool
    cost: float


@dataclass(frozen=True)
class Candidate:
    """A planned layout with its rank and what it leaves unimaged (plan frame)."""

    objective: Objective
    variant: Variant
    plan: CoveragePlan
    fill_lanes: int
    residual: Polygon | MultiPolygon  # outside the margin band
    band: Polygon | MultiPolygon  # inside it
    shapes: tuple[Polygon, ...]  # the cells (map frame)


def _blocks(lanes: list[CellLane]) -> list[list[LanePiece]]:
    """Blocks of one cell's lanes (or of the strips): runs of consecutive lanes that are one
    piece each; a lane cut in pieces by a hole makes each piece a block."""
    blocks: list[list[LanePiece]] = []
    run: list[LanePiece] = []
    for lane in sorted((ln for ln in lanes if ln.pieces), key=lambda ln: ln.centre):
        if len(lane.pieces) == 1:
            run.extend(lane.split())
            continue
        if run:
            blocks.append(run)
            run = []
        blocks.extend([piece] for piece in lane.split())
    if run:
        blocks.append(run)
    return blocks


class _Layouts:
    """The layouts of one plan (see the module doc): each variant's lanes, fill lanes, waypoints
    and rank; the cells of each decomposition and their whole-line lanes computed once."""

    def __init__(self, geometry: MissionGeometry, frames: CellFrames, spacing: float, start_local, quick: bool) -> None:
        self.geometry, self.frames, self.spacing, self.start, self.quick = geometry, frames, spacing, start_local, quick
        self.nominal = frames.sweeps[0].nominal
        self.min_area = max(1.0, 1e-9 * self.nominal.required.area)
        self.min_swath = min_line_swath(geometry)
        self._cells: dict[int, tuple[list[Cell], list[list[CellLane]]]] = {}

    def variants(self) -> list[Variant]:
        """The plan frame's cells (the whole line; in full plans also fitted lines, and each cell
        along its own direction), the strips, and in full plans the cells of decompositions cut
        along the no-fly holes' edges, each cell along its own direction. A sketch (``quick``)
        ranks sweep directions: without fill lanes its coverage says little, and a narrower line
        images the same lanes."""
        out = [Variant(0, "cells"), Variant(0, "strips")]
        if self.quick:
            return out
        cut = [k for k in dict.fromkeys(self.frames.add(yaw) for yaw in hole_axes(self.geometry)) if k != 0]
        out += [Variant(0, "cells", True, False), Variant(0, "cells", True, True)]
        return out + [Variant(k, "cells", True, turn) for k in cut for turn in (False, True)]

    def cells(self, k: int) -> tuple[list[Cell], list[list[CellLane]]]:
        """The cells of the decomposition in frame k and each one's lanes of the whole line."""
        if k not in self._cells:
            sweep = self.frames.sweeps[k].nominal
            cells = sweep.cells()
            self._cells[k] = cells, [sweep.cell_lanes(cell) for cell in cells]
        return self._cells[k]

    def lanes(self, v: Variant) -> list[list[CellLane]]:
        """The lanes of ``v``, one group per cell (one group of strips)."""
        if v.layout == "strips":
            return [self.nominal.strip_lanes()]
        cells, lanes_of = self.cells(v.frame)
        if v.fit:
            sweeps = self.frames.sweeps[v.frame]
            lanes_of = [fitted_cell_lanes(sweeps, c, w, self.min_swath) for c, w in zip(cells, lanes_of, strict=True)]
        if v.turn:
            lanes_of = [
                own_direction_lanes(self.frames, c, v.frame, w, self.min_swath)
                for c, w in zip(cells, lanes_of, strict=True)
            ]
        return lanes_of

    def candidate(self, v: Variant, polygon: np.ndarray) -> Candidate | None:
        """``v`` planned and ranked; None when it is the same as a variant before it, gives no
        lane, or (fitted or turned) finds no clear re-space or turning point."""
        frames, swath = self.frames, self.nominal.swath
        lanes_of = self.lanes(v)
        lanes = [ln for group in lanes_of for ln in group]
        fitted = any(ln.swath != swath for ln in lanes)
        turned = any(ln.frame != 0 for ln in lanes)
        if v.frame == 0 and ((v.fit and not v.turn and not fitted) or (v.turn and not turned)):
            return None  # the same as a variant before it
        imaged = unary_union([frames.imaged(ln) for ln in lanes if ln.pieces] or [Polygon()])
        # Fill lanes along the decomposition's direction (a turn less per fill lane).
        own = frames.sweeps[v.frame].nominal
        fills = [] if self.quick else own.fill(frames.shape_own(v.frame, imaged), self.min_area)
        imaged = unary_union([imaged] + [frames.imaged(ln) for ln in fills])
        blocks = [b for group in lanes_of for b in _blocks(group)] + [[p] for ln in fills for p in ln.split()]
        if not blocks:
            return None
        try:
            plan = _assemble(frames, blocks, self.start, polygon, self.spacing, route=not self.quick)
        except InvalidPolygon:
            if fitted or any(p.frame != 0 for blk in blocks for p in blk):
                return None  # no clear re-space or turning point: the whole line along the plan's direction
            raise
        out, band = self.nominal.residual(imaged)
        axes = np.asarray(plan.lane_axes) if plan.lane_axes else np.zeros(1)
        cost = plan.path_length + swath * len(plan.lanes) + swath * float(np.abs(np.diff(axes)).sum())
        rank = Objective(out.area > self.min_area, round(band.area / (swath * self.nominal.reach)), fitted, cost)
        if v.layout == "cells":
            shapes = tuple(to_map(cell.shape, own.frame) for cell in self.cells(v.frame)[0])
        else:
            shapes = (to_map(self.nominal.required, self.nominal.frame),)
        return Candidate(rank, v, plan, len(fills), out, band, shapes)


def plan_cells(
    geometry: MissionGeometry,
    spacing: float,
    frame: SweepFrame,
    start: np.ndarray | None = None,
    region=None,
    quick: bool = False,
) -> tuple[CoveragePlan, CellPlan]:
    """The boustrophedon waypoints of an area with holes in ``frame`` (see the module doc);
    with ``region`` (map-frame shapely geometry), of that part of it only (a re-fly's gaps).
    ``quick``: no fill lanes and straight transits, a sketch to rank sweep directions by."""
    start_local = None
    if start is not None:
        a, c = frame.to_local(np.asarray(start, dtype=float)[None, :])
        start_local = np.array([a[0], c[0]])
    layouts = _Layouts(geometry, CellFrames(geometry, frame, region), spacing, start_local, quick)
    candidates = [layouts.candidate(v, geometry.polygon) for v in layouts.variants()]
    candidates = [c for c in candidates if c is not None]
    if not candidates:
        raise InvalidPolygon(
            "the area with its holes produced no lane: every lane would bring a UAV into a no-fly hole"
        )
    best = min(candidates, key=lambda c: c.objective)
    info = CellPlan(
        cells=best.shapes,
        fill_lanes=best.fill_lanes,
        unreachable=to_map(best.band, frame),
        residual=to_map(best.residual, frame),
        layout=best.variant.layout,
    )
    return best.plan, info


def _respace_route(a: LineRegion, b: LineRegion, p: np.ndarray, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """A transit from ``p`` (line a) to ``q`` (line b) with the re-space point X on it, where
    the leader clears the holes for line a, line b and every line between (each camera's span
    between its two offsets swept over the grown holes; convex hulls, so never less). Narrowing,
    the path runs round the narrower line's K' to q and X is its last such point (walking back
    from q in 1 m steps), reached round line a's K'; widening, the mirror image. Returns the
    interior points of the transit (X among them unless X = q) and X."""
    narrowing = b.swath < a.swath
    inner, outer = (b, a) if narrowing else (a, b)  # the narrower line's path, the wider's detour
    path = [np.asarray(p, float), *inner.route(p, q), np.asarray(q, float)]
    if not narrowing:
        path = path[::-1]  # widening: walk from p, the narrow end (the search below walks to path[0])
    zone = a.zone
    blocked = None
    if not zone.is_empty:
        hulls = [
            translate(part, 0.0, -float(ca)).union(translate(part, 0.0, -float(cb))).convex_hull
            for part in parts(zone)
            for ca, cb in zip(a.offsets, b.offsets, strict=True)
        ]
        blocked = filled(unary_union(hulls).buffer(CLEARANCE, quad_segs=2))
        shapely.prepare(blocked)
    p, q = np.asarray(p, float), np.asarray(q, float)
    for k in range(len(path) - 1, 0, -1):  # from the far end of the walk backwards
        u, v = path[k - 1], path[k]
        length = float(np.hypot(*(v - u)))
        steps = np.arange(0.0, length, 1.0)
        pts = v + (u - v) * (steps / max(length, 1e-12))[:, None]
        clear = np.hypot(*(pts - p).T) >= 1.0
        if blocked is not None:
            clear &= ~shapely.intersects(blocked, shapely.points(pts))
        if not clear.any():
            continue
        x = pts[int(np.argmax(clear))]
        at_q = float(np.hypot(*(x - q))) <= 1e-6
        try:
            detour = outer.router.route(p, x) if narrowing else outer.router.route(x, q)
        except NoRoute:
            continue
        if narrowing:  # p -> round line a's K' -> X -> the narrower line's path on to q
            return [*detour, *([] if at_q else [x]), *path[k:-1]], x
        # widening (the path reversed, q ... p): p -> the narrower line's path to X -> X -> on to q
        return [*path[k:-1][::-1], *([] if at_q else [x]), *detour], x
    raise InvalidPolygon(
        f"no point of the transit between lines of L = {a.swath:.1f} m and L = {b.swath:.1f} m lets the line "
        "re-space clear of the no-fly holes"
    )


def _assemble(
    frames: CellFrames,
    blocks: list[list[LanePiece]],
    start_local,
    polygon: np.ndarray,
    spacing: float,
    route: bool = True,
) -> CoveragePlan:
    """The waypoints of ``blocks`` in the order of ``order_blocks``, lanes alternating (each
    along its own frame's axis), with the transits routed round K' (of the line of the lanes
    they join), a re-space point on each transit between lanes of different swaths and a
    turning point on each between lanes of different directions."""
    sw = frames.sweeps[0].nominal
    frame = sw.frame
    lane_blocks = [
        LaneBlock(
            np.array([p.centre for p in blk]), np.array([[p.lo, p.hi] for p in blk]), frames.to_common(blk[0].frame)
        )
        for blk in blocks
    ]
    order = order_blocks(lane_blocks, start_local, exact=route)
    pts: list[np.ndarray] = []  # per lane, its waypoints (plan frame)
    lane_ids: list[np.ndarray] = []
    lanes: list[Lane] = []
    swaths: list[float] = []
    keys: list[int] = []
    respace: list[int] = []
    first = 0
    last: np.ndarray | None = None  # plan frame
    for b, rev in order:
        blk = blocks[b][::-1] if rev else blocks[b]
        for piece in blk:
            c, lo, hi, swath, k = piece.centre, piece.lo, piece.hi, piece.swath, piece.frame
            index = len(lanes)
            direction = 1 if index % 2 == 0 else -1
            a = lane_stations(((lo, hi),), spacing, direction)
            lane = frames.common(k, np.column_stack([a, np.full(a.size, c)]))
            if last is not None and np.hypot(*(lane[0] - last)) <= 1e-6:
                if len(lane) == 1:
                    continue  # a point lane where the last one ended: nothing to fly
                lane = lane[1:]  # the lane starts where the last one ended
            x = None
            if last is not None and route:
                entry = lane[0]
                if k != keys[-1]:
                    via, x = turn_route(frames, (keys[-1], swaths[-1]), (k, swath), last, entry)
                elif swath == swaths[-1]:
                    ends = frames.own(k, np.array([last, entry]))
                    via = list(frames.common(k, np.array(frames[k, swath].route(ends[0], ends[1])).reshape(-1, 2)))
                else:
                    ends = frames.own(k, np.array([last, entry]))
                    via_k, x_k = _respace_route(frames[k, swaths[-1]], frames[k, swath], ends[0], ends[1])
                    via = list(frames.common(k, np.array(via_k).reshape(-1, 2)))
                    x = frames.common(k, x_k[None, :])[0]
                if via:
                    via_pts = densify([last, *via, entry], spacing)[1:-1]
                    via_pts = via_pts[np.hypot(*(via_pts - entry).T) > 1e-6]
                    lane = np.concatenate([via_pts, lane])
            if x is not None:
                at = np.flatnonzero(np.hypot(*(lane - x).T) < 1e-6)
                respace.append(first + int(at[0]))
            pts.append(lane)
            lane_ids.append(np.full(len(lane), index))
            lanes.append(Lane(index, float(c), direction, ((float(lo), float(hi)),), first, len(lane)))
            swaths.append(float(swath))
            keys.append(int(k))
            first += len(lane)
            last = lane[-1]
    xy_local, lane_of = np.concatenate(pts), np.concatenate(lane_ids)
    xy = frame.to_map(xy_local[:, 0], xy_local[:, 1])
    axes = np.array([frame.yaw + frames.turns[k] for k in keys])
    headings = axis_headings(axes, np.array([ln.direction for ln in lanes]), lane_of)
    fitted = route and any(abs(v - sw.swath) > 1e-9 for v in swaths)
    turned = route and any(k != 0 for k in keys)
    return CoveragePlan(
        np.asarray(polygon, float),
        frame,
        float(sw.swath),
        float(spacing),
        tuple(lanes),
        xy,
        headings,
        lane_of,
        tuple(swaths) if fitted else (),
        tuple(respace) if fitted or turned else (),
        tuple(float(v) for v in axes) if turned else (),
    )
