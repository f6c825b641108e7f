"""`make demo SCENARIO=terrain` end to end (SPEC section 14): the fleet flies over the
repository's own DEM as separate processes over DDS; the coverage monitor, which reads the DEM
itself and casts every footprint on it, finds the whole field imaged, and every tick of the
setpoints, cast on the same DEM with the monitor's model, has its footprint as asked for, its
neighbours meeting it, its height above the ground in bounds and its climb within the ground's
share of the limits."""

import json

import pytest

from mission_manager.core.mission.geometry import TERRAIN_RATE_SHARE

from dds import ROOT, run_demo

pytestmark = pytest.mark.dds


def test_the_terrain_scenario_is_imaged_whole_and_its_setpoints_follow_the_ground(tmp_path):
    config = ROOT / "config" / "terrain.yaml"
    run_demo(config, tmp_path, 600)
    run = json.loads((tmp_path / "run.json").read_text())
    mon = run["monitor"]
    assert run["goal"]["outcome"] == 1  # COMPLETED
    assert mon["imaged_fraction"] >= 1.0 - 1e-6 and mon["missed_samples"] == 0
    env = run["envelope"]
    ground = run["setpoints_ground"]
    assert ground["setpoints"] > 0
    assert ground["ground_length_ratio_max"] <= 1.0 + 1e-6  # the ground GSD asked for, never coarser
    assert ground["neighbour_gap_max_m"] <= 1e-6  # neighbours' footprints meet on the ground
    assert env["min_altitude"] <= ground["agl_min_m"] and ground["agl_max_m"] <= env["max_altitude"]
    for agent in run["continuity"]["agents"].values():
        assert agent["climb_mps"] <= env["max_climb_rate"] * TERRAIN_RATE_SHARE * (1 + 1e-6)
        assert agent["descent_mps"] <= env["max_descent_rate"] * TERRAIN_RATE_SHARE * (1 + 1e-6)
    # the vehicles flew over the ground, never into it (the simulator stops one that touches it)
    assert not any("lost" in reason for _, _, reason, _ in run["events"])
    assert all(a["agl_min_m"] >= env["min_altitude"] for a in run["terrain"]["agents"])
    assert run["terrain"]["slowdowns"]  # the ridge's flanks slow the leader, and the report says where
    report = (tmp_path / "report.md").read_text()
    assert "## Terrain (SPEC §14)" in report and (tmp_path / "terrain.png").is_file()
