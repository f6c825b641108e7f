"""`mission-plan --export` (SPEC section 10): plan.geojson valid RFC 7946 in WGS84, one
QGroundControl plan per UAV with the fields QGroundControl's loader requires and its waypoints
on the field at the agent's altitude, leader.csv equal to the trajectory, and a round trip of
the exported plan back into area.file."""

import csv
import json
import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from mission_manager.cli import main
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission
from mission_manager.export import export
from mission_manager.geo import area_in_map, read_area
from mission_manager.monitor.grid import rectangle as monitor_rectangle

from dds import ROOT

CONFIG = ROOT / "config" / "field_wgs84.yaml"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    values = {**load_parameters(CONFIG), "area.file": str(ROOT / "config" / "field.geojson")}
    values["demo.inspection.time"] = 200.0  # the export draws the scenario's inspection area
    values["demo.inspection.ahead"] = 300.0
    plan = plan_mission(mission_config(values))
    out = tmp_path_factory.mktemp("export")
    written = export(plan, values, out, sample_dt=1.0, firmware="px4")
    return plan, out, written


def to_map(plan, lon_lat) -> np.ndarray:
    o = plan.config.geometry.origin
    pts = np.asarray(lon_lat, dtype=float)
    return o.to_enu(pts[:, 1], pts[:, 0], o.altitude)[:, :2]


def signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def test_files_written(exported):
    plan, _, written = exported
    names = sorted(p.name for p in written)
    assert names == sorted(
        ["plan.geojson", "leader.csv", *(f"uav_{i}.plan" for i in range(1, plan.config.fleet_size + 1))]
    )


def test_geojson_is_valid_wgs84(exported):
    plan, out, _ = exported
    doc = json.loads((out / "plan.geojson").read_text())
    assert doc["type"] == "FeatureCollection"
    kinds: dict[str, int] = {}
    for f in doc["features"]:
        assert f["type"] == "Feature" and isinstance(f["properties"], dict)
        g = f["geometry"]
        assert g["type"] in ("Polygon", "LineString")
        kinds[f["properties"]["kind"]] = kinds.get(f["properties"]["kind"], 0) + 1
        rings = g["coordinates"] if g["type"] == "Polygon" else [g["coordinates"]]
        for ring in rings:
            for p in ring:
                assert len(p) in (2, 3) and -180 <= p[0] <= 180 and -90 <= p[1] <= 90
        if g["type"] == "Polygon":
            for ring in rings:
                assert len(ring) >= 4 and ring[0] == ring[-1]  # closed linear rings
            assert signed_area(np.array(rings[0])[:, :2]) > 0  # exterior counter-clockwise (RFC 7946)
        else:
            assert len(g["coordinates"]) >= 2
    n = plan.config.fleet_size
    assert kinds["area"] == 1 and kinds["lane"] == len(plan.coverage.lanes) and kinds["leader"] == 1
    assert kinds["agent"] == n and kinds["footprint"] >= n and kinds["inspection"] == 1


def test_geojson_geometry_back_in_map(exported):
    plan, out, _ = exported
    doc = json.loads((out / "plan.geojson").read_text())
    by_kind = {}
    for f in doc["features"]:
        by_kind.setdefault(f["properties"]["kind"], []).append(f)
    area = to_map(plan, by_kind["area"][0]["geometry"]["coordinates"][0])[:-1]
    assert Polygon(area).symmetric_difference(Polygon(plan.config.polygon)).area < 1.0  # m^2 of 1.2 km^2
    lanes = plan.coverage.lanes
    for f, lane in zip(by_kind["lane"], lanes, strict=True):
        xy = to_map(plan, f["geometry"]["coordinates"])
        assert np.abs(xy - plan.coverage.waypoints[lane.first : lane.first + lane.count]).max() < 1e-3
    origin_alt = plan.config.geometry.origin.altitude
    agents = {f["properties"]["id"]: f for f in by_kind["agent"]}
    for a in plan.agents:
        coords = np.array(agents[a.id]["geometry"]["coordinates"])
        # WGS84 altitude = origin altitude + agent altitude + the ground's curvature drop (< 0.3 m here)
        assert np.abs(coords[:, 2] - origin_alt - a.altitude).max() < 0.3
    # every footprint: the independent monitor's rectangle at the agent's position and yaw
    for f in by_kind["footprint"][:40]:
        a = plan.agents[f["properties"]["id"] - 1]
        k = round(f["properties"]["time_s"])
        _, x, y, _, yaw = a.samples[k]
        ring = to_map(plan, f["geometry"]["coordinates"][0])[:-1]
        expected = monitor_rectangle(x, y, yaw, a.coverage_length, a.footprint_width)
        assert Polygon(ring).symmetric_difference(Polygon(expected)).area < 1e-2 * a.coverage_length


