"""Closing the loop over real DDS (SPEC section 9): the four nodes as separate processes on
the wall clock, one stand-in vehicle process per UAV reporting uav_<i>/pose; `kill -9` of one
vehicle's process stops its pose stream mid-mission, and the supervisor re-forms the line with
N - 1 within fleet.pose_timeout + 1 s, with no setpoint jump."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from formation_msgs.msg import MissionState

from dds import TEST_DIR, executable

pytestmark = pytest.mark.dds
EXECUTING = MissionState.PHASE_EXECUTING
N, L, POSE_TIMEOUT = 5, 200.0, 2.0


def start_vehicles(m, n=N):
    for i in range(1, n + 1):
        m.graph.start(
            f"pose_echo_{i}", None, (), argv=[str(TEST_DIR / "pose_echo.py"), str(i)], exe=Path(sys.executable)
        )


def test_open_loop_without_poses_then_a_stopped_pose_stream_re_forms_the_line(start_mission):
    m = start_mission(**{"fleet.pose_timeout": POSE_TIMEOUT})
    m.spin_for(1.0)
    assert not m.state.closed_loop and list(m.state.health) == [0] * N  # no pose: open loop, as before
    start_vehicles(m)
    m.spin_until(lambda: m.state.closed_loop, 30, "the first pose")
    closed = time.monotonic()
    # every UAV reporting for longer than the timeout (a vehicle process still starting after it is
    # LOST in READY, and re-admitted by the goal once it reports: wait for that to settle)
    m.spin_until(
        lambda: time.monotonic() - closed > POSE_TIMEOUT + 0.5 and list(m.state.health) == [0] * N,
        30,
        "every UAV reporting",
    )
    _, result = m.execute()
    m.spin_until(lambda: m.state.phase == EXECUTING and m.offsets[-1].mission_time > 4.0, 30, "tau running")
    assert list(m.state.active) == [True] * N
    m.graph.kill("pose_echo_3")
    killed = time.monotonic()
    m.spin_until(lambda: len(m.state.active) == N and not m.state.active[2], POSE_TIMEOUT + 5, "UAV 3 out of the line")
    detected = time.monotonic() - killed
    assert detected <= POSE_TIMEOUT + 1.0, detected
    assert m.state.health[2] == MissionState.HEALTH_LOST and "pose" in m.state.health_reasons[2]
    assert any("UAV 3 lost" in s.reason for s in m.states), [s.reason for s in m.states][-5:]
    assert "re-forming without UAVs [3]" in m.state.reason
    # 4 UAVs cover 200 m within the envelope: the mission goes on
    assert m.state.phase == EXECUTING, [s.reason for s in m.states][-6:]
    # the re-spread runs in mission time; wait for its end and read the layout the nodes publish
    # (its end: the lost UAV's length exactly 0, which the last microns before it are not)
    m.spin_until(
        lambda: (
            abs(m.offsets[-1].coverage_lengths[0] - L / (N - 1)) < 1e-6 and m.offsets[-1].coverage_lengths[2] == 0.0
        ),
        60,
        "the line of 4 at L/4 each, UAV 3 at 0",
    )
    off = m.offsets[-1]
    lengths = np.array(off.coverage_lengths)
    active = np.array(off.active)
    assert list(active) == [True, True, False, True, True]
    np.testing.assert_allclose(lengths[active], L / (N - 1), atol=1e-6)
    assert lengths[2] == 0.0
    # the lost UAV's setpoint held still since it left, and no setpoint of anyone jumped
    held = [p for t, p in m.setpoint_log[3] if t >= m.setpoint_log[3][-1][0] - 5.0]
    assert np.ptp(np.array(held), axis=0).max() == 0.0
    assert not m.recorder.violations, m.recorder.violations[:3]
    assert not result.done() or result.result().result.outcome != 2


def test_a_bad_fault_entry_stops_the_simulator_with_its_reason():
    done = subprocess.run(
        [str(executable("fleet_simulator")), "--ros-args", "-p", "fleet.size:=3", "-p", "demo.faults:=['drop 4 10']"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "UAV 4 outside 1..3" in done.stderr


def test_plan_refly_is_refused_without_gaps_and_while_flying_and_plans_over_the_gaps(start_mission):
    from geometry_msgs.msg import Point32, Polygon
    from std_srvs.srv import Trigger

    from formation_msgs.msg import CoverageGaps
    from mission_manager.ros.qos import LATCHED

    from dds import call

    m = start_mission()
    refly = m.node.create_client(Trigger, "mission/plan_refly")
    answer = call(m.node, refly, Trigger.Request())
    assert not answer.success and "no coverage/gaps received yet" in answer.message

    def ask_until_heard(old: str):
        """mission/plan_refly until the planner has heard the gaps just published (an answer
        that no longer says ``old``; a loaded machine may take more than a second to deliver)."""
        for _ in range(20):
            answer = call(m.node, refly, Trigger.Request())
            if old not in answer.message:
                return answer
            m.spin_for(0.5)
        return answer

    pub = m.node.create_publisher(CoverageGaps, "coverage/gaps", LATCHED)
    pub.publish(CoverageGaps())
    answer = ask_until_heard("no coverage/gaps received yet")
    assert not answer.success and "lists no gap" in answer.message
    gap = Polygon(
        points=[Point32(x=x, y=y) for x, y in ((300.0, 100.0), (700.0, 100.0), (700.0, 140.0), (300.0, 140.0))]
    )
    pub.publish(CoverageGaps(polygons=[gap], areas=[16000.0], total_area=16000.0))
    first = m.trajectory.plan_id
    answer = ask_until_heard("lists no gap")
    assert answer.success and "1 lanes at L = 40.0 m" in answer.message, answer.message
    m.spin_until(
        lambda: m.trajectory.plan_id != first and m.state.plan_id == m.trajectory.plan_id, 30, "the re-fly plan"
    )
    assert m.state.phase == MissionState.PHASE_READY and m.trajectory.geometry.coverage_length == 40.0
    refly_id = m.trajectory.plan_id
    record = m.state_file.parent / "refly.json"
    assert record.exists()
    handle, _ = m.execute()
    # Decided where the phase is owned: the moment the goal is accepted a re-fly is refused.
    answer = call(m.node, refly, Trigger.Request())
    assert not answer.success and "executing" in answer.message, answer.message
    m.spin_until(lambda: m.state.phase == EXECUTING, 20, "executing the re-fly")
    # kill -9 of the planner mid re-fly: restarted, it republishes the re-fly, not the area
    m.graph.kill("coverage_planner")
    m.graph.start("coverage_planner", m.config, m.args)
    m.spin_until(lambda: "restored" in m.graph.log("coverage_planner"), 30, "the re-fly restored")
    m.spin_for(2.0)
    assert m.trajectory.plan_id == refly_id and m.state.plan_id == refly_id and m.state.phase == EXECUTING
    assert "trajectory_optimiser" not in m.graph.dead()
    # the re-fly ends (cancelled: aborted): the record is dropped, a restart plans the area again
    cancel = handle.cancel_goal_async()
    m.spin_until(cancel.done, 10, "the cancel answer")
    m.spin_until(lambda: m.state.phase == MissionState.PHASE_ABORTED, 30, "the re-fly aborted")
    m.spin_until(lambda: not record.exists(), 10, "the re-fly record dropped")


def test_the_simulator_reports_batteries_that_drain_by_the_energy_model(probe, graph):
    """fleet_simulator with energy.battery_wh: UAV 1 hovers at 10 m, UAV 2 stands on the ground,
    UAV 3 never spawns. uav_<i>/battery (sensor_msgs/BatteryState): UAV 1 loses the hover power
    times the simulated time between two reports, UAV 2 nothing, UAV 3 reports nothing."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import BatteryState

    from mission_manager.ros.qos import STREAM
    from mission_manager.ros.stamps import from_time, to_time

    from dds import spin_until

    wh, hover = 2.0, 300.0
    graph.start("fleet_simulator", TEST_DIR / "config" / "small.yaml", ["fleet.size:=3", f"energy.battery_wh:={wh}"])
    got: dict[int, list[tuple[float, float]]] = {1: [], 2: [], 3: []}
    for i in (1, 2, 3):
        probe.create_subscription(
            BatteryState,
            f"uav_{i}/battery",
            lambda m, i=i: got[i].append((from_time(m.header.stamp), m.percentage, m.present)),
            STREAM,
        )
    pubs = {i: probe.create_publisher(PoseStamped, f"uav_{i}/setpoint", STREAM) for i in (1, 2)}

    def send() -> None:
        for i, z in ((1, 10.0), (2, 0.0)):
            msg = PoseStamped()
            msg.header.stamp = to_time(time.time())
            msg.header.frame_id = "map"
            msg.pose.position.x, msg.pose.position.z = 5.0 * i, z
            pubs[i].publish(msg)

    probe.create_timer(0.05, send)
    spin_until(
        probe,
        lambda: len(got[1]) > 5 and got[1][-1][0] - got[1][5][0] > 1.0 and len(got[2]) > 5,
        60,
        "a second of battery reports of UAVs 1 and 2",
    )
    full = wh * 3600.0
    (t0, p0, _), (t1, p1, present) = got[1][5], got[1][-1]
    assert present and t1 - t0 > 1.0
    # at rest on its setpoint: the hover power (percentage is a float32: 6e-8 of the battery each)
    assert (p0 - p1) * full == pytest.approx(hover * (t1 - t0), rel=1e-4)
    assert {p for _, p, _ in got[2]} == {1.0}
    assert not got[3]
