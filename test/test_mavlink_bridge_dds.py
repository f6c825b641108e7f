"""mavlink_bridge as a separate process over DDS and loopback UDP (SPEC section 10).

The test plays the vehicles with pymavlink's own parser on `udpin` sockets: it publishes
setpoints and formation offsets over DDS and decodes what the bridge sends; it sends HEARTBEAT,
ATTITUDE and LOCAL_POSITION_NED back and reads uav_<i>/pose and /diagnostics."""

from __future__ import annotations

import math
import os
import socket
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, PoseStamped, Vector3

from formation_msgs.msg import FormationOffsets
from mission_manager.core.vehicle import offboard as vh
from mission_manager.ros.qos import POSES, STREAM, TRIGGERS
from mission_manager.ros.stamps import header, quaternion_yaw, yaw_quaternion

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from dds import spin_once, spin_until

pytestmark = pytest.mark.dds
PX4_POSCTL = 3 << 16
PX4_OFFBOARD = 6 << 16


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FakeVehicle:
    """One autopilot's MAVLink endpoint: listens where the bridge sends, answers as ``sysid``."""

    def __init__(self, sysid: int, autopilot: int = vh.MAV_AUTOPILOT_PX4) -> None:
        self.port = free_port()
        self.sysid, self.autopilot = sysid, autopilot
        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{self.port}", source_system=sysid, source_component=1, dialect="common"
        )
        self.received: list = []
        self.base_mode, self.custom_mode = 0, PX4_POSCTL

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def pump(self) -> None:
        while (m := self.conn.recv_match(blocking=False)) is not None:
            if m.get_type() != "BAD_DATA":
                self.received.append(m)

    def of_type(self, kind: str) -> list:
        return [m for m in self.received if m.get_type() == kind]

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(2, self.autopilot, self.base_mode, self.custom_mode, 4)  # quadrotor, active


@pytest.fixture
def bridge(probe, graph):
    """Start mavlink_bridge for fake vehicles; returns (vehicles, spin)."""

    def start(vehicles: list[FakeVehicle], **params):
        args = [f"mavlink.urls:=[{', '.join(repr(v.url) for v in vehicles)}]"]
        args.append(f"mavlink.system_ids:=[{', '.join(str(v.sysid) for v in vehicles)}]")
        args += [f"{k}:={v}" for k, v in params.items()]
        graph.start("mavlink_bridge", None, args)

        def spin(seconds: float = 0.05) -> None:
            deadline = time.monotonic() + seconds
            while True:
                spin_once(probe, 0.01)
                for v in vehicles:
                    v.pump()
                if time.monotonic() >= deadline:
                    return

        return spin

    return start


