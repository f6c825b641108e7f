"""The supervisor node's policies, in the core (core/execution/restore.py): the setpoint-stream
watchdog, the restore decision and when a fleet check may judge; each rule with a case that
breaks only it."""

import numpy as np
import pytest

from mission_manager.core.execution.restore import (
    RESUME_DELAY,
    LiveSetpoints,
    adopt_decision,
    fleet_check_due,
    restore_decision,
    stream_cadence,
    stream_heard_at,
    stream_silence,
    watch_stream,
    watchdog_due,
)
from mission_manager.core.execution.snapshot import Phase

TIMEOUT, PERIOD = 0.5, 0.05


def test_an_executing_mission_pauses_once_the_stream_is_silent_longer_than_the_timeout():
    assert watch_stream(Phase.EXECUTING, "", TIMEOUT + 0.01, None, 10.0, TIMEOUT, True) == ("pause", None)
    assert watch_stream(Phase.EXECUTING, "", TIMEOUT - 0.01, None, 10.0, TIMEOUT, True) == (None, None)
    for phase in (Phase.READY, Phase.PAUSED, Phase.LANDED, Phase.COMPLETE, Phase.ABORTED):  # nothing to pause
        assert watch_stream(phase, "", 10.0, None, 10.0, TIMEOUT, True)[0] is None


def test_a_return_home_holds_on_a_silent_stream_once_and_flies_on_when_it_is_back():
    fault = "setpoint stream silent for 0.60 s"
    assert watch_stream(Phase.RETURNING, "", TIMEOUT + 0.01, None, 10.0, TIMEOUT, True) == ("pause", None)
    assert watch_stream(Phase.RETURNING, "", TIMEOUT - 0.01, None, 10.0, TIMEOUT, True) == (None, None)
    assert watch_stream(Phase.RETURNING, fault, TIMEOUT + 5.0, None, 10.0, TIMEOUT, True) == (None, None)  # held
    assert watch_stream(Phase.RETURNING, fault, 0.01, None, 20.0, TIMEOUT, True) == (None, 20.0)
    assert watch_stream(Phase.RETURNING, fault, 0.01, 20.0, 20.0 + RESUME_DELAY, TIMEOUT, True) == ("resume", None)
    assert watch_stream(Phase.RETURNING, fault, 0.01, 20.0, 30.0, TIMEOUT, False)[0] is None  # the operator's resume


@pytest.mark.parametrize(
    ("stamps", "cadence"),
    [
        ([], 0.0),
        ([5.0], 0.0),
        ([1.0, 2.0, 3.0, 4.0, 5.0], 1.0),  # one message a lock-step step of 1 s
        ([1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 4.0], 1.0),  # ticks on state changes within the step: no period
        ([10.0, 10.05, 10.1, 10.1, 10.15], 0.05),  # a 20 Hz stream, one extra tick
        ([1.0, 2.0, 2.0, 4.0], 2.0),  # the widest spacing of the distinct stamps
    ],
)
def test_the_streams_period_is_the_widest_spacing_of_its_latest_distinct_stamps(stamps, cadence):
    """A burst of ticks at one clock time (mission/state changes) is not the stream's period:
    counted, it made the period 0 and one clock step read as a silence (a pause under load)."""
    assert stream_cadence(stamps) == pytest.approx(cadence)
    # one clock step past the last message is no silence, however many ticks the step held
    assert stream_silence(0.7, 1.0, stream_cadence([1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 4.0])) == 0.0


@pytest.mark.parametrize(
    ("received_at", "stamp", "clock", "paused"),
    [
        (9.0, 10.0, 11.0, False),  # stamped 10, taken before /clock said 10: one step past it, none
        (10.0, 10.0, 11.0, False),  # taken after /clock said 10: the same
        (9.0, 10.0, 13.0, True),  # the clock three steps past the stamp: a silence
        (10.0, 9.5, 13.0, True),  # a stream lagging its clock is heard as of its arrival: a silence
    ],
)
def test_the_stream_is_heard_as_of_the_later_of_its_stamp_and_its_arrival(received_at, stamp, clock, paused):
    """On a lock-step clock of 1 s steps, a stream stopped at the stamp 10 leaves the clock at
    11 (the simulator waits for the stream). Its message, taken before the /clock message of
    the same time, once made that clock 2 s past it, 1 s past its period: a silence of the whole
    timeout, under load (test_demo_e2e's stopped distance computer)."""
    heard = stream_heard_at(received_at, stamp)
    silent = stream_silence(3.0, clock - heard, stream_cadence([7.0, 8.0, 9.0, 10.0]))
    assert (watch_stream(Phase.EXECUTING, "", silent, None, 10.0, TIMEOUT, True)[0] == "pause") is paused


def test_on_real_time_the_silence_is_the_steady_time_since_the_last_message():
    assert stream_silence(0.7, None, 0.05) == 0.7


@pytest.mark.parametrize(
    ("wall", "clock", "cadence", "silence"),
    [
        (0.7, 0.0, 1.0, 0.0),  # a lock-step clock standing still (waiting for the stream): none
        (0.7, 1.0, 1.0, 0.0),  # the clock one step of 1 s past the last message: none yet
        (0.7, 3.0, 1.0, 0.7),  # the clock two steps past it: the steady silence counts
        (0.7, 1.2, 0.05, 0.7),  # a 20 Hz stream on a clock run 1.2 s past it: the steady silence
        (0.2, 50.0, 1.0, 0.2),  # a fast clock, the stream's messages queued here 0.2 s: 0.2 s only
    ],
)
def test_on_sim_time_the_silence_must_also_show_on_the_clock_past_the_streams_period(wall, clock, cadence, silence):
    assert stream_silence(wall, clock, cadence) == pytest.approx(silence)
    paused = watch_stream(Phase.EXECUTING, "", stream_silence(wall, clock, cadence), None, 10.0, TIMEOUT, True)[0]
    assert (paused == "pause") is (silence > TIMEOUT)


