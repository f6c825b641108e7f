"""Holes, no-fly zones, the sweep and the start (SPEC section 11), against exact geometry.

Every plan here is checked on what the formation flies: each camera centre sampled every
0.25 s along the optimised trajectory, consecutive samples joined, against the holes (shapely
distance), and the footprints swept between consecutive samples against the area minus the
holes.
"""

import itertools
import json
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.affinity import rotate as shp_rotate
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from mission_manager.core.coverage.lanes import plan_coverage, sweep_frame
from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.core.mission.holes import grown
from mission_manager.core.planning.area import frame_at, variants
from mission_manager.core.planning.config import mission_config
from mission_manager.core.planning.plan import MissionPlan, plan_mission
from mission_manager.core.planning.refly import plan_refly
from mission_manager.errors import (
    HoleProblem,
    InspectionRejected,
    InvalidHoles,
    InvalidParameter,
    InvalidPolygon,
    Rejection,
)

from factories import SMALL, load, run

MARGIN = 10.0


def values(holes=(), kinds=None, **extra):
    """The small mission (1.5 km x 0.6 km, L = 200 m, 5 UAVs) with ``holes`` (rings)."""
    flat = [float(v) for ring in holes for xy in ring for v in xy]
    out = {
        **SMALL,
        "area.holes": flat,
        "area.hole_vertex_counts": [len(r) for r in holes],
        "area.hole_kinds": list(kinds) if kinds else [],
        "area.hole_margin": MARGIN,
    }
    out.update(extra)
    return out


def swept(samples: np.ndarray, camera) -> Polygon:
    """The ground one camera's footprints sweep between consecutive samples [t, x, y, z, yaw]:
    the union of the convex hulls of consecutive footprints (each from the sample's own
    altitude: a fitted cell's narrower line flies lower). A run of samples on one straight
    line at one footprint and heading sweeps exactly the hull of its first and last footprint,
    so such runs are merged before the hulls are built (vectorised, one union)."""
    _, x, y, z, yaw = samples.T
    length = np.asarray(camera.coverage_length(z), dtype=float)
    width = np.asarray(camera.footprint_width(length), dtype=float)
    along = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)
    across = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
    centre = np.stack([x, y], axis=1)
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])  # (across, along) per corner
    corners = (
        centre[:, None, :]
        + (signs[None, :, 0, None] * 0.5 * length[:, None, None]) * across[:, None, :]
        + (signs[None, :, 1, None] * 0.5 * width[:, None, None]) * along[:, None, :]
    )
    step = np.diff(centre, axis=0)
    norm = np.linalg.norm(step, axis=1)
    unit = step / np.where(norm > 0.0, norm, 1.0)[:, None]
    moving = norm > 1e-9
    straight = (
        moving[:-1]
        & moving[1:]
        & (np.abs(unit[:-1, 0] * unit[1:, 1] - unit[:-1, 1] * unit[1:, 0]) < 1e-9)
        & (np.einsum("ij,ij->i", unit[:-1], unit[1:]) > 0.0)
    )
    same = (np.abs(np.diff(z)) <= 1e-9) & (np.abs(np.diff(yaw)) <= 1e-12)
    through = straight & same[:-1] & same[1:]  # sample k + 1 lies inside one straight run
    keep = np.concatenate([[0], np.flatnonzero(~through) + 1, [len(samples) - 1]])
    pairs = np.concatenate([corners[keep[:-1]], corners[keep[1:]]], axis=1)
    return shapely.union_all(shapely.convex_hull(shapely.multipoints(pairs)))


def tracks(plan):
    """Per camera: its sampled centre path (LineString); and what all of them image."""
    cam = plan.config.camera
    paths = [LineString(a.samples[:, 1:3]) for a in plan.agents]
    return paths, unary_union([swept(a.samples, cam) for a in plan.agents])


def check_plan(plan, area: Polygon, no_fly: list[Polygon], no_care: list[Polygon], also=None):
    """No camera within the margin of a no-fly hole; returns what the flight (with the
    footprints ``also`` of another flight) leaves unimaged: (all of it, the part farther than
    the margin from any no-fly hole), in m^2 and as geometry."""
    paths, imaged = tracks(plan)
    if no_fly:
        zone = unary_union(no_fly)
        closest = min(p.distance(zone) for p in paths)
        assert closest >= MARGIN - 0.01, f"a camera came {closest:.3f} m from a no-fly hole"
    if also is not None:
        imaged = imaged.union(also)
    required = area.difference(unary_union(no_fly + no_care)) if no_fly or no_care else area
    left = required.difference(imaged)
    band = unary_union([grown(h, MARGIN) for h in no_fly]) if no_fly else Polygon()
    outside = left.difference(band.buffer(1e-6)) if no_fly else left
    return left, outside, imaged


def assert_covered(plan, area, no_fly, no_care):
    """Everything but the holes imaged, except what lies within the margin of a no-fly hole."""
    left, outside, _ = check_plan(plan, area, no_fly, no_care)
    assert outside.area < 1.0, f"{outside.area:.2f} m^2 unimaged farther than the margin from any no-fly hole"
    return left.area


# --- input and its errors -------------------------------------------------------------------


SQUARE = [(600.0, 200.0), (800.0, 200.0), (800.0, 400.0), (600.0, 400.0)]


@pytest.mark.parametrize(
    ("overrides", "problem"),
    [
        ({"area.hole_vertex_counts": [3]}, HoleProblem.COUNTS),  # 4 vertices given, 3 counted
        ({"area.hole_kinds": ["no_fly", "no_care"]}, HoleProblem.KINDS),  # two kinds, one hole
        ({"area.hole_kinds": ["forbidden"]}, HoleProblem.KINDS),  # not a kind
        ({"area.holes": [600.0, 200.0, 800.0, 400.0, 800.0, 200.0, 600.0, 400.0]}, HoleProblem.NOT_SIMPLE),  # bow tie
        ({"area.holes": [1400.0, 200.0, 1600.0, 200.0, 1600.0, 400.0, 1400.0, 400.0]}, HoleProblem.OUTSIDE),
    ],
)
def test_each_bad_hole_is_refused_with_its_problem(overrides, problem):
    v = {**values([SQUARE]), **overrides}
    with pytest.raises(InvalidHoles) as info:
        mission_config(v)
    assert info.value.problem is problem and info.value.code == "INVALID_HOLES", str(info.value)