def wait(spin, predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out after {timeout:.0f} s waiting for {what}"
        spin(0.02)


def setpoint(x: float, y: float, z: float, yaw: float, stamp: float) -> PoseStamped:
    msg = PoseStamped(header=header(stamp))
    msg.pose.position = Point(x=x, y=y, z=z)
    msg.pose.orientation = yaw_quaternion(yaw)
    return msg


def test_setpoints_reach_each_vehicle_converted_to_its_local_ned(probe, bridge):
    v1, v2 = FakeVehicle(3), FakeVehicle(7)
    spin = bridge([v1, v2], **{"mavlink.origin_offsets": "[0.0, 0.0, 0.0, 100.0, -50.0, 2.0]", "mavlink.rate": 20.0})
    pubs = [probe.create_publisher(PoseStamped, f"uav_{i}/setpoint", STREAM) for i in (1, 2)]
    offsets = probe.create_publisher(FormationOffsets, "formation/offsets", STREAM)
    sp = [(120.0, 340.0, 80.0, math.radians(30.0)), (150.0, 300.0, 90.0, math.radians(-170.0))]
    leader_v = Vector3(x=3.0, y=-4.0, z=0.5)

    def publish():
        for pub, (x, y, z, yaw) in zip(pubs, sp, strict=True):
            pub.publish(setpoint(x, y, z, yaw, time.time()))
        offsets.publish(FormationOffsets(leader_velocity=leader_v))

    probe.create_timer(0.05, publish)
    wait(spin, lambda: all(len(v.of_type("SET_POSITION_TARGET_LOCAL_NED")) > 5 for v in (v1, v2)), 30, "targets")
    for v, (x, y, z, yaw), off in ((v1, sp[0], (0.0, 0.0, 0.0)), (v2, sp[1], (100.0, -50.0, 2.0))):
        m = v.of_type("SET_POSITION_TARGET_LOCAL_NED")[-1]
        assert m.get_srcSystem() == 245 and m.get_srcComponent() == 191
        assert m.get_msgbuf()[0] == 0xFD  # MAVLink 2 framing
        assert (m.target_system, m.target_component, m.coordinate_frame) == (
            v.sysid,
            1,
            mavutil.mavlink.MAV_FRAME_LOCAL_NED,
        )
        assert m.type_mask == 2496  # position, velocity, yaw; acceleration and yaw rate ignored
        assert (m.x, m.y, m.z) == pytest.approx((y - off[1], x - off[0], -(z - off[2])), abs=1e-4)
        assert (m.vx, m.vy, m.vz) == pytest.approx((-4.0, 3.0, -0.5), abs=1e-5)
        expected = math.remainder(math.pi / 2 - yaw, 2 * math.pi)
        assert math.remainder(m.yaw - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-5)
        beats = v.of_type("HEARTBEAT")
        assert beats and beats[-1].type == mavutil.mavlink.MAV_TYPE_GCS
        assert not v.of_type("COMMAND_LONG")  # auto_offboard false: never arms or switches modes


def test_a_stopped_setpoint_stream_holds_the_last_position(probe, bridge):
    v = FakeVehicle(1)
    spin = bridge([v], **{"mavlink.setpoint_timeout": 0.3})
    pub = probe.create_publisher(PoseStamped, "uav_1/setpoint", STREAM)
    offsets = probe.create_publisher(FormationOffsets, "formation/offsets", STREAM)
    sent = []

    def publish():
        sent.append(10.0 + 0.5 * len(sent))
        pub.publish(setpoint(sent[-1], 20.0, 30.0, 0.0, time.time()))
        offsets.publish(FormationOffsets(leader_velocity=Vector3(x=10.0)))

    timer = probe.create_timer(0.05, publish)

    def targets():
        return v.of_type("SET_POSITION_TARGET_LOCAL_NED")

    wait(spin, lambda: sum(m.type_mask == 2496 for m in targets()) >= 5, 30, "a stream with feed-forward")
    probe.destroy_timer(timer)  # the stream's source stops: a real fault as the bridge sees it
    streaming = len(targets())
    spin(1.0)
    after = targets()[streaming + 8 :]  # past mavlink.setpoint_timeout (0.3 s at 20 Hz)
    assert len(after) >= 5, "the bridge kept sending"
    for m in after:
        assert m.type_mask == 2552  # position and yaw only: no stale velocity
        assert (m.x, m.y, m.z) == pytest.approx((20.0, sent[-1], -30.0))  # the last setpoint, no jump


def test_telemetry_becomes_poses_and_a_silent_vehicle_is_reported(probe, bridge):
    v1, v2 = FakeVehicle(1), FakeVehicle(2, vh.MAV_AUTOPILOT_ARDUPILOTMEGA)
    spin = bridge(
        [v1, v2], **{"mavlink.origin_offsets": "[5.0, 6.0, 0.0, 0.0, 0.0, 0.0]", "mavlink.heartbeat_timeout": 1.0}
    )
    poses: list[PoseStamped] = []
    probe.create_subscription(PoseStamped, "uav_1/pose", poses.append, POSES)
    diags: list[DiagnosticArray] = []
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    # udpin learns the bridge's address from its first packet (the bridge's heartbeat)
    wait(spin, lambda: v1.of_type("HEARTBEAT") and v2.of_type("HEARTBEAT"), 30, "the bridge's heartbeats")
    speaking = {"v1": True}

    def telemetry():
        if speaking["v1"]:
            v1.heartbeat()
            v1.conn.mav.attitude_send(0, 0.0, 0.0, math.radians(10.0), 0.0, 0.0, 0.0)  # heading 10 deg
            v1.conn.mav.local_position_ned_send(0, 40.0, -12.0, -25.0, 1.0, 2.0, 0.0)
        v2.heartbeat()

    probe.create_timer(0.1, telemetry)
    wait(spin, lambda: len(poses) > 3 and math.isfinite(quaternion_yaw(poses[-1].pose.orientation)), 30, "poses")
    p = poses[-1].pose
    assert (p.position.x, p.position.y, p.position.z) == pytest.approx((-12.0 + 5.0, 40.0 + 6.0, 25.0))
    assert quaternion_yaw(p.orientation) == pytest.approx(math.radians(80.0), abs=1e-5)
    assert poses[-1].header.frame_id == "map"

    def status(uav: int):
        if not diags:
            return None
        return next(s for s in diags[-1].status if s.name.endswith(f"uav_{uav}"))

    both_ok = lambda: status(1) is not None and status(1).level == status(2).level == DiagnosticStatus.OK  # noqa: E731
    wait(spin, both_ok, 30, "both vehicles OK")
    speaking["v1"] = False  # vehicle 1 goes silent
    wait(spin, lambda: status(1).level == DiagnosticStatus.ERROR, 10, "vehicle 1 reported lost")
    values = {kv.key: kv.value for kv in status(1).values}
    assert values["link"] == "lost"
    assert status(2).level == DiagnosticStatus.OK and {kv.key: kv.value for kv in status(2).values}["autopilot"] == "3"


def test_auto_offboard_switches_mode_then_arms_then_stops_asking(probe, bridge):
    v = FakeVehicle(1)
    spin = bridge([v], **{"mavlink.auto_offboard": "true"})
    pub = probe.create_publisher(PoseStamped, "uav_1/setpoint", STREAM)
    probe.create_timer(0.05, lambda: pub.publish(setpoint(0.0, 0.0, 10.0, 0.0, time.time())))
    probe.create_timer(0.2, v.heartbeat)

    def commands(cmd: int) -> list:
        return [m for m in v.of_type("COMMAND_LONG") if m.command == cmd]

    wait(spin, lambda: commands(vh.MAV_CMD_DO_SET_MODE), 30, "the OFFBOARD request")
    m = commands(vh.MAV_CMD_DO_SET_MODE)[0]
    assert (m.target_system, m.param1, m.param2) == (1, 1.0, 6.0)
    first_target = v.of_type("SET_POSITION_TARGET_LOCAL_NED")[0]
    assert v.received.index(first_target) < v.received.index(m)  # a stream before the switch
    assert not commands(vh.MAV_CMD_COMPONENT_ARM_DISARM)  # not armed before it is offboard
    v.custom_mode = PX4_OFFBOARD
    wait(spin, lambda: commands(vh.MAV_CMD_COMPONENT_ARM_DISARM), 10, "the arm request")
    assert commands(vh.MAV_CMD_COMPONENT_ARM_DISARM)[0].param1 == 1.0
    v.base_mode = vh.MAV_MODE_FLAG_SAFETY_ARMED
    spin(1.0)
    v.custom_mode = PX4_POSCTL  # the pilot takes over
    before = len(v.of_type("COMMAND_LONG"))
    spin(3.0)
    assert len(v.of_type("COMMAND_LONG")) == before, "the bridge must not take the vehicle back"


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ["mavlink.urls:=['udpout:127.0.0.1:1', 'udpout:127.0.0.1:2']", "mavlink.system_ids:=[1]"],
            "mavlink.system_ids has 1 ids for 2",
        ),
        (["mavlink.urls:=['udpout:127.0.0.1']"], "is not a pymavlink connection URL"),
        (["mavlink.urls:=['udpout:127.0.0.1:1']", "mavlink.rate:=5.0"], "mavlink.rate = 5.0: must be in [10, 100]"),
    ],
)
def test_bad_bridge_parameters_end_with_one_line_and_status_2(graph, args, line):
    proc = graph.start("mavlink_bridge", None, args)
    assert proc.wait(timeout=30) == 2
    log = graph.log("mavlink_bridge")
    assert line in log and "Traceback" not in log


