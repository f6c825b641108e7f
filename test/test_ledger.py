"""The coverage ledger (SPEC section 9): known poses give the known gap polygons (exact
geometry), the GSD split, the gaps file format, and a monitor that imports nothing of the
planner."""

import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from mission_manager.monitor.grid import CameraModel
from mission_manager.monitor.ledger import CoverageLedger, gaps_document, write_gaps

# footprint: across track = z, along track = z / 2; GSD = z / 100 px
CAMERA = CameraModel(2 * math.atan(0.5), 2 * math.atan(0.25), 100)
AREA = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0]])


def _fly(ledger, agent, y, x0, x1, z, step=1.0, yaw=0.0):
    for x in np.arange(x0, x1 + 1e-9, step):
        ledger.add(agent, float(x), y, z, yaw)


def test_two_lanes_leave_the_exact_strip_between_them():
    led = CoverageLedger(AREA, CAMERA)
    _fly(led, 0, 10.0, -10.0, 110.0, 20.0)
    _fly(led, 1, 50.0, -10.0, 110.0, 20.0)
    gaps = led.gaps()
    assert len(gaps) == 1
    assert gaps[0].symmetric_difference(box(0, 20, 100, 40)).area < 1e-6
    s = led.summary()
    assert s["gap_area_m2"] == pytest.approx(2000.0, abs=1e-6)
    assert s["imaged_fraction"] == pytest.approx(4000.0 / 6000.0, abs=1e-9)


def test_a_lane_that_stops_short_leaves_the_rest_and_its_end_footprint_counts():
    led = CoverageLedger(AREA, CAMERA)
    _fly(led, 0, 10.0, -10.0, 110.0, 20.0)
    _fly(led, 1, 50.0, 110.0, -10.0, 20.0, step=-1.0, yaw=math.pi)
    _fly(led, 2, 30.0, -10.0, 50.0, 20.0)  # its last footprint reaches x = 55
    gaps = led.gaps()
    assert len(gaps) == 1 and gaps[0].symmetric_difference(box(55, 20, 100, 40)).area < 1e-6


def test_noisy_poses_give_the_same_ground_as_the_hulls_of_consecutive_footprints():
    rng = np.random.default_rng(1)
    led = CoverageLedger(AREA, CAMERA)
    xs = np.arange(-10.0, 110.0, 2.0)
    ys = 30.0 + rng.normal(0.0, 0.5, xs.size)
    zs = 40.0 + rng.normal(0.0, 1.0, xs.size)
    yaws = rng.normal(0.0, 0.02, xs.size)
    for x, y, z, yaw in zip(xs, ys, zs, yaws, strict=True):
        led.add(0, float(x), float(y), float(z), float(yaw))
    from mission_manager.monitor.grid import convex_hull, rectangle

    rects = [rectangle(x, y, yaw, *CAMERA.footprint(z)) for x, y, z, yaw in zip(xs, ys, zs, yaws, strict=True)]
    from shapely.ops import unary_union

    ref = unary_union([Polygon(convex_hull(np.vstack([a, b]))) for a, b in itertools.pairwise(rects)])
    area = Polygon(AREA)
    expect = area.difference(ref).area
    assert led.summary()["gap_area_m2"] == pytest.approx(expect, rel=1e-9, abs=1e-6)


def test_ground_imaged_only_too_high_is_imaged_but_not_at_the_required_gsd():
    led = CoverageLedger(AREA, CAMERA, required_gsd=0.25, min_gap_area=1.0)
    _fly(led, 0, 10.0, -10.0, 110.0, 20.0)  # GSD 0.2: fine
    _fly(led, 1, 40.0, -10.0, 110.0, 40.0)  # GSD 0.4: coarse, covers y 20..60
    s = led.summary()
    assert s["imaged_fraction"] == pytest.approx(1.0)
    assert s["fraction_at_required_gsd"] == pytest.approx(2000.0 / 6000.0, abs=1e-9)
    assert led.gaps() == []


def test_slivers_are_counted_but_not_listed_and_the_file_has_the_spec_format(tmp_path):
    led = CoverageLedger(AREA, CAMERA, min_gap_area=50.0)
    _fly(led, 0, 10.0, -10.0, 110.0, 20.0)
    _fly(led, 1, 40.2, -10.0, 110.0, 40.0)  # leaves y 20..20.2: 20 m^2
    assert led.gaps() == [] and led.summary()["gap_area_m2"] == pytest.approx(20.0, abs=1e-6)
    led2 = CoverageLedger(AREA, CAMERA)
    _fly(led2, 0, 10.0, -10.0, 110.0, 20.0)
    path = tmp_path / "gaps.json"
    write_gaps(path, led2.gaps())
    doc = json.loads(path.read_text())
    assert doc["frame"] == "map" and len(doc["polygons"]) == 1
    assert Polygon(doc["polygons"][0]).symmetric_difference(box(0, 20, 100, 60)).area < 1e-6
    assert doc == gaps_document(led2.gaps())


def test_the_monitor_node_imports_nothing_of_the_planner():
    code = (
        "import sys, mission_manager.nodes.coverage_monitor, mission_manager.monitor.ledger;"
        "print('\\n'.join(sorted(m for m in sys.modules if m.startswith('mission_manager'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    planner = [
        m
        for m in out
        if m.startswith("mission_manager.core")
        or m.split(".")[-1]
        in ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor", "conversions", "plan")
    ]
    assert "mission_manager.monitor.ledger" in out and planner == []


@pytest.mark.parametrize(("strip", "listed"), [(0.05, False), (0.19, False), (0.5, True), (2.0, True)])
def test_strips_narrower_than_min_gap_width_are_slivers(strip, listed):
    """Lanes 20 m wide whose edges miss each other by ``strip`` (a 100 m long gap)."""
    led = CoverageLedger(AREA, CAMERA, min_gap_area=1.0, min_gap_width=0.2)
    _fly(led, 0, 10.0, -10.0, 110.0, 20.0)  # y 0..20
    _fly(led, 1, 30.0 + strip, -10.0, 110.0, 20.0)  # y 20 + strip .. 40 + strip
    _fly(led, 2, 50.0 + strip / 2, -10.0, 110.0, 20.0 - strip)  # y 40 + strip .. 60
    gaps = led.gaps()
    assert led.summary()["gap_area_m2"] == pytest.approx(100.0 * strip, rel=1e-6)
    if listed:
        assert len(gaps) == 1 and gaps[0].symmetric_difference(box(0, 20, 100, 20 + strip)).area < 1e-6
    else:
        assert gaps == []
