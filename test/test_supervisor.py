"""The execution phase machine (SPEC section 8): commands, refusals with a code, the mission clock
under random command sequences, and the schedule of an inspection in mission time."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mission_manager.core.execution.machine import TABLE, Event, Go, Refuse
from mission_manager.core.execution.reference import formation_at
from mission_manager.core.execution.restore import LiveSetpoints
from mission_manager.core.execution.snapshot import Mode, Phase
from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.errors import CommandRefused, InspectionRejected, Refusal

from factories import load, mission, run, supervisor


def refused(code: int, command, *args):
    with pytest.raises(CommandRefused) as info:
        command(*args)
    assert info.value.reason_code == code, str(info.value)
    return str(info.value)


def test_nothing_moves_before_the_goal_then_tau_runs():
    sup = supervisor()
    assert sup.phase is Phase.READY
    run(sup, 10.0, 60.0)
    assert sup.tau(60.0) == 0.0 and sup.rate(60.0) == 0.0
    sup.execute(60.0)
    assert sup.phase is Phase.EXECUTING
    run(sup, 60.0, 90.0)
    assert 29.0 < sup.tau(90.0) <= 30.0 and sup.rate(90.0) == 1.0


def test_every_command_that_does_not_apply_is_refused_with_its_code():
    sup = MissionSupervisor(SupervisorSettings(), 0.0)
    refused(Refusal.NO_PLAN, sup.execute, 1.0)
    load(sup, mission().flight, 1.0)
    refused(Refusal.UNKNOWN_PLAN, sup.execute, 1.0, "f" * 64)
    refused(Refusal.BAD_START_TIME, sup.execute, 1.0, "", -1.0)
    refused(Refusal.BAD_START_TIME, sup.execute, 1.0, "", 1e9)
    refused(Refusal.NOT_APPLICABLE, sup.pause, 1.0)
    refused(Refusal.NOT_APPLICABLE, sup.resume, 1.0)
    refused(Refusal.NOT_APPLICABLE, sup.abort, 1.0)
    sup.execute(2.0)
    refused(Refusal.BUSY, sup.execute, 3.0, "", 0.0, True)  # a goal while another is attached
    refused(Refusal.NOT_APPLICABLE, sup.resume, 3.0)  # resume while executing
    sup.pause(20.0)
    assert "already pausing" in refused(Refusal.NOT_APPLICABLE, sup.pause, 20.5)
    run(sup, 20.0, 40.0)
    assert sup.phase is Phase.PAUSED
    assert "already paused" in refused(Refusal.NOT_APPLICABLE, sup.pause, 40.0)
    refused(Refusal.BUSY, sup.execute, 40.0, "", 0.0, True)  # a goal while another is attached
    refused(Refusal.BAD_START_TIME, sup.execute, 40.0, "", 100.0)  # paused, not at its tau
    tau = sup.tau(40.0)
    sup.resume(40.0)
    run(sup, 40.0, 60.0)
    assert sup.tau(60.0) > tau
    sup.abort(60.0)
    assert "aborting" in refused(Refusal.NOT_APPLICABLE, sup.resume, 60.1)
    run(sup, 60.0, 80.0)
    assert sup.phase is Phase.ABORTED
    refused(Refusal.NOT_APPLICABLE, sup.pause, 80.0)


def test_a_refused_command_changes_nothing():
    sup = supervisor()
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    before = sup.snapshot(30.0)
    for command in (
        sup.resume,
        lambda now: sup.execute(now, goal_attached=True),
        lambda now: sup.execute(now, "f" * 64),
    ):
        with pytest.raises(CommandRefused):
            command(30.0)
    after = sup.snapshot(30.0)
    assert (after.phase, after.clock, after.revision) == (before.phase, before.clock, before.revision)


def test_a_goal_takes_over_an_executing_mission_that_lost_its_goal_and_abort_ends_it():
    """After a supervisor restart the mission executes with no goal attached: a new goal takes it
    over where it is (nothing restarts, tau goes on), one for another mission time is refused;
    mission/abort (no goal needed) ends it."""
    sup = supervisor()
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    tau = sup.tau(40.0)
    refused(Refusal.BAD_START_TIME, sup.execute, 40.0, "", 100.0)
    line = sup.execute(40.0)  # the node attaches the new goal: no goal was attached
    assert "goal attached" in line and sup.phase is Phase.EXECUTING and sup.tau(40.0) == tau
    assert sup.rate(40.0) == 1.0  # no ramp, no join: the mission just goes on
    sup.abort(41.0, "aborted by mission/abort")
    run(sup, 41.0, 60.0)
    assert sup.phase is Phase.ABORTED and sup.reason == "aborted by mission/abort"


def test_every_pair_of_the_phase_table_refuses_with_its_code_or_ends_in_a_phase_it_lists():
    """Walk the table: every (phase, event) is either a refusal (a code the action's answers
    know) or an action, and every phase is reachable from IDLE by accepted events."""
    assert {(p, e) for p in Phase for e in Event} == set(TABLE)
    for (phase, event), entry in TABLE.items():
        if isinstance(entry, Refuse):
            assert entry.code in {int(c) for c in Refusal} | {1}, (phase, event)
        else:
            assert isinstance(entry, Go) and entry.targets, (phase, event)
    reached, frontier = {Phase.IDLE}, [Phase.IDLE]
    while frontier:
        phase = frontier.pop()
        for (p, _), entry in TABLE.items():
            if p is phase and isinstance(entry, Go):
                new = set(entry.targets) - reached
                reached |= new
                frontier += list(new)
    assert reached == set(Phase)


def test_a_refusal_from_the_table_changes_nothing_and_names_the_phase():
    sup = supervisor()
    before = sup.state
    with pytest.raises(CommandRefused) as info:
        sup.resume(11.0)
    assert info.value.reason_code == Refusal.NOT_APPLICABLE and "phase ready" in str(info.value)
    assert sup.state is before
    idle = MissionSupervisor(SupervisorSettings(), 0.0)
    with pytest.raises(InspectionRejected) as rejected:
        idle.request(InspectionRequest(np.zeros(2), 10.0, count=1), 1.0)
    assert rejected.value.rule.name == "NO_MISSION" and idle.last_rejection_code == int(rejected.value.rule)


def test_pause_and_abort_stop_within_the_acceleration_limit():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    sup.pause(40.0)
    stop = sup.clock.ramp_end
    run(sup, 40.0, stop + 1.0)
    assert sup.phase is Phase.PAUSED
    # 10 m/s at 2.5 m/s^2: about 4 s and 20 m (SPEC: 12 m/s takes about 5 s and 29 m).
    assert 3.5 <= stop - 40.0 <= 6.0
    # Nothing moves while paused; the formation holds its positions.
    a = formation_at(plan.flight, sup.snapshot(stop + 5), stop + 5).offsets.positions
    b = formation_at(plan.flight, sup.snapshot(stop + 50), stop + 50).offsets.positions
    assert np.array_equal(a, b)


@pytest.mark.parametrize("stop", ["pause", "abort"])
def test_a_stop_is_announced_ahead_so_the_stream_never_runs_tau_back(stop):
    # the stream extrapolates the clock it last had: any delivery within SupervisorSettings().clock_lead sees the old
    # and the new clock agree, so switching to the new one never sends tau back
    sup = supervisor()
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    old = sup.clock
    getattr(sup, stop)(40.0)
    new = sup.clock
    assert new.start == pytest.approx(40.0 + SupervisorSettings().clock_lead) and sup.phase is Phase.PAUSING
    t = np.linspace(40.0, 40.0 + SupervisorSettings().clock_lead, 31)
    np.testing.assert_allclose(new.tau(t), old.tau(t), rtol=0, atol=1e-12)
    # and after it the new clock is never ahead of what the old one would have said
    later = np.linspace(40.0 + SupervisorSettings().clock_lead, new.ramp_end + 1.0, 200)
    assert np.all(np.asarray(new.tau(later)) <= np.asarray(old.tau(later)) + 1e-12)


def test_every_command_is_announced_ahead_the_stream_agrees_until_it_takes_effect():
    """A consumer that extrapolates the last state it had and hears of a command within
    SupervisorSettings().clock_lead sees no difference: old and new state give the same setpoints until then."""
    from mission_manager.core.formation.progress import ahead_of

    plan = mission()
    sup = supervisor(plan)

    def agrees(command, now, *args):
        old = sup.state
        before = [formation_at(plan.flight, sup.snapshot(t), t).offsets.positions for t in lead(now)]
        command(now, *args)
        after = [formation_at(plan.flight, sup.snapshot(t), t).offsets.positions for t in lead(now)]
        assert sup.state is not old
        np.testing.assert_allclose(np.array(after), np.array(before), rtol=0, atol=1e-9)

    def lead(now):
        return np.linspace(now, now + SupervisorSettings().clock_lead, 7)

    agrees(sup.execute, 11.0)
    run(sup, 11.0, 30.0)
    f, pr = sup.positions(30.0).mean(axis=0), sup.progress(30.0)
    centre = ahead_of(f[0], f[1], pr.formation_yaw, pr.lane, 300.0, 80.0)
    old = sup.state
    before = [sup.positions(t) for t in lead(30.0)]
    sup.request(InspectionRequest(centre, 60.0, count=3), 30.0)
    assert sup.state is not old
    np.testing.assert_allclose([sup.positions(t) for t in lead(30.0)], before, rtol=0, atol=1e-9)
    agrees(sup.cancel, 31.0)
    run(sup, 31.0, 60.0)
    agrees(sup.pause, 60.0)
    run(sup, 60.0, 80.0)
    agrees(sup.resume, 80.0)
    run(sup, 80.0, 100.0)
    agrees(sup.abort, 100.0)


def test_completion_at_the_end_of_the_plan():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 11.0 + plan.flight.duration + 5.0, dt=0.5)
    assert sup.phase is Phase.COMPLETE and sup.mode is Mode.COMPLETE
    assert sup.tau(1e6) == pytest.approx(plan.flight.duration)
    refused(Refusal.NOT_APPLICABLE, sup.pause, 1e6)


def test_start_later_in_the_plan_joins_there_first():
    plan = mission()
    sup = supervisor(plan)
    line = sup.execute(11.0, start_time=200.0)
    assert sup.join is not None and "joining" in line
    assert sup.tau(12.0) == 200.0  # tau waits for the join
    end = 11.0 + sup.join.duration
    run(sup, 11.0, end + 30.0, dt=0.1)
    assert sup.join is None and sup.phase is Phase.EXECUTING
    assert 200.0 < sup.tau(end + 30.0) < 230.0


def test_a_new_plan_is_refused_while_the_mission_runs_and_taken_after_it():
    sup = supervisor()
    sup.execute(11.0)
    other = mission(**{"quality.coverage_length": 150.0}).flight
    refused(Refusal.BUSY, sup.load, other, 20.0)
    sup.abort(20.0)
    run(sup, 20.0, 30.0)
    assert sup.phase is Phase.ABORTED
    held = sup.positions(30.0)
    load(sup, other, 30.0)
    assert sup.phase is Phase.READY and sup.plan.plan_id == other.plan_id
    assert np.array_equal(sup.positions(31.0), held)  # READY holds where the fleet stopped
    sup.execute(31.0)
    assert sup.join is not None  # ... and joins the new plan's start


def test_inspection_holds_while_paused_and_completes_on_mission_time():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    p = sup.progress(40.0)
    f = formation_at(plan.flight, sup.snapshot(40.0), 40.0).offsets
    from mission_manager.core.formation.progress import ahead_of

    centre = ahead_of(f.leader[0], f.leader[1], f.formation_yaw, p.lane, 450.0, 80.0)
    acc = sup.request(InspectionRequest(centre, 60.0, count=3), 40.0)
    insp = acc.inspection
    assert insp.transition_start > sup.tau(40.0) and insp.transition_end <= insp.near_time
    # Pause half-way through the transition: lambda (and the mode) hold for the whole pause.
    t_mid = 40.0 + (0.5 * (insp.transition_start + insp.transition_end) - sup.tau(40.0))
    run(sup, 40.0, t_mid)
    sup.pause(t_mid)
    run(sup, t_mid, t_mid + 300.0, dt=0.5)
    lam_paused = sup.transition.lam(sup.tau(t_mid + 300.0))[0]
    assert sup.mode is Mode.INSPECTION and 0.0 < lam_paused < 1.0
    run(sup, t_mid + 300.0, t_mid + 600.0, dt=0.5)
    assert sup.transition.lam(sup.tau(t_mid + 600.0))[0] == lam_paused
    sup.resume(t_mid + 600.0)
    t_far = sup.clock.time_of(insp.far_time)
    run(sup, t_mid + 600.0, t_far - 0.5)
    assert sup.mode is Mode.INSPECTION
    run(sup, t_far - 0.5, t_far + 0.5)
    assert sup.mode is Mode.SURVEILLANCE  # on mission time: the far edge, 600 s of pause later


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(st.sampled_from(["execute", "pause", "resume", "abort", "wait"]), st.integers(1, 400)),
        min_size=1,
        max_size=10,
    )
)
def test_random_commands_keep_tau_monotone_rate_bounded_and_ramps_within_the_limit(commands):
    """Commands at random instants of a uniform 50 ms grid (the waits are whole ticks). tau is
    monotone within a run; a new goal after COMPLETE or ABORTED starts a run of its own."""
    dt = 0.05
    plan = mission()
    sup = supervisor(plan, now=10.0)
    poly = plan.flight.reference.polynomial
    a_max = plan.flight.acceleration_limit
    tick = 0
    runs: list[list[float]] = [[sup.tau(10.0)]]
    for name, wait in commands:
        t = 10.0 + tick * dt
        phase_before, revision = sup.phase, sup.revision
        try:
            if name == "execute":
                sup.execute(t)
                if phase_before in (Phase.READY, Phase.COMPLETE, Phase.ABORTED):
                    runs.append([sup.tau(t)])
            elif name == "pause":
                sup.pause(t)
            elif name == "resume":
                sup.resume(t)
            elif name == "abort":
                sup.abort(t)
        except CommandRefused as exc:
            assert exc.reason_code != 0 and str(exc)
            assert sup.phase is phase_before and sup.revision == revision
        for _ in range(wait):
            tick += 1
            tt = 10.0 + tick * dt
            sup.update(tt)
            runs[-1].append(sup.tau(tt))
            assert 0.0 <= sup.rate(tt) <= 1.0
    for taus in map(np.array, runs):
        assert np.all(np.diff(taus) >= -1e-12)
        assert taus.max() <= plan.flight.duration + 1e-9
        if len(taus) > 3:
            # The leader reference as flown, sigma(tau(t)), within a_max: second differences.
            p = poly.evaluate(taus)[:, :2]
            acc = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / dt**2
            assert acc.max() <= a_max * 1.02 + 1e-6


def test_stream_fault_pause_records_the_fault_and_resume_clears_it():
    sup = supervisor()
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    sup.pause(30.0, "setpoint stream silent for 0.6 s", fault=True)
    assert sup.fault.startswith("setpoint stream")
    run(sup, 30.0, 40.0)
    sup.resume(40.0)
    assert sup.fault == "" and sup.phase is Phase.EXECUTING
    assert math.isfinite(sup.tau(41.0))


def test_an_abort_during_a_fault_pause_ends_the_fault_so_nothing_resumes_by_itself():
    """Seen over DDS: a stream fault's pause, the goal cancelled while it decelerated, then the
    stream back: the watchdog resumed an aborting mission and the refusal ended the node."""
    from mission_manager.core.execution.restore import RESUME_DELAY, watch_stream

    sup = supervisor()
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    sup.pause(30.0, "setpoint stream silent for 1.0 s", fault=True)
    sup.abort(31.0, "aborted: ExecuteMission goal cancelled")
    assert sup.phase is Phase.PAUSING and sup.fault == ""
    # the stream back and healthy for longer than RESUME_DELAY: no resume asked for
    action, back = watch_stream(sup.phase, sup.fault, 0.0, None, 32.0, 1.0, True)
    assert action is None
    action, _ = watch_stream(sup.phase, sup.fault, 0.0, back, 32.0 + 2 * RESUME_DELAY, 1.0, True)
    assert action is None
    run(sup, 31.0, 60.0)
    assert sup.phase is Phase.ABORTED


def test_restart_with_a_live_stream_goes_on_exactly():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 50.0)
    record = sup.snapshot(49.5)  # the last file write, half a second before the crash
    again = MissionSupervisor(SupervisorSettings(), 55.0)
    again.restore(record, plan.flight, 55.0, live=True)
    assert again.phase is Phase.EXECUTING
    for t in (55.0, 60.0, 100.0):
        assert again.tau(t) == pytest.approx(sup.tau(t), abs=1e-12)
    assert again.revision > record.revision


def test_restart_of_the_whole_graph_comes_back_paused_at_the_recorded_tau():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 50.0)
    record = sup.snapshot(49.5)
    again = MissionSupervisor(SupervisorSettings(), 80.0)
    again.restore(record, plan.flight, 80.0, live=False)
    assert again.phase is Phase.PAUSED and "recorded" in again.reason
    assert again.tau(80.0) == pytest.approx(sup.tau(49.5))
    again.resume(80.0)
    run(again, 80.0, 100.0)
    assert again.tau(100.0) > again.tau(80.0)


@pytest.mark.parametrize("stopping", [False, True])
def test_the_whole_graph_restored_ahead_is_never_behind_the_last_setpoint(stopping):
    """The record is at most FILE_PERIOD old when the graph dies: taken ``ahead`` past it, the
    restored tau is where the clock was then (the fleet flew it until the graph died), a clock
    that was stopping stopped on its own ramp; never past now."""
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 50.0)
    if stopping:
        sup.pause(49.6, "paused by the operator")
    record = sup.snapshot(49.7)
    again = MissionSupervisor(SupervisorSettings(), 80.0)
    again.restore(record, plan.flight, 80.0, live=False, ahead=0.2)
    assert again.phase is Phase.PAUSED
    assert again.tau(80.0) == pytest.approx(sup.tau(49.9), abs=1e-9)
    assert again.tau(80.0) > sup.tau(49.7)  # the clock moves (a ramp takes time to stop)
    # a restart sooner than ``ahead`` after the record: the clock at most as it is now
    soon = MissionSupervisor(SupervisorSettings(), 49.8)
    soon.restore(record, plan.flight, 49.8, live=False, ahead=0.2)
    assert soon.tau(49.8) == pytest.approx(sup.tau(49.8), abs=1e-9)


def _live(sup, t, plan_id=None):
    """What the stream of ``sup`` said at t (the distance computer's last offsets)."""
    snap = sup.snapshot(t)
    fleet = snap.fleet.active if snap.fleet is not None else None
    return LiveSetpoints(
        sup.positions(t), plan_id or snap.plan_id, snap.phase, snap.mission_time(t), fleet, t, snap.time_rate(t)
    )


@pytest.mark.parametrize("at", [50.0, 95.0])
def test_a_restart_without_a_record_holds_the_live_setpoints_paused_and_resume_joins_from_there(at):
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    if at == 95.0:  # in an inspection: the line is not the surveillance layout
        run(sup, 11.0, 30.0)
        f, pr = sup.positions(30.0).mean(axis=0), sup.progress(30.0)
        from mission_manager.core.formation.progress import ahead_of

        centre = ahead_of(f[0], f[1], pr.formation_yaw, pr.lane, 700.0, 80.0)
        sup.request(InspectionRequest(centre, 60.0, count=3), 30.0)
    run(sup, 11.0 if at == 50.0 else 30.0, at)
    assert (sup.mode is Mode.INSPECTION) is (at == 95.0)
    live = _live(sup, at)
    again = MissionSupervisor(SupervisorSettings(), at + 0.5)
    again.adopt(plan.flight, at + 0.5, live, "no state file")
    assert "no state file" in again.reason
    if at == 50.0:
        # the whole line in surveillance: it goes on from the stream and stops, no hold to snap to
        assert again.phase is Phase.PAUSING
        for t in np.linspace(at, at + 0.5 + again.settings.clock_lead, 9):  # what the stream would have said
            np.testing.assert_allclose(again.positions(t), sup.positions(t), rtol=0, atol=1e-9)
        run(again, at + 0.5, at + 30.0)
        assert again.phase is Phase.PAUSED
    else:
        # an inspection's layout is not rebuilt from tau: held exactly where the stream was
        assert again.phase is Phase.PAUSED
        assert again.tau(at + 0.5) == pytest.approx(live.mission_time, abs=1e-12)
        for t in (at + 0.5, at + 30.0):
            assert np.array_equal(again.positions(t), live.positions)
    again.resume(at + 30.0)
    assert (again.phase is Phase.EXECUTING and again.join is not None) or at == 50.0
    # from the hold to the slots at that tau, then the clock: no jump on the way
    v_max = plan.flight.geometry.envelope.max_agent_speed
    prev, t = again.positions(at + 30.0), at + 30.0
    while t < at + 30.0 + 120.0:
        t += 0.05
        again.update(t)
        now = again.positions(t)
        assert np.abs(now - prev).max() <= v_max * 0.05 * 1.05 + 1e-9, t
        prev = now
    assert again.join is None and again.tau(t) > live.mission_time


def test_a_restart_without_a_record_of_a_ready_or_other_plan_stream_is_ready_held_there():
    plan, other = mission(), mission(**{"quality.coverage_length": 150.0})
    sup = supervisor(other)
    sup.execute(11.0)
    run(sup, 11.0, 40.0)
    live = _live(sup, 40.0)
    again = MissionSupervisor(SupervisorSettings(), 41.0)
    again.adopt(plan.flight, 41.0, live, "no state file")
    assert again.phase is Phase.READY and np.array_equal(again.positions(41.0), live.positions)
    again.sorties(41.0, None, plan.flight.plan_id)  # its split arrives
    again.execute(50.0)  # a goal joins from there
    assert again.join is not None and np.allclose(again.positions(50.0), live.positions)


def test_the_live_setpoints_are_adopted_only_at_start_up():
    sup = supervisor()
    live = _live(sup, 11.0)
    refused(Refusal.BUSY, sup.adopt, mission().flight, 12.0, live, "no state file")


def test_a_record_of_another_plan_is_discarded():
    plan = mission()
    other = mission(**{"quality.coverage_length": 150.0})
    sup = supervisor(plan)
    sup.execute(11.0)
    record = sup.snapshot(20.0)
    again = MissionSupervisor(SupervisorSettings(), 30.0)
    line = again.restore(record, other.flight, 30.0, live=True)
    assert again.phase is Phase.READY and "starting READY" in line


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.sampled_from(["execute", "pause", "resume", "abort", "inspect", "cancel", "start_later", "wait"]),
            st.integers(1, 300),
        ),
        min_size=1,
        max_size=10,
    )
)
def test_setpoints_never_jump_under_random_commands(commands):
    """SPEC section 8: consecutive setpoints at 20 Hz keep ||p2 - p1|| <= v_i dt + 0.5 m through
    joins, pauses, resumes, aborts, inspections and cancels."""
    from mission_manager.core.formation.progress import ahead_of
    from mission_manager.demo.recorder import ContinuityRecorder
    from mission_manager.errors import InspectionRejected

    dt = 0.05
    plan = mission()
    sup = supervisor(plan, now=10.0)
    rec = ContinuityRecorder()
    rec.set_speeds(plan.flight.agent_max_speeds)
    tick = 0
    for name, wait in commands:
        t = 10.0 + tick * dt
        try:
            if name == "execute":
                sup.execute(t)
            elif name == "start_later":
                sup.execute(t, start_time=150.0)
            elif name == "pause":
                sup.pause(t)
            elif name == "resume":
                sup.resume(t)
            elif name == "abort":
                sup.abort(t)
            elif name == "cancel":
                sup.cancel(t)
            elif name == "inspect":
                f = sup.positions(t).mean(axis=0)
                p = sup.progress(t)
                centre = ahead_of(f[0], f[1], p.formation_yaw, p.lane, 400.0, 80.0)
                sup.request(InspectionRequest(centre, 60.0, count=3), t)
        except (CommandRefused, InspectionRejected):
            pass
        for _ in range(wait):
            tick += 1
            tt = 10.0 + tick * dt
            sup.update(tt)
            for i, p in enumerate(formation_at(plan.flight, sup.snapshot(tt), tt).offsets.positions, start=1):
                rec.add(i, tt, p)
    assert not rec.violations, rec.violations[:3]


