"""The coverage monitor's geometry against hand-made cases with known answers."""

import math

import numpy as np
import pytest

from mission_manager.monitor.grid import (
    CameraModel,
    CoverageGrid,
    convex_hull,
    inside_convex,
    inside_polygon,
    rectangle,
)

# alpha = beta = 90 deg: at altitude h the footprint is 2h x 2h.
SQUARE_CAMERA = CameraModel(math.pi / 2, math.pi / 2, 1000)


def field(width: float = 100.0, height: float = 40.0) -> np.ndarray:
    return np.array([[0, 0], [width, 0], [width, height], [0, height]], float)


def test_rectangle_orientation_long_side_across_heading():
    r = rectangle(0.0, 0.0, 0.0, 10.0, 4.0)  # heading +x: 4 m along x, 10 m across (along y)
    assert np.ptp(r[:, 0]) == pytest.approx(4.0) and np.ptp(r[:, 1]) == pytest.approx(10.0)


def test_two_static_footprints_leave_the_known_gap():
    # Cameras at h = 10 m (20 x 20 m footprints) centred at x = 10 and x = 50 over a 60 x 20 field:
    # they image [0, 20] and [40, 60]; the gap is [20, 40] x [0, 20] = 400 m^2 of 1200.
    grid = CoverageGrid(field(60, 20), SQUARE_CAMERA, cell=0.25)
    grid.add(0, 10.0, 10.0, 10.0, 0.0)
    grid.add(1, 50.0, 10.0, 10.0, 0.0)
    s = grid.summary(gsd_required=20.0 / 1000)
    assert s["polygon_area_m2"] == pytest.approx(1200.0, rel=1e-3)
    assert s["gap_area_m2"] == pytest.approx(400.0, rel=1e-2)
    assert s["imaged_fraction"] == pytest.approx(800 / 1200, rel=1e-2)
    assert s["area_at_required_gsd_fraction"] == pytest.approx(800 / 1200, rel=1e-2)


def test_swept_motion_images_the_whole_strip_between_poses():
    # One camera (20 x 20 m) moving from x = 10 to x = 90 in two poses images [0, 100] x [0, 20].
    grid = CoverageGrid(field(100, 20), SQUARE_CAMERA, cell=0.25)
    grid.add(0, 10.0, 10.0, 10.0, 0.0)
    grid.add(0, 90.0, 10.0, 10.0, 0.0)
    assert grid.summary(1.0)["gap_area_m2"] == pytest.approx(0.0, abs=1.0)


def test_finer_gsd_only_where_flown_lower():
    grid = CoverageGrid(field(100, 20), SQUARE_CAMERA, cell=0.25)
    grid.add(0, 10.0, 10.0, 10.0, 0.0)  # 20 m footprint: gsd 0.02
    grid.add(1, 80.0, 10.0, 5.0, 0.0)  # 10 m footprint over [75, 85] x [5, 15]: gsd 0.01
    s = grid.summary(gsd_required=0.01)
    assert s["area_at_required_gsd_fraction"] * 2000 == pytest.approx(100.0, rel=2e-2)
    square = np.array([[75, 5], [85, 5], [85, 15], [75, 15]], float)
    assert grid.area_summary(grid.area_mask(square), 0.01)["inspection_fraction_at_gsd"] == pytest.approx(1.0)
    wider = np.array([[70, 5], [85, 5], [85, 15], [70, 15]], float)
    assert grid.area_summary(grid.area_mask(wider), 0.01)["inspection_fraction_at_gsd"] == pytest.approx(
        2 / 3, rel=2e-2
    )


def test_simultaneous_overlap_area():
    grid = CoverageGrid(field(100, 40), SQUARE_CAMERA, cell=0.25)
    # Two 20 x 20 footprints whose centres are 15 m apart overlap in 5 x 20 = 100 m^2.
    grid.add_instant(np.array([[20.0, 20.0, 10.0, 0.0], [35.0, 20.0, 10.0, 0.0]]))
    assert grid.overlap_max == pytest.approx(100.0, rel=2e-2)
    grid.add_instant(np.array([[20.0, 20.0, 10.0, 0.0], [40.0, 20.0, 10.0, 0.0]]))  # edge to edge
    assert grid.overlap_sum == pytest.approx(100.0, rel=2e-2)


def test_point_in_polygon_helpers():
    hull = convex_hull(np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1]], float))
    assert len(hull) == 4
    x, y = np.array([1.0, 3.0]), np.array([1.0, 1.0])
    assert inside_convex(hull, x, y).tolist() == [True, False]
    l_shape = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], float)
    assert inside_polygon(l_shape, np.array([0.5, 3.0, 3.0]), np.array([3.0, 0.5, 3.0])).tolist() == [True, True, False]


@pytest.mark.parametrize("seed", range(4))
def test_the_polygon_test_over_a_raster_broadcasts_to_the_meshgrid_result_bit_for_bit(seed):
    """The raster form (a row of x, a column of y) is the point form over the meshgrid, exactly:
    the same crossings, computed once per row."""
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 9))
    poly = np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(20, 50, 9)[:, None]
    poly[6, 1] = poly[7, 1]  # a horizontal edge
    xs, ys = np.linspace(-55, 55, 301), np.linspace(-55, 55, 257)
    gx, gy = np.meshgrid(xs, ys)
    mask = inside_polygon(poly, xs[None, :], ys[:, None])
    assert np.array_equal(mask, inside_polygon(poly, gx, gy)) and 0 < mask.sum() < mask.size
