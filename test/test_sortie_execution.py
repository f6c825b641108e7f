"""Flying a mission in sorties through the phase machine (SPEC section 12): take-off, the line,
the stop at the seam, the return, the landing, the swap, the next take-off where the last one
stopped; the early return on a battery report; abort and the refusals of the new phases."""

from __future__ import annotations

import copy
import json
from functools import lru_cache

import numpy as np
import pytest

from mission_manager.core.execution.schedule import schedule_from_document
from mission_manager.core.execution.snapshot import Phase
from mission_manager.core.mission.energy import WH, EnergyModel
from mission_manager.core.planning.sorties import plan_sorties, sorties_document
from mission_manager.errors import CommandRefused, InspectionRejected, Refusal, Rejection

from factories import mission, supervisor

DT = 0.4  # [s] between ticks (supervisor.rate 2.5 Hz: the phases do not need more)
BATTERY_WH = 65.0  # two sorties of the small mission (the clock's ramps counted)
SPEED = 12.0  # [m/s] no setpoint moves faster (the line's and the joins' bounds of the small mission)


@lru_cache(maxsize=2)
def split(battery_wh: float = BATTERY_WH):
    """The small mission's split, through its JSON document as the optimiser publishes it."""
    m = mission()
    model = EnergyModel(battery_wh=battery_wh, swap_time=20.0)
    home = np.array([-50.0, 60.0])
    plan = plan_sorties(m.flight, model, home, 5.0, 5.0)
    doc = json.loads(json.dumps({"plan_id": m.flight.plan_id, **sorties_document(plan, m.flight)}))
    return m, plan, schedule_from_document(doc, m.flight.geometry.fleet_size)


@lru_cache(maxsize=1)
def _returning():
    m, _, schedule = split()
    sup = supervisor(m, 10.0, schedule)
    sup.execute(10.0)
    t, _, _ = fly(sup, 10.0, lambda s, t: s.phase is Phase.RETURNING and s.clock.tau(t) > 5.0)
    return sup, t


@lru_cache(maxsize=1)
def _landed():
    sup, t = _returning()
    sup = copy.copy(sup)
    t, _, _ = fly(sup, t, lambda s, t: s.phase is Phase.LANDED)
    return sup, t


def returning():
    """A supervisor (without mission.auto_swap) flying home after sortie 1, 5 s into the return,
    and the time (a copy, as ``landed``)."""
    sup, t = _returning()
    return copy.copy(sup), t


def landed():
    """A supervisor (without mission.auto_swap) just landed after sortie 1, and the time: a copy
    of one flight (the state is immutable, so a shallow copy is the supervisor as it was)."""
    sup, t = _landed()
    return copy.copy(sup), t


def fly(sup, t: float, until, battery=None, limit: float = 4000.0):
    """Tick (and meter) from t until ``until(sup)`` or ``limit`` seconds; returns the time, the
    setpoints' largest step per tick and the phases passed."""
    last = sup.positions(t)
    step, phases = 0.0, [sup.phase]
    end = t + limit
    n = len(last)
    while t < end and not until(sup, t):
        t += DT
        sup.update(t)
        p = sup.positions(t)  # metering changes no setpoint (sorties.meter: energy and reports only)
        sup.meter(t, p, np.full(n, np.nan) if battery is None else battery(sup, t))
        step = max(step, float(np.linalg.norm(p - last, axis=1).max()))
        last = p
        if phases[-1] is not sup.phase:
            phases.append(sup.phase)
    return t, step, phases


