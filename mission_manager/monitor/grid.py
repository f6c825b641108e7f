"""A raster of the surveillance area that accumulates camera footprints.

Every cell centre inside the polygon is a sample point of the area. A footprint is the
rectangle l x w on the ground below a camera at altitude h (l = 2 h tan(alpha/2) across the
camera's x axis, w = 2 h tan(beta/2) along its heading); the ground swept between two
consecutive poses is the convex hull of the two rectangles. For each point the grid keeps the
finest ground sample distance it was imaged at; per instant it counts points seen by more than
one camera (simultaneous overlap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .ground import Ground


def rectangle(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    """Corners (4, 2) of a footprint centred at (x, y): ``width`` along the heading ``yaw``,
    ``length`` across it."""
    along = np.array([math.cos(yaw), math.sin(yaw)])
    across = np.array([math.sin(yaw), -math.cos(yaw)])
    hl, hw = length / 2.0, width / 2.0
    c = np.array([x, y])
    return np.array(
        [
            c + hl * across + hw * along,
            c - hl * across + hw * along,
            c - hl * across - hw * along,
            c + hl * across - hw * along,
        ]
    )


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of a few points (monotone chain, on plain floats: the monitor
    calls it for every pose)."""
    pts = sorted({(round(float(x), 9), round(float(y), 9)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and (
                (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1]) - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0]) <= 0
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def inside_convex(poly: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Points (x, y) inside (or on) the counter-clockwise convex polygon ``poly``."""
    ok = np.ones(x.shape, dtype=bool)
    n = len(poly)
    for k in range(n):
        ax, ay = poly[k]
        bx, by = poly[(k + 1) % n]
        ok &= (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= -1e-9
    return ok


def convex_rows(poly: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every row y of ``ys``, the x interval [lo, hi] the counter-clockwise convex polygon
    ``poly`` covers (lo > hi where the row misses it): a scanline, so that stamping a footprint
    costs one comparison per cell instead of one cross product per cell and edge."""
    a, b = poly, np.roll(poly, -1, axis=0)
    dy = b[:, 1] - a[:, 1]
    lo = np.full(len(ys), np.inf)
    hi = np.full(len(ys), -np.inf)
    y = ys[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[None, :, 0] + (y - a[None, :, 1]) * ((b[:, 0] - a[:, 0]) / dy)[None, :]
    spans = (np.minimum(a[:, 1], b[:, 1])[None, :] <= y + 1e-9) & (y - 1e-9 <= np.maximum(a[:, 1], b[:, 1])[None, :])
    crossing = spans & (dy != 0.0)[None, :]
    lo = np.where(crossing, x, np.inf).min(axis=1)
    hi = np.where(crossing, x, -np.inf).max(axis=1)
    flat = spans & (dy == 0.0)[None, :]  # a horizontal edge on the row: its whole extent
    if flat.any():
        ex_lo, ex_hi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
        lo = np.minimum(lo, np.where(flat, ex_lo[None, :], np.inf).min(axis=1))
        hi = np.maximum(hi, np.where(flat, ex_hi[None, :], -np.inf).max(axis=1))
    return lo, hi


def inside_polygon(poly: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Even-odd test for any simple polygon at the points (x, y), which broadcast: for a raster
    pass its column centres as a row and its row centres as a column, and each edge's crossing
    of a row is computed once per row instead of once per cell (the monitor's 3.6 million cells
    took it a second at start-up over a meshgrid; the result is the same, bit for bit)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    inside = np.zeros(np.broadcast_shapes(x.shape, y.shape), dtype=bool)
    n = len(poly)
    for k in range(n):
        ax, ay = poly[k]
        bx, by = poly[(k + 1) % n]
        if ay == by:
            continue
        crosses = (ay > y) != (by > y)
        xc = ax + (y - ay) * (bx - ax) / (by - ay)
        inside ^= crosses & (x < xc)
    return inside


@dataclass(frozen=True)
class CameraModel:
    """The nadir camera as the monitor measures it, over the ground it reads itself (SPEC
    section 14: ``area.terrain_file``; flat without one)."""

    horizontal_fov: float
    vertical_fov: float
    image_width_px: int
    ground: Ground | None = None  # the DEM this node read itself; None: flat at z = 0

    @cached_property
    def _per_metre(self) -> tuple[float, float]:
        """Footprint (across, along) per metre of altitude: 2 tan(fov / 2)."""
        return 2.0 * math.tan(self.horizontal_fov / 2.0), 2.0 * math.tan(self.vertical_fov / 2.0)

    def footprint(self, altitude: float) -> tuple[float, float]:
        """(l across track, w along track) at ``altitude``."""
        h = max(altitude, 0.0)
        across, along = self._per_metre
        return h * across, h * along

    def gsd(self, altitude: float) -> float:
        return self.footprint(altitude)[0] / self.image_width_px

    def on_ground(self, x: float, y: float, z: float, yaw: float) -> tuple[float, float, float, float, float]:
        """The footprint of a camera at (x, y, z) in map heading ``yaw`` on the ground: its
        centre (x, y), length across and width along track, and GSD (length / W_px). Over
        terrain the four edge rays (across and along, through the image's centre lines) are
        cast to where they first meet the ground (``Ground.reach``), and the footprint is the
        rectangle they span; flat, the centred rectangle of ``footprint(z)``."""
        if self.ground is None:
            length, width = self.footprint(z)
            return x, y, length, width, length / self.image_width_px
        s, c = math.sin(yaw), math.cos(yaw)
        dirs = np.array([[s, -c], [-s, c], [c, s], [-c, -s]])  # right, left, ahead, behind
        across, along = self._per_metre
        tans = np.array([across, across, along, along]) * 0.5
        r, lft, f, b = (float(v) for v in self.ground.reach(x, y, z, dirs, tans))
        if not all(math.isfinite(v) for v in (r, lft, f, b)):
            return x, y, 0.0, 0.0, math.inf  # a ray that never meets the ground: nothing imaged
        dx, dy = 0.5 * (r - lft), 0.5 * (f - b)
        length, width = r + lft, f + b
        return x + dx * s + dy * c, y - dx * c + dy * s, length, width, length / self.image_width_px


class CoverageGrid:
    def __init__(
        self,
        polygon: np.ndarray,
        camera: CameraModel,
        cell: float | None = None,
        max_cells: int = 4_000_000,
        holes: tuple[np.ndarray, ...] = (),
    ) -> None:
        self.polygon = np.asarray(polygon, dtype=float)
        self.camera = camera
        lo, hi = self.polygon.min(axis=0), self.polygon.max(axis=0)
        if cell is None:
            cell = max(0.5, math.sqrt(float(np.prod(hi - lo)) / max_cells))
        self.cell = cell
        self.origin = lo
        self.shape = (math.ceil((hi[1] - lo[1]) / cell) + 1, math.ceil((hi[0] - lo[0]) / cell) + 1)
        ys = lo[1] + (np.arange(self.shape[0]) + 0.5) * cell
        xs = lo[0] + (np.arange(self.shape[1]) + 0.5) * cell
        self.xs, self.ys = xs, ys
        self.mask = inside_polygon(self.polygon, xs[None, :], ys[:, None])
        for ring in holes:  # holes need no imaging (SPEC section 11)
            self.mask &= ~inside_polygon(np.asarray(ring, dtype=float), xs[None, :], ys[:, None])
        self.holes = tuple(np.asarray(r, dtype=float) for r in holes)
        self.best_gsd = np.full(self.shape, np.inf)
        self.overlap_max = 0.0  # largest area seen by 2+ cameras at one instant [m^2]
        self.overlap_sum = 0.0  # sum over instants of that area [m^2 x instants]
        self.instants = 0
        self._last: dict[int, tuple[np.ndarray, float]] = {}

    @property
    def cell_area(self) -> float:
        return self.cell * self.cell

    def _window(self, poly: np.ndarray) -> tuple[slice, slice]:
        lo = np.floor((poly.min(axis=0) - self.origin) / self.cell).astype(int)
        hi = np.ceil((poly.max(axis=0) - self.origin) / self.cell).astype(int) + 1
        return (slice(max(lo[1], 0), min(hi[1], self.shape[0])), slice(max(lo[0], 0), min(hi[0], self.shape[1])))

    def _stamp(self, poly: np.ndarray, gsd: float) -> tuple[tuple[slice, slice], np.ndarray] | None:
        rows, cols = self._window(poly)
        if rows.start >= rows.stop or cols.start >= cols.stop:
            return None
        lo, hi = convex_rows(poly, self.ys[rows])
        xs = self.xs[cols]
        hit = (xs[None, :] >= lo[:, None] - 1e-9) & (xs[None, :] <= hi[:, None] + 1e-9)
        view = self.best_gsd[rows, cols]
        np.minimum(view, np.where(hit, gsd, np.inf), out=view)
        return (rows, cols), hit

    def add(self, agent: int, x: float, y: float, z: float, yaw: float) -> None:
        """One pose of camera ``agent``: image the ground swept since its previous pose."""
        x, y, length, width, gsd = self.camera.on_ground(x, y, z, yaw)
        rect = rectangle(x, y, yaw, length, width)
        ground_gsd = gsd
        prev = self._last.get(agent)
        if prev is None:
            poly = convex_hull(rect)
        else:
            prev_rect, prev_gsd = prev
            poly = convex_hull(np.vstack([prev_rect, rect]))
            gsd = max(gsd, prev_gsd)  # the coarser of the two ends: conservative
        self._last[agent] = (rect, ground_gsd)
        if length > 0 and width > 0:
            self._stamp(poly, gsd)

    def add_instant(self, poses: np.ndarray) -> None:
        """Poses (N, 4: x, y, z, yaw) of every camera at one instant: measure the overlap."""
        polys = []
        for x0, y0, z, yaw in poses:
            x, y, length, width, _ = self.camera.on_ground(x0, y0, z, yaw)
            if length > 0 and width > 0:
                polys.append(convex_hull(rectangle(x, y, yaw, length, width)))
        if not polys:
            return
        rows, cols = self._window(np.vstack(polys))
        if rows.start >= rows.stop or cols.start >= cols.stop:
            return
        gx, gy = np.meshgrid(self.xs[cols], self.ys[rows])
        counts = np.zeros(gx.shape, dtype=np.int16)
        for poly in polys:
            counts += inside_convex(poly, gx, gy)
        area = float(((counts > 1) & self.mask[rows, cols]).sum()) * self.cell_area
        self.overlap_max = max(self.overlap_max, area)
        self.overlap_sum += area
        self.instants += 1

    def area_mask(self, polygon: np.ndarray) -> tuple[tuple[slice, slice], np.ndarray]:
        """Cells of the grid inside ``polygon`` (a window and its mask), computed once per area."""
        rows, cols = self._window(np.asarray(polygon, dtype=float))
        inside = inside_polygon(np.asarray(polygon, dtype=float), self.xs[cols][None, :], self.ys[rows][:, None])
        return (rows, cols), inside & self.mask[rows, cols]

    def summary(self, gsd_required: float) -> dict:
        inside = self.mask
        n = max(float(inside.sum()), 1.0)
        imaged = np.isfinite(self.best_gsd) & inside
        fine = (self.best_gsd <= gsd_required * (1 + 1e-9)) & inside
        return {
            "cell_m": self.cell,
            "polygon_area_m2": float(inside.sum()) * self.cell_area,
            "imaged_fraction": float(imaged.sum()) / n,
            "gap_area_m2": float((inside & ~imaged).sum()) * self.cell_area,
            "gap_fraction": float((inside & ~imaged).sum()) / n,
            "area_at_required_gsd_fraction": float(fine.sum()) / n,
            "required_gsd_m": gsd_required,
            "overlap_max_m2": self.overlap_max,
            "overlap_mean_m2": self.overlap_sum / max(self.instants, 1),
        }

    def area_summary(self, area: tuple[tuple[slice, slice], np.ndarray], gsd: float) -> dict:
        """How much of an area (from ``area_mask``, e.g. an inspection square within the
        polygon) was imaged at or below ``gsd``."""
        (rows, cols), mask = area
        best = self.best_gsd[rows, cols][mask]
        return {
            "inspection_area_m2": float(mask.sum()) * self.cell_area,
            "inspection_gsd_m": gsd,
            "inspection_fraction_at_gsd": float((best <= gsd * (1 + 1e-6)).sum()) / max(float(best.size), 1.0),
            "inspection_best_gsd_max_m": float(best.max()) if best.size else math.inf,
        }
