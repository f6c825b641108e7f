"""A polygon with a no-fly hole planned and flown over DDS end to end (SPEC section 11): the
nodes plan cells and transits round the hole, the simulated fleet flies the goal, and the
independent monitor, from the poses and its own parameters only, finds no camera within the
margin and the area minus the hole imaged."""

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Polygon

from dds import TEST_DIR, demo_fixture, start_on_sim_time

pytestmark = pytest.mark.dds

HOLE = Polygon([(600.0, 220.0), (820.0, 260.0), (760.0, 420.0), (620.0, 380.0)])
MARGIN = 10.0


def tracking(config: str) -> float:
    """[m] How far a simulated vehicle may run past its setpoints where the line brakes towards a
    hole (a lane's end beside it), from the model: ``sim.fleet.stop_overshoot`` with the
    simulator's gains, step and tick, for a stop at the leader's acceleration limit from any
    speed up to the agents' bound. The setpoints themselves keep the margin exactly (asserted
    on every one of them)."""
    from mission_manager.core.planning.config import load_parameters
    from mission_manager.parameters import SPECS
    from mission_manager.sim.fleet import TrackingGains, stop_overshoot

    v = load_parameters(TEST_DIR / "config" / f"{config}.yaml")
    get = lambda name: float(v.get(name, SPECS[name].default))  # noqa: E731
    gains = TrackingGains(get("sim.omega"), get("sim.zeta"), get("sim.max_speed"), get("sim.max_acceleration"))
    speeds = np.linspace(0.5 * get("limits.cruise_speed"), get("limits.max_agent_speed"), 8)
    return max(
        stop_overshoot(gains, s, get("limits.max_acceleration"), get("sim.period"), get("sim.step")) for s in speeds
    )


TRACKING = tracking("nofly_short")


def assert_setpoints_clear(run: dict) -> None:
    """Every camera setpoint the demo saw kept the margin (the plan's guarantee)."""
    sp = run["setpoints_no_fly"]
    assert sp["setpoints"] > 1000 and sp["within_margin"] == 0 and sp["min_distance_m"] >= MARGIN * (1 - 1e-9), sp


def assert_flown_clear(out, run: dict, holes: list[Polygon]) -> dict:
    """The goal completed; the monitor counted no entry and nothing closer than tracking allows;
    every setpoint kept the margin; every UAV's recorded poses kept it within tracking; no setpoint
    jumped. Returns the monitor's tracks."""
    assert [g["outcome"] for g in run["goals"]] == [1]
    nf = run["monitor"]["no_fly"]
    assert nf["no_fly_holes"] == len(holes) and nf["entries"] == 0 and nf["min_distance_m"] >= MARGIN - TRACKING
    assert_setpoints_clear(run)
    data = np.load(out / "monitor.npz")
    for i in range(1, run["fleet_size"] + 1):
        for h in holes:
            poses = shapely.points(data[f"uav_{i}"][:, 1:3])  # every pose the monitor recorded
            assert shapely.distance(h, poses).min() >= MARGIN - TRACKING, i
    assert run["continuity"]["violations"] == 0
    return data


@pytest.fixture(scope="module")
def nofly(tmp_path_factory):
    return demo_fixture(tmp_path_factory, "nofly_short", 300)


def test_no_pose_comes_within_the_margin_and_the_goal_completes(nofly):
    out, run = nofly
    # The setpoints keep the margin exactly; a simulated vehicle tracks them within TRACKING; the
    # monitor's count and, independently, every camera's recorded track say so.
    assert_flown_clear(out, run, [HOLE])


def test_the_area_minus_the_hole_is_imaged_and_the_report_draws_it(nofly):
    out, run = nofly
    assert run["monitor"]["imaged_fraction"] >= 0.99
    cells = run["cells"]
    assert cells["matches_published_waypoints"] and cells["residual_m2"] < 1.0
    report = (out / "report.md").read_text()
    assert "| poses inside a no-fly hole | 0 |" in report


@pytest.fixture(scope="module")
def corridor(tmp_path_factory):
    return demo_fixture(tmp_path_factory, "corridor_short", 300)


