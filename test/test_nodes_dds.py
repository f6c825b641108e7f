"""The four nodes as separate processes over real DDS, started like `ros2 run`, each test on a
graph of its own (wall clock): plans, offsets, inspections with codes, parameters."""

import json
import math
import subprocess

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.srv import ListParameters
from rclpy.parameter import Parameter
from std_msgs.msg import String

from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection
from mission_manager.core.formation.progress import ahead_of
from mission_manager.parameters import specs_for
from mission_manager.ros.conversions import msg_to_plan
from mission_manager.ros.qos import LATCHED
from mission_manager.ros.stamps import from_time

from dds import LEAD_WALL, NODES, TEST_DIR, call, executable, set_param, spin_for, spin_until, start_on_sim_time

pytestmark = pytest.mark.dds
CONFIG = TEST_DIR / "config" / "small.yaml"
Code = RequestInspection.Response


def ahead(m, distance: float, across: float) -> Point:
    o = m.offsets[-1]
    x, y = ahead_of(o.leader_position.x, o.leader_position.y, o.formation_yaw, m.state.lane, distance, across)
    return Point(x=x, y=y)


def tiles(off: FormationOffsets) -> bool:
    across = np.array([math.sin(off.formation_yaw), -math.cos(off.formation_yaw)])
    x = np.array([[p.x, p.y] for p in off.positions]) @ across
    half = np.asarray(off.coverage_lengths) / 2
    iv = np.stack([x - half, x + half], axis=1)
    return bool(np.allclose(iv[1:, 0], iv[:-1, 1], atol=1e-6))


def test_plan_equals_mission_plan_for_the_same_yaml(start_mission, tmp_path):
    """The graph's plan and its sorties (the small mission on an 80 Wh battery: two, with a
    30 % side overlap) are mission-plan's for the same YAML, computed in another process; the
    stream's footprints and altitudes are the plan's (the overlap travels with the plan's
    geometry: no node reads it from a parameter of its own)."""
    tree = yaml.safe_load(CONFIG.read_text())
    tree["/**"]["ros__parameters"]["energy"] = {"battery_wh": 80.0}
    tree["/**"]["ros__parameters"].setdefault("quality", {})["side_overlap"] = 0.3
    config = tmp_path / "small_on_a_battery.yaml"
    config.write_text(yaml.safe_dump(tree))
    m = start_mission(config=config)
    out = tmp_path / "plan.json"
    subprocess.run([str(executable("mission-plan")), str(config), "--json", str(out)], check=True, capture_output=True)
    plan = json.loads(out.read_text())
    # The same plan, computed in another process: the same content hash.
    assert m.trajectory.plan_id == plan["plan_id"] == m.state.plan_id
    got = {}
    m.node.create_subscription(Path, "mission/waypoints", lambda msg: got.__setitem__("wp", msg), LATCHED)
    m.node.create_subscription(Path, "mission/leader_path", lambda msg: got.__setitem__("path", msg), LATCHED)
    m.node.create_subscription(String, "mission/sorties", lambda msg: got.__setitem__("sorties", msg), LATCHED)
    m.spin_until(lambda: len(got) == 3, 20, "waypoints, leader path and sorties")
    sorties = json.loads(got["sorties"].data)
    assert sorties["plan_id"] == plan["plan_id"] and len(sorties["sorties"]) == len(plan["sorties"]) == 2
    for mine, theirs in zip(sorties["sorties"], plan["sorties"], strict=True):
        for agent in theirs["agents"]:
            del agent["samples"]
        assert mine == theirs
    assert sorties["total_time_s"] == plan["total_time_s"]
    assert sorties["usable_energy_j"] == plan["usable_energy_j"] == pytest.approx(80.0 * 3600.0 * 0.8)
    wp = np.array([[p.pose.position.x, p.pose.position.y] for p in got["wp"].poses])
    assert wp == pytest.approx(np.array(plan["waypoints"]), abs=1e-6)
    ref = msg_to_plan(m.trajectory).reference
    assert ref.duration == pytest.approx(plan["duration_s"], rel=1e-12)
    assert plan["side_overlap"] == m.trajectory.geometry.side_overlap == 0.3
    off = m.offsets[-1]
    assert list(off.coverage_lengths) == pytest.approx([a["coverage_length_m"] for a in plan["agents"]], rel=1e-12)
    assert list(off.altitudes) == pytest.approx([a["altitude_m"] for a in plan["agents"]], rel=1e-12)
    assert m.trajectory.trajectory_length == pytest.approx(plan["trajectory_length_m"], rel=1e-12)
    # leader_path pose stamps are mission times on the same reference.
    stamps = np.array([from_time(p.header.stamp) for p in got["path"].poses])
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in got["path"].poses])
    assert xy == pytest.approx(ref.polynomial.evaluate(stamps)[:, :2], abs=1e-9)


