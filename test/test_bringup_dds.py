"""`bringup`: the four nodes in one process on one executor (no `ros2 launch` needed): the whole
graph, its stream at its rate while a replan runs, and one line for a bad start-up value."""

import subprocess

import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from formation_msgs.msg import MissionState
from mission_manager.ros.stamps import from_time

from dds import NODES, TEST_DIR, Mission, call, executable

pytestmark = pytest.mark.dds
CONFIG = TEST_DIR / "config" / "small.yaml"


def test_bringup_runs_the_whole_graph_and_keeps_streaming_through_a_replan(probe, graph, tmp_path):
    m = Mission(probe, graph, CONFIG, 5, tmp_path / "state.json")
    graph.start("bringup", CONFIG, [f"mission.state_file:={m.state_file}"])
    m.spin_until(lambda: m.state is not None and m.state.phase == MissionState.PHASE_READY and m.offsets, 60, "READY")
    # graph discovery (node names) lags behind the data it already delivered: wait for it
    m.spin_until(lambda: set(NODES) <= set(probe.get_node_names()), 20, "the four nodes in the graph")
    old = m.trajectory.plan_id
    # A replan of 18 000 waypoints, a segment each (seconds of solving), must not stop the
    # setpoint stream of the same process.
    first = len(m.offsets)
    for node, param in (
        ("trajectory_optimiser", Parameter("trajectory.merge_collinear", Parameter.Type.BOOL, False)),
        ("coverage_planner", Parameter("grid.waypoint_spacing", Parameter.Type.DOUBLE, 0.2)),
    ):
        client = probe.create_client(SetParameters, f"/{node}/set_parameters")
        result = call(probe, client, SetParameters.Request(parameters=[param.to_parameter_msg()]), timeout=30)
        assert result.results[0].successful, result.results[0].reason
    m.spin_until(lambda: m.trajectory.plan_id != old and len(m.trajectory.durations) > 10_000, 120, "the new plan")
    m.spin_for(1.0)
    stamps = np.array([from_time(o.header.stamp) for o in m.offsets[first:]])
    # The stream never paused as long as the supervisor's stream timeout (0.5 s).
    assert np.diff(stamps).max() < 0.5, np.diff(stamps).max()


def test_bringup_ends_with_one_line_on_a_bad_value(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(CONFIG.read_text().replace("coverage_length: 200.0", "coverage_length: -1.0"))
    done = subprocess.run(
        [str(executable("bringup")), "--ros-args", "--params-file", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "quality.coverage_length = -1.0" in done.stderr
    assert "Traceback" not in done.stderr
