"""The four nodes as separate processes over real DDS, started like `ros2 run`, on sim time
driven by this test's /clock."""

import json
import math
import subprocess
import time

import numpy as np
import pytest
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection
from mission_manager.core.config import load_parameters, mission_config
from mission_manager.demo.run import ahead_of
from mission_manager.ros.conversions import from_time, msg_to_reference, to_time
from mission_manager.ros.qos import LATCHED, STREAM

from dds import TEST_DIR, Graph, call, executable, spin_until

pytestmark = pytest.mark.dds
CONFIG = TEST_DIR / "config" / "small.yaml"
NODES = ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")
SIM_START = 1000.0
SIM_STEP = 0.5  # sim seconds per /clock tick
TICK = 0.05  # wall seconds per tick: 10x real time


class Mission:
    """The running graph as the probe sees it."""

    def __init__(self, node, graph: Graph) -> None:
        self.node, self.graph = node, graph
        self.sim = SIM_START
        self.clock_pub = node.create_publisher(Clock, "/clock", 10)
        node.create_timer(TICK, self._tick)
        self.latest: dict[str, object] = {}
        self.counts = {"waypoints": 0}
        self.offsets: list[FormationOffsets] = []
        self.setpoints: dict[int, PoseStamped] = {}
        node.create_subscription(Path, "mission/waypoints", self._on_waypoints, LATCHED)
        for name, typ in (("trajectory", PolynomialTrajectory), ("leader_path", Path), ("state", MissionState)):
            topic = "mission/leader_trajectory" if name == "trajectory" else f"mission/{name}"
            node.create_subscription(typ, topic, lambda m, n=name: self.latest.__setitem__(n, m), LATCHED)
        node.create_subscription(FormationOffsets, "formation/offsets", self.offsets.append, STREAM)
        node.create_subscription(
            MarkerArray, "formation/footprints", lambda m: self.latest.__setitem__("footprints", m), STREAM
        )
        self.cfg = mission_config(load_parameters(CONFIG))
        for i in range(1, self.cfg.fleet_size + 1):
            node.create_subscription(
                PoseStamped, f"uav_{i}/setpoint", lambda m, i=i: self.setpoints.__setitem__(i, m), STREAM
            )
        self.request = node.create_client(RequestInspection, "mission/request_inspection")
        self.cancel = node.create_client(Trigger, "mission/cancel_inspection")

    def _tick(self) -> None:
        self.sim += SIM_STEP
        self.clock_pub.publish(Clock(clock=to_time(self.sim)))

    def _on_waypoints(self, msg: Path) -> None:
        self.latest["waypoints"] = msg
        self.counts["waypoints"] += 1

    def spin_until(self, predicate, timeout: float, what: str) -> None:
        spin_until(self.node, predicate, timeout, what)

    def last(self) -> FormationOffsets:
        return self.offsets[-1]

    def fresh_offsets(self, n: int = 3) -> FormationOffsets:
        start = len(self.offsets)
        self.spin_until(lambda: len(self.offsets) >= start + n, 20, "fresh formation offsets")
        return self.offsets[-1]

    def ask(self, **fields) -> RequestInspection.Response:
        return call(self.node, self.request, RequestInspection.Request(**fields))


@pytest.fixture(scope="module")
def mission(rclpy_context, tmp_path_factory):
    from rclpy.node import Node

    graph = Graph(tmp_path_factory.mktemp("nodes"))
    node = Node("probe_nodes")
    m = Mission(node, graph)
    # The clock runs before the nodes start, so their sim time is set from the start.
    spin_until(node, lambda: m.sim > SIM_START + 2, 5, "the sim clock")
    for name in NODES:
        graph.start(name, CONFIG, ros_args=["use_sim_time:=true"])
    m.spin_until(
        lambda: {"waypoints", "trajectory", "state"} <= m.latest.keys() and m.offsets, 60, "the first plan and offsets"
    )
    yield m
    graph.stop()
    node.destroy_node()


def formation_intervals(off: FormationOffsets) -> np.ndarray:
    """Footprint extents across track, from the published positions only."""
    across = np.array([math.sin(off.formation_yaw), -math.cos(off.formation_yaw)])
    x = np.array([[p.x, p.y] for p in off.positions]) @ across
    half = np.asarray(off.coverage_lengths) / 2
    return np.stack([x - half, x + half], axis=1)


def assert_tiles(off: FormationOffsets) -> None:
    iv = formation_intervals(off)
    assert np.allclose(iv[1:, 0], iv[:-1, 1], atol=1e-6), iv