def test_a_vehicle_not_up_yet_is_waited_for_over_tcp(probe, graph):
    """ArduPilot SITL serves MAVLink on TCP: the bridge may start first. It keeps running,
    reports the vehicle, and connects once the vehicle listens."""
    port = free_port()
    diags: list[DiagnosticArray] = []
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    proc = graph.start("mavlink_bridge", None, [f"mavlink.urls:=['tcp:127.0.0.1:{port}']"])
    spin_until(probe, lambda: len(diags) >= 3, 30, "diagnostics")
    assert proc.poll() is None
    status = diags[-1].status[0]
    assert status.level == DiagnosticStatus.STALE and "cannot open" in status.message
    vehicle = mavutil.mavlink_connection(
        f"tcpin:127.0.0.1:{port}", source_system=1, source_component=1, dialect="common"
    )
    pub = probe.create_publisher(PoseStamped, "uav_1/setpoint", STREAM)
    probe.create_timer(0.05, lambda: pub.publish(setpoint(1.0, 2.0, 3.0, 0.0, time.time())))
    got: list = []

    def pump() -> bool:
        vehicle.mav.heartbeat_send(2, vh.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 4)
        while (m := vehicle.recv_match(blocking=False)) is not None:
            got.append(m)
        return any(m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" for m in got) and (
            diags[-1].status[0].level == DiagnosticStatus.OK
        )

    spin_until(probe, pump, 30, "the bridge to connect, stream and hear the vehicle")
    m = next(m for m in got if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED")
    assert (m.x, m.y, m.z) == pytest.approx((2.0, 1.0, -3.0))
    vehicle.close()


def test_battery_reports_become_battery_states_sys_status_only_until_battery_status_comes(probe, bridge):
    from sensor_msgs.msg import BatteryState

    from mission_manager.ros.qos import STREAM

    v1 = FakeVehicle(1)
    spin = bridge([v1])
    got: list[BatteryState] = []
    probe.create_subscription(BatteryState, "uav_1/battery", got.append, STREAM)
    wait(spin, lambda: v1.of_type("HEARTBEAT"), 30, "the bridge's heartbeat")
    sent = {"battery_status": False}

    def telemetry():
        v1.heartbeat()
        # SYS_STATUS: 22.2 V, 10.5 A, 80 % (sensors fields 0; load, drop rates and errors unused)
        v1.conn.mav.sys_status_send(0, 0, 0, 0, 22200, 1050, 80, 0, 0, 0, 0, 0, 0)
        if sent["battery_status"]:
            cells = [3700] * 6 + [65535] * 4
            v1.conn.mav.battery_status_send(0, 0, 0, 2100, cells, 1500, -1, -1, 55)

    probe.create_timer(0.1, telemetry)
    wait(spin, lambda: len(got) > 2, 30, "battery states from SYS_STATUS")
    b = got[-1]
    assert (b.voltage, b.current, b.percentage) == pytest.approx((22.2, -10.5, 0.8)) and b.present
    assert math.isnan(b.temperature) and not b.cell_voltage  # SYS_STATUS has neither
    sent["battery_status"] = True
    wait(spin, lambda: got[-1].percentage == pytest.approx(0.55), 30, "battery states from BATTERY_STATUS")
    n = len(got)
    spin(1.0)  # SYS_STATUS keeps coming: ignored now
    later = got[n:]
    assert later and all(m.percentage == pytest.approx(0.55) for m in later)
    b = later[-1]
    assert (
        b.voltage == pytest.approx(22.2) and b.current == pytest.approx(-15.0) and b.temperature == pytest.approx(21.0)
    )
    assert list(b.cell_voltage) == pytest.approx([3.7] * 6)


def test_camera_triggers_become_single_image_captures_with_their_sequence_numbers(probe, bridge):
    """Photo mode (SPEC section 13): every uav_<i>/camera_trigger reaches vehicle i as one
    MAV_CMD_IMAGE_START_CAPTURE (2000) decoded by pymavlink: one image (param3 1), no interval,
    the frame's sequence + 1 (MAVLink counts captures from 1), to that vehicle only."""
    from formation_msgs.msg import CameraTrigger

    v1, v2 = FakeVehicle(1), FakeVehicle(2)
    spin = bridge([v1, v2])
    pub = probe.create_publisher(CameraTrigger, "uav_2/camera_trigger", TRIGGERS)

    def captures(v) -> list:
        return [m for m in v.of_type("COMMAND_LONG") if m.command == 2000]

    wait(spin, lambda: pub.get_subscription_count() > 0, 20, "the bridge's trigger subscription")
    for seq in (0, 1, 2, 7):
        pub.publish(CameraTrigger(plan_id="p", sequence=seq, mission_time=2.0 * seq))
    wait(spin, lambda: len(captures(v2)) >= 4, 20, "four image captures")
    got = captures(v2)
    assert [(m.target_system, m.param2, m.param3, m.param4) for m in got] == [
        (2, 0.0, 1.0, float(s + 1)) for s in (0, 1, 2, 7)
    ]
    assert not captures(v1)
