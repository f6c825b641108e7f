"""An inspection in photo mode (SPEC section 13): the mission clock slows through the window so
the lower UAVs' shorter frames still overlap. The supervisor and the setpoint owner's trigger
rule (``FlownFrames``) run together over the whole window; the frames as triggered are checked
against the camera's rules at the formation's own positions and footprints: consecutive frames
of a UAV overlap along track by at least the front overlap, never come closer in time than the
trigger interval, and the speed at each exposure keeps the blur within bound. Without the
slow-down the same window breaks the overlap (the test can fail)."""

import itertools
import math

import numpy as np
import pytest

from mission_manager.core.execution.fields import from_fields, to_fields
from mission_manager.core.execution.ramps import ramp
from mission_manager.core.execution.reference import formation_at
from mission_manager.core.execution.slowdown import as_flown
from mission_manager.core.execution.snapshot import Phase, SlowDown
from mission_manager.core.execution.state import Draft
from mission_manager.core.execution.triggers import FlownFrames
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.core.planning.frames import frame_schedule
from mission_manager.errors import InspectionRejected, MalformedMessage, Rejection

from factories import mission, run, supervisor

PHOTO = {"camera.mode": "photo", "quality.front_overlap": 0.75, "camera.trigger_interval": 2.0}
DT = 0.05  # [s] the supervisor's and the stream's tick


def test_as_flown_lays_the_bracket_anew_in_equal_steps_of_at_least_r_t():
    """Frames every 2 s, r = 0.5, T = 2 s, slowed over [5, 15]: the bracket is the frames at 6
    and 14 (X = 8 s), n = floor(8 / 1) = 8 steps of 1 s; the rest is the plan's."""
    times = np.arange(0.0, 21.0, 2.0)
    flown, planned = as_flown(times, (SlowDown(0.5, 1.0, 5.0, 15.0),), 2.0)
    assert flown.tolist() == [0.0, 2.0, 4.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 16.0, 18.0, 20.0]
    assert planned.tolist() == [0, 1, 2, 3, -1, -1, -1, -1, -1, -1, -1, 7, 8, 9, 10]
    # a step that does not divide: X = 8 s at r T = 1.5 s gives floor(5.33) = 5 steps of 1.6 s
    flown, _ = as_flown(times, (SlowDown(0.75, 1.0, 5.0, 15.0),), 2.0)
    assert np.diff(flown[3:9]) == pytest.approx([1.6] * 5)
    assert as_flown(times, (), 2.0)[0].tolist() == times.tolist()


def _request(sup, now: float, ahead: float = 400.0, count: int = 3):
    f = sup.positions(now).mean(axis=0)
    p = sup.progress(now)
    return InspectionRequest(ahead_of(f[0], f[1], p.formation_yaw, p.lane, ahead, 80.0), 60.0, count=count)


def _fly_with_triggers(plan, sup, t0: float, t1: float):
    """Run the supervisor and the trigger rule together from t0 to t1: per UAV the frames as
    triggered (stamp, position, along-track footprint w, GSD, speed at the exposure, tau)."""
    geo = plan.flight.geometry
    flown = FlownFrames(geo.photo.trigger_interval)
    flown.lay([e.samples[:, 0] for e in frame_schedule(geo, plan.flight)])
    out = [[] for _ in range(geo.fleet_size)]
    for t in np.arange(t0, t1, DT):
        sup.update(float(t))
        snap = sup.snapshot(float(t))
        flown.follow(snap.slowdowns)
        running = snap.phase not in (Phase.IDLE, Phase.READY) and not snap.joining
        for i, due in enumerate(flown.cursor.advance(snap.mission_time(float(t)), running)):
            for k in due:
                stamp = min(float(t), float(snap.clock.time_of(flown.time(i, int(k)))))
                here = formation_at(plan.flight, snap, stamp).offsets
                later = formation_at(plan.flight, snap, stamp + 1e-3).offsets
                speed = float(np.linalg.norm(later.positions[i, :2] - here.positions[i, :2])) / 1e-3
                out[i].append(
                    (
                        stamp,
                        here.positions[i, :2],
                        float(here.widths[i]),
                        float(here.gsd[i]),
                        speed,
                        flown.time(i, int(k)),
                    )
                )
    return out