def test_overlapping_holes_are_refused():
    other = [(700.0, 300.0), (900.0, 300.0), (900.0, 500.0), (700.0, 500.0)]
    with pytest.raises(InvalidHoles) as info:
        mission_config(values([SQUARE, other]))
    assert info.value.problem is HoleProblem.OVERLAP and "holes 1 and 2" in str(info.value)
    apart = [(900.0, 300.0), (1000.0, 300.0), (1000.0, 500.0), (900.0, 500.0)]
    assert len(mission_config(values([SQUARE, apart])).geometry.holes) == 2  # the same two, apart: fine


# --- exact geometry ---------------------------------------------------------------------------


def test_rectangular_no_fly_hole_along_the_lanes_the_area_is_imaged_in_full():
    """A hole whose edges run along and across the lanes: every point but the hole is imaged
    (the footprints reach the margin band from outside it), and no camera comes near."""
    hole = [(500.0, 250.0), (800.0, 250.0), (800.0, 330.0), (500.0, 330.0)]
    plan = plan_mission(mission_config(values([hole])), sample_dt=0.25)
    left = assert_covered(plan, Polygon(np.reshape(SMALL["area.polygon"], (-1, 2))), [Polygon(hole)], [])
    assert left < 1.0
    assert plan.area.cells.residual.area < 1.0


@st.composite
def area_with_holes(draw):
    """A rotated rectangle (0.9-1.5 km by 0.4-0.7 km) with one or two convex holes inside."""
    w, h = draw(st.floats(900, 1500)), draw(st.floats(400, 700))
    angle = draw(st.floats(0, 180))
    outer = shp_rotate(box(0, 0, w, h), angle, origin=(0, 0))
    holes = []
    for _ in range(draw(st.integers(1, 2))):
        cx, cy = draw(st.floats(0.2, 0.8)), draw(st.floats(0.25, 0.75))
        size = draw(st.floats(40, 180))
        k = draw(st.integers(3, 5))
        turn = draw(st.floats(0, 2 * math.pi))
        radii = [draw(st.floats(0.6, 1.0)) for _ in range(k)]
        ring = [
            (
                cx * w + size * r * math.cos(turn + 2 * math.pi * i / k),
                cy * h + size * r * math.sin(turn + 2 * math.pi * i / k),
            )
            for i, r in enumerate(radii)
        ]
        holes.append(shp_rotate(Polygon(ring), angle, origin=(0, 0)))
    assume(all(outer.buffer(-5).contains(p) for p in holes))
    assume(all(not a.buffer(5).intersects(b) for a, b in itertools.combinations(holes, 2)))
    return outer, holes


# The generated cases hypothesis once found failing (WKT at full precision, each with what it
# broke), and their neighbours 1e-6 m away: each a test of its own, run on every run.
FOUND = json.loads((Path(__file__).parent / "config" / "holes_examples.json").read_text())


@pytest.mark.parametrize("case", FOUND, ids=[f"found{i}" for i in range(len(FOUND))])
def test_found_areas_with_no_fly_holes_are_covered_and_kept_clear(case):
    """The cases of ``test/config/holes_examples.json`` (see ``check_area``)."""
    from shapely import from_wkt

    check_area(from_wkt(case["outer"]), [from_wkt(h) for h in case["holes"]])


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(area_with_holes())
def test_generated_areas_with_no_fly_holes_are_covered_and_kept_clear(case):
    """Random areas with holes (derandomised): see ``check_area``."""
    check_area(*case)


def check_area(outer: Polygon, holes: list[Polygon]) -> None:
    """The plan keeps every camera out of the margins and images everything farther than the
    margin, but for what its own prediction says it cannot reach with the whole line (a
    corridor between two holes narrower than the line); the re-fly of that prediction, with a
    narrower line flying lower, images it, keeping clear too."""
    rings = [np.array(p.exterior.coords)[:-1] for p in holes]
    v = values(rings)
    v["area.polygon"] = np.array(outer.exterior.coords)[:-1].ravel().tolist()
    plan = plan_mission(mission_config(v), sample_dt=0.25)
    _, outside, imaged = check_plan(plan, outer, holes, [])
    predicted = plan.area.cells.residual
    assert outside.difference(predicted.buffer(1.0)).area < 1.0  # nothing unimaged it did not predict
    # What the whole line cannot reach lies beside a no-fly hole, within the line's width of its
    # margin (a corridor between holes), never out in the open.
    near = unary_union([grown(h, MARGIN + plan.config.swath) for h in holes])
    assert predicted.difference(near).area < 1.0
    parts = [g for g in getattr(predicted, "geoms", [predicted]) if g.area > 1.0]  # the planner's min gap
    if not parts:
        return
    narrowest = 5 * float(plan.config.camera.coverage_length(10.0))  # N cameras at limits.min_altitude
    try:
        refly = plan_refly(v, [np.array(g.exterior.coords)[:-1] for g in parts], sample_dt=0.25)
    except InvalidPolygon as exc:  # no line of any legal width reaches them: they lie in a corridor
        assert "closer than that" in str(exc)
        assert predicted.difference(unary_union([grown(h, MARGIN + narrowest) for h in holes])).area < 1.0
        return
    assert refly.config.swath < plan.config.swath  # narrower, lower
    _, outside, _ = check_plan(refly, outer, holes, [], also=imaged)
    # Left after the re-fly: only where even the narrowest line cannot reach.
    near = unary_union([grown(h, MARGIN + narrowest) for h in holes])
    assert outside.difference(near).area < 1.0, f"{outside.difference(near).area:.2f} m^2 left after the re-fly"


def test_no_care_hole_is_overflown_not_imaged_and_shortens_the_plan():
    """A lake at the edge of the area: the lanes across it end at it, so the plan is shorter
    than covering it; flying over it is allowed."""
    lake = [(1100.0, 0.0), (1500.0, 0.0), (1500.0, 600.0), (1100.0, 600.0)]  # on the edge: inside
    with_lake = plan_mission(mission_config(values([lake], kinds=["no_care"])), sample_dt=0.25)
    without = plan_mission(mission_config(values()), sample_dt=0.25)
    assert with_lake.trajectory.duration < without.trajectory.duration - 60.0
    assert_covered(with_lake, Polygon(np.reshape(SMALL["area.polygon"], (-1, 2))), [], [Polygon(lake)])
    inner = [(600.0, 200.0), (800.0, 200.0), (800.0, 400.0), (600.0, 400.0)]
    middle = plan_mission(mission_config(values([inner], kinds=["no_care"])), sample_dt=0.25)
    paths, _ = tracks(middle)
    assert any(p.intersects(Polygon(inner)) for p in paths)  # overflown