def test_one_goal_flies_every_sortie_seam_to_seam_and_lands_on_the_spots():
    m, plan, schedule = split()
    assert len(plan.sorties) == 2
    sup = supervisor(m, 10.0, schedule, auto_swap=True)
    assert sup.phase is Phase.READY and np.allclose(sup.positions(10.0), schedule.spots)  # waiting on the spots
    sup.execute(10.0)
    assert sup.snapshot(10.0).sorties.sortie == 1
    used, starts, reached = [], [], []
    t = 10.0
    for k in range(2):
        starts.append(sup.join_mission_time)
        t, step, phases = fly(sup, t, lambda s, t: s.phase in (Phase.LANDED, Phase.COMPLETE))
        used.append(sup.snapshot(t).sorties.used.copy())
        reached.append(sup.tau_reached)
        assert step <= SPEED * DT  # continuous: never faster than the joins' and the line's speeds
        assert Phase.RETURNING in phases
        assert np.allclose(sup.positions(t), schedule.spots)  # landed on its own spot
        if k < 1:
            assert sup.phase is Phase.LANDED and sup.snapshot(t).sorties.count == 2
            t, _, _ = fly(sup, t, lambda s, t: s.phase is Phase.EXECUTING)  # mission.auto_swap
    assert sup.phase is Phase.COMPLETE and reached[-1] == pytest.approx(m.flight.duration)
    # the next sortie starts where the last one stopped: no gap, nothing flown twice
    assert starts[1:] == pytest.approx(reached[:-1], abs=1e-9)
    for k, s in enumerate(plan.sorties):
        assert reached[k] == pytest.approx(s.tau_end, abs=0.5)  # the stop ends at the seam
        # every sortie within the usable energy, as the plan said (the model over the setpoints)
        assert used[k].max() <= schedule.model.usable
        assert np.allclose(used[k], s.energy, rtol=0.02)


def test_the_swap_waits_for_the_operator_without_auto_swap_and_a_low_battery_refuses_the_take_off():
    m, _, schedule = split()
    sup, t = landed()
    t2, _, _ = fly(sup, t, lambda s, t: s.phase is not Phase.LANDED, limit=60.0)
    assert sup.phase is Phase.LANDED  # nothing takes off by itself
    with pytest.raises(CommandRefused) as exc:
        sup.pause(t2)
    assert exc.value.reason_code == Refusal.NOT_APPLICABLE
    with pytest.raises(InspectionRejected) as rej:
        from mission_manager.core.formation.inspection import InspectionRequest

        sup.request(InspectionRequest(np.zeros(2), 10.0), t2)
    assert rej.value.rule == Rejection.NO_MISSION
    # a battery report that does not cover the next sortie: the take-off is refused
    n = m.flight.geometry.fleet_size
    low = np.full(n, schedule.capacity)
    low[2] = schedule.reserve
    sup.meter(t2 + DT, sup.positions(t2), low)
    with pytest.raises(CommandRefused) as exc:
        sup.resume(t2 + DT)
    assert exc.value.reason_code == Refusal.BATTERY_LOW and "[3]" in str(exc.value)
    sup.meter(t2 + 2 * DT, sup.positions(t2), np.full(n, schedule.capacity))  # swapped
    sup.resume(t2 + 2 * DT)
    assert sup.phase is Phase.EXECUTING and sup.snapshot(t2).sorties.sortie == 2


def test_a_battery_draining_faster_ends_the_sortie_early_and_the_next_one_flies_on_from_there():
    m, plan, schedule = split()
    sup = supervisor(m, 10.0, schedule, auto_swap=True)
    sup.execute(10.0)

    def battery(s, t):  # UAV 2's battery drains at twice the model's rate
        used = s.snapshot(t).sorties.used
        left = schedule.capacity - used
        left[1] = schedule.capacity - 2.0 * used[1]
        return left

    t, _, _phases = fly(sup, 10.0, lambda s, t: s.phase is Phase.LANDED, battery=battery)
    assert "early return" in sup.reason or "landed" in sup.reason
    early = sup.tau_reached
    planned_end = plan.sorties[0].tau_end
    assert early < planned_end - 10.0
    snap = sup.snapshot(t)
    assert snap.sorties.count == 3  # one sortie more
    assert snap.sorties.measured.all()
    # the report was honoured: the UAV lands with its reserve
    assert battery(sup, t)[1] >= schedule.reserve * 0.99
    t, _, _ = fly(sup, t, lambda s, t: s.phase is Phase.EXECUTING)
    assert sup.join_mission_time == pytest.approx(early)