def test_plan_matches_mission_plan_for_the_same_yaml(mission, tmp_path):
    out = tmp_path / "plan.json"
    subprocess.run([str(executable("mission-plan")), str(CONFIG), "--json", str(out)], check=True, capture_output=True)
    plan = json.loads(out.read_text())
    wp = np.array([[p.pose.position.x, p.pose.position.y] for p in mission.latest["waypoints"].poses])
    assert wp == pytest.approx(np.array(plan["waypoints"]), abs=1e-6)
    ref, t0 = msg_to_reference(mission.latest["trajectory"])
    assert ref.duration == pytest.approx(plan["duration_s"], rel=1e-9)
    assert mission.latest["trajectory"].max_speed == pytest.approx(plan["max_speed_mps"], rel=1e-6)
    # The leader reference passes through the planned agent tracks' centre (agents symmetric).
    agents = plan["agents"]
    samples = np.array(agents[len(agents) // 2]["samples"])
    pos = ref.polynomial.evaluate(samples[:, 0])
    assert pos[:, :2] == pytest.approx(samples[:, 1:3], abs=1e-3)
    # leader_path pose stamps are times t0 + t on the same reference.
    path = mission.latest["leader_path"]
    stamps = np.array([from_time(p.header.stamp) for p in path.poses]) - t0
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in path.poses])
    assert xy == pytest.approx(ref.polynomial.evaluate(stamps)[:, :2], abs=1e-3)


def test_offsets_follow_the_leader_reference_and_tile(mission):
    off = mission.fresh_offsets()
    ref, t0 = msg_to_reference(mission.latest["trajectory"])
    t = from_time(off.header.stamp) - t0
    assert off.mode == FormationOffsets.MODE_SURVEILLANCE
    leader = np.array([off.leader_position.x, off.leader_position.y])
    assert leader == pytest.approx(ref.polynomial.evaluate(t)[:2], abs=1e-6)
    assert off.altitudes == pytest.approx([mission.cfg.surveillance_altitude] * mission.cfg.fleet_size)
    assert sum(off.coverage_lengths) == pytest.approx(mission.cfg.swath)
    assert_tiles(off)
    # Chain consistency: p_i = p_{i-1} + R delta_{i-1,i}.
    yaw = off.formation_yaw
    rot = np.array([[math.sin(yaw), math.cos(yaw)], [-math.cos(yaw), math.sin(yaw)]])
    chain = np.cumsum([[d.x, d.y] for d in off.chain_offsets], axis=0) @ rot.T + leader
    assert chain == pytest.approx(np.array([[p.x, p.y] for p in off.positions]), abs=1e-6)
    mission.spin_until(
        lambda: len(mission.setpoints) == mission.cfg.fleet_size and "footprints" in mission.latest, 10, "setpoints"
    )
    assert len(mission.latest["footprints"].markers) == mission.cfg.fleet_size


def test_late_joiner_receives_the_plans(mission, rclpy_context):
    from rclpy.node import Node

    late = Node("late_joiner")
    got = {}
    late.create_subscription(Path, "mission/waypoints", lambda m: got.__setitem__("waypoints", m), LATCHED)
    late.create_subscription(
        PolynomialTrajectory, "mission/leader_trajectory", lambda m: got.__setitem__("trajectory", m), LATCHED
    )
    late.create_subscription(MissionState, "mission/state", lambda m: got.__setitem__("state", m), LATCHED)
    spin_until(late, lambda: len(got) == 3, 20, "latched plans for a late joiner")
    assert len(got["waypoints"].poses) == len(mission.latest["waypoints"].poses)
    assert got["trajectory"].durations == mission.latest["trajectory"].durations
    late.destroy_node()


def ahead(mission, distance: float, across: float) -> Point:
    """A point ``distance`` ahead of the leader on its lane and ``across`` to the right of the lane axis."""
    x, y = ahead_of(mission.last(), mission.latest["state"].lane, distance, across)
    return Point(x=x, y=y)


def test_inspection_descends_spreads_tiles_and_returns(mission):
    L, n = mission.cfg.swath, mission.cfg.fleet_size
    mission.fresh_offsets()
    before = {i: mission.setpoints[i].pose.position.z for i in mission.setpoints}
    # The paper's case: an area reaching past the swath's right edge, 3 of 5 UAVs assigned.
    length = 60.0
    center = ahead(mission, 200.0, L / 2 - length / 2 + 10.0)
    answer = mission.ask(center=center, length=length, count=3)
    assert answer.accepted, answer.message
    assigned = list(answer.assigned_ids)
    assert assigned == [3, 4, 5]
    assert answer.altitudes[2] == pytest.approx(mission.cfg.camera.altitude(length / 3))
    accepted_at = time.monotonic()
    mission.spin_until(
        lambda: all(mission.setpoints[i].pose.position.z < before[i] - 1.0 for i in assigned),
        5,
        "assigned UAVs descending",
    )
    assert time.monotonic() - accepted_at < 1.0
    off = mission.fresh_offsets()
    assert off.mode == FormationOffsets.MODE_INSPECTION
    lengths = np.asarray(off.coverage_lengths)
    assert np.all(lengths[:2] > L / n)  # unassigned spread
    assert_tiles(off)
    mission.spin_until(
        lambda: mission.last().coverage_lengths[3] == pytest.approx(length / 3, rel=1e-3), 20, "the inspection layout"
    )
    assert_tiles(mission.last())
    mission.spin_until(
        lambda: mission.latest["state"].mode == MissionState.MODE_SURVEILLANCE, 60, "the return to surveillance"
    )
    mission.spin_until(
        lambda: np.allclose(mission.last().coverage_lengths, L / n, rtol=1e-3), 30, "surveillance spacing again"
    )
    assert_tiles(mission.last())


