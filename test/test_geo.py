"""Geographic areas (SPEC section 10): the ENU conversion against hand-computed geodesy and the
library's own inverse, every input format read from a file the test writes, every bad file
with its problem code, and the same plan from WGS84 as from map metres."""

import json
import math

import numpy as np
import pymap3d
import pytest
from shapely.geometry import Polygon

from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission
from mission_manager.errors import AreaFileError, AreaProblem
from mission_manager.geo import GeoOrigin, area_in_map, read_area

from dds import ROOT

A, F = 6378137.0, 1 / 298.257223563  # WGS84
E2 = F * (2 - F)
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
#: a field in map metres (east, north): a pentagon about the origin
FIELD = np.array([[60.0, 40.0], [1460.0, 40.0], [1560.0, 700.0], [700.0, 980.0], [0.0, 760.0]])


def lat_lon(xy: np.ndarray, origin: GeoOrigin = ORIGIN) -> np.ndarray:
    """(k, 2) [lat, lon] of map points, with the library's inverse."""
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], 0.0, origin.latitude, origin.longitude, origin.altitude)
    return np.column_stack([lat, lon])


def test_one_km_north_and_east_by_hand():
    """Meridian and prime-vertical radii of curvature of WGS84 (closed forms) against pymap3d."""
    for lat0 in (0.0, 47.397742, -33.9):
        phi = math.radians(lat0)
        w = math.sqrt(1 - E2 * math.sin(phi) ** 2)
        meridian, prime = A * (1 - E2) / w**3, A / w
        north = GeoOrigin(lat0, 10.0).to_geodetic(np.array([[0.0, 1000.0]]))[0]
        assert north[0] - lat0 == pytest.approx(math.degrees(1000.0 / meridian), abs=2e-8)
        east = GeoOrigin(lat0, 10.0).to_geodetic(np.array([[1000.0, 0.0]]))[0]
        assert east[1] - 10.0 == pytest.approx(math.degrees(1000.0 / (prime * math.cos(phi))), abs=2e-8)
    # the figure: 1 km north is about 0.008993 deg of latitude (a 6371 km sphere)
    assert GeoOrigin(45.0, 0.0).to_geodetic(np.array([[0.0, 1000.0]]))[0, 0] - 45.0 == pytest.approx(0.008993, rel=1e-3)


def test_the_ground_falls_below_the_tangent_plane_as_a_sphere_would():
    enu = ORIGIN.to_enu(*lat_lon(np.array([[0.0, 1000.0]]))[0], ORIGIN.altitude)[0]
    assert enu[2] == pytest.approx(-(1000.0**2) / (2 * 6371e3), rel=0.01)  # -7.8 cm


@pytest.mark.parametrize("distance", [10.0, 1_000.0, 10_000.0])
def test_round_trip_through_the_library_inverse_well_under_a_decimetre(distance):
    rng = np.random.default_rng(7)
    xy = rng.uniform(-distance, distance, (200, 2))
    up = rng.uniform(-50, 300, 200)
    lla = ORIGIN.to_geodetic(np.column_stack([xy, up]))
    back = ORIGIN.to_enu(lla[:, 0], lla[:, 1], lla[:, 2])
    assert np.abs(back - np.column_stack([xy, up])).max() < 1e-6


# --- the input formats ---------------------------------------------------------------------------

HOLE = np.array([[600.0, 300.0], [800.0, 300.0], [800.0, 500.0], [600.0, 500.0]])


def geojson_ring(xy: np.ndarray) -> list:
    ll = lat_lon(xy)
    ring = [[float(lon), float(lat)] for lat, lon in ll]
    return [*ring, ring[0]]


def write_geojson(path, doc):
    path.write_text(json.dumps(doc))
    return path


def polygon_doc(holes=()):
    return {"type": "Polygon", "coordinates": [geojson_ring(FIELD), *(geojson_ring(h) for h in holes)]}


def kml(xy: np.ndarray, hole: np.ndarray | None) -> str:
    def coords(r):
        return " ".join(f"{lon:.10f},{lat:.10f},0" for lat, lon in [*lat_lon(r), lat_lon(r)[0]])

    inner = (
        f"<innerBoundaryIs><LinearRing><coordinates>{coords(hole)}</coordinates></LinearRing></innerBoundaryIs>"
        if hole is not None
        else ""
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark>'
        f"<name>field</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{coords(xy)}</coordinates>"
        f"</LinearRing></outerBoundaryIs>{inner}</Polygon></Placemark></Document></kml>"
    )


