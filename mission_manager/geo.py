"""Geographic areas and the local ENU `map` frame (SPEC section 10).

Areas drawn on maps come as WGS84: a GeoJSON Polygon (or the first Polygon of a
FeatureCollection), a KML Polygon, or a QGroundControl `.plan` (its first survey polygon, else
its first inclusion geofence). They are read here, checked (ranges, rings, holes), and turned
into the `map` frame, east-north-up metres about an origin [lat, lon, alt], with pymap3d: its
geodetic2enu / enu2geodetic go through ECEF on the WGS84 ellipsoid exactly (no flat-earth
approximation; micrometres over 10 km), in vectorised numpy, as a small pure-Python wheel (pyproj
would bring PROJ's native library and data for the same two calls).

Nothing here imports the planning core or rclpy: the coverage planner and the independent
coverage monitor read the same files through it.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pymap3d

from .errors import AreaFileError, AreaProblem

#: An origin farther than this from the area is a mix-up (another site's origin).
MAX_ORIGIN_DISTANCE = 100_000.0  # [m]


@dataclass(frozen=True)
class GeoOrigin:
    """The WGS84 point at the `map` frame's origin: latitude, longitude [deg] and altitude [m]
    in the datum of the area's altitudes (the ENU conversion only needs them consistent)."""

    latitude: float
    longitude: float
    altitude: float = 0.0

    def __post_init__(self) -> None:
        check_lat_lon(self.latitude, self.longitude, "area.origin")

    def to_enu(self, lat: np.ndarray, lon: np.ndarray, alt: np.ndarray | float = 0.0) -> np.ndarray:
        """(k, 3) east, north, up [m] of WGS84 points."""
        e, n, u = pymap3d.geodetic2enu(
            np.asarray(lat, dtype=float),
            np.asarray(lon, dtype=float),
            np.broadcast_to(np.asarray(alt, dtype=float), np.shape(lat)),
            self.latitude,
            self.longitude,
            self.altitude,
        )
        return np.stack([np.atleast_1d(e), np.atleast_1d(n), np.atleast_1d(u)], axis=-1)

    def to_geodetic(self, enu: np.ndarray) -> np.ndarray:
        """(k, 3) latitude, longitude [deg], altitude [m] of map points (k, 2 or 3)."""
        enu = np.atleast_2d(np.asarray(enu, dtype=float))
        up = enu[:, 2] if enu.shape[1] > 2 else np.zeros(len(enu))
        lat, lon, alt = pymap3d.enu2geodetic(enu[:, 0], enu[:, 1], up, self.latitude, self.longitude, self.altitude)
        return np.stack([lat, lon, alt], axis=-1)


@dataclass(frozen=True)
class GeoArea:
    """An area as read: outer ring and holes as (k, 2) [lat, lon] in degrees, where it came from."""

    outer: np.ndarray
    holes: tuple[np.ndarray, ...] = ()
    source: str = ""
    altitude: float = 0.0  # the altitude of the file's first vertex, if it gives one [m]
    notes: tuple[str, ...] = field(default_factory=tuple)
    hole_kinds: tuple[str, ...] = ()  # from the file (GeoJSON properties); () = every hole no_fly


def check_lat_lon(lat: float, lon: float, where: str) -> None:
    if not (math.isfinite(lat) and math.isfinite(lon)):
        raise AreaFileError(f"{where}: coordinate ({lat}, {lon}) is not finite", AreaProblem.OUT_OF_RANGE)
    if abs(lat) > 90.0:
        hint = " (longitude and latitude swapped?)" if abs(lon) <= 90.0 else ""
        raise AreaFileError(f"{where}: latitude {lat} is outside [-90, 90]{hint}", AreaProblem.OUT_OF_RANGE)
    if abs(lon) > 180.0:
        raise AreaFileError(f"{where}: longitude {lon} is outside [-180, 180]", AreaProblem.OUT_OF_RANGE)