def test_bad_requests_rejected_and_service_keeps_serving(mission):
    mission.fresh_offsets()
    ok_center = ahead(mission, 300.0, 0.0)
    bad = [
        ({"count": 5}, "all 5"),
        ({"agent_ids": [3, 9]}, "unknown"),
        ({"agent_ids": [2, 4]}, "not contiguous"),
        ({"length": 0.0, "count": 2}, "length"),
        ({"length": -3.0, "count": 2}, "length"),
        ({"length": math.nan, "count": 2}, "length"),
        ({"center": Point(x=-5000.0, y=0.0), "count": 2}, "outside"),
    ]
    for fields, reason in bad:
        request = {"center": ok_center, "length": 40.0, **fields}
        answer = mission.ask(**request)
        assert not answer.accepted and reason in answer.message, (fields, answer.message)
    mission.spin_until(lambda: reason in mission.latest["state"].last_rejection, 10, "the rejection in mission/state")
    assert mission.graph.alive() == dict.fromkeys(NODES, True)
    first = mission.ask(center=ok_center, length=40.0, count=2)
    assert first.accepted, first.message
    second = mission.ask(center=ahead(mission, 350.0, 0.0), length=40.0, count=2)
    assert not second.accepted and "still running" in second.message
    cancelled = call(mission.node, mission.cancel, Trigger.Request())
    assert cancelled.success and "cancelled" in cancelled.message
    mission.spin_until(
        lambda: mission.latest["state"].mode == MissionState.MODE_SURVEILLANCE, 10, "surveillance after cancel"
    )


def set_param(mission, node_name: str, param: Parameter):
    client = mission.node.create_client(SetParameters, f"/{node_name}/set_parameters")
    result = call(mission.node, client, SetParameters.Request(parameters=[param.to_parameter_msg()]))
    mission.node.destroy_client(client)
    return result.results[0]


def test_bad_parameters_rejected_and_plan_kept(mission):
    before = mission.counts["waypoints"]
    old = mission.latest["waypoints"]
    bowtie = Parameter("area.polygon", Parameter.Type.DOUBLE_ARRAY, [0.0, 0.0, 500.0, 500.0, 500.0, 0.0, 0.0, 500.0])
    result = set_param(mission, "coverage_planner", bowtie)
    assert not result.successful and "self-intersecting" in result.reason
    result = set_param(mission, "coverage_planner", Parameter("quality.coverage_length", Parameter.Type.DOUBLE, -5.0))
    assert not result.successful and "quality.coverage_length" in result.reason
    result = set_param(mission, "trajectory_optimiser", Parameter("trajectory.degree", Parameter.Type.INTEGER, 6))
    assert not result.successful and "odd" in result.reason
    deadline = time.monotonic() + 1.0
    mission.spin_until(lambda: time.monotonic() > deadline, 5, "a pause")
    assert mission.counts["waypoints"] == before and mission.latest["waypoints"] is old
    # A valid change replans and republishes.
    result = set_param(mission, "coverage_planner", Parameter("grid.waypoint_spacing", Parameter.Type.DOUBLE, 10.0))
    assert result.successful, result.reason
    mission.spin_until(lambda: mission.counts["waypoints"] > before, 10, "the new plan")
    assert len(mission.latest["waypoints"].poses) > len(old.poses)


def test_bad_waypoints_keep_the_previous_trajectory(mission):
    # The trajectory of the latest waypoints first (an earlier test may just have replanned).
    mission.spin_until(
        lambda: (
            from_time(mission.latest["trajectory"].header.stamp) >= from_time(mission.latest["waypoints"].header.stamp)
        ),
        20,
        "the trajectory of the latest waypoints",
    )
    before = mission.latest["trajectory"]
    bad = Path()
    bad.header.frame_id = "map"
    for x in (0.0, 100.0, 100.0):  # two consecutive waypoints coincide
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.z = x, 50.0
        pose.pose.orientation.w = 1.0
        bad.poses.append(pose)
    pub = mission.node.create_publisher(Path, "mission/waypoints", LATCHED)
    mission.spin_until(lambda: pub.get_subscription_count() > 0, 10, "the optimiser's subscription")
    pub.publish(bad)
    mission.spin_until(lambda: "keeping the previous one" in mission.graph.log("trajectory_optimiser"), 10, "the error")
    assert "coincide" in mission.graph.log("trajectory_optimiser")
    deadline = time.monotonic() + 1.0
    mission.spin_until(lambda: time.monotonic() > deadline, 5, "a pause")
    assert mission.latest["trajectory"] is before
    assert mission.graph.alive()["trajectory_optimiser"]
    mission.node.destroy_publisher(pub)
