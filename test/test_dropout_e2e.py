"""The dropout scenario end to end (SPEC section 9), short: UAV 2 of 5 drops out mid-lane in the
simulator (pose and motion stop); the supervisor re-forms the line with 4, the product's
coverage_monitor leaves gaps in its file, mission/plan_refly plans the re-fly over them and a
second ExecuteMission goal flies it; the independent raster monitor then measures the area
imaged in full."""

import json

import numpy as np
import pytest
from shapely.geometry import Polygon

from mission_manager.core.planning.config import load_parameters
from mission_manager.parameters import SPECS

from dds import TEST_DIR, demo_fixture

pytestmark = pytest.mark.dds


@pytest.fixture(scope="module")
def dropout(tmp_path_factory):
    return demo_fixture(tmp_path_factory, "dropout_short", 400)


def test_the_line_re_forms_with_four_and_the_mission_completes(dropout):
    _, run = dropout
    lost = [e for e in run["events"] if "UAV 2 lost" in e[2]]
    assert lost and "re-forming without UAVs [2]" in lost[0][2]
    t_lost = lost[0][0]
    # From the model: the simulator's last pose of UAV 2 is stamped within one step after the
    # fault time (the first step that starts at or after it is silent); in lock-step the
    # supervisor takes it within one step of its stamp (its clock at the stamp or the step
    # before); LOST is the first check, one per step, at which that pose is older than
    # fleet.pose_timeout.
    values = load_parameters(TEST_DIR / "config" / "dropout_short.yaml")
    fault = float(values["demo.faults"][0].split()[2])
    period, timeout = float(values.get("sim.period", SPECS["sim.period"].default)), float(values["fleet.pose_timeout"])
    assert fault + timeout - period < t_lost < fault + timeout + 2.0 * period, t_lost
    assert lost[0][3] == [True, False, True, True, True]
    assert [g["outcome"] for g in run["goals"]] == [1, 1]  # the mission and the re-fly, both COMPLETED
    assert run["continuity"]["violations"] == 0


def test_the_others_climb_to_the_n_minus_1_altitude(dropout):
    out, run = dropout
    data = np.load(out / "monitor.npz")
    alt_5 = run["altitude_m"]
    alt_4 = alt_5 * 5 / 4  # eqs. 10-13 with N - 1: L / 4 each
    for i in (1, 3, 4, 5):
        tr = data[f"uav_{i}"]
        first = tr[(tr[:, 0] > 60.0) & (tr[:, 0] < 95.0), 3]
        later = tr[(tr[:, 0] > 150.0) & (tr[:, 0] < 190.0), 3]
        assert np.allclose(first, alt_5, atol=0.5) and np.allclose(later, alt_4, atol=0.5), i
    assert data["uav_2"][:, 0].max() < 101.0  # the dropped one went silent


def test_gaps_after_the_mission_are_closed_by_the_refly(dropout):
    out, run = dropout
    r = run["refly"]
    gaps = r["gaps"]["polygons"]
    assert r["accepted"] and gaps and r["before_ledger"]["imaged_fraction"] < 0.999
    assert sum(Polygon(g).area for g in gaps) > 500.0  # the dropped UAV's strip while it was missed
    assert r["coverage_length_m"] < run["coverage_length_m"]  # sized to the gaps, finer
    assert run["monitor"]["imaged_fraction"] >= 0.999  # the independent raster, both flights
    final = json.loads((out / "monitor.gaps.json").read_text())
    assert final["frame"] == "map" and sum(final["areas_m2"]) < 1.0
    report = (out / "report.md").read_text()
    assert "## Faults, re-forming and re-fly" in report
    for fig in ("altitude_dropout.png", "coverage_live.png", "refly.png"):
        assert (out / fig).stat().st_size > 10_000
