"""Conversions between core types and messages, both ways, without DDS."""

from dataclasses import replace

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message, serialize_message

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import MissionState
from formation_msgs.srv import RequestInspection
from mission_manager.core.execution.reference import formation_at
from mission_manager.core.execution.snapshot import Phase
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.errors import Refusal, Rejection
from mission_manager.ros import conversions as cv
from mission_manager.ros import mission_state as ms
from mission_manager.ros import stream as st

from factories import mission, run, supervisor


def test_waypoints_round_trip_and_digest_ignores_stamps():
    plan = mission()
    msg = cv.waypoints_to_msg(plan.coverage, 52.1)
    back, altitude = cv.msg_to_waypoints(msg)
    assert altitude == 52.1 and np.allclose(back.waypoints, plan.coverage.waypoints)
    assert np.array_equal(back.lane_of, plan.coverage.lane_of)
    digest = cv.waypoints_digest(msg)
    msg.header.stamp.sec = 99
    assert cv.waypoints_digest(msg) == digest
    msg.poses[3].pose.position.x += 1e-9
    assert cv.waypoints_digest(msg) != digest


def test_geometry_round_trip():
    geo = mission().config.geometry
    back = cv.msg_to_geometry(cv.geometry_to_msg(geo, "abc"))
    assert np.array_equal(back.polygon, geo.polygon)
    assert (back.camera, back.fleet_size, back.swath, back.envelope) == (
        geo.camera,
        geo.fleet_size,
        geo.swath,
        geo.envelope,
    )


def test_flight_plan_round_trip_keeps_the_plan_id_and_the_polynomial():
    plan = mission()
    msg = cv.plan_to_msg(plan.flight, plan.coverage.swath, 11.0, 2.0, 0, plan.trajectory.length)
    back = cv.msg_to_plan(msg)
    assert back.plan_id == plan.flight.plan_id
    assert np.array_equal(back.reference.polynomial.coefficients, plan.flight.reference.polynomial.coefficients)
    assert np.array_equal(back.agent_max_speeds, plan.flight.agent_max_speeds)
    assert back.geometry.swath == plan.flight.geometry.swath
    msg.coefficients_x = msg.coefficients_x[:-1]
    with pytest.raises(cv.MalformedMessage, match="malformed"):
        cv.msg_to_plan(msg)


def test_snapshot_round_trip_gives_the_same_formation():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f = sup.positions(30.0).mean(axis=0)
    p = sup.progress(30.0)
    sup.request(InspectionRequest(ahead_of(f[0], f[1], p.formation_yaw, p.lane, 800.0, 80.0), 60.0, count=3), 30.0)
    for t_cmd, command in ((60.0, sup.pause), (75.0, sup.resume)):
        run(sup, t_cmd - 15.0 if t_cmd > 60 else 30.0, t_cmd)
        command(t_cmd)
        snap = sup.snapshot(t_cmd)
        back = ms.msg_to_snapshot(ms.snapshot_to_msg(snap))
        assert back.phase is snap.phase and back.revision == snap.revision
        for t in (t_cmd, t_cmd + 1.0, t_cmd + 3.3, t_cmd + 40.0):
            a = formation_at(plan.flight, snap, t)
            b = formation_at(plan.flight, back, t)
            assert np.abs(a.offsets.positions - b.offsets.positions).max() < 1e-6  # stamps in ns
            assert b.mission_time == pytest.approx(a.mission_time, abs=1e-8)


def test_join_survives_the_round_trip():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0, start_time=200.0)
    snap = sup.snapshot(15.0)
    back = ms.msg_to_snapshot(ms.snapshot_to_msg(snap))
    assert back.joining and back.phase is Phase.EXECUTING
    assert (
        np.abs(
            formation_at(plan.flight, back, 20.0).offsets.positions
            - formation_at(plan.flight, snap, 20.0).offsets.positions
        ).max()
        < 1e-6
    )


