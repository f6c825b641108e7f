"""Sorties end to end over DDS (SPEC section 12): the short mission on a battery two sorties
long, flown by one ExecuteMission goal through the simulator, with UAV 3's pack draining 1.5
times the model: its battery reports end the first sortie early; the second flies on from there
to the planned seam and stops there, the third to the end. Take-off from the spots, the return,
the landing, the swap (mission.auto_swap), the next take-off where the last sortie stopped;
proven by the independent monitor and the simulated UAVs' own tracks."""

import json

import numpy as np
import pytest

from mission_manager.core.execution.snapshot import Phase

from dds import ROOT, run_demo

pytestmark = pytest.mark.dds
GROUND = 0.2  # [m] a UAV this low stands on the ground (SPEC section 12's airborne bound)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("sorties")
    done = run_demo(ROOT / "config" / "battery.yaml", out, 300)
    state = json.loads((out / "mission_state.json").read_text())["state"]
    return out, done.stdout, json.loads((out / "run.json").read_text()), state


def test_one_goal_flies_both_sorties_and_the_area_is_imaged_across_the_seam(flown):
    out, _, run, state = flown
    assert run["goal"]["outcome"] == 1  # COMPLETED, one goal for both sorties
    assert state["phase"] == Phase.COMPLETE and state["sortie"] == 3 and state["sortie_count"] == 3
    assert state["landing_phase"] == Phase.COMPLETE
    mon = run["monitor"]
    assert mon["imaged_fraction"] >= 0.999 and mon["missed_samples"] == 0
    log = (out / "logs" / "mode_supervisor.log").read_text()
    assert "2 sortie(s) planned" in log
    assert "early return at tau" in log and "UAVs [3]" in log  # the faulty pack, and it alone
    assert "mission.auto_swap: sortie 2 takes off" in log and "mission.auto_swap: sortie 3 takes off" in log
    # the recorded landings: sortie 1 left the line early, sortie 2 at the planned seam
    landings = run["sorties"]
    assert [s["sortie"] for s in landings] == [1, 2, 3]
    assert "early return" in landings[0]["reason"] and landings[0]["tau"] < 300.0
    assert landings[1]["tau"] == pytest.approx(337.0, abs=1.0)  # mission-plan's seam of this config
    assert all(all(s["measured"]) for s in landings)  # the simulator's battery reports


def test_every_uav_takes_off_from_its_spot_lands_between_the_sorties_and_at_the_end(flown):
    out, _, run, _ = flown
    data = np.load(out / "monitor.npz")
    spots = []
    for i in range(run["fleet_size"]):
        track = data[f"uav_{i + 1}"]  # t, x, y, z, yaw: the simulated UAV's poses
        start, end = track[0, 1:4], track[-1, 1:4]
        assert start[2] <= GROUND and end[2] <= GROUND  # on the ground at both ends
        assert np.linalg.norm(start[:2] - end[:2]) <= 0.5  # back on its own spot
        spots.append(start[:2])
        z = track[:, 3]
        aloft = np.flatnonzero(z > GROUND)
        first, last = aloft[0], aloft[-1]
        down = np.flatnonzero(z[first:last] <= GROUND)
        assert len(down) > 0, f"UAV {i + 1} never landed between the sorties"
        mid = track[first + down[len(down) // 2], 1:3]
        assert np.linalg.norm(mid - start[:2]) <= 0.5  # the swap on its own spot
        assert np.diff(track[:, 0]).max() <= 1.0 + 1e-6  # a pose every simulated second throughout
    spots = np.array(spots)
    gaps = np.linalg.norm(spots[:, None] - spots[None], axis=2)[~np.eye(len(spots), dtype=bool)]
    assert gaps.min() >= 5.0 - 0.01  # fleet.home_spacing: every UAV its own spot


def test_the_energy_in_mission_state_stays_within_the_battery(flown):
    _, _, _, state = flown
    usable = 63.0 * 3600.0 * 0.8  # energy.battery_wh 63, energy.reserve 0.2
    used = np.array(state["energy_used"])
    assert used.shape == (5,) and (used > 0).all() and (used <= usable).all()
    # the battery reports at every landing: never below the reserve, the faulty pack included
    for landing in flown[2]["sorties"]:
        assert min(landing["energy_remaining_j"]) >= 63.0 * 3600.0 * 0.2