def test_an_abort_in_a_sortie_returns_home_and_lands_then_ends():
    m, _plan, schedule = split()
    sup = supervisor(m, 10.0, schedule)
    sup.execute(10.0)
    t, _, _ = fly(sup, 10.0, lambda s, t: s.phase is Phase.EXECUTING and s.join is None and s.tau(t) > 100.0)
    sup.abort(t, "aborted by the operator")
    t, step, phases = fly(sup, t, lambda s, t: s.phase is Phase.ABORTED)
    assert phases[-2:] == [Phase.RETURNING, Phase.ABORTED] and step <= SPEED * DT
    assert np.allclose(sup.positions(t), schedule.spots)


def test_an_unlimited_battery_is_one_flight_as_the_paper():
    m = mission()
    model = EnergyModel(battery_wh=0.0)
    plan = plan_sorties(m.flight, model, np.zeros(2), 5.0, 5.0)
    doc = json.loads(json.dumps({"plan_id": m.flight.plan_id, **sorties_document(plan, m.flight)}))
    assert schedule_from_document(doc, m.flight.geometry.fleet_size) is None
    sup = supervisor(m, 10.0, None)
    assert sup.snapshot(10.0).sorties is None


def test_a_goal_waits_for_the_split_of_its_plan():
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    m = mission()
    sup = MissionSupervisor(SupervisorSettings(), 9.0)
    sup.load(m.flight, 10.0)
    with pytest.raises(CommandRefused) as exc:
        sup.execute(10.0)
    assert exc.value.reason_code == Refusal.NO_PLAN
    sup.sorties(10.0, None, "another plan")  # not this plan's split
    with pytest.raises(CommandRefused):
        sup.execute(10.0)
    sup.sorties(10.0, None, m.flight.plan_id)
    sup.execute(10.0)
    assert sup.phase is Phase.EXECUTING


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("home_spots", [[0.0, 0.0, 0.0]], "home_spots of shape"),
        ("energy_model", None, "lacks"),
        ("plan_id", None, "no plan_id"),
    ],
)
def test_a_sorties_document_that_breaks_one_rule_is_refused(key, value, message):
    m, plan, _ = split()
    doc = json.loads(json.dumps({"plan_id": m.flight.plan_id, **sorties_document(plan, m.flight)}))
    doc[key] = value
    with pytest.raises(ValueError, match=message):
        schedule_from_document(doc, m.flight.geometry.fleet_size)


def test_usable_energy_is_what_the_schedule_reserves():
    _, _, schedule = split()
    assert schedule.capacity == BATTERY_WH * WH and schedule.reserve == pytest.approx(0.2 * BATTERY_WH * WH)


def test_an_inspection_flown_over_after_the_sorties_end_is_refused_and_only_then():
    """The same request at the same time: accepted in a sortie that flies the area, refused
    (BEYOND_SORTIE) when the sortie ends before the area's far edge."""
    from dataclasses import replace

    from mission_manager.core.formation.inspection import InspectionRequest
    from mission_manager.core.formation.progress import ahead_of

    m, _, schedule = split()
    answers = []
    for ends in (schedule.ends, (120.0, schedule.ends[-1])):
        sup = supervisor(m, 10.0, replace(schedule, ends=ends))
        sup.execute(10.0)
        t, _, _ = fly(sup, 10.0, lambda s, t: s.join is None and s.phase is Phase.EXECUTING and s.tau(t) >= 60.0)
        f = sup.positions(t).mean(axis=0)
        p = sup.progress(t)
        request = InspectionRequest(ahead_of(f[0], f[1], p.formation_yaw, p.lane, 800.0, 60.0), 60.0, count=2)
        try:
            answers.append(sup.request(request, t).inspection.far_time)
        except InspectionRejected as exc:
            answers.append(exc.rule)
    assert 120.0 < answers[0] < schedule.ends[0]  # accepted: flown over before sortie 1 ends
    assert answers[1] == Rejection.BEYOND_SORTIE