def test_formation_round_trip():
    plan = mission()
    sup = supervisor(plan)
    f = formation_at(plan.flight, sup.snapshot(12.0), 12.0)
    back, stamp, plan_id = st.msg_to_formation(st.formation_to_msg(f, 12.0, "p", 7))
    assert stamp == 12.0 and plan_id == "p"
    assert np.array_equal(back.offsets.positions, f.offsets.positions)
    assert np.array_equal(back.offsets.chain, f.offsets.chain)
    setpoints = [deserialize_message(raw, PoseStamped) for raw in st.setpoints(f.offsets, 12.0)]
    assert [s.pose.position.z for s in setpoints] == list(f.offsets.positions[:, 2])
    assert [s.pose.position.x for s in setpoints] == list(f.offsets.positions[:, 0])
    assert all(s.header.frame_id == "map" and s.header.stamp.sec == 12 for s in setpoints)


def test_request_round_trip():
    req = InspectionRequest((1.5, -2.0), 60.0, (3, 4), 0)
    assert cv.msg_to_request(cv.request_to_msg(req)) == req


def test_codes_agree_with_the_interfaces():
    """One value per rule on both sides (core enums and the .msg/.srv/.action constants)."""
    for rule in Rejection:
        assert getattr(RequestInspection.Response, f"CODE_{rule.name}") == rule.value
    for name in ("NO_PLAN", "UNKNOWN_PLAN", "BUSY", "BAD_START_TIME", "ENDED"):
        assert getattr(ExecuteMission.Result, f"CODE_{name}") == getattr(Refusal, name)
    for phase in Phase:
        assert getattr(MissionState, f"PHASE_{phase.name}") == phase.value


def test_the_fleet_survives_the_round_trips_of_the_message_and_the_state_file(tmp_path):
    """A lost UAV (inactive, holding) with its health: mission/state and mission.state_file
    give the same formation (the lost one where it holds) and the same active set."""
    from mission_manager.core.execution import persistence
    from mission_manager.core.execution.health import FleetHealth

    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    n = plan.config.fleet_size
    health = np.zeros(n, np.uint8)
    health[3] = 2
    reasons = tuple("last pose 3.0 s old" if i == 3 else "" for i in range(n))
    sup.observe(40.0, FleetHealth(health, reasons, True), sup.positions(40.0))
    run(sup, 40.0, 45.0)
    snap = sup.snapshot(45.0)
    assert not snap.fleet.active[3] and snap.transition.lengths_to[3] == 0.0
    msg = ms.snapshot_to_msg(snap)
    assert list(msg.health) == list(health) and msg.health_reasons[3] and msg.closed_loop
    back = ms.msg_to_snapshot(msg)
    path = tmp_path / "state.json"
    persistence.write(path, snap, 1.0)
    restored = persistence.read(path)
    assert list(restored.fleet.active) == list(snap.fleet.active)
    for other in (back, restored):
        for t in (45.0, 47.0, 60.0):
            a = formation_at(plan.flight, snap, t)
            b = formation_at(plan.flight, other, t)
            assert np.abs(a.offsets.positions - b.offsets.positions).max() < 1e-6
            assert list(b.active) == list(a.active)
    f = formation_at(plan.flight, snap, 60.0)
    np.testing.assert_allclose(f.offsets.positions[3], snap.fleet.lost_hold[3])
    assert list(st.formation_to_msg(f, 60.0, plan.flight.plan_id).active) == list(snap.fleet.active)


