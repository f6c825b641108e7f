"""A polygon with a no-fly hole planned and flown over DDS end to end (SPEC section 11): the
nodes plan cells and transits round the hole, the simulated fleet flies the goal, and the
independent monitor, from the poses and its own parameters only, finds no camera within the
margin and the area minus the hole imaged."""

import json

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from dds import TEST_DIR, run_demo

pytestmark = pytest.mark.dds

HOLE = Polygon([(600.0, 220.0), (820.0, 260.0), (760.0, 420.0), (620.0, 380.0)])
MARGIN = 10.0
TRACKING = 1.0  # [m] the simulator's 2nd-order tracking of the setpoints in turns


@pytest.fixture(scope="module")
def nofly(tmp_path_factory):
    out = tmp_path_factory.mktemp("nofly")
    run_demo(TEST_DIR / "config" / "nofly_short.yaml", out, 300)
    return out, json.loads((out / "run.json").read_text())


def test_no_pose_comes_within_the_margin_and_the_goal_completes(nofly):
    out, run = nofly
    assert [g["outcome"] for g in run["goals"]] == [1]
    nf = run["monitor"]["no_fly"]
    # The setpoints keep the margin; a simulated vehicle tracks them within about a metre.
    assert nf["no_fly_holes"] == 1 and nf["entries"] == 0 and nf["min_distance_m"] >= MARGIN - TRACKING
    # The same from the recorded tracks, independently of the monitor's own count: every
    # camera's sampled path, consecutive samples joined, stays out of the hole and its margin.
    data = np.load(out / "monitor.npz")
    for i in range(1, run["fleet_size"] + 1):
        tr = data[f"uav_{i}"]
        assert LineString(tr[:, 1:3]).distance(HOLE) >= MARGIN - TRACKING - 0.5, i  # 1 Hz samples, 10 m/s
    assert run["continuity"]["violations"] == 0


def test_the_area_minus_the_hole_is_imaged_and_the_report_draws_it(nofly):
    out, run = nofly
    assert run["monitor"]["imaged_fraction"] >= 0.99
    cells = run["cells"]
    assert cells["matches_published_waypoints"] and cells["residual_m2"] < 1.0
    report = (out / "report.md").read_text()
    assert "| poses inside a no-fly hole | 0 |" in report
