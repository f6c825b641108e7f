"""ENU <-> NED conversions and the bridge's per-vehicle rules (SPEC section 10), without sockets."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mission_manager.core.vehicle import ned
from mission_manager.core.vehicle import offboard as vh
from mission_manager.errors import InvalidParameter

finite = st.floats(-1e4, 1e4, allow_nan=False)


@pytest.mark.parametrize(
    ("yaw_enu", "yaw_ned"),
    [
        (0.0, math.pi / 2),  # facing east: heading 90 deg
        (math.pi / 2, 0.0),  # facing north: heading 0
        (math.pi, -math.pi / 2),  # facing west: heading 270 deg = -90 deg
        (-math.pi / 2, math.pi),  # facing south: heading 180 deg
        (math.pi / 4, math.pi / 4),  # north-east is the fixed point
    ],
)
def test_yaw_hand_cases(yaw_enu, yaw_ned):
    assert ned.yaw_enu_to_ned(yaw_enu) == pytest.approx(yaw_ned)
    assert ned.yaw_ned_to_enu(yaw_ned) == pytest.approx(ned.wrap(yaw_enu))


def test_axes_hand_case():
    # 10 m east, 20 m north, 30 m up is 20 m north, 10 m east, 30 m up (z down -30)
    assert ned.enu_to_ned(np.array([10.0, 20.0, 30.0])).tolist() == [20.0, 10.0, -30.0]


@given(st.tuples(finite, finite, finite), st.tuples(finite, finite, finite), st.floats(-10, 10))
def test_target_and_pose_are_inverse_up_to_the_offset(p, offset, yaw):
    p, offset = np.array(p), np.array(offset)
    t = ned.position_target(p, yaw, offset, None)
    back = ned.pose_in_map(np.array(t.position), offset)
    assert np.allclose(back, p, atol=1e-9)
    assert ned.yaw_ned_to_enu(t.yaw) == pytest.approx(ned.wrap(yaw), abs=1e-9)
    assert -math.pi < t.yaw <= math.pi


def test_type_masks_ignore_exactly_what_is_not_sent():
    with_v = ned.position_target(np.zeros(3), 0.0, np.zeros(3), np.array([1.0, 2.0, 3.0]))
    without = ned.position_target(np.zeros(3), 0.0, np.zeros(3), None)
    # bits 0-2 position, 3-5 velocity, 6-8 acceleration, 10 yaw, 11 yaw rate; set = ignored
    assert with_v.type_mask == 0b1001_1100_0000 == 2496
    assert without.type_mask == 0b1001_1111_1000 == 2552
    assert with_v.velocity == (2.0, 1.0, -3.0)
    assert without.velocity == (0.0, 0.0, 0.0)


def state(auto=False):
    return vh.VehicleState(heartbeat_timeout=2.0, setpoint_timeout=0.5, auto_offboard=auto)


PX4_POSCTL = 3 << 16
PX4_OFFBOARD = vh.PX4_CUSTOM_MAIN_MODE_OFFBOARD << 16
ARMED = vh.MAV_MODE_FLAG_SAFETY_ARMED


def test_link_never_alive_lost():
    s = state()
    assert s.link(0.0) is vh.Link.NEVER
    s.on_heartbeat(1.0, vh.MAV_AUTOPILOT_PX4, 0, PX4_POSCTL)
    assert s.link(2.9) is vh.Link.ALIVE
    assert s.link(3.1) is vh.Link.LOST
    assert s.describe(3.1)[0] == "ERROR"


def test_stale_setpoint_is_reported_and_setpoint_velocity_from_stamps():
    s = state()
    s.on_heartbeat(0.0, vh.MAV_AUTOPILOT_PX4, 0, 0)
    assert s.describe(0.0) == ("OK", "alive; no setpoint yet (nothing streamed)")
    s.on_setpoint(0.0, np.array([0.0, 0.0, 10.0]), 0.0, stamp=100.0)
    s.on_setpoint(0.05, np.array([0.5, 0.0, 10.0]), 0.0, stamp=100.05)
    assert np.allclose(s.setpoint_velocity(), [10.0, 0.0, 0.0])
    assert s.fresh(0.5)
    assert not s.fresh(0.6)
    assert s.describe(0.6)[0] == "WARN"


def test_never_commands_without_auto_offboard():
    s = state(auto=False)
    s.on_heartbeat(0.0, vh.MAV_AUTOPILOT_PX4, 0, PX4_POSCTL)
    for k in range(100):
        s.on_setpoint(k * 0.05, np.zeros(3), 0.0, k * 0.05)
        assert s.next_command(k * 0.05) is None


@pytest.mark.parametrize(("autopilot", "mode"), [(vh.MAV_AUTOPILOT_PX4, 6.0), (vh.MAV_AUTOPILOT_ARDUPILOTMEGA, 4.0)])
def test_auto_offboard_engages_once_then_leaves_the_operator_alone(autopilot, mode):
    s = state(auto=True)
    manual = PX4_POSCTL if autopilot == vh.MAV_AUTOPILOT_PX4 else 5  # ArduCopter LOITER
    offboard = PX4_OFFBOARD if autopilot == vh.MAV_AUTOPILOT_PX4 else vh.COPTER_MODE_GUIDED
    s.on_heartbeat(0.0, autopilot, 0, manual)
    t, sent = 0.0, []
    for _ in range(30):  # 1.5 s of setpoints at 20 Hz
        s.on_setpoint(t, np.zeros(3), 0.0, t)
        s.on_heartbeat(t, autopilot, 0, manual)
        if (c := s.next_command(t)) is not None:
            sent.append((t, c))
        t += 0.05
    assert len(sent) == 1 and sent[0][0] >= vh.ENGAGE_AFTER  # a stream first, then one request a second
    assert sent[0][1] == vh.Command(vh.MAV_CMD_DO_SET_MODE, (1.0, mode, 0.0, 0.0, 0.0, 0.0, 0.0))
    s.on_heartbeat(t, autopilot, 0, offboard)  # the vehicle switched
    for _ in range(round(vh.COMMAND_RETRY / 0.05)):  # the stream goes on
        t += 0.05
        s.on_setpoint(t, np.zeros(3), 0.0, t)
    assert s.next_command(t) == vh.Command(vh.MAV_CMD_COMPONENT_ARM_DISARM, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    s.on_heartbeat(t, autopilot, ARMED, offboard)
    assert s.engaged
    s.on_heartbeat(t + 5.0, autopilot, ARMED, manual)  # the operator takes over
    for k in range(100):
        s.on_setpoint(t + 5.0 + k * 0.05, np.zeros(3), 0.0, 0.0)
        assert s.next_command(t + 5.0 + k * 0.05) is None
    assert s.taken_over and s.describe(t + 5.0)[0] == "WARN"


def test_no_command_to_an_unknown_autopilot_or_a_lost_link():
    s = state(auto=True)
    s.on_heartbeat(0.0, 0, 0, 0)  # MAV_AUTOPILOT_GENERIC: no known offboard mode
    for k in range(40):
        s.on_setpoint(k * 0.05, np.zeros(3), 0.0, 0.0)
    assert s.next_command(2.0) is None
    s2 = state(auto=True)
    s2.on_heartbeat(0.0, vh.MAV_AUTOPILOT_PX4, 0, 0)
    for k in range(80):
        s2.on_setpoint(k * 0.05, np.zeros(3), 0.0, 0.0)
    assert s2.link(4.0) is vh.Link.LOST and s2.next_command(4.0) is None


def test_vehicle_table_rules():
    rows = vh.vehicle_table(["udpout:a:1", "udpout:a:2"], [], [1, 2, 3, 4, 5, 6])
    assert [r[1] for r in rows] == [1, 2]
    assert rows[1][2].tolist() == [4.0, 5.0, 6.0]
    assert vh.vehicle_table(["u"], [], [])[0][2].tolist() == [0.0, 0.0, 0.0]
    for urls, ids, offsets, words in [
        ([], [], [], "is empty"),
        (["u1", "u2"], [1], [], "1 ids for 2"),
        (["u1", "u1"], [], [], "more than once"),
        (["u1"], [], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "6 numbers for 1 UAVs"),
    ]:
        with pytest.raises(InvalidParameter, match=words):
            vh.vehicle_table(urls, ids, offsets)