def test_a_goal_and_a_refly_are_never_both_accepted():
    """mission/plan_refly is decided by the supervisor: once accepted, no goal starts the plan in
    hand until the re-fly's plan is loaded (or the planner refuses it); once a goal runs, a
    re-fly is refused."""
    sup = supervisor()
    sup.begin_refly(11.0)
    refused(Refusal.BUSY, sup.execute, 11.5)
    refused(Refusal.BUSY, sup.begin_refly, 11.5)  # one at a time
    sup.end_refly(12.0, "the planner refused: no gap")
    sup.execute(12.0)
    refused(Refusal.BUSY, sup.begin_refly, 12.5)
    sup.abort(13.0)
    run(sup, 13.0, 30.0)
    sup.begin_refly(30.0)
    other = mission(**{"quality.coverage_length": 150.0}).flight
    load(sup, other, 31.0)  # the re-fly's plan: goals start it
    sup.execute(31.5)
    assert sup.phase is Phase.EXECUTING and sup.plan.plan_id == other.plan_id


def test_the_same_plan_again_changes_nothing_in_every_phase_it_may_arrive_in():
    """A planner or optimiser restart republishes the plan in hand: after it completed too."""
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 11.0 + plan.flight.duration + 5.0, dt=0.5)
    assert sup.phase is Phase.COMPLETE
    before = sup.state
    assert "nothing changes" in sup.load(plan.flight, 1e4)
    assert sup.phase is Phase.COMPLETE and sup.revision == before.revision


