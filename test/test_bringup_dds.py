"""`bringup`: the four nodes in one process (no `ros2 launch` needed), on the wall clock."""

import pytest
from nav_msgs.msg import Path

from formation_msgs.msg import FormationOffsets, PolynomialTrajectory
from mission_manager.ros.qos import LATCHED, STREAM

from dds import TEST_DIR, spin_until

pytestmark = pytest.mark.dds


def test_bringup_runs_the_whole_graph_in_one_process(probe, graph):
    graph.start("bringup", TEST_DIR / "config" / "small.yaml")
    got: dict[str, object] = {}
    probe.create_subscription(Path, "mission/waypoints", lambda m: got.__setitem__("waypoints", m), LATCHED)
    probe.create_subscription(
        PolynomialTrajectory, "mission/leader_trajectory", lambda m: got.__setitem__("trajectory", m), LATCHED
    )
    probe.create_subscription(FormationOffsets, "formation/offsets", lambda m: got.__setitem__("offsets", m), STREAM)
    spin_until(probe, lambda: len(got) == 3, 30, "waypoints, trajectory and offsets from bringup")
    names = set(probe.get_node_names())
    assert {"coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor"} <= names
    assert got["offsets"].mode == FormationOffsets.MODE_SURVEILLANCE
    assert len(got["offsets"].positions) == 5
