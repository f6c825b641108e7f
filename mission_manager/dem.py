"""DEM input (SPEC section 14): a GeoTIFF of ground heights, read with rasterio (GDAL inside its
wheels) and placed in the `map` frame through ``area.origin``.

The DEM may be in any CRS GDAL knows (geographic EPSG:4326 as SRTM and Copernicus ship, or a
projected one such as UTM): every node of a regular grid in `map` metres is taken to WGS84 about
the origin (pymap3d, ``geo.GeoOrigin``), then into the DEM's CRS (``rasterio.warp.transform``),
and the DEM is sampled there bilinearly between pixel centres. Heights become `map` z by
subtracting the origin's altitude, so the DEM and ``area.origin`` must give heights in the same
vertical datum (both above mean sea level, as survey tools and the DEMs above do).

The grid covers the area plus the line's reach (the swath L beyond every edge: the outer
footprints of the first and last lanes and the turns between lanes) at the DEM's own pixel
size; a DEM that does not reach over all of it, or has no-data cells there, is refused with
the place and the rule (``TerrainError``): a survey must never fly blind over missing ground.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import TerrainError, TerrainProblem
from .geo import GeoOrigin

#: The finest and the coarsest grid the DEM is resampled to in `map` [m].
MIN_STEP, MAX_STEP = 0.5, 30.0
#: The most grid nodes a DEM becomes (a 10 km square at 5 m): a bigger request is refused.
MAX_NODES = 4_000_000


@dataclass(frozen=True, eq=False)
class DemGrid:
    """A DEM resampled onto a regular `map` grid: ``heights[j, i]`` at (x0 + i step,
    y0 + j step) [m, z of map]; the file it came from (absolute) and the sha256 of its bytes.
    Plain arrays: the planner's ground (``core.mission.terrain.GridTerrain``) and the coverage
    monitor's own (``monitor.ground``) are both built from it."""

    x0: float
    y0: float
    step: float
    heights: np.ndarray
    source: str
    file_digest: str


def terrain_reach(swath: float) -> float:
    """How far beyond the area the DEM must reach [m]: the line's L (its outer footprints over
    the first and last lanes and the turns between lanes)."""
    return float(swath)


def file_digest(path: str | Path) -> str:
    """sha256 (hex) of the file's bytes: which DEM a plan was made over."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _pixel_metres(src, lat: float) -> float:
    """The DEM's pixel size in metres (the smaller side), near latitude ``lat``."""
    a, e = abs(src.transform.a), abs(src.transform.e)
    if src.crs is not None and src.crs.is_geographic:
        return min(a * 111_320.0 * math.cos(math.radians(lat)), e * 110_574.0)
    return min(a, e)


def _sample(
    src, band: np.ndarray, mask: np.ndarray, xs: np.ndarray, ys: np.ndarray, where: str, in_map: np.ndarray
) -> np.ndarray:
    """Bilinear heights of the raster at CRS coordinates ``xs, ys``, between pixel centres;
    refuses points outside the raster or next to a no-data pixel (naming the first in `map`,
    ``in_map`` (k, 2))."""
    cols, rows = ~src.transform @ (np.asarray(xs), np.asarray(ys))
    fx, fy = np.asarray(cols) - 0.5, np.asarray(rows) - 0.5  # pixel centres at integer + 0.5
    h, w = band.shape
    outside = (fx < 0.0) | (fy < 0.0) | (fx > w - 1) | (fy > h - 1)
    if outside.any():
        k = int(np.flatnonzero(outside.ravel())[0])
        raise TerrainError(
            f"{where}: the DEM does not cover the area plus the line's reach ({int(outside.sum())} of {outside.size} "
            f"grid points beyond it, the first at ({in_map[k, 0]:.0f}, {in_map[k, 1]:.0f}) m in map)",
            TerrainProblem.NOT_COVERED,
        )
    i = np.minimum(np.floor(fx).astype(int), w - 2)
    j = np.minimum(np.floor(fy).astype(int), h - 2)
    u, v = fx - i, fy - j
    holes = mask[j, i] | mask[j, i + 1] | mask[j + 1, i] | mask[j + 1, i + 1]
    if holes.any():
        k = int(np.flatnonzero(holes.ravel())[0])
        raise TerrainError(
            f"{where}: the DEM has no-data cells over the area plus the line's reach ({int(holes.sum())} grid "
            f"points, the first at ({in_map[k, 0]:.0f}, {in_map[k, 1]:.0f}) m in map)",
            TerrainProblem.NO_DATA,
        )
    b = band
    return (1 - v) * ((1 - u) * b[j, i] + u * b[j, i + 1]) + v * ((1 - u) * b[j + 1, i] + u * b[j + 1, i + 1])