def test_offsets_follow_the_leader_reference_at_the_mission_time_and_tile(start_mission):
    m = start_mission()
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 3.0, 20, "the mission under way")  # past the start's ramp
    off = m.fresh_offsets()
    ref = msg_to_plan(m.trajectory).reference
    assert off.mode == FormationOffsets.MODE_SURVEILLANCE and off.plan_id == m.state.plan_id
    leader = np.array([off.leader_position.x, off.leader_position.y])
    assert leader == pytest.approx(ref.polynomial.evaluate(off.mission_time)[:2], abs=1e-9)
    v = np.array([off.leader_velocity.x, off.leader_velocity.y])
    assert v == pytest.approx(ref.polynomial.evaluate(off.mission_time, 1)[:2] * off.time_rate, abs=1e-9)
    geo = m.trajectory.geometry
    assert off.altitudes == pytest.approx([geo.surveillance_altitude] * geo.fleet_size)
    assert sum(off.coverage_lengths) == pytest.approx(geo.coverage_length)
    assert tiles(off)
    yaw = off.formation_yaw
    rot = np.array([[math.sin(yaw), math.cos(yaw)], [-math.cos(yaw), math.sin(yaw)]])
    chain = np.cumsum([[d.x, d.y] for d in off.chain_offsets], axis=0) @ rot.T + leader
    assert chain == pytest.approx(np.array([[p.x, p.y] for p in off.positions]), abs=1e-6)
    # Each uav_<i>/setpoint is the offsets' position of agent i at the same stamp.
    stamp = from_time(off.header.stamp)
    m.spin_until(lambda: all(log and log[-1][0] >= stamp for log in m.setpoint_log.values()), 5, "the setpoints")
    for i, log in m.setpoint_log.items():
        same = [p for t, p in log if abs(t - stamp) < 1e-9]
        assert same and same[0] == pytest.approx(
            [off.positions[i - 1].x, off.positions[i - 1].y, off.positions[i - 1].z]
        )