def _measure(plan, frames, along: np.ndarray) -> tuple[float, float, float]:
    """The frames as triggered against the camera: the least front overlap of two consecutive
    frames of a UAV (along track, of the shorter), the least time between them over the
    trigger interval, the largest smear over the blur limit."""
    photo = plan.flight.geometry.photo
    overlap, gap, blur = 1.0, math.inf, 0.0
    for uav in frames:
        stamps = np.array([f[0] for f in uav])
        gap = min(gap, float(np.diff(stamps).min()) / photo.trigger_interval)
        for (_, p, w, g, v, _), (_, q, w2, _, _, _) in itertools.pairwise(uav):
            step = abs(float((q - p) @ along))
            overlap = min(overlap, (0.5 * (w + w2) - step) / min(w, w2))
            blur = max(blur, v * photo.exposure_time / (photo.max_blur_px * g))
    return overlap, gap, blur


def _inspecting(**settings):
    """The small photo mission flown to 30 s, and the inspection 400 m ahead accepted then:
    (plan, supervisor, acceptance, its slow-down, the lane's along-track axis)."""
    plan = mission(**PHOTO)
    sup = supervisor(plan, **settings)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    velocity = plan.flight.reference.polynomial.evaluate(sup.tau(30.0), 1)[:2]
    accepted = sup.request(_request(sup, 30.0), 30.0)
    return plan, sup, accepted, sup.snapshot(30.0).slowdowns[-1], velocity / np.linalg.norm(velocity)


@pytest.fixture(scope="module")
def flown_inspection():
    plan, sup, accepted, slow, along = _inspecting()
    t_end = 30.0 + (slow.end - sup.tau(30.0)) / slow.rate + 20.0
    frames = _fly_with_triggers(plan, sup, 30.0 + DT, t_end)
    return plan, sup, accepted, slow, frames, along, t_end


def test_the_clock_slows_through_the_window_and_the_response_and_the_state_say_so(flown_inspection):
    plan, sup, accepted, slow, _, _, t_end = flown_inspection
    geo = plan.flight.geometry
    lanes = geo.line.footprint_width(np.asarray(accepted.inspection.layout.targets))
    # the lower UAVs' frames are about half as long: the clock runs about half as fast
    ratio = float(lanes.min() / geo.line.footprint_width(geo.swath / geo.fleet_size))
    assert accepted.time_rate == slow.rate and 0.7 * ratio <= slow.rate <= ratio
    assert f"slows to r = {slow.rate:.3f}" in accepted.message
    assert slow.start <= accepted.inspection.transition_start and slow.end >= accepted.inspection.far_time
    assert sup.snapshot(t_end).clock.rate_to == 1.0  # back to cruise after the window
    assert sup.snapshot(t_end).inspection is None


def test_the_frames_as_triggered_keep_the_overlap_the_interval_and_the_blur(flown_inspection):
    plan, _sup, accepted, slow, frames, along, _ = flown_inspection
    overlap, gap, blur = _measure(plan, frames, along)
    assert overlap >= 0.75 and gap >= 1.0 - 1e-9 and blur <= 1.0 + 1e-9
    # the assigned UAVs took more frames in the window than the plan laid there
    planned = frame_schedule(plan.flight.geometry, plan.flight)
    i = accepted.inspection.assigned_ids[0] - 1
    t = planned[i].samples[:, 0]
    taus = np.array([f[5] for f in frames[i]])
    in_window = (taus >= slow.start) & (taus <= slow.end)
    assert in_window.sum() > ((t >= slow.start) & (t <= slow.end)).sum()


def test_without_the_slow_down_the_lower_uavs_frames_break_the_front_overlap():
    """The plan's frames alone (no slow-down: the clock at 1, the planned frames) over the same
    inspection: the lower UAVs' frames no longer overlap by f — what the slow-down is for."""
    plan, sup, _, slow, along = _inspecting()
    d = Draft(sup.state)  # the same inspection as if no slow-down had been planned
    d.slowdowns = ()
    d.clock = ramp(d, 30.0, 1.0, 0.0)
    sup.state = d.freeze()
    frames = _fly_with_triggers(plan, sup, 30.0 + DT, 30.0 + (slow.end - sup.tau(30.0)) + 20.0)
    overlap, _, _ = _measure(plan, frames, along)
    assert overlap < 0.75