def read_dem(path: str | Path, origin: GeoOrigin | None, polygon: np.ndarray, reach: float) -> DemGrid:
    """The DEM at ``path`` on a `map` grid over the bounding box of ``polygon`` (k, 2) grown by
    ``reach`` [m] on every side (module docstring). Raises TerrainError (with its rule)."""
    import rasterio
    import rasterio.warp

    where = f"area.terrain_file = {str(path)!r}"
    if origin is None:
        raise TerrainError(
            f"{where}: the map frame has no WGS84 origin to place the DEM through: set area.origin "
            "(or give the area as a WGS84 file)",
            TerrainProblem.NO_ORIGIN,
        )
    try:
        src = rasterio.open(path)
    except (rasterio.errors.RasterioIOError, OSError) as exc:
        raise TerrainError(f"{where}: cannot be read as a raster: {exc}", TerrainProblem.UNREADABLE) from exc
    with src:
        if src.crs is None:
            raise TerrainError(f"{where}: the raster has no CRS (not georeferenced)", TerrainProblem.UNREADABLE)
        masked = src.read(1, masked=True)
        band = np.asarray(masked.filled(np.nan), dtype=float)
        mask = np.ma.getmaskarray(masked) | ~np.isfinite(band)
        lo = np.asarray(polygon, dtype=float).min(axis=0) - reach
        hi = np.asarray(polygon, dtype=float).max(axis=0) + reach
        step = float(np.clip(_pixel_metres(src, origin.latitude), MIN_STEP, MAX_STEP))
        nx, ny = (math.ceil((hi - lo)[k] / step) + 1 for k in range(2))
        if nx * ny > MAX_NODES:
            raise TerrainError(
                f"{where}: the area plus its reach at the DEM's {step:g} m needs {nx} x {ny} grid points "
                f"(at most {MAX_NODES})",
                TerrainProblem.NOT_COVERED,
            )
        gx, gy = np.meshgrid(lo[0] + step * np.arange(nx), lo[1] + step * np.arange(ny))
        in_map = np.stack([gx.ravel(), gy.ravel()], axis=1)
        geodetic = origin.to_geodetic(in_map)
        lat, lon = geodetic[:, 0], geodetic[:, 1]
        if src.crs.to_epsg() == 4326:
            xs, ys = lon, lat
        else:
            xs, ys = (np.asarray(v) for v in rasterio.warp.transform("EPSG:4326", src.crs, lon, lat))
        heights = _sample(src, band, mask, xs, ys, where, in_map).reshape(ny, nx) - origin.altitude
    return DemGrid(float(lo[0]), float(lo[1]), step, heights, str(Path(path).resolve()), file_digest(path))


def read_dem_extent(path: str | Path, origin: GeoOrigin | None) -> DemGrid:
    """The whole DEM at ``path`` on a `map` grid (the simulator's world): the largest
    axis-aligned box in `map` inside the raster, less a pixel's margin on every side."""
    import rasterio
    import rasterio.warp

    where = f"area.terrain_file = {str(path)!r}"
    if origin is None:
        raise TerrainError(f"{where}: set area.origin to place the DEM in map", TerrainProblem.NO_ORIGIN)
    try:
        with rasterio.open(path) as src:
            b, crs, pixel = src.bounds, src.crs, _pixel_metres(src, origin.latitude)
    except (rasterio.errors.RasterioIOError, OSError) as exc:
        raise TerrainError(f"{where}: cannot be read as a raster: {exc}", TerrainProblem.UNREADABLE) from exc
    if crs is None:
        raise TerrainError(f"{where}: the raster has no CRS (not georeferenced)", TerrainProblem.UNREADABLE)
    xs, ys = [b.left, b.right, b.right, b.left], [b.bottom, b.bottom, b.top, b.top]
    if crs.to_epsg() != 4326:
        xs, ys = rasterio.warp.transform(crs, "EPSG:4326", xs, ys)
    corners = origin.to_enu(np.asarray(ys), np.asarray(xs), origin.altitude)[:, :2]
    margin = 2.0 * pixel
    lo = np.array([max(corners[0, 0], corners[3, 0]), max(corners[0, 1], corners[1, 1])]) + margin
    hi = np.array([min(corners[1, 0], corners[2, 0]), min(corners[2, 1], corners[3, 1])]) - margin
    return read_dem(path, origin, np.array([lo, hi]), 0.0)


def dem_of_plan(path: str, digest: str, origin: GeoOrigin | None, polygon: np.ndarray, reach: float) -> DemGrid:
    """The DEM a received plan names (``MissionGeometry.terrain_file``), read as the planner
    read it; refused if the file is no longer the one the plan was made over (``digest``)."""
    flat = tuple(float(v) for v in np.asarray(polygon, dtype=float).ravel())
    try:
        now = file_digest(path)
    except OSError as exc:
        raise TerrainError(
            f"the plan's terrain file {path!r} cannot be read: {exc}", TerrainProblem.UNREADABLE
        ) from exc
    if now != digest:
        raise TerrainError(
            f"the plan's terrain file {path!r} has changed since the plan was made (sha256 {now[:12]}, the plan's "
            f"{digest[:12]}): plan again over the file as it is",
            TerrainProblem.CHANGED,
        )
    return _cached(path, digest, origin, flat, reach)


@functools.lru_cache(maxsize=4)
def _cached(path: str, digest: str, origin: GeoOrigin | None, polygon: tuple[float, ...], reach: float) -> DemGrid:
    """``read_dem`` once per plan and file content (a node receives the same plan often)."""
    return read_dem(path, origin, np.asarray(polygon, dtype=float).reshape(-1, 2), reach)