def test_late_joiner_receives_the_plans_and_the_state(start_mission, rclpy_context):
    """The latched plans and state reach a node that joins late; and a pose publisher with a QoS
    the supervisor cannot take (best effort, where it asks for reliable) is reported in its log:
    the first of the pose family keeps rclpy's QoS-event handlers (``ros.node.QuietNode``)."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    m = start_mission()
    mismatched = m.node.create_publisher(
        PoseStamped, "uav_1/pose", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    late = Node("late_joiner")
    got = {}
    late.create_subscription(Path, "mission/waypoints", lambda msg: got.__setitem__("waypoints", msg), LATCHED)
    late.create_subscription(
        PolynomialTrajectory, "mission/leader_trajectory", lambda msg: got.__setitem__("trajectory", msg), LATCHED
    )
    late.create_subscription(MissionState, "mission/state", lambda msg: got.__setitem__("state", msg), LATCHED)
    spin_until(late, lambda: len(got) == 3, 20, "latched plans for a late joiner")
    assert got["trajectory"] == m.trajectory  # byte-identical content
    assert got["state"].plan_id == m.trajectory.plan_id
    late.destroy_node()
    m.spin_until(
        lambda: "uav_1/pose', offering incompatible QoS" in m.graph.log("mode_supervisor"), 20, "the QoS warning"
    )
    m.node.destroy_publisher(mismatched)


def test_inspection_descends_spreads_tiles_and_returns(probe, start_mission):
    m = start_on_sim_time(probe, start_mission, 8.0, lockstep=True)  # a minute of mission in seconds
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 3.0, 20, "the mission under way")
    geo = m.trajectory.geometry
    L, n = geo.coverage_length, geo.fleet_size
    length = 60.0
    lead = m.trajectory.speed_limit * LEAD_WALL * 8.0  # flown while the request is announced (clock_lead)
    answer = m.ask(center=ahead(m, 260.0 + lead, L / 2 - length / 2 + 10.0), length=length, count=3)
    assert answer.accepted and answer.code == Code.CODE_ACCEPTED, answer.message
    assert list(answer.assigned_ids) == [3, 4, 5]
    assert answer.transition_start < answer.transition_end <= answer.near_edge_time < answer.far_edge_time
    m.spin_until(lambda: m.offsets[-1].mission_time > answer.transition_start + 1.0, 60, "the transition")
    off = m.fresh_offsets()
    assert off.mode == FormationOffsets.MODE_INSPECTION and tiles(off)
    m.spin_until(lambda: m.offsets[-1].mission_time > answer.near_edge_time, 60, "the near edge")
    off = m.fresh_offsets()
    assert off.coverage_lengths[3] == pytest.approx(length / 3) and tiles(off)
    assert np.all(np.asarray(off.coverage_lengths[:2]) > L / n)  # the unassigned spread
    m.spin_until(lambda: m.state.mode == MissionState.MODE_SURVEILLANCE, 60, "the return to surveillance")
    m.spin_until(lambda: np.allclose(m.offsets[-1].coverage_lengths, L / n), 90, "surveillance spacing again")
    assert all(tiles(o) for o in m.offsets[::5])
    assert not m.recorder.violations, m.recorder.violations[:3]


def test_bad_requests_refused_with_their_codes_and_the_service_keeps_serving(start_mission):
    m = start_mission()
    # READY: an area ahead on the first lane is accepted, scheduled in mission time.
    answer = m.ask(center=Point(x=500.0, y=60.0), length=40.0, count=2)
    assert answer.accepted and answer.transition_start > 0.0, answer.message
    assert m.trigger(m.cancel_client).success
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 3.0, 20, "the mission under way")
    ok_center = ahead(m, 400.0, 0.0)
    bad = [
        ({"count": 5}, Code.CODE_ALL_ASSIGNED),
        ({"agent_ids": [42]}, Code.CODE_UNKNOWN_IDS),
        ({"agent_ids": [2, 4]}, Code.CODE_NOT_CONTIGUOUS),
        ({"length": 0.0, "count": 2}, Code.CODE_INVALID_VALUE),
        ({"length": math.nan, "count": 2}, Code.CODE_INVALID_VALUE),
        ({"length": 250.0, "count": 2}, Code.CODE_TOO_LONG),
        ({"center": Point(x=-5000.0, y=0.0), "count": 2}, Code.CODE_OUTSIDE_AREA),
        ({"center": "too close", "count": 2}, Code.CODE_TOO_CLOSE),
    ]
    for fields, code in bad:
        if fields.get("center") == "too close":
            fields = {**fields, "center": ahead(m, 70.0, 0.0)}  # the transition needs more than 5 s
        answer = m.ask(**{"center": ok_center, "length": 40.0, **fields})
        assert not answer.accepted and answer.code == code, (fields, answer.code, answer.message)
    m.spin_until(lambda: m.state.last_rejection_code == Code.CODE_TOO_CLOSE, 10, "the rejection in mission/state")
    assert m.graph.dead() == []
    first = m.ask(center=ok_center, length=40.0, count=2)
    assert first.accepted, first.message
    second = m.ask(center=ahead(m, 450.0, 0.0), length=40.0, count=2)
    assert not second.accepted and second.code == Code.CODE_BUSY
    cancelled = m.trigger(m.cancel_client)
    assert cancelled.success and "cancelled" in cancelled.message
    m.spin_until(lambda: m.state.mode == MissionState.MODE_SURVEILLANCE, 10, "surveillance after cancel")


def test_bad_parameters_refused_and_the_plan_kept_a_good_one_replans(start_mission):
    m = start_mission()
    old = m.trajectory.plan_id
    bowtie = Parameter("area.polygon", Parameter.Type.DOUBLE_ARRAY, [0.0, 0.0, 500.0, 500.0, 500.0, 0.0, 0.0, 500.0])
    r = set_param(m, "coverage_planner", bowtie)
    assert not r.successful and "self-intersecting" in r.reason and "INVALID_POLYGON" in r.reason
    r = set_param(m, "coverage_planner", Parameter("quality.coverage_length", Parameter.Type.DOUBLE, -5.0))
    assert not r.successful and "quality.coverage_length" in r.reason
    r = set_param(m, "coverage_planner", Parameter("limits.max_altitude", Parameter.Type.DOUBLE, 40.0))
    assert not r.successful and "ABOVE_MAX_ALTITUDE" in r.reason
    r = set_param(m, "trajectory_optimiser", Parameter("trajectory.degree", Parameter.Type.INTEGER, 6))
    assert not r.successful and "odd" in r.reason
    m.spin_for(1.0)
    assert m.trajectory.plan_id == old
    r = set_param(m, "coverage_planner", Parameter("grid.waypoint_spacing", Parameter.Type.DOUBLE, 10.0))
    assert r.successful, r.reason
    m.spin_until(lambda: m.trajectory.plan_id != old and m.state.plan_id == m.trajectory.plan_id, 30, "the new plan")
    assert m.state.phase == MissionState.PHASE_READY


def test_bad_waypoints_keep_the_previous_trajectory(start_mission):
    m = start_mission()
    before = m.trajectory
    bad = Path()
    bad.header.frame_id = "map"
    for x in (0.0, 100.0, 100.0):  # two consecutive waypoints coincide
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.z = x, 50.0
        pose.pose.orientation.w = 1.0
        bad.poses.append(pose)
    pub = m.node.create_publisher(Path, "mission/waypoints", LATCHED)
    m.spin_until(lambda: pub.get_subscription_count() > 0, 10, "the optimiser's subscription")
    pub.publish(bad)
    m.spin_until(lambda: "waiting for the mission/geometry" in m.graph.log("trajectory_optimiser"), 10, "the wait")
    m.spin_for(1.0)
    assert m.trajectory is before and m.graph.alive()["trajectory_optimiser"]
    m.node.destroy_publisher(pub)


def test_each_node_declares_only_the_parameters_it_reads(start_mission):
    m = start_mission()
    for name in NODES:
        client = m.node.create_client(ListParameters, f"/{name}/list_parameters")
        result = call(m.node, client, ListParameters.Request())
        declared = set(result.result.names) - {"use_sim_time", "start_type_description_service"}
        declared = {d for d in declared if not d.startswith("qos_overrides")}
        assert declared == {p.name for p in specs_for(name)}, name


@pytest.mark.parametrize(
    ("yaml", "line"),
    [
        ("quality: {coverage_length: -5.0}", "quality.coverage_length = -5.0: must be in [0, 1e+06] m"),
        ("quality: {coverage_lenght: 300.0}", "did you mean 'quality.coverage_length'"),
        ("fleet: {size: 2.5}", "fleet.size = 2.5: must be a whole number"),
    ],
)
def test_a_bad_start_up_value_ends_with_one_line_and_status_2(yaml, line, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 900.0, 0.0, 900.0, 500.0]}\n    " + yaml + "\n"
    )
    done = subprocess.run(
        [str(executable("coverage_planner")), "--ros-args", "--params-file", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert line in done.stderr and "Traceback" not in done.stderr + done.stdout
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_no_polygon_no_plan_and_a_clear_message(probe, graph, tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("/**:\n  ros__parameters:\n    fleet: {size: 5}\n")
    graph.start("coverage_planner", empty)
    spin_until(probe, lambda: "no default surveillance area" in graph.log("coverage_planner"), 30, "the message")
    assert graph.alive()["coverage_planner"]


def test_an_area_too_large_to_plan_is_refused_with_its_code_and_the_node_keeps_running(probe, graph, tmp_path):
    """A 1000 km square (item 9 of the hardening issue: 6 GB, then dead) is refused before
    anything is built, and the node stays up for a better area."""
    huge = tmp_path / "huge.yaml"
    huge.write_text(
        "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 1.0e+6, 0.0, 1.0e+6, 1.0e+6, 0.0, 1.0e+6]}\n"
        "    fleet: {size: 5}\n    quality: {coverage_length: 200.0}\n"
    )
    graph.start("coverage_planner", huge)
    spin_until(probe, lambda: "[PLAN_TOO_LARGE]" in graph.log("coverage_planner"), 30, "the refusal")
    spin_for(probe, 1.0)
    assert graph.alive()["coverage_planner"]
