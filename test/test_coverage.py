"""Coverage planner: the lane strips cover the polygon exactly; the path is a boustrophedon."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from mission_manager.core.coverage.lanes import plan_coverage, sweep_frame

from conftest import l_shape, rectangle, rotated, thin, u_shape


def strips_union(plan) -> shapely.Geometry:
    """The ground the formation's swath sweeps along the waypoints (map frame), built from the
    waypoints alone (not from the planner's lane intervals): each run of consecutive waypoints
    on one lane lies on a straight line (checked), and the swath is the rectangle L wide from
    its first to its last waypoint."""
    half = plan.swath / 2
    rects = []
    for lane in np.unique(plan.lane_of):
        pts = plan.waypoints[plan.lane_of == lane]
        if len(pts) < 2:
            continue
        d = (pts[-1] - pts[0]) / np.linalg.norm(pts[-1] - pts[0])
        n = np.array([-d[1], d[0]])
        assert np.abs((pts - pts[0]) @ n).max() < 1e-6  # straight lane
        along = (pts - pts[0]) @ d
        a, b = pts[0] + along.min() * d, pts[0] + along.max() * d
        rects.append(Polygon([a + n * half, b + n * half, b - n * half, a - n * half]).buffer(1e-6))
    return shapely.union_all(rects)


def uncovered_fraction(polygon: np.ndarray, plan) -> float:
    poly = Polygon(polygon)
    return poly.difference(strips_union(plan)).area / poly.area


@pytest.mark.parametrize(
    "polygon",
    [
        rectangle(),
        rotated(rectangle(1300, 700), 0.7, (50, -20)),
        l_shape(),
        u_shape(),
        thin(),
        rotated(u_shape(), -2.1, (1e4, 5e3)),
        rectangle()[::-1],
    ],
    ids=["rectangle", "rotated", "concave-L", "concave-U", "thin", "rotated-U", "clockwise"],
)
def test_lane_strips_cover_the_polygon(polygon):
    plan = plan_coverage(polygon, 170.0, 60.0)
    assert uncovered_fraction(polygon, plan) < 1e-9


def test_lane_strip_reaches_corners_its_centre_line_misses():
    # A triangle: the centre line of the last strip ends well before the apex region it must cover.
    tri = np.array([[0, 0], [1000, 0], [500, 350]], float)
    plan = plan_coverage(tri, 200.0, 50.0)
    assert uncovered_fraction(tri, plan) < 1e-9
    top = plan.lanes[-1]  # strip 200..400, centre line at 300
    ((lo, hi),) = top.intervals
    assert hi - lo == pytest.approx(1000 * (1 - 200 / 350))  # the strip's lower edge, not 1000 (1 - 300/350)


def test_sweep_starts_on_longest_edge_first_lane_half_swath_inside():
    poly = np.array([[0, 0], [100, 0], [900, 500], [0, 400]], float)  # longest edge: 100,0 -> 900,500
    plan = plan_coverage(poly, 100.0, 40.0)
    edge = poly[2] - poly[1]
    assert np.allclose(plan.frame.origin, poly[1])
    assert np.allclose(plan.frame.along, edge / np.linalg.norm(edge))
    assert plan.lanes[0].offset == pytest.approx(50.0)
    assert np.diff([lane.offset for lane in plan.lanes]) == pytest.approx(100.0)


def test_closing_edge_counts_for_the_sweep_direction():
    poly = np.array([[0, 0], [0, 10], [-300, 10], [-300, -1000]], float)  # longest: closing edge
    frame = sweep_frame(poly)
    assert np.allclose(frame.origin, poly[3])


def test_waypoints_step_along_lanes_and_alternate_direction():
    plan = plan_coverage(rotated(l_shape(), 0.3), 150.0, 45.0)
    along, across = plan.frame.to_local(plan.waypoints)
    same_lane = plan.lane_of[1:] == plan.lane_of[:-1]
    assert np.all(np.diff(plan.lane_of) >= 0) and np.all(np.diff(plan.lane_of) <= 1)
    steps = np.diff(along)[same_lane]
    dirs = np.array([lane.direction for lane in plan.lanes])[plan.lane_of[1:][same_lane]]
    assert np.all(steps * dirs > 0)  # monotone in the lane's direction
    assert np.allclose(np.diff(across)[same_lane], 0.0)  # stays on the centre line
    inside_interval = np.abs(steps) <= 45.0 + 1e-9
    assert inside_interval.sum() >= len(steps) - 2 * len(plan.lanes)  # only gaps are longer
    assert [lane.direction for lane in plan.lanes] == [(-1) ** i for i in range(len(plan.lanes))]
    headings = np.where(dirs > 0, plan.frame.yaw, plan.frame.yaw + math.pi)
    assert np.allclose(np.cos(plan.headings[1:][same_lane] - headings), 1.0)


def test_path_length_and_paper_time():
    plan = plan_coverage(rectangle(1000, 400), 200.0, 100.0)
    # two lanes of 1000 m and one 200 m step
    assert plan.path_length == pytest.approx(2200.0)
    assert plan.duration_at(10.0) == pytest.approx(220.0)


@st.composite
def star_polygons(draw):
    n = draw(st.integers(3, 12))
    angles = np.sort(
        np.array(draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=n, max_size=n, unique=True)))
    )
    if np.min(np.diff(np.concatenate([angles, [angles[0] + 2 * math.pi]]))) < 0.05:
        angles = np.linspace(0, 2 * math.pi, n, endpoint=False)
    radii = np.array(draw(st.lists(st.floats(200, 2000), min_size=n, max_size=n)))
    pts = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    return pts


@settings(max_examples=60, deadline=None)
@given(star_polygons(), st.floats(50, 800), st.floats(10, 300))
def test_random_polygons_fully_covered(polygon, swath, spacing):
    assume(Polygon(polygon).is_valid and Polygon(polygon).area >= 1.0)
    plan = plan_coverage(polygon, swath, spacing)
    assert uncovered_fraction(polygon, plan) < 1e-7
    steps = np.linalg.norm(np.diff(plan.waypoints, axis=0), axis=1)
    assert np.all(steps > 0)


def test_bad_swath_or_spacing_rejected():
    from mission_manager.errors import InvalidQuality

    with pytest.raises(InvalidQuality, match="coverage length"):
        plan_coverage(rectangle(), 0.0, 10.0)
    with pytest.raises(InvalidQuality, match="spacing"):
        plan_coverage(rectangle(), 100.0, float("nan"))


def test_lanes_rebuilt_from_received_waypoints_match_the_plan():
    from mission_manager.core.coverage.lanes import plan_from_waypoints

    plan = plan_coverage(rotated(u_shape(), 1.1, (30, 40)), 150.0, 55.0)
    rebuilt = plan_from_waypoints(plan.waypoints, plan.headings)
    assert np.array_equal(rebuilt.lane_of, plan.lane_of)
    assert [lane.count for lane in rebuilt.lanes] == [lane.count for lane in plan.lanes]
    assert rebuilt.swath == pytest.approx(150.0)
    assert rebuilt.frame.yaw == pytest.approx(plan.frame.yaw)
