"""The geometry of one line in one sweep frame (SPEC section 11): where the leader may be (K'),
the boustrophedon cells of the area with holes, each cell's lanes (the whole line's, or a line
fitted to the cell), the paper's strips, fill lanes and the line's transits. ``core/cells.py``
plans with it; ``core/directions.py`` turns it to a cell's own direction.

Everything is in the sweep frame (along a, across c) with exact polygons (shapely).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.affinity import affine_transform, translate
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from ...errors import InvalidPolygon
from ..mission.geometry import MissionGeometry, line_centres
from ..mission.holes import no_fly_zone, required_area
from .lanes import SweepFrame
from .route import NoRoute, Router, filled, parts

CLEARANCE = 1.0  # [m] kept between the leader's lanes and K' beyond the margin itself
OVERLAP = 0.02  # neighbouring lanes of a fitted cell overlap by this share of L_c (the turns round the corners)
SLACK = 0.05  # [m] a fitted line's camera next to a hole flies this far inside its cell's edge (room to fly)
MAX_FILL_LANES = 400


@dataclass(frozen=True)
class Cell:
    """A cell of the decomposition (sweep frame): its shape, cross-track bounds, and whether
    the low / high side is a cut at a no-fly hole."""

    shape: Polygon
    lo: float
    hi: float
    near: bool
    far: bool


@dataclass(frozen=True)
class CellLane:
    """A lane of a cell (or of the strips) in its sweep frame: the leader's cross-track offset
    ``centre``, the along-track ``pieces`` it flies (the lane minus where the line would enter
    K'), the ``swath`` of the line flying it and the key of its sweep ``frame`` (0 the plan's
    own; see ``directions.CellFrames``)."""

    centre: float
    pieces: tuple[tuple[float, float], ...]
    swath: float
    frame: int = 0

    def split(self) -> list[LanePiece]:
        """Its pieces, each one flown in one go."""
        return [LanePiece(self.centre, lo, hi, self.swath, self.frame) for lo, hi in self.pieces]


@dataclass(frozen=True)
class LanePiece:
    """One piece of a lane flown in one go (leader's cross-track offset, along-track extent,
    swath, sweep frame): what the order strings into blocks."""

    centre: float
    lo: float
    hi: float
    swath: float
    frame: int = 0


def flown(lanes: list[CellLane]) -> float:
    """The flown length of ``lanes``: their pieces plus a U-turn of L each."""
    return sum(hi - lo + lane.swath for lane in lanes for lo, hi in lane.pieces)


def local(geom, frame: SweepFrame):
    """A map-frame geometry in the sweep frame (a, c)."""
    al, ac, o = frame.along, frame.across, frame.origin
    return affine_transform(geom, [al[0], al[1], ac[0], ac[1], -float(o @ al), -float(o @ ac)])


def to_map(geom, frame: SweepFrame):
    """A sweep-frame geometry (a, c) in the map frame."""
    al, ac, o = frame.along, frame.across, frame.origin
    return affine_transform(geom, [al[0], ac[0], al[1], ac[1], float(o[0]), float(o[1])])


def leader_obstacle(zone_local, offsets: np.ndarray):
    """K' = union_i (K - c_i): where the leader would put a camera centre in K."""
    if zone_local.is_empty:
        return zone_local
    return unary_union([translate(zone_local, 0.0, -float(c)) for c in offsets])


