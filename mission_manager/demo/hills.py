"""The repository's own DEM (SPEC section 14): an analytic landform written as a GeoTIFF, so the
terrain scenario, the tests and the benchmarks fly over a file read the way an operator's is
(``mission_manager.dem``), with no download.

The file is geographic (EPSG:4326, as SRTM and Copernicus DEMs are), float32 heights above
mean sea level, pixel-is-area; its heights at the pixel centres are ``origin.altitude`` plus the
landform at their `map` coordinates about ``origin``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.mission.terrain import Landform
from ..geo import GeoOrigin

#: The terrain scenario's site (PX4 SITL's default home) and its ground: a tilt of 2 % east and
#: north, a 24 m ridge 300 m wide running north-south across the lanes (east of x = 300 m), and
#: a 10 m bowl 100 m in radius in the field's west part.
SITE = GeoOrigin(47.397742, 8.545594, 488.0)
HILLS = Landform(
    slope=(0.02, 0.02),
    ridge=24.0,
    ridge_axis=0.0,
    ridge_at=450.0,
    ridge_width=300.0,
    bowl=10.0,
    bowl_at=(120.0, 200.0),
    bowl_radius=110.0,
)


def write_dem(
    path: str | Path,
    origin: GeoOrigin = SITE,
    ground: Landform = HILLS,
    half_extent: float = 1200.0,
    pixel: float = 5.0,
    nodata_box: tuple[float, float, float, float] | None = None,
    crs: str = "EPSG:4326",
) -> Path:
    """Write ``ground`` about ``origin`` as a GeoTIFF covering +-``half_extent`` m east and
    north at about ``pixel`` m, in ``crs`` (geographic EPSG:4326 by default, or a projected
    CRS in metres such as UTM); with ``nodata_box`` (x0, y0, x1, y1 in map metres) the cells
    there are no-data (for the reader's refusal test). Returns the path."""
    import rasterio
    import rasterio.warp
    from rasterio.transform import from_origin

    n = math.ceil(2.0 * half_extent / pixel)
    if crs == "EPSG:4326":
        dx = pixel / (111_320.0 * math.cos(math.radians(origin.latitude)))
        dy = pixel / 110_574.0
        cx, cy = origin.longitude, origin.latitude
    else:
        dx = dy = pixel
        (cx,), (cy,) = rasterio.warp.transform("EPSG:4326", crs, [origin.longitude], [origin.latitude])
    west, north = cx - 0.5 * n * dx, cy + 0.5 * n * dy
    gx, gy = np.meshgrid(west + dx * (np.arange(n) + 0.5), north - dy * (np.arange(n) + 0.5))
    if crs == "EPSG:4326":
        glon, glat = gx.ravel(), gy.ravel()
    else:
        glon, glat = (np.asarray(v) for v in rasterio.warp.transform(crs, "EPSG:4326", gx.ravel(), gy.ravel()))
    enu = origin.to_enu(glat, glon, origin.altitude)[:, :2]
    heights = (origin.altitude + ground.height(enu)).reshape(n, n).astype(np.float32)
    nodata = -9999.0
    if nodata_box is not None:
        x0, y0, x1, y1 = nodata_box
        e, nn = enu[:, 0].reshape(n, n), enu[:, 1].reshape(n, n)
        heights[(e >= x0) & (e <= x1) & (nn >= y0) & (nn <= y1)] = nodata
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    profile = {
        "driver": "GTiff",
        "height": n,
        "width": n,
        "count": 1,
        "dtype": "float32",
        "crs": crs,
        "transform": from_origin(west, north, dx, dy),
        "nodata": nodata,
        "compress": "deflate",
    }
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(heights, 1)
    return path