# --- sweep and start -----------------------------------------------------------------------------


POLYGONS = [
    [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0],  # the rectangle: the longest edge is best
    [0.0, 0.0, 1600.0, 0.0, 1900.0, 900.0, 300.0, 900.0],  # a parallelogram
    [0.0, 0.0, 1400.0, 200.0, 1000.0, 900.0, 100.0, 700.0],  # an irregular quad
]


@pytest.mark.parametrize("polygon", POLYGONS)
def test_best_never_flies_longer_than_the_longest_edge(polygon):
    paper = plan_mission(mission_config({**SMALL, "area.polygon": polygon}))
    best = plan_mission(mission_config({**SMALL, "area.polygon": polygon, "coverage.sweep": "best"}))
    assert best.trajectory.duration <= paper.trajectory.duration + 1e-9
    timed = dict(best.area.candidates)
    assert min(timed.values()) == pytest.approx(best.trajectory.duration)


@pytest.mark.parametrize("corner", [(0.0, 0.0), (1500.0, 0.0), (1500.0, 600.0), (0.0, 600.0)])
def test_the_plan_starts_at_the_corner_nearest_the_start_point(corner):
    """The possible starts are the ends of the first and last lanes of the paper's plan; the
    plan starts at the one nearest the point (a launch site 50 m outside the corner)."""
    start = np.array(corner) + 50.0 * np.sign(np.array(corner) - np.array([750.0, 300.0]))
    plan = plan_mission(mission_config({**SMALL, "coverage.start": start.tolist()}))
    paper = plan_coverage(np.reshape(SMALL["area.polygon"], (-1, 2)), 200.0, plan.config.spacing)
    first, last = paper.lanes[0], paper.lanes[-1]
    ends = paper.waypoints[[first.first, first.first + first.count - 1, last.first, last.first + last.count - 1]]
    nearest = ends[np.argmin(np.linalg.norm(ends - start, axis=1))]
    assert np.allclose(plan.coverage.waypoints[0], nearest, atol=1e-6)
    assert np.linalg.norm(plan.coverage.waypoints[0] - np.array(corner)) < 150.0


def test_start_with_holes_moves_the_first_waypoint_to_the_near_corner():
    hole = [(600.0, 200.0), (800.0, 200.0), (800.0, 400.0), (600.0, 400.0)]
    for corner in ((0.0, 0.0), (1500.0, 600.0)):
        plan = plan_mission(mission_config(values([hole], **{"coverage.start": list(corner)})))
        assert np.linalg.norm(plan.coverage.waypoints[0] - np.array(corner)) < 250.0, corner


def test_frame_variants_are_the_four_corners():
    poly = np.reshape(SMALL["area.polygon"], (-1, 2))
    firsts = {
        tuple(np.round(plan_coverage(poly, 200.0, 50.0, f).waypoints[0])) for f in variants(sweep_frame(poly), False)
    }
    assert len(firsts) == 4
    frame = frame_at(poly, math.radians(30.0))
    _, across = frame.to_local(poly)
    assert across.min() == pytest.approx(0.0, abs=1e-9)


# --- inspections ------------------------------------------------------------------------------------


def test_an_inspection_whose_layout_enters_a_no_fly_margin_is_refused_with_its_code():
    """Lane 0 flies +x along y = 100 (band 0-200 m; cameras at 20 ... 180 m). A no-fly hole
    above it (y from 225 m, margin 40 m) leaves the surveillance line clear (45 m); an
    inspection at the band's edge puts the edge camera at 190 m (35 m): refused, NO_FLY. The
    same request without the hole is accepted."""
    hole = [(1100.0, 225.0), (1250.0, 225.0), (1250.0, 260.0), (1100.0, 260.0)]
    common = {"coverage.start": [0.0, 0.0], "area.hole_margin": 40.0}
    outcomes = {}
    for name, holes in (("hole", [hole]), ("free", [])):
        plan = plan_mission(mission_config(values(holes, **common)))
        sup = MissionSupervisor(SupervisorSettings(), 9.0)
        load(sup, plan.flight, 10.0)
        sup.execute(11.0)
        run(sup, 11.0, 20.0)
        f = sup.positions(20.0).mean(axis=0)
        prog = sup.progress(20.0)
        assert prog.lane == 0 and abs(f[1] - 100.0) < 1.0
        centre = ahead_of(f[0], f[1], prog.formation_yaw, prog.lane, 1175.0 - f[0], -70.0)
        try:
            sup.request(InspectionRequest(centre, 60.0, count=3), 20.0)
            outcomes[name] = None
        except InspectionRejected as exc:
            outcomes[name] = exc.rule
    assert outcomes == {"hole": Rejection.NO_FLY, "free": None}


def test_the_plan_json_and_the_message_carry_the_holes():
    from mission_manager.cli import plan_to_json as plan_json

    hole = [(600.0, 200.0), (800.0, 200.0), (800.0, 400.0), (600.0, 400.0)]
    plan = plan_mission(mission_config(values([hole])))
    doc = json.loads(json.dumps(plan_json(plan)))
    assert doc["holes"][0]["kind"] == "no_fly" and len(doc["holes"][0]["ring"]) == 4
    assert doc["cells"]["count"] >= 1 and doc["cells"]["residual_m2"] < 1.0


# --- the re-fly, the ledger, the monitor's watch, the messages ------------------------------------


def test_a_refly_of_gaps_beside_a_no_fly_hole_keeps_clear_and_covers_them():
    hole = [(600.0, 250.0), (820.0, 280.0), (780.0, 420.0), (620.0, 380.0)]
    v = values([hole])
    gaps = [
        np.array([(560.0, 200.0), (900.0, 200.0), (900.0, 245.0), (560.0, 245.0)]),  # below the hole
        np.array([(830.0, 260.0), (900.0, 260.0), (900.0, 440.0), (830.0, 440.0)]),  # beside it
    ]
    plan = plan_refly(v, gaps, sample_dt=0.25)
    paths, imaged = tracks(plan)
    assert min(p.distance(Polygon(hole)) for p in paths) >= MARGIN - 0.01
    band = grown(Polygon(hole), MARGIN)
    left = unary_union([Polygon(g) for g in gaps]).difference(Polygon(hole)).difference(imaged)
    assert left.difference(band.buffer(1e-6)).area < 1.0


