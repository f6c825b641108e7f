"""Coverage of an area with holes (SPEC section 11): cells, each in its own direction, lanes
that keep the line clear, fill lanes, and transits round the no-fly zones.

Everything is computed in sweep frames (along a, across c) with exact polygons (shapely): the
plan's, and one per other direction a cell is swept in; waypoints are assembled in the plan's.
This module chooses the layout and assembles the waypoints; ``core/sweep_geometry.py`` holds one
line's geometry in one frame (K', cells, lanes, fills, transits), ``core/directions.py`` the
frames, the cells' own directions and the turning points.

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
- **A line fitted to a cell** (core/respace.py): the cell's n lanes flown by a line narrowed
  to tile it (``fitted_swath``), lower, where that images more of the cell and its band than the
  whole line (a corridor between holes the whole line cannot enter); each lane then has its
  own swath and a transit between two swaths a re-space point (``_respace_route``) where the
  leader holds while the line re-spaces, clear of the holes for both lines and all between.
- **Each cell in its own direction.** Beside the decomposition in the plan's frame, full plans
  cut one in the frame of each no-fly hole's longest edge (``hole_axes``), so that a corridor
  between two holes is one cell whatever angle the plan's lanes cross it at. Each cell is swept
  along its decomposition's axis, its own longest edge (``cell_axis``) or the plan's, each with
  its own sweep (K' of the line turned to that axis) and fitted line, whichever images the most
  of it and its band, then flies least (``_own_direction_lanes``). Lanes keep alternating over
  the whole plan, each along its own axis (``_Frames`` holds the frames; a block's ends are
  mapped into the plan frame for the order). Between lanes of different axes a **turning point**
  (``_turn_route``) on the transit lets the line turn about the still leader: no camera can
  reach a margin there whatever the axis (the leader is farther than the line's half width).
- **Layouts**, all planned and the best kept (nothing left unimaged outside the margin band,
  then the least of the band, then the whole line over fitted ones, then the shorter path plus
  a U-turn per lane and L |turn| per turn): the cells above, with and without fitted lines and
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

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.affinity import translate
from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union

from ...errors import InvalidPolygon
from ..mission.geometry import MissionGeometry
from .directions import Frames, hole_axes, own_direction_lanes, turn_route
from .lanes import CoveragePlan, Lane, SweepFrame, axis_headings
from .line_region import CLEARANCE, Cell, Sweep, fitted_cell_lanes, min_line_swath, to_map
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


def _blocks(lanes: list[tuple]) -> list[list[tuple[float, float, float, float, int]]]:
    """Blocks of (c, lo, hi, L, k) lanes of one cell (or of the strips): runs of consecutive
    lanes that are one piece each; a lane cut in pieces by a hole makes each piece a block."""
    blocks: list[list[tuple[float, float, float, float, int]]] = []
    run: list[tuple[float, float, float, float, int]] = []
    for c, pieces, swath, k in sorted((ln for ln in lanes if ln[1]), key=lambda ln: ln[0]):
        if len(pieces) == 1:
            run.append((c, pieces[0][0], pieces[0][1], swath, k))
            continue
        if run:
            blocks.append(run)
            run = []
        blocks.extend([[(c, lo, hi, swath, k)] for lo, hi in pieces])
    if run:
        blocks.append(run)
    return blocks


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
    frames = Frames(geometry, frame, region)
    sweeps = frames.sweeps[0]
    sw = sweeps.nominal
    polygon, swath = geometry.polygon, geometry.swath
    start_local = None
    if start is not None:
        a, c = frame.to_local(np.asarray(start, dtype=float)[None, :])
        start_local = np.array([a[0], c[0]])
    min_area = max(1.0, 1e-9 * sw.required.area)
    min_swath = min_line_swath(geometry)
    # Layouts: the plan frame's cells (the whole line; fitted lines; each cell along its own
    # direction), the strips, and, in full plans, the cells of decompositions cut along the
    # no-fly holes' edges, each cell along its own direction. Fitted cells and own directions
    # only in full plans: a sketch ranks directions, without fill lanes its coverage says
    # little, and a narrower line images the same lanes.
    decompositions = [0]
    if not quick:
        decompositions += [k for k in dict.fromkeys(frames.add(yaw) for yaw in hole_axes(geometry)) if k != 0]
    variants = [(0, "cells", False, False), (0, "strips", False, False)]
    if not quick:
        variants += [(0, "cells", True, False), (0, "cells", True, True)]
        variants += [(k, "cells", True, turn) for k in decompositions[1:] for turn in (False, True)]
    cells_of: dict[int, list[Cell]] = {}
    whole_of: dict[int, list[list[tuple]]] = {}
    options = []
    for kd, layout, fit, turn in variants:
        if layout == "cells":
            if kd not in cells_of:
                swd = frames.sweeps[kd].nominal
                cells_of[kd] = swd.cells()
                whole_of[kd] = [[(c, p, swath, kd) for c, p in swd.cell_lanes(cell)] for cell in cells_of[kd]]
            cells, lanes_of = cells_of[kd], whole_of[kd]
            if fit:
                lanes_of = [
                    [
                        (c, p, L, kd)
                        for c, p, L in fitted_cell_lanes(frames.sweeps[kd], cell, [ln[:3] for ln in w], min_swath)
                    ]
                    for cell, w in zip(cells, lanes_of, strict=True)
                ]
            if turn:
                lanes_of = [
                    own_direction_lanes(frames, cell, kd, w, min_swath) for cell, w in zip(cells, lanes_of, strict=True)
                ]
        else:
            lanes_of = [[(c, p, swath, 0) for c, p in sw.strip_lanes()]]
        lanes = [ln for group in lanes_of for ln in group]
        fitted = any(L != swath for _, _, L, _ in lanes)
        turned = any(k != 0 for *_, k in lanes)
        if kd == 0 and ((fit and not turn and not fitted) or (turn and not turned)):
            continue  # the same as a variant before it
        imaged = unary_union(
            [frames.shape_common(k, frames[k, L].imaged(c, p)) for c, p, L, k in lanes if p] or [Polygon()]
        )
        # Fill lanes along the decomposition's direction (a turn less per fill lane).
        swd = frames.sweeps[kd].nominal
        fills = [] if quick else swd.fill(frames.shape_own(kd, imaged), min_area)
        imaged = unary_union([imaged] + [frames.shape_common(kd, swd.imaged(c, p)) for c, p in fills])
        blocks = [b for group in lanes_of for b in _blocks(group)] + [
            [(c, lo, hi, swath, kd)] for c, pieces in fills for lo, hi in pieces
        ]
        if not blocks:
            continue
        try:
            plan = _assemble(frames, blocks, start_local, polygon, spacing, route=not quick)
        except InvalidPolygon:
            if fitted or any(ln[4] != 0 for blk in blocks for ln in blk):
                continue  # no clear re-space or turning point: the whole line along the plan's direction
            raise
        out, band = sw.residual(imaged)
        axes = np.asarray(plan.lane_axes) if plan.lane_axes else np.zeros(1)
        cost = plan.path_length + swath * len(plan.lanes) + swath * float(np.abs(np.diff(axes)).sum())
        # Coverage first (nothing left outside the band, then the least of the band), then the
        # whole line (a narrower one only where it images more: no holds), then cost.
        key = (out.area > min_area, round(band.area / (swath * sw.reach)), fitted, cost)
        shapes = (
            tuple(to_map(cell.shape, frames.sweeps[kd].nominal.frame) for cell in cells)
            if layout == "cells"
            else (to_map(sw.required, frame),)
        )
        options.append((key, layout, plan, len(fills), out, band, shapes))
    if not options:
        raise InvalidPolygon(
            "the area with its holes produced no lane: every lane would bring a UAV into a no-fly hole"
        )
    _, layout, plan, n_fill, out, band, shapes = min(options, key=lambda o: o[0])
    info = CellPlan(
        cells=shapes,
        fill_lanes=n_fill,
        unreachable=to_map(band, frame),
        residual=to_map(out, frame),
        layout=layout,
    )
    return plan, info


def _respace_route(a: Sweep, b: Sweep, p: np.ndarray, q: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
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
    frames: Frames, blocks, start_local, polygon: np.ndarray, spacing: float, route: bool = True
) -> CoveragePlan:
    """The waypoints of ``blocks`` in the order of ``order_blocks``, lanes alternating (each
    along its own frame's axis), with the transits routed round K' (of the line of the lanes
    they join), a re-space point on each transit between lanes of different swaths and a
    turning point on each between lanes of different directions."""
    sw = frames.sweeps[0].nominal
    frame = sw.frame
    lane_blocks = [
        LaneBlock(
            np.array([b[0] for b in blk]), np.array([[b[1], b[2]] for b in blk]), frames.to_common(int(blk[0][4]))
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
        for c, lo, hi, swath, k in blk:
            index = len(lanes)
            direction = 1 if index % 2 == 0 else -1
            n = max(1, math.ceil((hi - lo) / spacing - 1e-9))
            a = np.linspace(lo, hi, n + 1)
            if direction < 0:
                a = a[::-1]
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