class LineRegion:
    """What one line of a given swath can fly in one sweep frame: the area it must image, the
    no-fly zone its centre must keep out of, and its lanes' reach (the plan's geometry in that
    frame; ``SweepFrame`` is the frame itself, ``coverage.sweep`` the choice of direction)."""

    def __init__(
        self,
        geometry: MissionGeometry,
        frame: SweepFrame,
        region=None,
        slack: float = 0.0,
        base: LineRegion | None = None,
        key: int = 0,
    ) -> None:
        """``base``: the sweep of the same area and holes for another swath, whose required area
        and no-fly zone this one shares (only the line differs); ``key``: the frame's key, which
        its lanes carry."""
        polygon, holes, margin, swath = geometry.polygon, geometry.holes, geometry.hole_margin, geometry.swath
        self.slack, self.margin, self.key = slack, margin, key
        footprint_width = float(geometry.line.footprint_width(geometry.surveillance_length))
        self.frame = frame
        self.swath = swath
        self.reach = 0.5 * footprint_width  # along-track half footprint
        self.offsets = line_centres(geometry.fleet_size, swath)  # the set is symmetric: F or c alike
        if base is not None:
            self.required, self.zone, self.zone_map = base.required, base.zone, base.zone_map
        else:
            required = required_area(polygon, holes)
            if region is not None:  # a re-fly: only its gaps
                required = required.intersection(region)
            self.required = local(required, frame)
            self.zone_map = no_fly_zone(holes, margin)
            self.zone = local(self.zone_map, frame)
        # Lanes stop at K' with CLEARANCE (``obstacle``); transits may not cut K' with half of
        # it (the router), so a lane's end is always a valid start of a transit.
        # A pocket K' encloses (between holes closer than the line is wide) cannot be reached
        # by the leader: it counts as K' (its area is left to a narrower line: a fitted cell's, the re-fly's).
        self.hard = filled(leader_obstacle(self.zone, self.offsets))
        self.obstacle = filled(self.hard.buffer(CLEARANCE, quad_segs=2)) if not self.hard.is_empty else self.hard
        self._obstacle = self.obstacle if not self.obstacle.is_empty else None
        if self._obstacle is not None:
            shapely.prepare(self.obstacle)
        self._blocked: dict[float, list[tuple[float, float]]] = {}
        self.router = Router(self.hard, CLEARANCE)  # transits of this line
        a0, c0, a1, c1 = self.required.bounds
        span = max(a1 - a0, c1 - c0, swath)
        self.a_lo, self.a_hi = a0 - 2.0 * span, a1 + 2.0 * span
        self.tol = 1e-9 * max(1.0, span)

    # --- lanes
    def blocked(self, c: float) -> list[tuple[float, float]]:
        """Along-track intervals where a leader at cross-track c puts a camera in K'."""
        return self.blocked_many([c])[0]

    def blocked_many(self, cs) -> list[list[tuple[float, float]]]:
        """``blocked`` for every cross-track c of ``cs`` (one vectorised intersection; each c
        computed once per line: the fill asks for the same ones again and again)."""
        if self._obstacle is None:
            return [[] for _ in cs]
        todo = sorted({float(c) for c in cs if float(c) not in self._blocked})
        if todo:
            c_arr = np.asarray(todo)
            lines = shapely.linestrings(
                np.stack(
                    [np.full(len(c_arr), self.a_lo), c_arr, np.full(len(c_arr), self.a_hi), c_arr], axis=1
                ).reshape(-1, 2, 2)
            )
            hits = shapely.intersects(self.obstacle, lines)
            cut = shapely.intersection(self.obstacle, lines[hits]) if hits.any() else []
            cuts = iter(cut)
            for c, hit in zip(todo, hits, strict=True):
                spans = []
                if hit:
                    geom = next(cuts)
                    for g in getattr(geom, "geoms", [geom]):
                        if g.is_empty:
                            continue
                        xs = (
                            np.asarray(g.coords)[:, 0] if hasattr(g, "coords") else np.array([g.bounds[0], g.bounds[2]])
                        )
                        spans.append((float(xs.min()), float(xs.max())))
                self._blocked[c] = sorted(spans)
        return [self._blocked[float(c)] for c in cs]

    def pieces(self, target, c: float) -> list[tuple[float, float]]:
        """The lane at cross-track c over the along-track extent of ``target``, minus where
        the line is blocked."""
        if target.is_empty:
            return []
        a0, _, a1, _ = target.bounds
        out = [(a0, a1)]
        for s, e in self.blocked(c):
            nxt = []
            for lo, hi in out:
                if e <= lo or s >= hi:
                    nxt.append((lo, hi))
                    continue
                if s > lo:
                    nxt.append((lo, s))
                if e < hi:
                    nxt.append((e, hi))
            out = nxt
        return [self._lengthen(lo, hi, c) for lo, hi in out if hi - lo > 1e-3]

    def _lengthen(self, lo: float, hi: float, c: float) -> tuple[float, float]:
        """A lane piece grown to at least the footprint's along-track width where the line
        stays clear: a lane of a few decimetres would cost the trajectory a stop for nothing."""
        need = 2.0 * self.reach - (hi - lo)
        if need <= 0.0:
            return lo, hi
        free_lo, free_hi = self.a_lo, self.a_hi
        for s, e in self.blocked(c):
            if e <= lo:
                free_lo = max(free_lo, e)
            elif s >= hi:
                free_hi = min(free_hi, s)
        new_lo = max(free_lo, lo - 0.5 * need)
        new_hi = min(free_hi, new_lo + 2.0 * self.reach)
        return max(free_lo, min(new_lo, new_hi - 2.0 * self.reach)), new_hi

    def imaged(self, c: float, pieces) -> Polygon:
        """What the line imaged flying ``pieces`` at cross-track c (the footprints' union)."""
        half = 0.5 * self.swath
        return unary_union([box(s - self.reach, c - half, e + self.reach, c + half) for s, e in pieces])

    def lane(self, c: float, pieces) -> CellLane:
        """The lane of this line at cross-track c over ``pieces``."""
        return CellLane(float(c), tuple(pieces), self.swath, self.key)

    # --- cells
    def cells(self) -> list[Cell]:
        """The cells of the boustrophedon decomposition of what may hold the leader's lanes:
        the required area out of K (the margin band is imaged from outside it), with their
        cross-track bounds and which of them are cuts at a no-fly hole (see ``extent``)."""
        kept = self.zone.buffer(CLEARANCE, quad_segs=2) if not self.zone.is_empty else self.zone
        region = self.required.difference(kept) if not kept.is_empty else self.required
        _, c_min, _, c_max = region.bounds
        cuts = {c_min, c_max}
        at_hole: set[float] = set()
        for part in parts(kept):
            _, lo, _, hi = part.bounds
            inside = {v for v in (lo, hi) if c_min < v < c_max}
            cuts |= inside
            at_hole |= inside
        cuts = sorted(cuts)
        slabs: list[list[Polygon]] = []
        for u, v in itertools.pairwise(cuts):
            if v - u <= self.tol:
                continue
            part = region.intersection(box(self.a_lo, u, self.a_hi, v))
            slabs.append([p for p in parts(part) if p.area > self.tol])
        cells: list[list[Polygon]] = []
        open_chains: dict[int, int] = {}  # piece index in the last slab -> cell index
        for j, slab in enumerate(slabs):
            up: dict[int, int] = {}
            prev = slabs[j - 1] if j else []
            touch = [[q_i for q_i, q in enumerate(slab) if p.intersection(q).length > 1e-6] for p in prev]
            below = {q_i: [p_i for p_i in range(len(prev)) if q_i in touch[p_i]] for q_i in range(len(slab))}
            for q_i, piece in enumerate(slab):
                parents = below[q_i]
                if len(parents) == 1 and len(touch[parents[0]]) == 1 and parents[0] in open_chains:
                    k = open_chains[parents[0]]
                    cells[k].append(piece)
                else:
                    cells.append([piece])
                    k = len(cells) - 1
                up[q_i] = k
            open_chains = up
        out = []
        for pieces in cells:
            cell = unary_union(pieces)
            _, lo, _, hi = cell.bounds
            near = any(abs(v - lo) <= 1e-6 for v in at_hole)
            far = any(abs(v - hi) <= 1e-6 for v in at_hole)
            out.append(Cell(cell, lo, hi, near, far))
        return out

    def extent(self, cell: Cell) -> tuple[float, float]:
        """The cross-track extent the lanes of ``cell`` tile with this line: a side at a hole
        extended by half a camera's swath l / 2 (the camera next to it flies on the margin and
        its clearance; a fitted line ``SLACK`` inside, so that it fits between two holes)."""
        half = 0.5 * self.swath / len(self.offsets) - self.slack
        return cell.lo - (half if cell.near else 0.0), cell.hi + (half if cell.far else 0.0)

    def fitted_swath(self, cell: Cell, min_swath: float) -> float:
        """The swath that tiles ``cell`` with whole lanes: L_c = w / n for the n = ceil(w / L)
        lanes of the full line (``OVERLAP`` between neighbours), its sides at holes extended by
        L_c / (2N); not below
        ``min_swath`` (the lowest altitude), and L itself when within 5 % of it."""
        n_fleet = len(self.offsets)
        lo, hi = self.extent(cell)
        n = max(1, math.ceil((hi - lo) / self.swath - 1e-9))
        sides = int(cell.near) + int(cell.far)
        fitted = (cell.hi - cell.lo - SLACK * sides) / (n - sides / (2.0 * n_fleet) - OVERLAP * (n - 1))
        if fitted >= 0.95 * self.swath or fitted < min_swath:
            return self.swath
        return float(fitted)

    def cell_lanes(self, cell: Cell) -> list[CellLane]:
        """The lanes of one cell, this line's."""
        L = self.swath
        lo, hi = self.extent(cell)
        cell = cell.shape
        w = hi - lo
        n = max(1, math.ceil(w / L - 1e-9))
        if n > 1:
            centres = np.linspace(lo + 0.5 * L, hi - 0.5 * L, n)
            return [self.lane(c, self._lane(cell, float(c), lo, hi)) for c in centres]
        best = None
        for c in (0.5 * (lo + hi), lo + 0.5 * L, hi - 0.5 * L):
            pieces = self._lane(cell, c, lo, hi)
            gain = cell.intersection(self.imaged(c, pieces)).area if pieces else 0.0
            if best is None or gain > best[0] + 1e-6:
                best = (gain, c, pieces)
        return [self.lane(best[1], best[2])]

    def _lane(self, cell, c: float, lo: float, hi: float) -> list[tuple[float, float]]:
        half = 0.5 * self.swath
        target = cell.intersection(box(self.a_lo, max(lo, c - half), self.a_hi, min(hi, c + half)))
        return self.pieces(target, c)

    def strip_lanes(self) -> list[CellLane]:
        """The paper's strips over the whole area (L apart from its first edge), each lane cut
        where the line would enter K': the alternative to cells when holes are small."""
        _, c_min, _, c_max = self.required.bounds
        n = max(1, math.ceil((c_max - c_min) / self.swath - 1e-9))
        half = 0.5 * self.swath
        lanes = []
        for k in range(n):
            c = c_min + (k + 0.5) * self.swath
            target = self.required.intersection(box(self.a_lo, c - half, self.a_hi, c + half))
            lanes.append(self.lane(c, self.pieces(target, c)))
        return lanes

    # --- fill
    def residual(self, imaged):
        """(outside the margin band, inside it) of the required area not in ``imaged``."""
        left = self.required.difference(imaged)
        if self.zone.is_empty:
            return left, Polygon()
        return left.difference(self.zone), left.intersection(self.zone)

    def fill(self, imaged, min_area: float) -> list[CellLane]:
        """Fill lanes for what is left (greedy, see the module doc): first everything outside the
        margin band, then the band where a camera on its edge can still reach a camera
        footprint's worth of it (``band_gain``); slivers below that are not worth a lane."""
        lanes: list[CellLane] = []
        stuck: set[tuple[float, float, float, float]] = set()
        cam = self.swath / len(self.offsets)
        band_gain = max(min_area, 0.5 * cam * self.reach)
        while len(lanes) < MAX_FILL_LANES:
            out, band = self.residual(imaged)
            todo = [(p, min_area) for p in parts(out) if p.area > min_area]
            todo += [(p, band_gain) for p in parts(band) if p.area > band_gain]
            todo = [(p, need) for p, need in todo if tuple(round(b, 6) for b in p.bounds) not in stuck]
            if not todo:
                break
            g, need = max(todo, key=lambda pn: (pn[1] == min_area, pn[0].area))
            best = self._best_fill_lane(g, cam)
            if best is None or best[0] <= need:
                stuck.add(tuple(round(b, 6) for b in g.bounds))
                continue
            lanes.append(self.lane(best[1], best[2]))
            imaged = unary_union([imaged, self.imaged(best[1], best[2])])
        return lanes

    def _best_fill_lane(self, g, cam: float) -> tuple[float, float, list[tuple[float, float]]] | None:
        """(gain, c, pieces) of the fill lane that images most of ``g``: each camera of the line
        over 9 cross-track marks of g (its edges, a camera's width in from them, between);
        the first of the best wins. Candidates are evaluated in vectorised shapely calls."""
        _, g0, _, g1 = g.bounds
        marks = np.concatenate([np.linspace(g0, g1, 7), [g0 + 0.5 * cam, g1 - 0.5 * cam]])
        cs = [float(gc - ci) for ci in self.offsets for gc in marks]
        half = 0.5 * self.swath
        c_arr = np.asarray(cs)
        targets = shapely.intersection(g, shapely.box(self.a_lo, c_arr - half, self.a_hi, c_arr + half))
        self.blocked_many(cs)
        lanes = [(c, self.pieces(t, c)) for c, t in zip(cs, targets, strict=True)]
        shapes = [self.imaged(c, pieces) for c, pieces in lanes if pieces]
        if not shapes:
            return None
        gains = shapely.area(shapely.intersection(g, np.asarray(shapes, dtype=object)))
        with_pieces = [lane for lane in lanes if lane[1]]
        k = int(np.argmax(gains))  # the first of the largest, as the scan in order kept it
        return float(gains[k]), with_pieces[k][0], with_pieces[k][1]

    # --- transits
    def route(self, p: np.ndarray, q: np.ndarray) -> list[np.ndarray]:
        """Interior points of the shortest path p -> q that keeps the leader out of K'."""
        try:
            return self.router.route(p, q)
        except NoRoute:
            raise InvalidPolygon(
                "no transit keeps the line clear of the no-fly holes between two cells (a hole with its margin "
                "closes the way): lower area.hole_margin or move the hole"
            ) from None


