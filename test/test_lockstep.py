"""The simulator's lock-step (mission_manager.sim.lockstep): when a pose consumer acknowledges,
and when simulated time may advance, as plain state machines."""

from mission_manager.sim.lockstep import AckWave, LockstepGate


def test_a_wave_is_acknowledged_once_every_uav_of_the_last_wave_has_reported():
    wave = AckWave(3)
    assert [wave.seen(i, 1.0) for i in range(3)] == [False, False, True]
    assert wave.taken() == [1.0, 1.0, 1.0] and not wave.dirty
    assert [wave.seen(i, 2.0) for i in (2, 0, 1)] == [False, False, True]  # any order


def test_a_uav_that_goes_silent_holds_one_wave_then_drops_out_of_it():
    wave = AckWave(3)
    for i in range(3):
        wave.seen(i, 1.0)
    assert [wave.seen(i, 2.0) for i in (0, 1)] == [False, False]  # UAV 3 reported at 1 s: awaited
    assert wave.dirty  # the timer says what there is
    wave.taken()
    assert [wave.seen(i, 3.0) for i in (0, 1)] == [False, True]  # silent since 1 s: not awaited


def test_a_new_uav_is_awaited_from_its_first_report_and_the_wave_grows():
    wave = AckWave(0)
    assert wave.seen(0, 1.0)
    assert not wave.seen(1, 2.0) and wave.seen(0, 2.0)
    assert wave.taken() == [2.0, 2.0]


def test_the_gate_waits_for_every_consumer_and_every_uav_published():
    gate = LockstepGate(("mode_supervisor", "coverage_monitor"), timeout=10.0)
    gate.start(0.0)
    assert gate.waiting_for([0, 1], 5.0, 0.1) == ["mode_supervisor", "coverage_monitor"]
    gate.ack("mode_supervisor", [5.0, 5.0], 0.2)
    gate.ack("coverage_monitor", [5.0, 4.0], 0.2)  # UAV 2's pose of 5 s not processed yet
    assert gate.waiting_for([0, 1], 5.0, 0.3) == ["coverage_monitor"]
    assert gate.waiting_for([0], 5.0, 0.3) == []  # UAV 2 was not published (silent): not awaited
    gate.ack("someone_else", [0.0, 0.0], 0.4)  # not a consumer of the gate: ignored
    gate.ack("coverage_monitor", [5.0, 5.0], 0.5)
    assert gate.waiting_for([0, 1], 5.0, 0.5) == []


def test_a_consumer_silent_past_the_timeout_is_given_up_and_taken_back_when_it_acks():
    gate = LockstepGate(("mode_supervisor",), timeout=10.0)
    gate.start(0.0)
    gate.ack("mode_supervisor", [1.0], 1.0)
    assert gate.waiting_for([0], 2.0, 10.9) == ["mode_supervisor"]  # a stall of 9.9 s: still waited for
    assert gate.waiting_for([0], 2.0, 11.1) == [] and gate.given_up == {"mode_supervisor"}
    assert gate.ack("mode_supervisor", [2.0], 12.0)  # back: True, and waited for again
    assert gate.waiting_for([0], 3.0, 12.1) == ["mode_supervisor"]
