"""The ground under the mission (SPEC section 14): its height in the `map` frame and its slope.

``FLAT`` is the paper's ground, z = 0 everywhere: every terrain-aware rule reduces to the flat
one on it, to the bit, so a plan without a DEM is today's plan. ``GridTerrain`` is a DEM
resampled onto a regular grid in `map` metres (``mission_manager.dem`` reads the GeoTIFF and
places it through ``area.origin``), interpolated bilinearly: continuous, with a slope that is
bounded cell by cell, so a dense check of sampled setpoints against it means something.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .hashing import digest

#: ``GridTerrain.slope_along`` bounds the ground this many cells around a point, so a region
#: needs sampling only that many cells apart.
NEAR_CELLS = 1


class Terrain(ABC):
    """Ground height z = T(x, y) in `map` [m] (REP-103 ENU; z = 0 at area.origin's altitude)."""

    @property
    def flat(self) -> bool:
        """True for the paper's flat ground (every rule then takes its flat form)."""
        return False

    @abstractmethod
    def height(self, xy: np.ndarray) -> np.ndarray:
        """T at the points ``xy`` (..., 2) -> (...)."""

    @abstractmethod
    def gradient(self, xy: np.ndarray) -> np.ndarray:
        """(dT/dx, dT/dy) at the points ``xy`` (..., 2) -> (..., 2)."""

    @abstractmethod
    def max_slope(self, lo: np.ndarray, hi: np.ndarray) -> float:
        """An upper bound of |grad T| over the box [lo, hi] (2,) each (the steepest ground a
        UAV over the box can meet)."""

    @abstractmethod
    def slope_along(self, xy: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """An upper bound (k,) of |grad T . u| over the ground within ``resolution`` of each
        point ``xy`` (k, 2), u the unit ``direction`` (k, 2) there: sampling a region at that
        spacing and taking the largest bounds the steepest rise or fall met crossing it that way."""

    @property
    def resolution(self) -> float:
        """How finely ``slope_along`` must sample a region [m] (inf: anywhere will do)."""
        return math.inf

    @property
    @abstractmethod
    def digest(self) -> str:
        """Content hash: the same ground gives the same hash on any machine (the plan id)."""


class FlatGround(Terrain):
    """The paper's ground: z = 0."""

    @property
    def flat(self) -> bool:
        return True

    def height(self, xy: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(xy)[:-1])

    def gradient(self, xy: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(xy))

    def max_slope(self, lo: np.ndarray, hi: np.ndarray) -> float:
        return 0.0

    def slope_along(self, xy: np.ndarray, direction: np.ndarray) -> np.ndarray:
        return np.zeros(len(xy))

    @property
    def digest(self) -> str:
        return ""


FLAT = FlatGround()


@dataclass(frozen=True, eq=False)
class GridTerrain(Terrain):
    """Heights on a regular grid in `map`: ``heights[j, i]`` at (x0 + i step, y0 + j step),
    bilinear in between; outside the grid the edge's height holds (the DEM's coverage of the
    area and the line's reach is checked where it is read, so that is only ever a tick's
    rounding). ``source`` names the file it was read from and ``file_digest`` its content
    (the plan carries both, so every node flies over the same ground)."""

    x0: float
    y0: float
    step: float
    heights: np.ndarray  # (ny, nx), ny, nx >= 2
    source: str = ""
    file_digest: str = ""

    @classmethod
    def of(cls, grid) -> GridTerrain:
        """The ground of a DEM read onto a `map` grid (``mission_manager.dem.DemGrid``)."""
        return cls(grid.x0, grid.y0, grid.step, grid.heights, grid.source, grid.file_digest)

    def __post_init__(self) -> None:
        h = np.asarray(self.heights, dtype=float)
        if h.ndim != 2 or min(h.shape) < 2 or not np.all(np.isfinite(h)) or not self.step > 0.0:
            raise ValueError("GridTerrain needs a finite (ny, nx) height grid, nx, ny >= 2, and a step > 0")
        object.__setattr__(self, "heights", h)

    @property
    def upper(self) -> np.ndarray:
        """The grid's far corner (x, y)."""
        ny, nx = self.heights.shape
        return np.array([self.x0 + (nx - 1) * self.step, self.y0 + (ny - 1) * self.step])

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cell indices (i, j) and the fractions (u, v) in [0, 1] of every point."""
        xy = np.asarray(xy, dtype=float)
        ny, nx = self.heights.shape
        fx = np.clip((xy[..., 0] - self.x0) / self.step, 0.0, nx - 1.0)
        fy = np.clip((xy[..., 1] - self.y0) / self.step, 0.0, ny - 1.0)
        i = np.minimum(np.floor(fx).astype(int), nx - 2)
        j = np.minimum(np.floor(fy).astype(int), ny - 2)
        return i, j, fx - i, fy - j

    @cached_property
    def _flat_heights(self) -> np.ndarray:
        return np.ascontiguousarray(self.heights).ravel()

    def height(self, xy: np.ndarray) -> np.ndarray:
        i, j, u, v = self._cells(xy)
        h, nx = self._flat_heights, self.heights.shape[1]
        k = j * nx + i
        h00, h01, h10, h11 = h.take(k), h.take(k + 1), h.take(k + nx), h.take(k + nx + 1)
        bottom = h00 + u * (h01 - h00)
        return bottom + v * (h10 + u * (h11 - h10) - bottom)

    def gradient(self, xy: np.ndarray) -> np.ndarray:
        i, j, u, v = self._cells(xy)
        h = self.heights
        gx = ((1.0 - v) * (h[j, i + 1] - h[j, i]) + v * (h[j + 1, i + 1] - h[j + 1, i])) / self.step
        gy = ((1.0 - u) * (h[j + 1, i] - h[j, i]) + u * (h[j + 1, i + 1] - h[j, i + 1])) / self.step
        return np.stack([gx, gy], axis=-1)

    @cached_property
    def _corner_gradients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """gx at the bottom and top corners and gy at the left and right corners of every cell
        (each (ny - 1, nx - 1)): a bilinear patch's gradient is affine in (u, v) component by
        component, so its norm, and each component's size, peaks at a corner."""
        h = self.heights
        dx = np.diff(h, axis=1) / self.step  # (ny, nx - 1): gx along the bottom / top edges
        dy = np.diff(h, axis=0) / self.step  # (ny - 1, nx): gy along the left / right edges
        return dx[:-1], dx[1:], dy[:, :-1], dy[:, 1:]

    @cached_property
    def _cell_slopes(self) -> np.ndarray:
        """The steepest slope |grad T| of every cell (ny - 1, nx - 1)."""
        gx0, gx1, gy0, gy1 = self._corner_gradients
        # corner (u, v): gx from the bottom (v = 0) or top edge, gy from the left (u = 0) or right
        return np.maximum.reduce([np.hypot(gx0, gy0), np.hypot(gx0, gy1), np.hypot(gx1, gy0), np.hypot(gx1, gy1)])

    @cached_property
    def _cell_components(self) -> tuple[np.ndarray, np.ndarray]:
        """max |dT/dx| and max |dT/dy| of every cell (ny - 1, nx - 1) (at its corners)."""
        gx0, gx1, gy0, gy1 = self._corner_gradients
        return np.maximum(np.abs(gx0), np.abs(gx1)), np.maximum(np.abs(gy0), np.abs(gy1))

    @cached_property
    def _near_components(self) -> tuple[np.ndarray, np.ndarray]:
        """``_cell_components`` at their largest over each cell and the NEAR_CELLS cells around
        it: a point's entry bounds the ground within ``resolution`` of it (``slope_along``)."""
        # imported here: scipy.ndimage is a third of a second of every node's start-up, and only
        # a DEM's slope bound needs it
        from scipy.ndimage import maximum_filter

        ax, ay = self._cell_components
        size = 2 * NEAR_CELLS + 1
        return maximum_filter(ax, size=size, mode="nearest"), maximum_filter(ay, size=size, mode="nearest")

    @property
    def resolution(self) -> float:
        return NEAR_CELLS * self.step

    def slope_along(self, xy: np.ndarray, direction: np.ndarray) -> np.ndarray:
        i, j, _, _ = self._cells(xy)
        ax, ay = self._near_components
        u = np.abs(np.asarray(direction, dtype=float))
        return u[..., 0] * ax[j, i] + u[..., 1] * ay[j, i]

    def _box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[slice, slice]:
        """The cells (rows, columns) the box [lo, hi] touches (clipped to the grid)."""
        ny, nx = self.heights.shape

        def index(v: float, origin: float, n: int) -> int:
            return min(max(math.floor((v - origin) / self.step), 0), n - 2)

        i0, i1 = index(float(lo[0]), self.x0, nx), index(float(hi[0]), self.x0, nx)
        j0, j1 = index(float(lo[1]), self.y0, ny), index(float(hi[1]), self.y0, ny)
        return slice(j0, j1 + 1), slice(i0, i1 + 1)

    def max_slope(self, lo: np.ndarray, hi: np.ndarray) -> float:
        return float(self._cell_slopes[self._box(lo, hi)].max())

    @cached_property
    def digest(self) -> str:
        return digest(np.array([self.x0, self.y0, self.step, *self.heights.shape]), self.heights)


@dataclass(frozen=True, eq=False)
class Landform(Terrain):
    """An analytic ground for tests, the generated DEM and the benchmarks: a plane
    T = g . (x, y) + z0, plus a ridge of height ``ridge`` across ``ridge_axis`` (a cosine bell
    ``ridge_width`` wide centred ``ridge_at`` along it), plus a bowl of depth ``bowl`` and radius
    ``bowl_radius`` at ``bowl_at`` (a cosine bowl, -B (1 + cos(pi r / R)) / 2). All three are
    smooth (C1: no kink where the ridge or the bowl meets the plane)."""

    slope: tuple[float, float] = (0.0, 0.0)
    z0: float = 0.0
    ridge: float = 0.0
    ridge_axis: float = 0.0  # map angle [rad] of the direction the ridge profile varies along
    ridge_at: float = 0.0
    ridge_width: float = 1.0
    bowl: float = 0.0
    bowl_at: tuple[float, float] = (0.0, 0.0)
    bowl_radius: float = 1.0

    def _ridge(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        axis = np.array([math.cos(self.ridge_axis), math.sin(self.ridge_axis)])
        s = (xy @ axis - self.ridge_at) / self.ridge_width  # in [-1/2, 1/2] on the ridge
        on = np.abs(s) < 0.5
        k = math.pi / self.ridge_width
        value = np.where(on, 0.5 * self.ridge * (1.0 + np.cos(2.0 * math.pi * s)), 0.0)
        rate = np.where(on, -self.ridge * k * np.sin(2.0 * math.pi * s), 0.0)
        return value, rate[..., None] * axis

    def _bowl(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = xy - np.asarray(self.bowl_at, dtype=float)
        r = np.sqrt(np.einsum("...i,...i->...", d, d))
        inside = r < self.bowl_radius
        k = math.pi / self.bowl_radius
        value = np.where(inside, -0.5 * self.bowl * (1.0 + np.cos(k * r)), 0.0)
        rate = np.where(inside, 0.5 * self.bowl * k * np.sin(k * r) / np.maximum(r, 1e-12), 0.0)
        return value, rate[..., None] * d

    def height(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        ridge, _ = self._ridge(xy)
        bowl, _ = self._bowl(xy)
        return self.z0 + xy @ np.asarray(self.slope, dtype=float) + ridge + bowl

    def gradient(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        _, ridge = self._ridge(xy)
        _, bowl = self._bowl(xy)
        return np.asarray(self.slope, dtype=float) + ridge + bowl

    @property
    def _steepest(self) -> tuple[float, float]:
        """The ridge's and the bowl's steepest slopes."""
        return abs(self.ridge) * math.pi / self.ridge_width, 0.5 * math.pi * abs(self.bowl) / self.bowl_radius

    def max_slope(self, lo: np.ndarray, hi: np.ndarray) -> float:
        ridge, bowl = self._steepest
        return float(math.hypot(*self.slope) + ridge + bowl)

    def slope_along(self, xy: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """The plane's rise along u, the ridge's steepest along u and the bowl's steepest."""
        u = np.asarray(direction, dtype=float)
        ridge, bowl = self._steepest
        axis = np.array([math.cos(self.ridge_axis), math.sin(self.ridge_axis)])
        return np.abs(u @ np.asarray(self.slope, dtype=float)) + ridge * np.abs(u @ axis) + bowl

    @cached_property
    def digest(self) -> str:
        return digest(
            np.array(
                [
                    *self.slope,
                    self.z0,
                    self.ridge,
                    self.ridge_axis,
                    self.ridge_at,
                    self.ridge_width,
                    self.bowl,
                    *self.bowl_at,
                    self.bowl_radius,
                ]
            )
        )

    def sampled(self, lo: np.ndarray, hi: np.ndarray, step: float) -> GridTerrain:
        """This ground on a grid over [lo, hi] (what a DEM of it holds)."""
        nx = math.ceil((hi[0] - lo[0]) / step) + 1
        ny = math.ceil((hi[1] - lo[1]) / step) + 1
        gx, gy = np.meshgrid(lo[0] + step * np.arange(nx), lo[1] + step * np.arange(ny))
        return GridTerrain(float(lo[0]), float(lo[1]), step, self.height(np.stack([gx, gy], axis=-1)))