def test_the_ledger_counts_no_hole_as_a_gap():
    from mission_manager.monitor.grid import CameraModel
    from mission_manager.monitor.ledger import CoverageLedger

    cam = CameraModel(2 * math.atan(0.5), 2 * math.atan(0.25), 100)
    area = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0]])
    hole = np.array([[40.0, 20.0], [60.0, 20.0], [60.0, 40.0], [40.0, 40.0]])
    led = CoverageLedger(area, cam, holes=(hole,))
    for agent, y in enumerate((10.0, 50.0)):  # two cameras imaging y 0-20 and 40-60 (20 m wide footprints)
        for x in np.arange(0.0, 100.0 + 1e-9, 1.0):
            led.add(agent, float(x), y, 20.0, 0.0)
    gaps = unary_union(led.gaps())
    # What is left: the strip y 20-40 beside the hole, not the hole itself.
    expected = box(0, 20, 100, 40).difference(Polygon(hole))
    assert gaps.symmetric_difference(expected).area < 1.0
    assert led.summary()["polygon_area_m2"] == pytest.approx(6000.0 - 400.0)


def test_the_monitor_watch_counts_entries_and_the_margin_on_hand_made_poses():
    from mission_manager.monitor.zones import MonitoredHoles, NoFlyWatch
    from mission_manager.parameters.holes import hole_rings

    rings, kinds = hole_rings([0, 0, 10, 0, 10, 10, 0, 10, 50, 50, 60, 50, 60, 60], [4, 3], ["no_fly", "no_care"])
    holes = MonitoredHoles(rings, kinds, 5.0)
    watch = NoFlyWatch(holes)
    for x, y in ((20.0, 5.0), (13.0, 5.0), (5.0, 5.0), (55.0, 52.0)):  # 10 m, 3 m, inside, in the no-care hole
        watch.add(0, 0.0, x, y)
    s = watch.summary()
    assert s["entries"] == 1 and s["within_margin"] == 2 and s["min_distance_m"] == 0.0
    assert s["first_entry"][0] == 1 and s["no_fly_holes"] == 1
    with pytest.raises(InvalidHoles) as info:
        hole_rings([0, 0, 1, 0, 1, 1], [4], [])
    assert info.value.problem is HoleProblem.COUNTS


@pytest.mark.parametrize(
    ("given", "in_file", "problem"),
    [
        (["no_fly"], (), HoleProblem.KINDS),  # area.hole_kinds: one for two holes (the monitor spread it)
        ((), ("no_care",), ("no_care", "no_care")),  # the file's one kind is every hole's (geo.read_area)
        ((), (), ("no_fly", "no_fly")),
    ],
)
def test_the_monitor_reads_an_area_files_hole_kinds_by_the_planners_rule(tmp_path, given, in_file, problem):
    """One kind for two holes was spread over both by the monitor and refused by the planner:
    both now read the parameter forms with parameters.holes, so they agree on every file."""
    from mission_manager.nodes.coverage_monitor import monitored_area
    from mission_manager.parameters import SPECS

    area = {
        "type": "Feature",
        "properties": {"hole_kinds": list(in_file)} if in_file else {},
        "geometry": {
            "type": "Polygon",
            "coordinates": [
                [[8.0, 47.0], [8.01, 47.0], [8.01, 47.01], [8.0, 47.01], [8.0, 47.0]],
                [[8.001, 47.001], [8.002, 47.001], [8.002, 47.002], [8.001, 47.001]],
                [[8.005, 47.005], [8.006, 47.005], [8.006, 47.006], [8.005, 47.005]],
            ],
        },
    }
    path = tmp_path / "area.geojson"
    path.write_text(json.dumps(area))
    p = {name: spec.default for name, spec in SPECS.items()} | {"area.file": str(path), "area.hole_kinds": list(given)}
    planner = {"area.file": str(path), "area.hole_kinds": list(given), "fleet.size": 7}
    if not isinstance(problem, HoleProblem):
        _, holes = monitored_area(p)
        assert holes.kinds == problem
        assert tuple(h.kind for h in mission_config(planner).geometry.holes) == problem
        return
    with pytest.raises(InvalidParameter):
        monitored_area(p)
    with pytest.raises(InvalidHoles) as info:
        mission_config(planner)
    assert info.value.problem is problem


def test_the_geometry_message_carries_the_holes_both_ways():
    from mission_manager.ros import conversions as cv
    from mission_manager.ros.conversions import MalformedMessage

    lake = [(1100.0, 0.0), (1500.0, 0.0), (1500.0, 600.0), (1100.0, 600.0)]
    geo = mission_config(values([SQUARE, lake], kinds=["no_fly", "no_care"])).geometry
    msg = cv.geometry_to_msg(geo, "abc")
    back = cv.msg_to_geometry(msg)
    assert [h.kind for h in back.holes] == ["no_fly", "no_care"] and back.hole_margin == MARGIN
    assert all(np.array_equal(a.ring, b.ring) for a, b in zip(geo.holes, back.holes, strict=True))
    msg.hole_kinds = [0, 7]
    with pytest.raises(MalformedMessage):
        cv.msg_to_geometry(msg)


def test_a_geojson_hole_takes_its_kind_from_the_feature(tmp_path):
    from mission_manager.core.planning.config import area_from

    o = (47.0, 8.0)
    ring = [[8.0, 47.0], [8.02, 47.0], [8.02, 47.01], [8.0, 47.01], [8.0, 47.0]]
    lake = [[8.005, 47.002], [8.01, 47.002], [8.01, 47.006], [8.005, 47.006], [8.005, 47.002]]
    doc = {
        "type": "Feature",
        "properties": {"kind": "no_care"},
        "geometry": {"type": "Polygon", "coordinates": [ring, lake]},
    }
    path = tmp_path / "a.geojson"
    path.write_text(json.dumps(doc))
    _, _, _, holes = area_from({"area.polygon": [], "area.file": str(path), "area.origin": [o[0], o[1], 0.0]})
    assert [h.kind for h in holes] == ["no_care"]