def test_a_restart_in_landed_comes_back_landed_and_takes_off_only_with_the_split_again():
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    m, _, schedule = split()
    sup, t = landed()
    record = sup.snapshot(t)
    again = MissionSupervisor(SupervisorSettings(), t + 1.0)
    again.restore(record, m.flight, t + 2.0, live=False)
    assert again.phase is Phase.LANDED and again.sortie == 1
    assert np.allclose(again.positions(t + 2.0), schedule.spots)
    with pytest.raises(CommandRefused) as exc:
        again.resume(t + 3.0)
    assert exc.value.reason_code == Refusal.NO_PLAN
    again.sorties(t + 3.0, schedule, m.flight.plan_id)
    again.resume(t + 3.0)
    assert again.phase is Phase.EXECUTING and again.sortie == 2 and again.join_mission_time == sup.tau_reached


def test_the_battery_estimate_takes_the_packs_own_drain_from_its_reports():
    from mission_manager.core.execution.schedule import BATTERY_FRESH, BatteryReports

    cap = 100.0
    none = BatteryReports.none(3)
    left, ratio, measured = none.estimate(cap, np.array([0.0, 10.0, 50.0]), 0.0)
    assert left.tolist() == [100.0, 90.0, 50.0] and ratio.tolist() == [1.0] * 3 and not measured.any()
    # UAV 1's pack spent 20 while the model counted 10 (twice the drain); UAV 2's as the model;
    # UAV 3's report came before the model had used RATIO_AFTER of the pack: not judged yet
    r = none.taken(np.array([80.0, 90.0, 99.0]), np.array([10.0, 10.0, 1.0]), 5.0)
    left, ratio, measured = r.estimate(cap, np.array([30.0, 30.0, 3.0]), 5.0 + BATTERY_FRESH)
    assert ratio.tolist() == [2.0, 1.0, 1.0]
    assert left == pytest.approx([80.0 - 20.0 * 2.0, 90.0 - 20.0, 99.0 - 2.0])
    assert measured.all()
    assert not r.estimate(cap, np.zeros(3), 5.0 + BATTERY_FRESH + 0.1)[2].any()  # stale: said so
    # never below the model's drain, never above RATIO_MAX
    r = none.taken(np.array([95.0, 0.0, np.nan]), np.array([10.0, 6.0, 0.0]), 0.0)
    _, ratio, _ = r.estimate(cap, np.array([10.0, 6.0, 0.0]), 0.0)
    assert ratio.tolist() == [1.0, 10.0, 1.0]


def test_the_split_moves_only_a_fresh_ready_to_the_spots():
    """Held at the first slots (nothing said where the UAVs are): to the spots. Held where the
    UAVs reported (closed loop) or where an adopted stream was: it stays, the take-off starts
    there."""
    m, _, schedule = split()
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    fresh = MissionSupervisor(SupervisorSettings(), 9.0)
    fresh.load(m.flight, 10.0)
    fresh.sorties(10.0, schedule, m.flight.plan_id)
    assert np.allclose(fresh.positions(10.0), schedule.spots)
    held = MissionSupervisor(SupervisorSettings(), 9.0)
    held.load(m.flight, 10.0)
    from dataclasses import replace

    elsewhere = schedule.spots + np.array([30.0, 0.0, 0.0])
    held.state = replace(held.state, hold=elsewhere)  # as the closed loop holds them where they report
    held.sorties(10.0, schedule, m.flight.plan_id)
    assert np.allclose(held.positions(10.0), elsewhere)
    held.execute(10.0)
    assert np.allclose(held.join.start, elsewhere)  # the take-off starts where they are


def _stream(sup, t):
    """What the stream of ``sup`` said at t (the distance computer's last formation/offsets)."""
    from mission_manager.core.execution.restore import LiveSetpoints

    snap = sup.snapshot(t)
    return LiveSetpoints(sup.positions(t), snap.plan_id, snap.phase, snap.mission_time(t), None, t, snap.time_rate(t))