def _ring(points: list, where: str, lon_first: bool) -> np.ndarray:
    """A ring as (k, 2) [lat, lon], closing vertex dropped, ranges checked."""
    try:
        pts = np.array([[float(p[0]), float(p[1])] for p in points])
    except (TypeError, ValueError, IndexError) as exc:
        raise AreaFileError(
            f"{where}: a ring's coordinates are not number pairs ({exc})", AreaProblem.BAD_RING
        ) from exc
    if lon_first:
        pts = pts[:, ::-1]
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise AreaFileError(
            f"{where}: a polygon ring needs at least 3 distinct vertices, found {len(pts)}", AreaProblem.BAD_RING
        )
    for lat, lon in pts:
        check_lat_lon(lat, lon, where)
    return pts


def _feature_kinds(feature: dict) -> tuple[str, ...]:
    """The hole kinds a GeoJSON Feature's properties give: ``kind`` (every hole) or
    ``hole_kinds`` (one per hole); () = the default (no_fly)."""
    props = feature.get("properties") or {}
    kinds = props.get("hole_kinds", props.get("kind"))
    if kinds is None:
        return ()
    return (kinds,) if isinstance(kinds, str) else tuple(str(k) for k in kinds)


def _geojson(doc: dict, where: str) -> tuple[list, float, tuple[str, ...]]:
    """Rings of the first Polygon of a GeoJSON document ([lon, lat] order) and the kinds of its
    holes from the Feature's properties."""
    if doc.get("type") == "FeatureCollection":
        for feature in doc.get("features") or []:
            geom = (feature or {}).get("geometry") or {}
            if geom.get("type") == "Polygon":
                return geom.get("coordinates") or [], 0.0, _feature_kinds(feature)
        raise AreaFileError(f"{where}: the FeatureCollection holds no Polygon", AreaProblem.NO_POLYGON)
    if doc.get("type") == "Feature":
        rings, alt, _ = _geojson(doc.get("geometry") or {}, where)
        return rings, alt, _feature_kinds(doc)
    if doc.get("type") == "Polygon":
        return doc.get("coordinates") or [], 0.0, ()
    kind = doc.get("type")
    raise AreaFileError(
        f"{where}: no Polygon (GeoJSON type {kind!r}; of a MultiPolygon export one)", AreaProblem.NO_POLYGON
    )


def _kml(text: str, where: str) -> list:
    """Rings of the first KML Polygon (outerBoundaryIs then innerBoundaryIs, 'lon,lat[,alt]')."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise AreaFileError(f"{where}: not valid KML/XML ({exc})", AreaProblem.NOT_PARSED) from exc
    ns = ""
    if root.tag.startswith("{"):
        ns = root.tag.split("}")[0] + "}"
    poly = root.find(f".//{ns}Polygon")
    if poly is None:
        raise AreaFileError(f"{where}: no <Polygon> in the KML", AreaProblem.NO_POLYGON)

    def coords(boundary) -> list:
        node = boundary.find(f".//{ns}coordinates") if boundary is not None else None
        if node is None or not (node.text or "").strip():
            raise AreaFileError(f"{where}: a KML boundary without coordinates", AreaProblem.BAD_RING)
        try:
            return [tuple(float(v) for v in item.split(",")[:2]) for item in node.text.split()]
        except ValueError as exc:
            raise AreaFileError(
                f"{where}: KML coordinates are not 'lon,lat[,alt]' numbers ({exc})", AreaProblem.BAD_RING
            ) from exc

    rings = [coords(poly.find(f"{ns}outerBoundaryIs"))]
    rings += [coords(b) for b in poly.findall(f"{ns}innerBoundaryIs")]
    return rings


def _qgc_plan(doc: dict, where: str) -> tuple[list, float]:
    """The first survey polygon of a QGroundControl .plan, else its first inclusion geofence
    polygon ([lat, lon] order), then its exclusion geofence polygons as (no-fly) holes; the
    planned home's altitude."""
    if doc.get("fileType") != "Plan":
        raise AreaFileError(
            f"{where}: not a QGroundControl plan (fileType {doc.get('fileType')!r})", AreaProblem.NOT_PARSED
        )
    mission = doc.get("mission") or {}
    home = mission.get("plannedHomePosition") or [0.0, 0.0, 0.0]
    altitude = float(home[2]) if len(home) > 2 and home[2] is not None else 0.0
    fences = (doc.get("geoFence") or {}).get("polygons") or []
    exclusions = [f["polygon"] for f in fences if not f.get("inclusion", True) and f.get("polygon")]
    for item in mission.get("items") or []:
        if item.get("type") == "ComplexItem" and item.get("complexItemType") == "survey" and item.get("polygon"):
            return [item["polygon"], *exclusions], altitude
    for fence in fences:
        if fence.get("inclusion", True) and fence.get("polygon"):
            return [fence["polygon"], *exclusions], altitude
    raise AreaFileError(
        f"{where}: no survey polygon and no inclusion geofence polygon in the plan", AreaProblem.NO_POLYGON
    )