def _join_case():
    """The 1.5 km x 0.6 km area with the tilted no-fly hole; the fleet holds at the plan's
    start (lane 0 from the corner (0, 0)), and ``beyond`` is a mission time whose slots lie on
    the far side of the hole."""
    hole = Polygon([(600.0, 220.0), (820.0, 260.0), (760.0, 420.0), (620.0, 380.0)])
    plan = plan_mission(mission_config(values([list(hole.exterior.coords)[:-1]], **{"coverage.start": [0.0, 0.0]})))
    ref = plan.flight.reference.polynomial
    taus = np.linspace(0.0, plan.flight.duration * 0.999, 4000)
    xy = ref.evaluate(taus)[:, :2]
    beyond = float(taus[np.argmin(np.hypot(xy[:, 0] - 1400.0, xy[:, 1] - 500.0))])
    sup = MissionSupervisor(SupervisorSettings(), 9.0)
    load(sup, plan.flight, 10.0)
    return hole, plan, sup, beyond


def test_a_join_across_a_no_fly_hole_flies_round_it_from_rest_to_rest():
    """A goal starting the mission beyond the hole: the straight level legs would cross it, so
    every UAV flies round it (corners of the shortest clear path, at rest at each); sampled
    densely, consecutive samples joined, no path comes within the margin, and the motion
    keeps the cruise speed and the agents' acceleration bound with no jump."""
    from mission_manager.core.execution.reference import join_breaches

    hole, plan, sup, beyond = _join_case()
    geo = plan.flight.geometry
    sup.execute(11.0, start_time=beyond)
    join = sup.join
    straight = np.stack([join.start[:, :2], join.goal[:, :2]], axis=1)
    assert join_breaches(geo, straight), "the case must need a detour"
    assert len(join.corners) >= 1 and len(join.durations) == len(join.corners) + 3
    u = np.linspace(0.0, join.duration, 20001)
    pos, vel, acc = join.state(u)
    for i in range(geo.fleet_size):
        assert LineString(pos[:, i, :2]).distance(hole) >= geo.hole_margin, i
    assert np.allclose(pos[0], join.start) and np.allclose(pos[-1], join.goal)
    step = np.linalg.norm(np.diff(pos, axis=0), axis=2).max()
    assert step <= np.linalg.norm(vel, axis=2).max() * (u[1] - u[0]) * 1.01  # no jump
    assert np.linalg.norm(vel[:, :, :2], axis=2).max() <= plan.flight.cruise_speed * (1 + 1e-6)
    assert np.linalg.norm(acc, axis=2).max() <= geo.envelope.max_agent_acceleration * (1 + 1e-6)
    # At rest at every corner: the level sub-legs start and end with zero velocity.
    ends = np.cumsum(join.durations)[:-1]
    assert np.abs(join.state(ends)[1]).max() < 1e-9


def test_a_join_from_within_the_margin_is_refused_with_its_code_and_nothing_moves():
    """A UAV holding within the margin of the hole has no clear level path: NO_FLY, the fleet
    stays where it holds; held just outside the margin's clearance it joins round the hole."""
    from mission_manager.core.execution.health import FleetHealth
    from mission_manager.errors import CommandRefused, Refusal

    def held_at(corner: tuple[float, float]):
        """The fleet reporting at its held slots but UAV 3 at ``corner``: READY holds it there."""
        hole, _, sup, beyond = _join_case()
        poses = sup.positions(10.5).copy()
        poses[2, :2] = corner
        n = len(poses)
        sup.observe(10.6, FleetHealth(np.zeros(n, np.uint8), ("",) * n, True), poses)
        assert np.allclose(sup.hold, poses)
        return hole, sup, beyond, poses

    hole, sup, beyond, inside = held_at((600.0 - 5.0, 220.0))  # 5 m from the hole's corner, margin 10 m
    with pytest.raises(CommandRefused) as info:
        sup.execute(11.0, start_time=beyond)
    assert info.value.reason_code == Refusal.NO_FLY and "UAV 3" in str(info.value)
    assert np.allclose(sup.positions(11.5), inside) and sup.join is None
    hole, sup, beyond, _ = held_at((600.0 - 12.0, 220.0))
    sup.execute(12.0, start_time=beyond)
    assert sup.join is not None and LineString(sup.join.level_paths()[2]).distance(hole) >= 10.0


def test_a_routed_join_survives_mission_state_and_the_state_file(tmp_path):
    """The corners travel in MissionState.join_via and in the state file: every consumer
    puts every UAV where the supervisor does at any time of the join."""
    from mission_manager.core.execution import persistence
    from mission_manager.core.execution.reference import formation_at
    from mission_manager.ros import mission_state as ms

    _, plan, sup, beyond = _join_case()
    sup.execute(11.0, start_time=beyond)
    assert len(sup.join.corners) >= 1
    snap = sup.snapshot(12.0)
    path = tmp_path / "state.json"
    persistence.write(path, snap, 12.0)
    for back in (ms.msg_to_snapshot(ms.snapshot_to_msg(snap)), persistence.read(path)):
        assert len(back.join.corners) == len(sup.join.corners)
        for t in np.linspace(11.0, 11.0 + sup.join.duration, 41):
            a = formation_at(plan.flight, snap, t).offsets.positions
            b = formation_at(plan.flight, back, t).offsets.positions
            assert np.abs(a - b).max() < 1e-6, t


# --- a swath fitted to each cell (core/respace.py) ----------------------------------------------

CORRIDOR = (
    [(500.0, 150.0), (900.0, 150.0), (900.0, 250.0), (500.0, 250.0)],
    [(500.0, 330.0), (900.0, 330.0), (900.0, 430.0), (500.0, 430.0)],
)

# Two no-fly blocks standing across the lanes, 80 m apart: the cells beside them are swept
# along the blocks' long edges (90 deg from the area's), so the line turns at rest between cells.
TURNING = (
    [(560.0, 150.0), (660.0, 150.0), (660.0, 450.0), (560.0, 450.0)],
    [(740.0, 150.0), (840.0, 150.0), (840.0, 450.0), (740.0, 450.0)],
)


@cache
def _planned_from_corner(holes: tuple) -> MissionPlan:
    return plan_mission(mission_config(values([list(r) for r in holes], **{"coverage.start": [0.0, 0.0]})))