def min_line_swath(geometry: MissionGeometry) -> float:
    """The narrowest line the envelope allows: every camera at the lowest altitude."""
    env = geometry.envelope
    if env.min_altitude <= 0.0:
        return 1e-3 * geometry.swath
    return float(geometry.fleet_size * geometry.line.share(env.min_altitude))


class LineRegions:
    """The ``LineRegion`` of one plan's frame for each swath its lanes fly at."""

    def __init__(self, geometry: MissionGeometry, frame: SweepFrame, region, key: int = 0) -> None:
        self._geometry, self._frame, self._region, self._key = geometry, frame, region, key
        self.nominal = LineRegion(geometry, frame, region, key=key)
        self._by_swath = {self.nominal.swath: self.nominal}

    def __getitem__(self, swath: float) -> LineRegion:
        if swath not in self._by_swath:
            geometry = replace(self._geometry, swath=swath)
            self._by_swath[swath] = LineRegion(
                geometry, self._frame, self._region, SLACK, base=self.nominal, key=self._key
            )
        return self._by_swath[swath]


def fitted_cell_lanes(sweeps: LineRegions, cell: Cell, lanes: list[CellLane], min_swath: float) -> list[CellLane]:
    """The lanes of one cell: ``lanes``, the whole line's, or those of the line
    fitted to the cell (``fitted_swath``) where that images more of it (a corridor the whole
    line cannot enter, a cell narrower than the line); elsewhere the whole line's overlapping
    lanes image it as well without the re-spacing holds."""
    sw = sweeps.nominal
    fitted = sw.fitted_swath(cell, min_swath)
    if fitted == sw.swath:
        return lanes
    narrow = sweeps[fitted]
    alt = narrow.cell_lanes(cell)

    # What they image of the cell and of the margin band beside it.
    near = sw.required.intersection(cell.shape.buffer(sw.margin + 2.0 * CLEARANCE, quad_segs=2))

    def gain(sweep: LineRegion, lns: list[CellLane]) -> float:
        shapes = [sweep.imaged(ln.centre, ln.pieces) for ln in lns if ln.pieces]
        return near.intersection(unary_union(shapes)).area if shapes else 0.0

    if gain(narrow, alt) > gain(sw, lanes) + max(1.0, 0.01 * cell.shape.area):  # worth the re-spacing
        return alt
    return lanes
