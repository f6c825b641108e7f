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
    # From the model: the simulator's last pose of UAV 2 is stamped at the fault time (its steps
    # land on whole periods after the mission's start; the first step that starts at or after
    # the fault is silent); in lock-step the
    # supervisor takes it within one step of its stamp (its clock at the stamp or the step
    # before); LOST is the first check, one per step, at which that pose is older than
    # fleet.pose_timeout.
    values = load_parameters(TEST_DIR / "config" / "dropout_short.yaml")
    fault = run["mission_start_t"] + float(values["demo.faults"][0].split()[2])  # after the mission's start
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
        tau = tr[:, 0] - run["mission_start_t"]  # the fault at 100 s, the re-spread done by about 130 s
        first = tr[(tau > 50.0) & (tau < 90.0), 3]
        later = tr[(tau > 140.0) & (tau < 180.0), 3]
        assert np.allclose(first, alt_5, atol=0.5) and np.allclose(later, alt_4, atol=0.5), i
    # the dropped one went silent: its last pose is the one at the fault time (100 s after the start)
    values = load_parameters(TEST_DIR / "config" / "dropout_short.yaml")
    fault = run["mission_start_t"] + float(values["demo.faults"][0].split()[2])
    assert data["uav_2"][:, 0].max() == pytest.approx(fault, abs=1e-6)


def test_the_gap_before_the_refly_is_the_dropped_uavs_strip_while_it_was_missed(dropout):
    """The gap from the model: UAV 2's strip (one footprint wide, L / N) from the front of its last
    footprint on. Nobody images it until the others spread: that starts supervisor.clock_lead
    after LOST, which comes no sooner than fleet.pose_timeout after the last pose; the monitor
    sweeps each camera between consecutive poses, so a spread shows up to one pose period and
    one footprint length early. At cruise speed v the strip is at least w (v (timeout + lead -
    period) - h) long; everything else is imaged (slivers of less than 10 m^2 in all aside)."""
    out, run = dropout
    r = run["refly"]
    gaps = [Polygon(g) for g in r["gaps"]["polygons"]]
    assert r["accepted"] and gaps
    values = {p.name: p.default for p in SPECS.values()} | load_parameters(TEST_DIR / "config" / "dropout_short.yaml")
    timeout, lead = float(values["fleet.pose_timeout"]), float(values["supervisor.clock_lead"])
    period, v = float(values["sim.period"]), float(values["limits.cruise_speed"])
    cam, alt = run["camera"], run["altitude_m"]
    w = run["per_agent_length_m"]
    h = 2.0 * alt * np.tan(0.5 * cam["vertical_fov"])  # the footprint's along-track length
    assert w == pytest.approx(2.0 * alt * np.tan(0.5 * cam["horizontal_fov"]))  # footprints abut: no overlap
    track = np.load(out / "monitor.npz")["uav_2"]
    last, before = track[-1, 1:3], track[-2, 1:3]
    along = (last - before) / np.linalg.norm(last - before)
    assert np.linalg.norm(last - before) == pytest.approx(v * period, rel=1e-3)  # cruising along a lane
    across = np.array([-along[1], along[0]])
    strip = max(gaps, key=lambda g: g.area)
    xy = np.asarray(strip.exterior.coords) - last
    assert (xy @ along).min() == pytest.approx(0.5 * h, abs=0.5)  # from the front of the last footprint
    assert np.all(np.abs(xy @ across) <= 0.5 * w + 0.01)  # within the dropped UAV's strip
    assert strip.area >= w * (v * (timeout + lead - period) - h)
    assert sum(g.area for g in gaps) - strip.area < 10.0
    ledger = r["before_ledger"]  # the monitor's own figures, of the polygons it wrote (rings simplified)
    assert ledger["gap_area_m2"] == pytest.approx(sum(g.area for g in gaps), rel=0.01)
    assert ledger["imaged_fraction"] == pytest.approx(1.0 - ledger["gap_area_m2"] / ledger["polygon_area_m2"])


def test_gaps_after_the_mission_are_closed_by_the_refly(dropout):
    out, run = dropout
    r = run["refly"]
    assert r["accepted"] and r["gaps"]["polygons"]
    assert r["coverage_length_m"] < run["coverage_length_m"]  # sized to the gaps, finer
    assert run["monitor"]["imaged_fraction"] >= 0.999  # the independent raster, both flights
    final = json.loads((out / "monitor.gaps.json").read_text())
    assert final["frame"] == "map" and sum(final["areas_m2"]) < 1.0
    report = (out / "report.md").read_text()
    assert "## Faults, re-forming and re-fly" in report
    for fig in ("altitude_dropout.png", "coverage_live.png", "refly.png"):
        assert (out / fig).stat().st_size > 10_000