def test_each_qgc_plan_has_the_fields_qgroundcontrol_requires(exported):
    plan, out, _ = exported
    cruise = plan.config.trajectory.cruise_speed
    area = Polygon(plan.config.polygon)
    for a in plan.agents:
        doc = json.loads((out / f"uav_{a.id}.plan").read_text())
        assert (doc["fileType"], doc["version"]) == ("Plan", 1) and isinstance(doc["groundStation"], str)
        m = doc["mission"]
        assert m["version"] == 2 and m["firmwareType"] == 12 and m["vehicleType"] == 2
        assert m["cruiseSpeed"] == cruise and m["hoverSpeed"] > 0
        home = m["plannedHomePosition"]
        assert len(home) == 3 and -90 <= home[0] <= 90 and -180 <= home[1] <= 180
        assert doc["geoFence"]["version"] == 2 and doc["rallyPoints"] == {"version": 2, "points": []}
        jumps = [it["doJumpId"] for it in m["items"]]
        assert jumps == list(range(1, len(jumps) + 1))
        for it in m["items"]:
            assert it["type"] == "SimpleItem" and it["autoContinue"] is True
            assert isinstance(it["command"], int) and isinstance(it["frame"], int) and len(it["params"]) == 7
        commands = [it["command"] for it in m["items"]]
        assert commands[0] == 22 and commands[1] == 178 and commands[-1] == 20  # takeoff, speed, ..., RTL
        assert m["items"][1]["params"][1] == cruise
        wps = [it for it in m["items"] if it["command"] == 16]
        assert len(wps) == 2 * len(plan.coverage.lanes)  # both ends of every lane
        for it in wps:
            assert it["frame"] == 3  # MAV_FRAME_GLOBAL_RELATIVE_ALT
            assert it["params"][6] == pytest.approx(a.altitude, abs=1e-3) == it["Altitude"]
            xy = to_map(plan, [[it["params"][5], it["params"][4]]])[0]
            # on the field: a lane end (where the lane's strip, L wide, leaves the area: within L / 2
            # of it), shifted across track by the agent's offset (under L / 2)
            assert area.distance(Point(xy)) <= plan.config.swath
        fences = doc["geoFence"]["polygons"]
        assert [f["inclusion"] for f in fences] == [True, True]
        grown = Polygon(to_map(plan, [[p[1], p[0]] for p in fences[1]["polygon"]]))
        assert len(fences[1]["polygon"]) <= 64  # a fence autopilots can store
        for it in wps:
            assert grown.contains(Point(to_map(plan, [[it["params"][5], it["params"][4]]])[0]))
        assert grown.contains(area)