def read_area(path: str | Path) -> GeoArea:
    """The area of a GeoJSON (.geojson, .json), KML (.kml) or QGroundControl (.plan) file."""
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise AreaFileError(f"{where}: file not found", AreaProblem.NOT_FOUND) from exc
    except OSError as exc:
        raise AreaFileError(f"{where}: cannot read it ({exc.strerror})", AreaProblem.NOT_FOUND) from exc
    suffix = path.suffix.lower()
    altitude = 0.0
    kinds: tuple[str, ...] = ()
    if suffix == ".kml":
        rings, lon_first = _kml(text, where), True
    else:
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise AreaFileError(f"{where}: not JSON ({exc.msg} at line {exc.lineno})", AreaProblem.NOT_PARSED) from exc
        if not isinstance(doc, dict):
            raise AreaFileError(f"{where}: not a GeoJSON object or QGroundControl plan", AreaProblem.NOT_PARSED)
        if suffix == ".plan" or doc.get("fileType") == "Plan":
            rings, altitude = _qgc_plan(doc, where)
            lon_first = False
        else:
            rings, altitude, kinds = _geojson(doc, where)
            lon_first = True
    if not rings:
        raise AreaFileError(f"{where}: the polygon has no rings", AreaProblem.BAD_RING)
    outer = _ring(rings[0], where, lon_first)
    holes = tuple(_ring(r, f"{where} (hole {k + 1})", lon_first) for k, r in enumerate(rings[1:]))
    if len(kinds) == 1 and len(holes) > 1:
        kinds = kinds * len(holes)
    notes = (f"{where}: {len(holes)} hole(s) read: {', '.join(kinds) or 'no_fly'}",) if holes else ()
    return GeoArea(outer, holes, where, altitude, notes, kinds)


def area_in_map(area: GeoArea, origin: GeoOrigin | None) -> tuple[np.ndarray, GeoOrigin, tuple[np.ndarray, ...]]:
    """The outer ring and the holes in the `map` frame (k, 2) [m], about ``origin`` (default:
    the first vertex at the file's altitude). An origin farther than MAX_ORIGIN_DISTANCE from
    the area is refused (a mixed-up origin)."""
    if origin is None:
        origin = GeoOrigin(float(area.outer[0, 0]), float(area.outer[0, 1]), area.altitude)
    outer = origin.to_enu(area.outer[:, 0], area.outer[:, 1], origin.altitude)[:, :2]
    far = float(np.linalg.norm(outer, axis=1).min())
    if far > MAX_ORIGIN_DISTANCE:
        raise AreaFileError(
            f"{area.source}: area.origin ({origin.latitude:.6f}, {origin.longitude:.6f}) is {far / 1000:.0f} km "
            "from the area: an origin of another site (mixed origins)?",
            AreaProblem.MIXED_ORIGIN,
        )
    holes = tuple(origin.to_enu(h[:, 0], h[:, 1], origin.altitude)[:, :2] for h in area.holes)
    return outer, origin, holes
