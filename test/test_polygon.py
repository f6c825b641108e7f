"""Polygon validation: every malformed input gets its own reason."""

import numpy as np
import pytest

from mission_manager.core.mission.polygon import contains, polygon_from_flat, signed_area, validate_polygon
from mission_manager.errors import InvalidPolygon

from conftest import l_shape, rectangle


@pytest.mark.parametrize(
    ("flat", "reason"),
    [
        ([0, 0, 1, 0], "at least 3"),
        ([0, 0, 1, 0, 1, 0, 0, 0], "at least 3"),
        ([0, 0, 1, 0, 2], "flat pairs"),
        ([0, 0, float("nan"), 0, 1, 1], "not finite"),
        ([0, 0, 1, 1, 2, 2], "zero area"),
        ([0, 0, 10, 10, 10, 0, 0, 10], "self-intersecting"),
        ([0, 0, 10, 0, 10, 10, 5, 0, 0, 10], "self-intersecting"),
    ],
)
def test_invalid_polygons_are_named(flat, reason):
    with pytest.raises(InvalidPolygon, match=reason):
        polygon_from_flat(flat)


def test_any_winding_and_duplicate_closing_vertex_accepted():
    ccw = rectangle()
    cw = ccw[::-1]
    closed = np.vstack([ccw, ccw[:1]])
    assert signed_area(validate_polygon(ccw)) == pytest.approx(-signed_area(validate_polygon(cw)))
    assert len(validate_polygon(closed)) == 4


def test_contains_inside_outside_and_boundary():
    poly = l_shape()
    pts = np.array([[100, 100], [800, 800], [1200, 200], [500, 700], [-1, 0]])
    assert contains(poly, pts).tolist() == [True, False, True, True, False]
