"""DEM input (SPEC section 14): a GeoTIFF read with rasterio and placed in `map` through
area.origin, checked against the analytic ground it was written from (geographic and UTM),
and each refusal with a request that breaks only its rule, asserting its code."""

from __future__ import annotations

import numpy as np
import pytest

from mission_manager.cli import main as mission_plan
from mission_manager.core.mission.terrain import GridTerrain, Landform
from mission_manager.core.planning.config import mission_config
from mission_manager.dem import dem_of_plan, file_digest, read_dem, read_dem_extent
from mission_manager.demo.hills import HILLS, SITE, write_dem
from mission_manager.errors import ErrorCode, TerrainError, TerrainProblem

FIELD = np.array([[0.0, 0.0], [600.0, 0.0], [600.0, 400.0], [0.0, 400.0]])
VALUES = {
    "area.polygon": FIELD.ravel().tolist(),
    "area.origin": [SITE.latitude, SITE.longitude, SITE.altitude],
    "fleet.size": 5,
    "quality.coverage_length": 200.0,
}


def curvature_bound(ground: Landform, step: float) -> float:
    """How far two bilinear interpolations at ``step`` (the DEM's, then the map grid's) may be
    from a smooth ground: step^2 / 8 of its largest second derivative, twice, plus float32."""
    ridge = 2.0 * np.pi**2 * ground.ridge / ground.ridge_width**2
    bowl = 0.5 * np.pi**2 * ground.bowl / ground.bowl_radius**2
    return 2.0 * step**2 / 8.0 * (ridge + bowl) + 1e-4


@pytest.fixture(scope="module")
def hills(tmp_path_factory):
    return write_dem(tmp_path_factory.mktemp("dem") / "hills.tif", half_extent=900.0)


@pytest.mark.parametrize("crs", ["EPSG:4326", "EPSG:32632"])
def test_the_dem_in_map_is_the_ground_it_was_written_from(tmp_path, crs):
    path = write_dem(tmp_path / "hills.tif", half_extent=900.0, crs=crs)
    grid = read_dem(path, SITE, FIELD, 200.0)
    assert grid.x0 <= -200.0 and grid.y0 <= -200.0
    assert grid.x0 + grid.step * (grid.heights.shape[1] - 1) >= 800.0
    ground = GridTerrain.of(grid)
    pts = np.random.default_rng(3).uniform([-200.0, -200.0], [800.0, 600.0], (5000, 2))
    assert np.abs(ground.height(pts) - HILLS.height(pts)).max() <= curvature_bound(HILLS, 5.0)
    assert grid.file_digest == file_digest(path) and grid.source == str(path.resolve())


def test_a_dem_that_does_not_reach_over_the_area_and_its_reach_is_refused(hills):
    read_dem(hills, SITE, FIELD, 50.0)  # inside
    with pytest.raises(TerrainError) as err:
        read_dem(hills, SITE, FIELD + np.array([500.0, 0.0]), 50.0)  # the field 500 m east: beyond the DEM's 900 m
    assert err.value.problem is TerrainProblem.NOT_COVERED and err.value.code is ErrorCode.TERRAIN


def test_a_dem_with_no_data_under_the_area_is_refused(tmp_path):
    clean = write_dem(tmp_path / "clean.tif", half_extent=900.0)
    holed = write_dem(tmp_path / "holed.tif", half_extent=900.0, nodata_box=(300.0, 150.0, 320.0, 170.0))
    read_dem(clean, SITE, FIELD, 50.0)
    with pytest.raises(TerrainError) as err:
        read_dem(holed, SITE, FIELD, 50.0)
    assert err.value.problem is TerrainProblem.NO_DATA
    read_dem(holed, SITE, FIELD + np.array([0.0, 250.0]), 0.0)  # the same file, the hole not under the area


def test_a_dem_needs_the_map_frames_origin(hills):
    with pytest.raises(TerrainError) as err:
        read_dem(hills, None, FIELD, 50.0)
    assert err.value.problem is TerrainProblem.NO_ORIGIN


def test_a_file_that_is_not_a_raster_is_refused(tmp_path):
    bad = tmp_path / "dem.tif"
    bad.write_text("not a GeoTIFF")
    with pytest.raises(TerrainError) as err:
        read_dem(bad, SITE, FIELD, 50.0)
    assert err.value.problem is TerrainProblem.UNREADABLE