def _until(sup, t: float, tau: float) -> float:
    """Run the supervisor until its mission time reaches ``tau``; returns the node time."""
    while sup.tau(t) < tau:
        t += DT
        sup.update(t)
    return t


def test_a_pause_in_the_window_resumes_at_the_slow_rate_and_the_next_request_waits_for_its_end():
    _, sup, accepted, slow, _ = _inspecting()
    assert sup.rate(30.0) == 1.0 and slow.ramp_from > sup.tau(30.0)  # it slows shortly before the window
    t = _until(sup, 30.0, slow.start)
    assert sup.rate(t) == pytest.approx(slow.rate)
    sup.pause(t)
    t = run(sup, t, t + 10.0)
    assert sup.phase is Phase.PAUSED
    sup.resume(t)
    assert sup.snapshot(t).clock.rate_to == pytest.approx(slow.rate)  # not 1: the window goes on
    t = _until(sup, t, accepted.inspection.far_time + 5.0)
    assert sup.inspection is None and sup.rate(t) == pytest.approx(slow.rate)
    with pytest.raises(InspectionRejected) as info:
        sup.request(_request(sup, t, ahead=300.0), t)
    assert info.value.rule == Rejection.BUSY and "runs slow" in str(info.value)
    t = _until(sup, t, slow.end + 1.0)
    t = run(sup, t, t + 5.0)
    assert sup.rate(t) == 1.0


def test_video_mode_inspections_keep_the_clock_at_one():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    accepted = sup.request(_request(sup, 30.0), 30.0)
    assert accepted.time_rate == 1.0 and sup.snapshot(30.0).slowdowns == ()
    run(sup, 30.0, 60.0)
    assert sup.rate(60.0) == 1.0


def test_photo_mode_with_the_papers_transitions_is_refused_with_its_code():
    plan = mission(**PHOTO)
    sup = supervisor(plan, transition="paper")
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    with pytest.raises(InspectionRejected) as info:
        sup.request(_request(sup, 30.0), 30.0)
    assert info.value.rule == Rejection.PHOTO_MODE
    assert sup.inspection is None


def test_the_slow_downs_travel_in_the_state_and_bad_ones_are_refused(flown_inspection):
    _, sup, _, slow, _, _, _ = flown_inspection
    snap = sup.snapshot(35.0)
    f = to_fields(snap)
    assert from_fields(f).slowdowns == snap.slowdowns == (slow,)
    with pytest.raises(MalformedMessage):
        from_fields({**f, "slowdown_end": []})
    with pytest.raises(MalformedMessage):
        from_fields({**f, "slowdown_rate": [0.0]})
    assert math.isfinite(slow.rate)


def test_a_restart_in_the_window_keeps_the_slow_down(tmp_path):
    """kill -9 of the supervisor mid-window: the state file carries the slow-down, so a restart
    on the live stream flies on at r and a restart of the whole graph resumes to r, not 1; both
    ramp back to 1 once its end is passed."""
    from mission_manager.core.execution import persistence
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    plan, sup, _, slow, _ = _inspecting()
    t = _until(sup, 30.0, slow.start + 10.0)
    path = tmp_path / "state.json"
    persistence.write(path, sup.snapshot(t), 0.0)
    record = persistence.read(path)
    assert record.slowdowns == (slow,)
    live = MissionSupervisor(SupervisorSettings(), t + 0.5)
    live.restore(record, plan.flight, t + 0.5, live=True)
    assert live.rate(t + 0.5) == pytest.approx(slow.rate)
    graph = MissionSupervisor(SupervisorSettings(), t + 30.0)
    graph.restore(record, plan.flight, t + 30.0, live=False)
    assert graph.phase is Phase.PAUSED
    graph.resume(t + 30.0)
    assert graph.snapshot(t + 30.0).clock.rate_to == pytest.approx(slow.rate)
    for again, t0 in ((live, t + 0.5), (graph, t + 30.0)):
        t1 = _until(again, t0, slow.end + 1.0)
        t1 = run(again, t1, t1 + 5.0)
        assert again.rate(t1) == 1.0
