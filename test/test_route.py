"""The visibility-graph router (core/route.py) against closed forms."""

import math

import numpy as np
import pytest
from shapely.geometry import LineString, box

from mission_manager.core.coverage.route import NoRoute, Router


def test_the_path_round_a_square_is_the_closed_form_shortest_one():
    """Round the square [-1, 1]^2 from (-3, 0) to (3, 0): over two corners of the square grown
    by e = 3/4 of the clearance, length 2 hypot(2 - e, 1 + e) + 2 (1 + e); the path keeps at
    least clearance / 2 from it."""
    clearance = 0.4
    e = 0.75 * clearance
    router = Router(box(-1.0, -1.0, 1.0, 1.0), clearance)
    p, q = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    via = router.route(p, q)
    path = LineString([p, *via, q])
    assert len(via) == 2
    assert path.length == pytest.approx(2.0 * math.hypot(2.0 - e, 1.0 + e) + 2.0 * (1.0 + e), rel=1e-9)
    assert path.distance(box(-1.0, -1.0, 1.0, 1.0)) >= 0.5 * clearance - 1e-9
    assert router.route(p, np.array([-3.0, 5.0])) == []  # a clear straight line needs no corner


def test_no_route_from_inside_or_out_of_a_closed_pocket():
    ring = box(-5.0, -5.0, 5.0, 5.0).difference(box(-4.0, -4.0, 4.0, 4.0))  # a closed wall
    router = Router(ring, 0.4)
    with pytest.raises(NoRoute):
        router.route(np.array([0.0, 0.0]), np.array([10.0, 0.0]))  # the pocket counts as inside
    with pytest.raises(NoRoute):
        Router(box(-1.0, -1.0, 1.0, 1.0), 0.4).route(np.array([0.0, 0.0]), np.array([3.0, 0.0]))