def from_corner(holes) -> MissionPlan:
    """The small mission with ``holes`` (CORRIDOR, TURNING, TILTED), started from the corner
    (0, 0): planned once per test process, as several tests fly the same plan (a MissionPlan is
    immutable; every test here derives, none changes it)."""
    return _planned_from_corner(tuple(tuple(map(tuple, r)) for r in holes))


# Blocks along the lanes turned 15 deg: the corridor between them crosses the lanes at an angle.
TILTED = tuple(
    [(x, y) for x, y in np.asarray(shp_rotate(Polygon(r), 15.0, origin=(700.0, 300.0)).exterior.coords)[:-1]]
    for r in (
        [(550.0, 160.0), (850.0, 160.0), (850.0, 260.0), (550.0, 260.0)],
        [(550.0, 340.0), (850.0, 340.0), (850.0, 440.0), (550.0, 440.0)],
    )
)


def test_a_corridor_narrower_than_the_line_is_flown_by_a_narrower_line_lower():
    """Two no-fly holes 80 m apart across the lanes: the line of L = 200 m (cameras over
    160 m) cannot pass between them with 10 m margins, so the corridor's cell is flown by a
    narrower line flying lower. Every camera's sampled path keeps the margin, and the
    footprints (each from its sample's altitude) image the whole area minus the holes outside
    the margin band, in one flight."""
    plan = from_corner(CORRIDOR)
    geo = plan.flight.geometry
    n = geo.fleet_size
    assert 200.0 * (n - 1) / n > 80.0 - 2 * MARGIN  # the whole line cannot fit between them
    assert geo.lane_swaths and min(geo.lane_swaths) < 200.0 and geo.respace
    area = Polygon(np.reshape(SMALL["area.polygon"], (-1, 2)))
    holes = [Polygon(r) for r in CORRIDOR]
    assert_covered(plan, area, holes, [])
    heights = np.concatenate([a.samples[:, 3] for a in plan.agents])
    nominal = geo.surveillance_altitude
    low = float(geo.camera.altitude(min(geo.lane_swaths) / n))
    assert heights.min() == pytest.approx(low, rel=1e-6) and low < nominal and low >= geo.envelope.min_altitude
    assert heights.max() == pytest.approx(nominal, rel=1e-9)


def _flown_through_hold(plan, j: int, holes) -> tuple[np.ndarray, MissionSupervisor, float]:
    """Fly hold segment ``j`` with the supervisor at 50 Hz from 5 s before it to 10 s after,
    the leader asserted at rest over it and no camera within the margin of ``holes`` at any
    step: the camera positions after the join, the supervisor and the last time."""
    from mission_manager.core.execution.reference import formation_at

    flight = plan.flight
    ref = flight.reference
    t0 = float(ref.polynomial.starts[j])
    t1 = t0 + float(ref.polynomial.durations[j])
    assert np.ptp(ref.polynomial.evaluate(np.linspace(t0, t1, 50))[:, :3], axis=0).max() < 1e-9  # at rest
    sup = MissionSupervisor(SupervisorSettings(), 9.0)
    load(sup, flight, 10.0)
    sup.execute(11.0, start_time=max(0.0, t0 - 5.0))
    t, track, zone = 11.0, [], unary_union([Polygon(r) for r in holes])
    end = 11.0 + sup.join.duration + (t1 - t0) + 15.0
    while t < end:
        sup.update(t)
        pos = formation_at(flight, sup.snapshot(t), t).offsets.positions
        assert shapely.distance(zone, shapely.points(pos[:, :2])).min() >= MARGIN - 1e-6, t
        if sup.join is None:
            track.append(pos)
        t += 0.02
    return np.array(track), sup, t


def test_the_line_re_spaces_at_rest_continuously_and_clear_of_the_holes():
    """Flown by the supervisor (the formation law every node evaluates): while the line narrows
    the leader holds still; no camera jumps (steps within its speed bound), none comes within
    the margin, and after the hold the line is the narrower one."""
    from mission_manager.core.execution.reference import formation_at

    plan = from_corner(CORRIDOR)
    flight, geo = plan.flight, plan.flight.geometry
    ref = flight.reference
    hold = np.flatnonzero(np.diff(np.concatenate([[ref.segment_swaths[0]], ref.segment_swaths])) != 0)
    assert hold.size >= 1
    j = int(hold[0])
    pos, sup, t = _flown_through_hold(plan, j, CORRIDOR)
    step = np.linalg.norm(np.diff(pos, axis=0), axis=2).max()
    assert step <= geo.envelope.max_agent_speed * 0.02 * 1.001 + 1e-9, step
    lengths = formation_at(flight, sup.snapshot(t), t).offsets.lengths
    assert lengths.sum() == pytest.approx(ref.segment_swaths[j], rel=1e-9)


@pytest.mark.parametrize(
    ("holes", "field"), [(CORRIDOR, "segment_swaths"), (TURNING, "segment_axes")], ids=["swaths", "axes"]
)
def test_the_line_schedule_travels_in_the_messages_and_names_the_plan(holes, field):
    """Geometry (lane_coverage_lengths, lane_axis_yaws, respace_waypoints) and trajectory
    (segment_coverage_lengths, segment_axis_yaws) round trips give the same slots at any time
    and the same plan id; the swaths and the axes are part of the id."""
    from dataclasses import replace

    from mission_manager.core.execution.reference import plan_digest, surveillance_slots
    from mission_manager.ros import conversions as cv

    flight = from_corner(holes).flight
    back = cv.msg_to_plan(cv.plan_to_msg(flight, 200.0, 1.0, 1.0, 0, 1.0))
    g, h = back.geometry, flight.geometry
    assert (g.lane_swaths, g.lane_axes, g.respace) == (h.lane_swaths, h.lane_axes, h.respace)
    assert getattr(flight.reference, field) is not None
    for name in ("segment_swaths", "segment_axes"):
        mine, theirs = getattr(flight.reference, name), getattr(back.reference, name)
        assert (mine is None and theirs is None) or np.array_equal(mine, theirs), name
    for tau in np.linspace(0.0, flight.duration, 97):
        assert np.abs(surveillance_slots(back, tau) - surveillance_slots(flight, tau)).max() < 1e-9
    args = (flight.formation_frame, flight.speed_limit, flight.acceleration_limit, flight.cruise_speed)
    assert plan_digest(back.reference, back.geometry, *args, back.agent_max_speeds) == flight.plan_id
    other = replace(flight.reference, **{field: getattr(flight.reference, field) * 0.99 + 1e-3})
    assert plan_digest(other, flight.geometry, *args, flight.agent_max_speeds) != flight.plan_id


