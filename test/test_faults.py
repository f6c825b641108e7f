"""The simulator's injected faults (``demo.faults``, SPEC section 9): the entry format with one
refusal per rule, and what drop, freeze and slow do to the simulated fleet."""

import numpy as np
import pytest

from mission_manager.sim.faults import Fault, FaultSpecError, fault_epoch, fault_state, parse_faults
from mission_manager.sim.fleet import Fleet, TrackingGains
from mission_manager.sim.lockstep import lockstep_offset


def test_entries_parse():
    assert parse_faults(["drop 2 100", "freeze 1 5.5", "slow 3 10 0.5"], 3) == (
        Fault("drop", 2, 100.0),
        Fault("freeze", 1, 5.5),
        Fault("slow", 3, 10.0, 0.5),
    )


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ("explode 1 10", "KIND"),
        ("drop 1", "KIND UAV TIME"),
        ("drop one 10", "invalid literal"),
        ("drop 4 10", "outside 1..3"),
        ("slow 1 10 1.5", "(0, 1]"),
        ("drop 1 10 0.5", "only slow and battery"),
        ("battery 1 10", "needs a drain factor"),
        ("battery 1 10 0.5", "needs a drain factor in [1, 100]"),
    ],
)
def test_each_bad_entry_is_refused_with_its_rule(entry, words):
    with pytest.raises(FaultSpecError) as info:
        parse_faults([entry], 3)
    assert words in str(info.value)


def test_drop_stops_pose_and_motion_freeze_only_the_pose_slow_the_speed():
    faults = parse_faults(["drop 1 10", "freeze 2 10", "slow 3 10 0.25"], 3)
    before, after = fault_state(faults, 3, 9.9), fault_state(faults, 3, 10.0)
    assert not before.silent.any() and not before.stopped.any() and (before.speed_factor == 1).all()
    assert list(after.silent) == [True, True, False] and list(after.stopped) == [True, False, False]
    assert list(after.speed_factor) == [1.0, 1.0, 0.25]
    fleet = Fleet(3, TrackingGains(max_speed=20.0))
    for i in range(3):
        fleet.set_setpoint(i, np.zeros(3), 0.0, 0.0)
        fleet.set_setpoint(i, np.array([1000.0, 0.0, 0.0]), 0.0, 0.1)  # far away: full speed
    for _ in range(400):
        fleet.step(0.05, after.stopped, after.speed_factor)
    speed = np.linalg.norm(fleet.velocity, axis=1)
    assert fleet.position[0, 0] == 0.0 and speed[0] == 0.0  # dropped: did not move
    assert speed[1] == pytest.approx(20.0) and speed[2] == pytest.approx(5.0)


def test_fault_times_count_from_the_first_executing_states_clock_start():
    assert fault_epoch(1, 12.3) is None  # READY: no mission started yet
    assert fault_epoch(2, 12.3) == 12.3  # EXECUTING: its clock start
    assert fault_epoch(5, 12.3) == 12.3  # a simulator started later still counts from it


@pytest.mark.parametrize(
    ("now", "epoch", "period", "first"),
    [
        (10.0, 10.3, 1.0, 0.3),  # the start announced 0.3 s ahead: the first step lands on it
        (10.5, 10.3, 1.0, 0.8),  # started already: the next whole period after it
        (10.3, 10.3, 1.0, 1.0),  # on the grid: a whole period
        (10.0, None, 1.0, 1.0),  # no mission: a whole period
        (7.01, 7.0, 0.25, 0.24),
    ],
)
def test_the_first_lockstep_step_puts_every_later_one_on_whole_periods_after_the_start(now, epoch, period, first):
    step = lockstep_offset(now, epoch, period)
    assert step == pytest.approx(first)
    if epoch is not None:
        assert ((now + step - epoch) / period) == pytest.approx(round((now + step - epoch) / period))


def test_a_battery_fault_multiplies_the_drain_from_its_time_on():
    faults = parse_faults(["battery 2 10 3.0", "battery 2 20 2.0"], 3)
    assert fault_state(faults, 3, 9.9).drain_factor.tolist() == [1.0, 1.0, 1.0]
    assert fault_state(faults, 3, 25.0).drain_factor.tolist() == [1.0, 3.0, 1.0]  # the worst holds


@pytest.mark.parametrize(
    ("z", "velocity", "running", "factor", "power"),
    [
        (10.0, (0.0, 0.0, 0.0), True, 1.0, 300.0),  # hover
        (10.0, (6.0, 8.0, 0.0), True, 1.0, 300.0 + 0.6 * 100.0),  # level at 10 m/s
        (10.0, (0.0, 0.0, 2.0), True, 1.0, 300.0 + 35.0 * 2.0),  # climbing
        (10.0, (0.0, 0.0, 0.0), True, 3.0, 900.0),  # a battery fault: three times the drain
        (0.1, (0.0, 0.0, 0.0), True, 1.0, 0.0),  # on the ground
        (10.0, (0.0, 0.0, 0.0), False, 1.0, 0.0),  # dropped: motors off
    ],
)
def test_a_simulated_battery_drains_by_the_energy_model(z, velocity, running, factor, power):
    from mission_manager.core.mission.energy import EnergyModel
    from mission_manager.sim.battery import NOMINAL_VOLTAGE, Batteries

    b = Batteries(EnergyModel(battery_wh=10.0), 1)
    for _ in range(100):
        b.drain(np.array([[0.0, 0.0, z]]), np.array([velocity]), 0.05, np.array([running]), np.array([factor]))
    assert 36_000.0 - b.energy[0] == pytest.approx(power * 5.0)
    assert b.percentage[0] == pytest.approx(1.0 - power * 5.0 / 36_000.0)
    assert b.capacity_ah == pytest.approx(10.0 / NOMINAL_VOLTAGE)


def test_an_empty_battery_stays_empty_and_an_unlimited_one_is_not_simulated():
    from mission_manager.core.mission.energy import EnergyModel
    from mission_manager.sim.battery import Batteries

    b = Batteries(EnergyModel(battery_wh=0.01), 1)  # 36 J: 0.12 s of hover
    b.drain(np.array([[0.0, 0.0, 10.0]]), np.zeros((1, 3)), 1.0, np.array([True]), np.ones(1))
    assert b.energy[0] == 0.0 and b.percentage[0] == 0.0
    with pytest.raises(ValueError):
        Batteries(EnergyModel(), 1)