def qgc_survey(xy: np.ndarray) -> dict:
    """A QGroundControl plan as QGC saves a survey: a ComplexItem with its polygon as [lat, lon]."""
    ll = lat_lon(xy)
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {
            "version": 2,
            "firmwareType": 12,
            "vehicleType": 2,
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "plannedHomePosition": [ORIGIN.latitude, ORIGIN.longitude, ORIGIN.altitude],
            "items": [
                {
                    "type": "SimpleItem",
                    "command": 22,
                    "frame": 3,
                    "params": [0, 0, 0, None, 0, 0, 50],
                    "autoContinue": True,
                },
                {
                    "type": "ComplexItem",
                    "complexItemType": "survey",
                    "version": 5,
                    "polygon": [[float(a), float(b)] for a, b in ll],
                },
            ],
        },
    }


def in_map(path) -> np.ndarray:
    ring, _, _ = area_in_map(read_area(path), ORIGIN)
    return ring


@pytest.mark.parametrize("wrap", ["polygon", "feature", "collection"])
def test_geojson_polygon_feature_and_collection(tmp_path, wrap):
    geom = polygon_doc()
    doc = {
        "polygon": geom,
        "feature": {"type": "Feature", "properties": {}, "geometry": geom},
        "collection": {
            "type": "FeatureCollection",
            "features": [
                {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [8.5, 47.4]}},
                {"type": "Feature", "properties": {}, "geometry": geom},
            ],
        },
    }[wrap]
    assert np.abs(in_map(write_geojson(tmp_path / "a.geojson", doc)) - FIELD).max() < 0.02  # 1e-7 deg rounding


def test_kml_and_qgc_plan(tmp_path):
    (tmp_path / "a.kml").write_text(kml(FIELD, None))
    (tmp_path / "a.plan").write_text(json.dumps(qgc_survey(FIELD)))
    assert np.abs(in_map(tmp_path / "a.kml") - FIELD).max() < 1e-3
    assert np.abs(in_map(tmp_path / "a.plan") - FIELD).max() < 1e-3  # read back at the origin's altitude


@pytest.mark.parametrize("fmt", ["geojson", "kml"])
def test_holes_are_read_and_reported(tmp_path, fmt):
    if fmt == "kml":
        path = tmp_path / "a.kml"
        path.write_text(kml(FIELD, HOLE))
    else:
        path = write_geojson(tmp_path / "a.geojson", polygon_doc([HOLE]))
    area = read_area(path)
    _, _, holes = area_in_map(area, ORIGIN)
    assert len(holes) == 1 and np.abs(holes[0] - HOLE).max() < 0.02
    assert len(area.notes) == 1 and "1 hole(s)" in area.notes[0] and str(path) in area.notes[0]


def test_default_origin_is_the_first_vertex(tmp_path):
    path = write_geojson(tmp_path / "a.geojson", polygon_doc())
    ring, origin, _ = area_in_map(read_area(path), None)
    assert np.abs(ring[0]).max() < 1e-6
    # the same shape, shifted: tangent planes 72 m apart differ by about a decimetre over 1.5 km
    assert np.abs(ring - (FIELD - FIELD[0])).max() < 0.2
    assert (origin.latitude, origin.longitude) == pytest.approx(tuple(lat_lon(FIELD[:1])[0]), abs=1e-7)


# --- bad files: each breaks one rule -------------------------------------------------------------


def bad_cases(tmp_path):
    bow_tie = np.array([[0.0, 0.0], [1000.0, 1000.0], [1000.0, 0.0], [0.0, 1000.0]])
    # a site at 120 deg E written [lat, lon] (wrong for GeoJSON): read as latitude 120
    far_east = {"type": "Polygon", "coordinates": [[[lat, lon + 111.4] for lon, lat in geojson_ring(FIELD)]]}
    line = {"type": "LineString", "coordinates": [[8.5, 47.4], [8.6, 47.4]]}
    point = '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Point><coordinates>8.5,47.4</coordinates></Point></Placemark></kml>'
    empty_plan = {"fileType": "Plan", "mission": {"items": []}, "geoFence": {"polygons": []}}

    def poly(xy):
        return json.dumps({"type": "Polygon", "coordinates": [geojson_ring(xy)]})

    return {
        "not_found": (tmp_path / "missing.geojson", AreaProblem.NOT_FOUND),
        "not_json": (tmp_path / "a.geojson", AreaProblem.NOT_PARSED, "{ not json"),
        "line_only": (tmp_path / "b.geojson", AreaProblem.NO_POLYGON, json.dumps(line)),
        "kml_point": (tmp_path / "c.kml", AreaProblem.NO_POLYGON, point),
        "plan_empty": (tmp_path / "d.plan", AreaProblem.NO_POLYGON, json.dumps(empty_plan)),
        "two_vertices": (tmp_path / "e.geojson", AreaProblem.BAD_RING, poly(FIELD[:2])),
        "self_intersecting": (tmp_path / "f.geojson", AreaProblem.NOT_SIMPLE, poly(bow_tie)),
        "swapped": (tmp_path / "g.geojson", AreaProblem.OUT_OF_RANGE, json.dumps(far_east)),
    }