def test_an_inspection_on_a_lane_flown_by_the_narrower_line_is_refused_with_its_code():
    """In the corridor the line is narrowed for its cell: an inspection there is refused
    (NARROWED, nothing changes); the same request on a lane of the full line is not."""
    plan = from_corner(CORRIDOR)
    ref = plan.flight.reference
    sw, poly = ref.segment_swaths, ref.polynomial
    narrow = np.flatnonzero((sw == sw.min()) & (np.concatenate([[sw[0]], sw[:-1]]) == sw))
    j = int(narrow[np.argmax(poly.durations[narrow])])
    full = np.flatnonzero((sw == plan.flight.geometry.swath) & (np.concatenate([[sw[0]], sw[:-1]]) == sw))
    k = int(full[np.argmax(poly.durations[full])])

    def ahead(sup: MissionSupervisor, t: float) -> np.ndarray:
        f = sup.positions(t).mean(axis=0)
        prog = sup.progress(t)
        return ahead_of(f[0], f[1], prog.formation_yaw, prog.lane, 400.0, 0.0)

    outcomes = {
        name: _inspection_outcome(plan, tau, 5.0, ahead)
        for name, tau in (("narrow", float(poly.starts[j]) + 1.0), ("full", float(poly.starts[k]) + 1.0))
    }
    assert outcomes["narrow"] == Rejection.NARROWED and outcomes["full"] != Rejection.NARROWED, outcomes


def _inspection_outcome(plan, tau: float, settle: float, centre, lane: int | None = None) -> Rejection | None:
    """The rule an inspection of 10 m (count 1) at ``centre(sup, t)`` breaks when requested
    ``settle`` s after the mission (joined) reaches ``tau`` (None: accepted); a refusal changes
    nothing. With ``lane``, the leader is asserted to be on it."""
    sup = MissionSupervisor(SupervisorSettings(), 9.0)
    load(sup, plan.flight, 10.0)
    sup.execute(11.0, start_time=tau)
    t = run(sup, 11.0, 11.0 + (sup.join.duration if sup.join is not None else 0.0) + settle)
    if lane is not None:
        assert sup.progress(t).lane == lane
    revision = sup.revision
    try:
        sup.request(InspectionRequest(centre(sup, t), 10.0, count=1), t)
    except InspectionRejected as exc:
        assert sup.revision == revision and sup.inspection is None
        return exc.rule
    return None


def _paused_mid_hold(plan, j: int) -> tuple[np.ndarray, MissionSupervisor, float]:
    """Fly hold segment ``j`` with the supervisor at 50 Hz, pausing half way through it and
    resuming 10 s later: the camera positions from 1 s before the hold, the supervisor and the
    last time."""
    from mission_manager.core.execution.reference import formation_at

    flight = plan.flight
    ref = flight.reference
    t0, d = float(ref.polynomial.starts[j]), float(ref.polynomial.durations[j])
    sup = MissionSupervisor(SupervisorSettings(), 9.0)
    load(sup, flight, 10.0)
    sup.execute(11.0, start_time=t0 - 2.0)
    dt, t, track, paused, resume_at = 0.02, 11.0, [], False, None
    joining = sup.join.duration if sup.join is not None else 0.0
    while t < 11.0 + joining + 2.0 + d + 40.0:
        sup.update(t)
        if not paused and sup.join is None and sup.tau(t) >= t0 + 0.5 * d:
            sup.pause(t)
            paused, resume_at = True, t + 10.0
        if paused and resume_at is not None and t >= resume_at:
            sup.resume(t)
            resume_at = None
        if sup.join is None and sup.tau(t) >= t0 - 1.0:
            track.append(formation_at(flight, sup.snapshot(t), t).offsets.positions)
        t += dt
    assert paused and resume_at is None
    return np.array(track), sup, t


def test_a_pause_in_the_middle_of_a_re_spacing_brakes_it_within_the_agents_bounds():
    """Paused half way through a hold, the clock ramps down as it would for the leader, with the
    end camera's re-spacing motion counted: no camera's acceleration (second differences at
    50 Hz) exceeds the agents' bound, and it resumes to the narrower line."""
    plan = from_corner(CORRIDOR)
    geo, ref = plan.flight.geometry, plan.flight.reference
    hold = np.flatnonzero(np.diff(np.concatenate([[ref.segment_swaths[0]], ref.segment_swaths])) != 0)
    pos, _, _ = _paused_mid_hold(plan, int(hold[0]))
    dt = 0.02
    acc = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=2) / dt**2
    assert acc.max() <= geo.envelope.max_agent_acceleration * 1.05, acc.max()
    assert np.linalg.norm(pos[-1] - pos[-2], axis=1).max() <= geo.envelope.max_agent_speed * dt * 1.001


def test_best_keeps_coverage_before_time():
    """Among the timed directions, one that leaves part of the area outside the margin band
    unimaged loses to a slower one that images it; among complete ones the fastest wins."""
    from mission_manager.core.coverage.cells import CellPlan
    from mission_manager.core.planning.area import fastest_complete

    def cells(residual: float) -> CellPlan:
        return CellPlan((), 0, Polygon(), box(0.0, 0.0, residual, 1.0) if residual else Polygon())

    assert fastest_complete([(900.0, cells(500.0)), (1000.0, cells(0.0)), (950.0, cells(0.0))]) == 2
    assert fastest_complete([(900.0, None), (800.0, None)]) == 1
    assert fastest_complete([(900.0, cells(0.5)), (1000.0, cells(0.0))]) == 0  # slivers below 1 m^2 count as none


# --- each cell swept in its own direction (core/cells.py, core/respace.py) -------------------------


def _turn_holds(ref) -> np.ndarray:
    axes = ref.segment_axes
    return np.flatnonzero(np.diff(axes) != 0) + 1