def test_leader_csv_is_the_trajectory(exported):
    plan, out, _ = exported
    with (out / "leader.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["t_s"]) for r in rows])
    assert t[0] == 0 and np.all(np.diff(t) > 0) and t[-1] == pytest.approx(plan.trajectory.duration, abs=1e-3)
    s = plan.trajectory.sample(t)
    xyz = np.array([[float(r["x_east_m"]), float(r["y_north_m"]), float(r["z_up_m"])] for r in rows])
    assert np.abs(xyz - s["position"]).max() < 1e-3
    o = plan.config.geometry.origin
    lla = np.array([[float(r["lat_deg"]), float(r["lon_deg"]), float(r["alt_m"])] for r in rows])
    assert np.abs(o.to_enu(lla[:, 0], lla[:, 1], lla[:, 2]) - xyz).max() < 0.01


def test_round_trip_plan_to_area_file(exported):
    plan, out, _ = exported
    ring, _, _ = area_in_map(read_area(out / "uav_1.plan"), plan.config.geometry.origin)
    assert np.abs(ring - plan.config.polygon).max() < 1e-3


def test_cli_export_and_its_refusals(tmp_path, capsys):
    assert main([str(CONFIG), "--export", str(tmp_path / "x"), "--firmware", "ardupilot"]) == 0
    assert json.loads((tmp_path / "x" / "uav_2.plan").read_text())["mission"]["firmwareType"] == 3
    assert "wrote" in capsys.readouterr().out
    # map metres without area.origin: nothing to place the plan on the globe
    assert main([str(ROOT / "config" / "mission.yaml"), "--export", str(tmp_path / "y")]) == 2
    assert "area.origin" in capsys.readouterr().err
    assert not (tmp_path / "y").exists()


def test_yaw_convention_of_footprints_matches_the_monitor():
    from mission_manager.core.mission.camera import footprint_corners

    for yaw in np.linspace(-math.pi, math.pi, 9):
        a = footprint_corners(np.array([3.0, 4.0]), yaw, 80.0, 30.0)
        b = monitor_rectangle(3.0, 4.0, yaw, 80.0, 30.0)
        assert np.allclose(a, b)


def test_exported_plans_of_an_area_with_a_no_fly_hole_keep_clear_and_fence_it(tmp_path):
    """Each UAV's QGroundControl waypoints, joined by the straight legs the autopilot flies,
    keep the margin of the no-fly hole; the hole is an exclusion geofence, which reads back as
    a no-fly hole."""
    from mission_manager.core.mission.holes import NO_FLY, grown

    values = load_parameters(ROOT / "test" / "config" / "nofly_short.yaml")
    values["area.origin"] = [47.3977, 8.5456, 488.0]
    plan = plan_mission(mission_config(values))
    export(plan, values, tmp_path, sample_dt=1.0, firmware="px4")
    hole = plan.config.geometry.holes[0]
    margin = plan.config.geometry.hole_margin
    o = plan.config.geometry.origin
    for a in plan.agents:
        doc = json.loads((tmp_path / f"uav_{a.id}.plan").read_text())
        wps = [it["params"][4:6] for it in doc["mission"]["items"] if it["command"] == 16]
        xy = o.to_enu(np.array([w[0] for w in wps]), np.array([w[1] for w in wps]), o.altitude)[:, :2]
        from shapely.geometry import LineString

        assert LineString(xy).distance(hole.shape) >= margin - 0.01, a.id
        assert not LineString(xy).intersects(grown(hole.shape, margin - 0.05)), a.id
    area = read_area(tmp_path / "uav_1.plan")
    _, _, rings = area_in_map(area, o)
    assert len(rings) == 1 and Polygon(rings[0]).symmetric_difference(hole.shape).area < 1.0
    values_back = {**values, "area.polygon": [], "area.holes": [], "area.hole_vertex_counts": []}
    values_back["area.file"] = str(tmp_path / "uav_1.plan")
    back = mission_config(values_back)
    assert [h.kind for h in back.geometry.holes] == [NO_FLY]


def test_exported_plans_of_a_corridor_fly_the_narrower_line_lower_and_keep_clear(tmp_path):
    """Two no-fly holes with a corridor narrower than the line between them (a fitted cell,
    core/respace.py): each UAV's QGroundControl legs keep the margin of both holes, the items in
    the corridor are at the narrower line's lower altitude, and the re-spacing is a leg of its
    own (the altitude changes there, not along a lane)."""
    from shapely.geometry import LineString

    values = load_parameters(ROOT / "test" / "config" / "corridor_short.yaml")
    values["area.origin"] = [47.3977, 8.5456, 488.0]
    plan = plan_mission(mission_config(values))
    geo = plan.flight.geometry
    assert geo.lane_swaths and min(geo.lane_swaths) < geo.swath
    export(plan, values, tmp_path, sample_dt=1.0, firmware="px4")
    holes = [h.shape for h in geo.holes]
    o = geo.origin
    low = float(geo.camera.altitude(min(geo.lane_swaths) / geo.fleet_size))
    for a in plan.agents:
        doc = json.loads((tmp_path / f"uav_{a.id}.plan").read_text())
        items = [it for it in doc["mission"]["items"] if it["command"] == 16]
        xy = o.to_enu(
            np.array([it["params"][4] for it in items]), np.array([it["params"][5] for it in items]), o.altitude
        )[:, :2]
        alts = np.array([it["Altitude"] for it in items])
        for h in holes:
            assert LineString(xy).distance(h) >= geo.hole_margin - 0.01, a.id
        assert alts.min() == pytest.approx(low, abs=1e-3) and alts.max() == pytest.approx(
            geo.surveillance_altitude, abs=1e-3
        )
        # a leg along which the altitude changes is a re-spacing leg: no longer than the line's change
        change = np.abs(np.diff(alts)) > 1e-3
        step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        assert change.any() and step[change].max() <= 0.5 * geo.swath + 1e-6


def test_a_battery_exports_one_plan_per_uav_and_sortie_from_take_off_to_landing_on_its_spot(tmp_path):
    """With energy.battery_wh set (100 Wh: two sorties of the field), every UAV gets a plan per
    sortie: take off on its landing spot, waypoints on the path the sortie's setpoints fly (each
    within 0.5 m of them, sampled every 0.1 s), land on the spot; at most export.max_items items.
    A limit below what a sortie needs refuses the export with its code and writes nothing."""
    from shapely.geometry import LineString
    from shapely.geometry import Point as ShapelyPoint

    from mission_manager.cli import plan_sorties_of
    from mission_manager.errors import ErrorCode, InvalidParameter

    values = {
        **load_parameters(CONFIG),
        "area.file": str(ROOT / "config" / "field.geojson"),
        "energy.battery_wh": 100.0,
    }
    plan = plan_mission(mission_config(values))
    sorties = plan_sorties_of(plan, values)
    assert len(sorties.sorties) == 2
    out = tmp_path / "export"
    written = {p.name for p in export(plan, values, out, sorties=sorties)}
    origin = plan.config.geometry.origin
    for s in sorties.sorties:
        samples = s.samples(plan.flight, 0.1)
        for a in plan.agents:
            name = f"uav_{a.id}_sortie_{s.index}.plan"
            assert name in written
            items = json.loads((out / name).read_text())["mission"]["items"]
            assert len(items) <= 500
            assert [items[0]["command"], items[1]["command"], items[-1]["command"]] == [22, 178, 21]
            spot = sorties.spots[a.id - 1]
            for item in (items[0], items[-1]):
                lat, lon = item["params"][4:6]
                assert np.allclose(origin.to_enu(lat, lon, origin.altitude)[0, :2], spot[:2], atol=1e-3)
            track = samples[a.id - 1]
            path = LineString(track[:, 1:4])
            for item in items[2:-1]:
                lat, lon, h = item["params"][4:7]
                x, y = origin.to_enu(lat, lon, origin.altitude)[0, :2]
                assert path.distance(ShapelyPoint(x, y, h + spot[2])) < 0.5, (name, x, y, h)
                # shapely's distance is planar: check the height at the nearest sample too
                k = int(np.argmin(np.hypot(track[:, 1] - x, track[:, 2] - y) + np.abs(track[:, 3] - h)))
                assert abs(track[k, 3] - h) < 0.5 and np.hypot(track[k, 1] - x, track[k, 2] - y) < 0.5
    with pytest.raises(InvalidParameter) as err:
        export(plan, {**values, "export.max_items": 10}, tmp_path / "refused", sorties=sorties)
    assert err.value.code is ErrorCode.INVALID_PARAMETER and "export.max_items = 10" in str(err.value)
    assert not (tmp_path / "refused").exists()


def test_photo_mode_plans_switch_distance_triggering_on_at_each_lane_start_and_off_at_its_end(tmp_path):
    """camera.mode photo (SPEC section 13): in every UAV's plan, and in every plan of a sortie,
    MAV_CMD_DO_SET_CAM_TRIGG_DIST (206) with d_i = (1 - f) w_i follows the waypoint of each
    lane's first point, and with 0 the waypoint of its last; on and off alternate, the camera is
    off at the landing. In the whole-mission plan there is one pair per lane, each right after
    the waypoint at the agent's position when the leader starts (ends) that lane."""
    from mission_manager.cli import plan_sorties_of
    from mission_manager.core.formation.law import surveillance_layout

    photo = {"camera.mode": "photo", "quality.front_overlap": 0.75, "camera.trigger_interval": 2.0}
    values = {
        **load_parameters(CONFIG),
        "area.file": str(ROOT / "config" / "field.geojson"),
        "energy.battery_wh": 100.0,
        **photo,
    }
    plan = plan_mission(mission_config(values))
    sorties = plan_sorties_of(plan, values)
    out = tmp_path / "export"
    export(plan, values, out, sorties=sorties)
    geo = plan.config.geometry
    shares = surveillance_layout(geo.fleet_size, geo.swath).targets
    origin = geo.origin
    wt = plan.trajectory.waypoint_times
    for a in plan.agents:
        d = geo.photo.trigger_distance(geo.line.footprint_width(shares[a.id - 1]))
        names = [f"uav_{a.id}.plan"] + [f"uav_{a.id}_sortie_{s.index}.plan" for s in sorties.sorties]
        for name in names:
            items = json.loads((out / name).read_text())["mission"]["items"]
            switches = [(k, it["params"][0]) for k, it in enumerate(items) if it["command"] == 206]
            assert switches and [v > 0 for _, v in switches] == [True, False] * (len(switches) // 2), name
            assert all(v == pytest.approx(d, abs=1e-3) for _, v in switches if v > 0)
            assert all(items[k - 1]["command"] == 16 for k, _ in switches)  # right after a waypoint
            assert len(items) <= 500
        items = json.loads((out / names[0]).read_text())["mission"]["items"]
        ons = [k for k, it in enumerate(items) if it["command"] == 206 and it["params"][0] > 0]
        offs = [k for k, it in enumerate(items) if it["command"] == 206 and it["params"][0] == 0]
        assert len(ons) == len(offs) == len(plan.coverage.lanes)
        starts = [wt[lane.first] for lane in plan.coverage.lanes]
        ends = [wt[lane.first + lane.count - 1] for lane in plan.coverage.lanes]
        for ks, times in ((ons, starts), (offs, ends)):
            expected = surveillance_tracks_at(plan, np.array(times))[a.id - 1]
            for k, p in zip(ks, expected, strict=True):
                lat, lon = items[k - 1]["params"][4:6]
                assert np.allclose(origin.to_enu(lat, lon, origin.altitude)[0, :2], p[:2], atol=1e-3)
    video = plan_mission(mission_config({**values, "camera.mode": "video"}))
    export(video, values, tmp_path / "video", sorties=plan_sorties_of(video, values))
    for path in (tmp_path / "video").glob("*.plan"):
        assert all(it["command"] != 206 for it in json.loads(path.read_text())["mission"]["items"])


def surveillance_tracks_at(plan, t):
    from mission_manager.core.planning.plan import surveillance_tracks

    return surveillance_tracks(plan.config.geometry, plan.flight, t)[0]