def test_a_restart_without_a_record_on_the_way_home_holds_then_returns_and_lands_once_the_split_is_in():
    """No state file, the stream RETURNING: held where it was (no jump), the return planned
    again from the hold when the split comes, landing on the spots at the tau reached; the next
    sortie takes off from there. A resume before the split is refused (NO_PLAN)."""
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    m, _, schedule = split()
    sup, t = returning()
    live = _stream(sup, t)
    reached = sup.tau_reached
    assert live.mission_time == pytest.approx(reached)  # a return's stream says the tau reached
    again = MissionSupervisor(SupervisorSettings(), t + 0.5)
    again.adopt(m.flight, t + 0.5, live, "no state file")
    assert again.phase is Phase.RETURNING and "no state file" in again.reason
    assert np.array_equal(again.positions(t + 1.0), live.positions)
    with pytest.raises(CommandRefused) as exc:
        again.resume(t + 1.0)
    assert exc.value.reason_code == Refusal.NO_PLAN
    again.sorties(t + 1.5, schedule, m.flight.plan_id)
    assert again.phase is Phase.RETURNING and again.join is not None and again.sortie == 1
    assert np.array_equal(again.join.start, live.positions)  # from the hold: no jump
    t, step, _ = fly(again, t + 1.5, lambda s, t: s.phase is Phase.LANDED)
    assert step <= SPEED * DT
    assert np.allclose(again.positions(t), schedule.spots) and again.tau_reached == pytest.approx(reached)
    again.resume(t + 1.0)
    assert again.phase is Phase.EXECUTING and again.sortie == 2 and again.join_mission_time == pytest.approx(reached)


def test_a_restart_without_a_record_on_the_ground_stays_landed_at_the_sortie_the_split_says():
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    m, _, schedule = split()
    sup, t = landed()
    live = _stream(sup, t)
    again = MissionSupervisor(SupervisorSettings(), t + 0.5)
    again.adopt(m.flight, t + 0.5, live, "no state file")
    assert again.phase is Phase.LANDED and np.array_equal(again.positions(t + 1.0), live.positions)
    again.update(t + 30.0)  # nothing takes off by itself (no mission.auto_swap)
    again.sorties(t + 30.0, schedule, m.flight.plan_id)
    assert again.phase is Phase.LANDED and again.sortie == 1 and "adopted" in again.reason
    again.resume(t + 31.0)
    assert (
        again.phase is Phase.EXECUTING
        and again.sortie == 2
        and again.join_mission_time == pytest.approx(sup.tau_reached)
    )


def test_a_silent_stream_holds_the_return_home_without_a_jump_and_it_flies_on_after():
    """The watchdog's pause in RETURNING (a fault only: the operator's is refused) ramps the
    return's clock to rest; however long the silence, the setpoints stay where they stopped;
    the resume flies the return on and the fleet lands on its spots."""
    _, _, schedule = split()
    sup, t = returning()
    with pytest.raises(CommandRefused) as exc:
        sup.pause(t, "paused by the operator")
    assert exc.value.reason_code == Refusal.NOT_APPLICABLE
    sup.pause(t, "setpoint stream silent for 1.10 s", fault=True)
    assert sup.phase is Phase.RETURNING and sup.fault
    t, step, _ = fly(sup, t, lambda s, t: s.clock.rate(t) == 0.0 and s.clock.rate_to == 0.0, limit=60.0)
    assert step <= SPEED * DT
    held = sup.positions(t)
    t, _, _ = fly(sup, t, lambda s, t: False, limit=120.0)  # two minutes of silence: nothing moves
    assert np.array_equal(sup.positions(t), held) and sup.phase is Phase.RETURNING
    sup.resume(t)
    assert not sup.fault
    t, step, _ = fly(sup, t, lambda s, t: s.phase is Phase.LANDED)
    assert step <= SPEED * DT and np.allclose(sup.positions(t), schedule.spots)


def test_a_return_planned_after_a_stream_fault_starts_without_it():
    """A stream fault while the adopted fleet is held on its way home (nothing moves) is not the
    return's to resume once the split plans it: the watchdog would otherwise ask a flying return
    to resume again and again."""
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings

    m, _, schedule = split()
    sup, t = returning()
    again = MissionSupervisor(SupervisorSettings(), t + 0.5)
    again.adopt(m.flight, t + 0.5, _stream(sup, t), "no state file")
    again.pause(t + 1.0, "setpoint stream silent for 1.10 s", fault=True)
    assert again.fault and np.array_equal(again.positions(t + 2.0), _stream(sup, t).positions)
    again.sorties(t + 2.0, schedule, m.flight.plan_id)
    assert again.phase is Phase.RETURNING and again.join is not None and not again.fault