def test_a_corridor_the_lanes_cross_at_an_angle_is_swept_along_it_by_a_fitted_line():
    """The corridor between two blocks turned 15 deg from the area's lanes, narrower than the
    line: the decomposition cut along the blocks' edges makes it one cell, swept along them by
    a narrower line; every camera keeps the margin and the area minus the holes outside the
    margin band is imaged in one flight (footprints from the samples' altitude and yaw)."""
    plan = from_corner(TILTED)
    geo = plan.flight.geometry
    axes = np.degrees(np.asarray(geo.lane_axes))
    assert axes.size and np.any(np.abs(axes - 15.0) < 1e-6), axes  # lanes along the blocks
    assert plan.coverage.frame.yaw == pytest.approx(0.0, abs=1e-12)  # the area's own direction
    assert geo.lane_swaths and min(geo.lane_swaths) < 0.5 * geo.swath
    area = Polygon(np.reshape(SMALL["area.polygon"], (-1, 2)))
    assert_covered(plan, area, [Polygon(r) for r in TILTED], [])


def test_cells_swept_in_their_own_directions_turn_the_line_at_rest_clear_and_continuous():
    """Blocks standing across the lanes: the cells beside them are swept along the blocks (90
    deg from the area's lanes). Flown by the supervisor through the first turning hold at 50 Hz:
    the leader holds still, the line turns about it by the minimum-jerk law, no camera comes
    within the margin, none steps or accelerates beyond the agents' bounds, and after the hold
    the formation yaw is the next lane's axis; the whole flight images the area."""
    from mission_manager.core.execution.reference import formation_at
    from mission_manager.core.formation.progress import lane_axis

    plan = from_corner(TURNING)
    flight, geo = plan.flight, plan.flight.geometry
    ref = flight.reference
    assert len(set(np.round(geo.lane_axes, 9))) == 2
    holds = _turn_holds(ref)
    assert holds.size >= 2
    turn = np.degrees(ref.segment_axes[holds] - ref.segment_axes[holds - 1])
    assert np.allclose(np.abs(turn), 90.0), turn
    area = Polygon(np.reshape(SMALL["area.polygon"], (-1, 2)))
    assert_covered(plan, area, [Polygon(r) for r in TURNING], [])
    j = int(holds[0])
    pos, sup, t = _flown_through_hold(plan, j, TURNING)
    dt = 0.02
    step = np.linalg.norm(np.diff(pos, axis=0), axis=2) / dt
    acc = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=2) / dt**2
    assert step.max() <= geo.envelope.max_agent_speed * 1.001, step.max()
    assert acc.max() <= geo.envelope.max_agent_acceleration * 1.05, acc.max()
    off = formation_at(flight, sup.snapshot(t), t).offsets
    lane = int(ref.segment_lanes[j])
    assert off.formation_yaw == pytest.approx(lane_axis(ref, lane), abs=1e-12)
    across = (off.positions[-1, :2] - off.positions[0, :2]) / np.linalg.norm(
        off.positions[-1, :2] - off.positions[0, :2]
    )
    yaw = lane_axis(ref, lane)
    assert across == pytest.approx([math.sin(yaw), -math.cos(yaw)], abs=1e-9)  # the line across the new axis


def test_a_pause_in_the_middle_of_a_turn_brakes_it_within_the_agents_bounds():
    """Paused half way through a turning hold, the clock ramps down with the end camera's turn
    counted (its tangential and centripetal terms): no camera's acceleration (second
    differences at 50 Hz) exceeds the agents' bound, and after the resume the turn completes."""
    plan = from_corner(TURNING)
    geo, ref = plan.flight.geometry, plan.flight.reference
    j = int(_turn_holds(ref)[0])
    pos, sup, t = _paused_mid_hold(plan, j)
    acc = np.linalg.norm(pos[2:] - 2 * pos[1:-1] + pos[:-2], axis=2) / 0.02**2
    assert sup.tau(t) > ref.polynomial.starts[j] + ref.polynomial.durations[j]
    assert acc.max() <= geo.envelope.max_agent_acceleration * 1.05, acc.max()


def test_an_inspection_whose_window_reaches_a_turn_is_refused_with_its_code():
    """An inspection of the same square near the end of the lane after a turning hold:
    requested on the transit before the hold, its window runs through the line's turn and it is
    refused (NARROWED, nothing changes); requested once the line has turned, it is not refused
    for that."""
    plan = from_corner(TURNING)
    ref = plan.flight.reference
    poly = ref.polynomial
    lanes = np.asarray(ref.segment_lanes)

    def lane_end(j: int) -> float:
        on = np.flatnonzero(lanes == lanes[j])
        return float(poly.starts[on[-1]] + poly.durations[on[-1]])

    j = max(_turn_holds(ref), key=lambda j: lane_end(j) - poly.starts[j])  # the longest lane after a turn
    lane = int(lanes[j])
    hold_t0, hold_t1 = float(poly.starts[j]), float(poly.starts[j] + poly.durations[j])
    lane_end = lane_end(j)
    centre = poly.evaluate(lane_end - 10.0)[:2]  # on the lane's centre line, ahead of both
    outcomes = {
        name: _inspection_outcome(plan, tau, 0.5, lambda sup, t: centre, lane)
        for name, tau in (("before the turn", hold_t0 - 6.0), ("after it", hold_t1 + 0.5))
    }
    assert outcomes["before the turn"] == Rejection.NARROWED, outcomes
    assert outcomes["after it"] != Rejection.NARROWED, outcomes


def test_a_turning_hold_is_exported_as_chords_of_a_small_turn():
    """The QGroundControl export's legs are straight: a turning hold is cut where the axis has
    turned by at most TURN_STEP since the last cut, so every UAV's arc is flown as short chords."""
    from mission_manager.core.formation.progress import formation_yaw
    from mission_manager.export import TURN_STEP, hold_times

    plan = from_corner(TURNING)
    ref = plan.flight.reference
    times = np.sort(hold_times(plan))
    for j in _turn_holds(ref):
        t0, t1 = float(ref.polynomial.starts[j]), float(ref.polynomial.starts[j] + ref.polynomial.durations[j])
        inside = times[(times >= t0 - 1e-9) & (times <= t1 + 1e-9)]
        yaw = np.asarray(formation_yaw(ref, inside, "lane_axis"))
        assert inside[0] == pytest.approx(t0) and inside[-1] == pytest.approx(t1)
        assert np.abs(np.diff(yaw)).max() <= TURN_STEP * (1 + 1e-6)
        assert abs(yaw[-1] - yaw[0]) == pytest.approx(math.pi / 2)