def test_a_corridor_is_flown_by_the_narrower_line_clear_of_both_holes_over_dds(corridor):
    """The corridor between two no-fly holes, narrower than the line (a fitted cell, SPEC
    section 11): the nodes plan it for a narrower line and re-space at rest; the simulated
    fleet flies it; the monitor, from the poses alone, finds no entry, nothing within the
    margin beyond tracking, the area minus the holes imaged, and no setpoint jumped."""
    out, run = corridor
    holes = [
        Polygon([(500.0, 150.0), (900.0, 150.0), (900.0, 250.0), (500.0, 250.0)]),
        Polygon([(500.0, 330.0), (900.0, 330.0), (900.0, 430.0), (500.0, 430.0)]),
    ]
    data = assert_flown_clear(out, run, holes)
    lows = []
    for i in range(1, run["fleet_size"] + 1):
        tr = data[f"uav_{i}"]
        between = (tr[:, 1] > 550.0) & (tr[:, 1] < 850.0) & (tr[:, 2] > 260.0) & (tr[:, 2] < 320.0)
        lows.append(tr[between, 3])
    low = np.concatenate(lows)
    assert low.size and low.max() < 0.5 * run["altitude_m"], "the corridor is flown lower"
    assert run["monitor"]["imaged_fraction"] >= 0.99 and run["cells"]["residual_m2"] < 1.0


@pytest.fixture(scope="module")
def turning(tmp_path_factory):
    return demo_fixture(tmp_path_factory, "turning_short", 300)


def test_cells_swept_in_their_own_directions_are_flown_turning_at_rest_over_dds(turning):
    """Two no-fly blocks standing across the lanes (SPEC section 11, each cell in its own
    direction): the nodes plan the cells beside them along the blocks, 90 deg from the area's
    lanes, and the line turns at rest between them; the simulated fleet flies it; the monitor,
    from the poses alone, finds no entry, the area minus the holes imaged, and no setpoint
    jumped. The UAVs' recorded headings show both directions (the footprints turn with them)."""
    out, run = turning
    cells = run["cells"]
    assert cells["turns"] >= 2 and sorted(abs(v) for v in cells["lane_directions_deg"]) == [0.0, 90.0]
    holes = [
        Polygon([(560.0, 150.0), (660.0, 150.0), (660.0, 450.0), (560.0, 450.0)]),
        Polygon([(740.0, 150.0), (840.0, 150.0), (840.0, 450.0), (740.0, 450.0)]),
    ]
    data = assert_flown_clear(out, run, holes)
    yaw = np.degrees(data["uav_1"][:, 4]) % 180.0
    assert np.any(np.abs(yaw - 90.0) < 1.0) and np.any(np.minimum(yaw, 180.0 - yaw) < 1.0)
    assert run["monitor"]["imaged_fraction"] >= 0.99 and cells["residual_m2"] < 1.0
    assert "the line turning at rest" in (out / "report.md").read_text()


def test_a_goal_beyond_the_hole_joins_round_it_over_dds(probe, start_mission):
    """The four nodes as processes, open loop: a goal starting the mission where the leader is
    beyond the hole. The supervisor's join (mission/state join_via) leads every UAV round the
    hole; every UAV's setpoint stream, consecutive setpoints joined, keeps out of the margin,
    never jumps, and the mission clock starts once the join is flown."""
    from formation_msgs.msg import MissionState
    from mission_manager.ros.conversions import msg_to_plan

    hole = Polygon([(85.0, 30.0), (115.0, 30.0), (115.0, 70.0), (85.0, 70.0)])
    m = start_on_sim_time(probe, start_mission, 8.0, lockstep=True, config=TEST_DIR / "config" / "nofly_join.yaml")
    plan = msg_to_plan(m.trajectory)
    taus = np.linspace(0.0, plan.duration * 0.999, 4000)
    xy = plan.reference.polynomial.evaluate(taus)[:, :2]
    beyond = float(taus[np.argmin(np.hypot(xy[:, 0] - 150.0, xy[:, 1] - 50.0))])
    first = {i: len(log) for i, log in m.setpoint_log.items()}
    m.execute(plan_id=m.trajectory.plan_id, start_time=beyond)
    m.spin_until(lambda: m.state.joining, 20, "the join")
    join = m.state
    assert len(join.join_via) >= len(join.join_from), "a corner round the hole for every UAV at least"
    m.spin_until(
        lambda: m.state.phase == MissionState.PHASE_EXECUTING and not m.state.joining,
        sum(join.join_durations) + 30.0,
        "the mission clock after the join",
    )
    m.spin_for(1.0)
    for i, log in m.setpoint_log.items():
        track = np.array([p for _, p in log[first[i] :]])
        assert len(track) > 100, i
        assert LineString(track[:, :2]).distance(hole) >= 3.0, i  # the margin
    assert not m.recorder.violations, m.recorder.violations[:3]