def test_a_late_watchdog_run_does_not_judge_a_silence_that_is_its_own_stall():
    # the node itself stalled for 2 s: its timer fires before the queued stream messages are taken
    assert not watchdog_due(2.0, PERIOD, TIMEOUT)
    assert watch_stream(Phase.EXECUTING, "", 2.0, None, 10.0, TIMEOUT, True, late=True) == (None, None)
    # the next, punctual run judges what it sees
    assert watchdog_due(PERIOD, PERIOD, TIMEOUT)
    assert watch_stream(Phase.EXECUTING, "", 2.0 + PERIOD, None, 10.0, TIMEOUT, True)[0] == "pause"


@pytest.mark.parametrize(
    ("since", "due"),
    [(0.05, True), (0.15, True), (0.25, True), (0.26, False), (1.0, False)],  # max(3 periods, timeout / 2) = 0.25 s
)
def test_a_watchdog_run_is_late_after_three_periods_or_half_the_timeout(since, due):
    assert watchdog_due(since, PERIOD, TIMEOUT) is due


def test_a_stream_fault_pause_resumes_after_the_stream_has_been_healthy_for_the_delay():
    fault = "setpoint stream silent for 0.60 s"
    # the stream comes back at wall 20: the time is noted, no resume yet
    assert watch_stream(Phase.PAUSED, fault, 0.01, None, 20.0, TIMEOUT, True) == (None, 20.0)
    assert watch_stream(Phase.PAUSED, fault, 0.01, 20.0, 20.0 + RESUME_DELAY - 0.01, TIMEOUT, True) == (None, 20.0)
    assert watch_stream(Phase.PAUSED, fault, 0.01, 20.0, 20.0 + RESUME_DELAY, TIMEOUT, True) == ("resume", None)
    # silent again before the delay: the count starts over
    assert watch_stream(Phase.PAUSED, fault, TIMEOUT + 0.1, 20.0, 20.5, TIMEOUT, True) == (None, None)
    # without supervisor.resume_after_fault, or after an operator's pause (no fault), it stays paused
    assert watch_stream(Phase.PAUSED, fault, 0.01, 20.0, 30.0, TIMEOUT, False)[0] is None
    assert watch_stream(Phase.PAUSED, "", 0.01, 20.0, 30.0, TIMEOUT, True)[0] is None


def test_the_restore_waits_for_the_recorded_plans_stream_then_gives_up_on_it():
    assert restore_decision("p1", "p1", 0.1, 0.0, TIMEOUT, 3.0) is True  # live stream of that plan
    assert restore_decision("p1", "p2", 0.1, 0.0, TIMEOUT, 3.0) is None  # another plan's stream: wait
    assert restore_decision("p1", "p1", TIMEOUT + 0.1, 1.0, TIMEOUT, 3.0) is None  # silent: wait
    assert restore_decision("p1", "p1", TIMEOUT + 0.1, 3.0, TIMEOUT, 3.0) is False  # waited enough: dead


@pytest.mark.parametrize(
    ("since", "pose_timeout", "tick", "due"),
    [(0.05, 5.0, 0.05, True), (2.5, 5.0, 0.05, True), (2.6, 5.0, 0.05, False), (0.3, 0.2, 0.1, True)],
)
def test_a_fleet_check_after_a_stall_waits_for_the_queued_poses(since, pose_timeout, tick, due):
    assert fleet_check_due(since, pose_timeout, tick) is due


def test_a_restart_without_a_record_waits_for_the_stream_then_adopts_or_loads():
    n = 3
    moving = LiveSetpoints(np.zeros((n, 3)), "p1", Phase.EXECUTING, 10.0)
    assert adopt_decision(None, "p1", n, waited=False, heard=False) == "wait"  # the stream may be starting
    assert adopt_decision(None, "p1", n, waited=True, heard=False) == "load"  # none: a fresh start
    assert adopt_decision(moving, "p1", n, waited=False, heard=False) == "wait"  # mission/state not matched yet
    assert adopt_decision(moving, "p1", n, waited=False, heard=True) == "adopt"
    assert adopt_decision(moving, "p1", n, waited=True, heard=False) == "adopt"  # waited long enough
    ready = LiveSetpoints(np.zeros((n, 3)), "p1", Phase.READY, 0.0)
    assert adopt_decision(ready, "p1", n, waited=False, heard=True) == "load"  # this plan, still READY
    assert adopt_decision(ready, "p2", n, waited=False, heard=True) == "adopt"  # another plan's: held there
    broken = LiveSetpoints(np.full((n, 3), np.nan), "p1", Phase.EXECUTING, 10.0)
    assert adopt_decision(broken, "p1", n, waited=False, heard=True) == "unusable"
    short = LiveSetpoints(np.zeros((n - 1, 3)), "p1", Phase.EXECUTING, 10.0)
    assert adopt_decision(short, "p1", n, waited=False, heard=True) == "unusable"