@pytest.mark.parametrize("when", [12.0, 45.0, 61.5])
@pytest.mark.parametrize("inspecting", [False, True])
def test_the_offsets_written_as_cdr_read_back_as_the_message(when, inspecting):
    """The distance computer publishes formation_cdr's bytes: rclpy must read back exactly the
    message formation_to_msg builds (every field, any layout, a line with a UAV out)."""
    from formation_msgs.msg import FormationOffsets
    from mission_manager.core.formation.inspection import InspectionRequest
    from mission_manager.core.formation.progress import ahead_of

    plan = mission()
    sup = supervisor(plan)
    if inspecting:
        f0 = sup.positions(11.0).mean(axis=0)
        p = sup.progress(11.0)
        sup.request(
            InspectionRequest(ahead_of(f0[0], f0[1], p.formation_yaw, p.lane, 500.0, 60.0), 60.0, count=2), 11.0
        )
    f = formation_at(plan.flight, sup.snapshot(when), when)
    if inspecting:
        f = replace(f, active=np.array([True, False, True, True, True][: len(f.offsets.lengths)]))
    want = st.formation_to_msg(f, when, "0123abc", 2**32 + 5)
    raw = st.formation_cdr(f, when, "0123abc", 2**32 + 5)
    assert deserialize_message(raw, FormationOffsets) == want
    assert len(raw) == len(serialize_message(want))


def test_every_error_type_has_a_code_of_its_own_and_every_code_a_type():
    """One form for the error codes (errors.ErrorCode): each MissionError subclass one code,
    none shared, none unused; and the codes of the interfaces' rejections and refusals agree
    with the enums (test_codes_agree_with_the_interfaces)."""
    import mission_manager.core.execution.machine
    import mission_manager.core.planning.refly  # noqa: F401  (defines GapsFileError)
    from mission_manager.errors import ErrorCode, MissionError

    def subclasses(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from subclasses(sub)

    types = [MissionError, *subclasses(MissionError)]
    assert [t.__name__ for t in types if "code" not in t.__dict__] == []  # none borrows its parent's
    codes = [t.code for t in types]
    assert all(isinstance(c, ErrorCode) for c in codes)
    assert len(codes) == len(set(codes)), sorted(codes)
    assert set(codes) == set(ErrorCode)
    assert f"{ErrorCode.PLAN_TOO_LARGE}" == "PLAN_TOO_LARGE"  # formats as its value in logs


def test_every_camera_and_envelope_field_names_the_plan_and_crosses_the_geometry_message():
    """The plan id and the geometry message take the camera's and the envelope's fields from
    the dataclasses themselves: a field changed changes the id, and every field survives the
    message (before, each was spelled out by hand: one forgotten kept the old id)."""
    from dataclasses import fields

    from mission_manager.core.execution.reference import plan_digest

    f = mission().flight
    geo = f.geometry
    args = (f.formation_frame, f.speed_limit, f.acceleration_limit, f.cruise_speed, f.agent_max_speeds)
    assert plan_digest(f.reference, geo, *args) == f.plan_id
    for part in ("camera", "envelope"):
        obj = getattr(geo, part)
        for field in fields(obj):
            value = getattr(obj, field.name)
            other = replace(geo, **{part: replace(obj, **{field.name: type(value)(value * 0.97 + 1)})})
            assert plan_digest(f.reference, other, *args) != f.plan_id, field.name
            back = cv.msg_to_geometry(cv.geometry_to_msg(other))
            assert getattr(getattr(back, part), field.name) == getattr(getattr(other, part), field.name)


def test_a_cruising_join_survives_the_round_trip_and_a_bad_ramp_is_refused():
    from mission_manager.errors import MalformedMessage

    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0, start_time=400.0)  # a start far down the line: a long transit cruises
    snap = sup.snapshot(15.0)
    assert snap.join is not None and snap.join.ramps is not None and snap.join.ramps.max() > 0.0
    msg = ms.snapshot_to_msg(snap)
    back = ms.msg_to_snapshot(msg)
    assert np.array_equal(back.join.ramps, snap.join.ramps)
    for t in (15.0, 15.0 + 0.5 * snap.join.duration, 12.0 + snap.join.duration):
        a = formation_at(plan.flight, snap, t).offsets.positions
        b = formation_at(plan.flight, back, t).offsets.positions
        assert np.abs(a - b).max() < 1e-6
    for bad in (list(msg.join_ramps)[:-1], [0.7] * len(msg.join_ramps)):  # a size, a share > 1/2
        msg.join_ramps = bad
        with pytest.raises(MalformedMessage):
            ms.msg_to_snapshot(msg)