@pytest.mark.parametrize("phase", [Phase.EXECUTING, Phase.PAUSING, Phase.PAUSED])
def test_the_same_plan_while_the_mission_runs_changes_nothing_and_another_is_refused(phase):
    """While a mission runs (the plan is locked) the same plan from a restarted planner or
    optimiser is taken as what it is, nothing to change (not an error), and only another plan
    is refused (BUSY)."""
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 60.0)
    if phase is not Phase.EXECUTING:
        sup.pause(60.0)
        run(sup, 60.0, 60.05 if phase is Phase.PAUSING else 90.0)
    assert sup.phase is phase
    before, now = sup.state, 90.1
    assert "nothing changes" in sup.load(plan.flight, now)
    assert sup.revision == before.revision and sup.phase is phase
    other = mission(**{"quality.coverage_length": 150.0}).flight
    assert "ignored" in refused(Refusal.BUSY, sup.load, other, now)
    assert sup.plan.plan_id == plan.flight.plan_id


def test_an_action_that_ends_outside_the_table_is_refused_and_the_state_kept(monkeypatch):
    """The table guards the actions: a defect that would end in a phase not listed is refused
    (TransitionError, a CommandRefused the node logs) and nothing changes."""
    from mission_manager.core.execution import machine

    sup = supervisor()
    before = sup.state

    def broken(d, s, now, *args):
        d.phase = Phase.COMPLETE
        d.changed = True

    monkeypatch.setitem(machine.TABLE, (Phase.READY, Event.PAUSE), Go(frozenset({Phase.PAUSING}), broken))
    with pytest.raises(machine.TransitionError) as info:
        sup.pause(12.0)
    assert "would end in COMPLETE" in str(info.value) and sup.state is before