def test_a_node_refuses_a_plan_whose_dem_changed_since_it_was_made(tmp_path):
    path = write_dem(tmp_path / "hills.tif", half_extent=900.0)
    digest = file_digest(path)
    assert dem_of_plan(str(path), digest, SITE, FIELD, 50.0).file_digest == digest
    write_dem(path, ground=Landform(slope=(0.01, 0.0)), half_extent=900.0)  # the file is replaced
    with pytest.raises(TerrainError) as err:
        dem_of_plan(str(path), digest, SITE, FIELD, 50.0)
    assert err.value.problem is TerrainProblem.CHANGED


def test_the_simulators_world_is_the_whole_dem(hills):
    world = read_dem_extent(hills, SITE)
    ground = GridTerrain.of(world)
    assert world.x0 < -600.0 and world.y0 < -600.0 and ground.upper.min() > 600.0
    pts = np.random.default_rng(5).uniform(-600.0, 600.0, (2000, 2))
    assert np.abs(ground.height(pts) - HILLS.height(pts)).max() <= curvature_bound(HILLS, 5.0)


def test_a_vehicle_that_reaches_the_ground_has_crashed(hills):
    from mission_manager.sim.ground import GROUND_CONTACT, ground_contacts

    ground = GridTerrain.of(read_dem_extent(hills, SITE))
    xy = np.array([[100.0, 50.0], [450.0, 200.0], [-300.0, 10.0]])
    z = ground.height(xy)
    position = np.column_stack([xy, z + np.array([GROUND_CONTACT + 0.01, GROUND_CONTACT - 0.01, -5.0])])
    assert ground_contacts(ground, position, np.ones(3, bool)).tolist() == [False, True, True]
    assert ground_contacts(ground, position, np.array([True, False, True])).tolist() == [False, False, True]


def test_the_plan_over_the_dem_differs_from_the_flat_one_and_names_its_file(hills):
    flat = mission_config(VALUES)
    over = mission_config({**VALUES, "area.terrain_file": str(hills)})
    assert flat.geometry.terrain.flat and not over.geometry.terrain.flat
    assert over.geometry.terrain.source == str(hills.resolve())
    assert over.geometry.terrain.file_digest == file_digest(hills)


def test_photo_mode_over_a_dem_is_refused_until_its_overlaps_are_guaranteed(hills):
    mission_config({**VALUES, "area.terrain_file": str(hills)})  # video: flown
    mission_config({**VALUES, "camera.mode": "photo"})  # flat: flown
    with pytest.raises(TerrainError) as err:
        mission_config({**VALUES, "area.terrain_file": str(hills), "camera.mode": "photo"})
    assert err.value.problem is TerrainProblem.PHOTO


def test_mission_plan_reports_a_dem_that_does_not_cover_the_area_with_its_code(tmp_path, capsys):
    small = write_dem(tmp_path / "small.tif", half_extent=300.0)
    config = tmp_path / "c.yaml"
    poly = ", ".join(str(v) for v in FIELD.ravel())
    config.write_text(
        "/**:\n  ros__parameters:\n"
        f"    area: {{polygon: [{poly}], origin: [{SITE.latitude}, {SITE.longitude}, {SITE.altitude}], "
        f"terrain_file: {small}}}\n"
        "    fleet: {size: 5}\n    quality: {coverage_length: 200.0}\n"
    )
    assert mission_plan([str(config)]) == 2
    assert "[TERRAIN]" in capsys.readouterr().err


def test_the_geometry_message_carries_the_dem_and_a_node_reads_the_same_ground(hills):
    from mission_manager.ros.conversions import geometry_to_msg, msg_to_geometry

    geo = mission_config({**VALUES, "area.terrain_file": str(hills)}).geometry
    msg = geometry_to_msg(geo)
    assert msg.terrain_file == str(hills.resolve()) and msg.terrain_digest == file_digest(hills)
    back = msg_to_geometry(msg).terrain
    assert np.array_equal(back.heights, geo.terrain.heights) and back.digest == geo.terrain.digest
    flat = msg_to_geometry(geometry_to_msg(mission_config(VALUES).geometry))
    assert flat.terrain.flat