CASES = [
    "not_found",
    "not_json",
    "line_only",
    "kml_point",
    "plan_empty",
    "two_vertices",
    "self_intersecting",
    "swapped",
]


@pytest.mark.parametrize("case", CASES)
def test_each_bad_file_gives_its_problem(tmp_path, case):
    path, problem, *text = bad_cases(tmp_path)[case]
    if text:
        path.write_text(text[0])
    values = {**load_parameters(ROOT / "config" / "field_wgs84.yaml"), "area.file": str(path), "area.origin": []}
    with pytest.raises(AreaFileError) as err:
        mission_config(values)
    assert err.value.problem is problem
    assert str(path) in str(err.value)
    if case == "swapped":
        assert "swapped" in str(err.value)


def test_an_origin_of_another_site_is_refused(tmp_path):
    path = write_geojson(tmp_path / "a.geojson", polygon_doc())
    values = {
        **load_parameters(ROOT / "config" / "field_wgs84.yaml"),
        "area.file": str(path),
        "area.origin": [48.1, 11.5, 520.0],
    }
    with pytest.raises(AreaFileError) as err:  # Munich for a field near Zurich
        mission_config(values)
    assert err.value.problem is AreaProblem.MIXED_ORIGIN


def test_wgs84_and_map_metres_together_are_refused(tmp_path):
    path = write_geojson(tmp_path / "a.geojson", polygon_doc())
    values = {
        **load_parameters(ROOT / "config" / "field_wgs84.yaml"),
        "area.file": str(path),
        "area.polygon": FIELD.ravel().tolist(),
    }
    with pytest.raises(AreaFileError) as err:
        mission_config(values)
    assert err.value.problem is AreaProblem.MIXED_ORIGIN


def test_a_field_in_wgs84_plans_as_the_same_field_in_map_metres(tmp_path):
    base = load_parameters(ROOT / "config" / "field_wgs84.yaml")
    path = write_geojson(tmp_path / "a.geojson", polygon_doc())
    origin = [ORIGIN.latitude, ORIGIN.longitude, ORIGIN.altitude]
    geo = plan_mission(mission_config({**base, "area.file": str(path), "area.origin": origin}))
    metres = plan_mission(
        mission_config({**base, "area.file": "", "area.polygon": FIELD.ravel().tolist(), "area.origin": origin})
    )
    assert geo.coverage.waypoints.shape == metres.coverage.waypoints.shape
    assert np.abs(geo.coverage.waypoints - metres.coverage.waypoints).max() < 0.1
    assert geo.trajectory.duration == pytest.approx(metres.trajectory.duration, rel=1e-3)


def test_the_independent_monitor_reads_the_same_area(tmp_path):
    from mission_manager.core.planning.config import area_from
    from mission_manager.nodes.coverage_monitor import monitored_area

    path = write_geojson(tmp_path / "a.geojson", polygon_doc([HOLE]))
    origin = [ORIGIN.latitude, ORIGIN.longitude, ORIGIN.altitude]
    planner, _, notes, holes = area_from({"area.polygon": [], "area.file": str(path), "area.origin": origin})
    assert notes  # the hole is reported
    assert len(holes) == 1 and holes[0].no_fly  # an interior ring without a kind is a no-fly hole
    ring, seen = monitored_area(
        {
            "area.polygon": [],
            "area.file": str(path),
            "area.origin": origin,
            "area.hole_margin": 10.0,
            "area.hole_kinds": [],
        }
    )
    assert np.abs(ring - planner).max() < 1e-9
    assert seen.kinds == ("no_fly",)
    assert Polygon(seen.rings[0]).symmetric_difference(Polygon(holes[0].ring)).area < 1e-6
