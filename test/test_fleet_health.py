"""Closing the loop (SPEC section 9) in the core: health from hand-made pose streams, the line
re-spread over N - 1 (exact tiling, eqs. 10-13), the pause when N - 1 cannot cover L, joining
from scattered poses and waiting for the slots, re-admission at resume."""

import math

import numpy as np
import pytest

from mission_manager.core.execution.health import Health, HealthMonitor, HealthSettings
from mission_manager.core.execution.reference import formation_at, formation_offsets
from mission_manager.core.execution.snapshot import Phase
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.law import footprint_intervals, surveillance_layout
from mission_manager.errors import CommandRefused, InspectionRejected, Refusal, Rejection

from factories import mission, supervisor

S = HealthSettings(pose_timeout=2.0, max_tracking_error=25.0, error_timeout=3.0)


# --- health -------------------------------------------------------------------------------


def test_no_pose_at_all_is_open_loop_and_everyone_ok():
    h = HealthMonitor(3, S)
    h.measure(100.0, lambda _t: np.zeros((3, 3)))
    out = h.classify(100.0)
    assert not out.closed_loop and list(out.health) == [Health.OK] * 3


def test_a_stale_stream_is_lagging_then_lost_and_fresh_again_is_ok():
    h = HealthMonitor(2, S)
    for t in np.arange(0.0, 5.0, 0.1):
        h.pose(0, t, [0, 0, 50])
        h.pose(1, t, [10, 0, 50])
    h.measure(5.0, lambda _t: np.array([[0, 0, 50], [10, 0, 50]]))
    assert list(h.classify(5.0).health) == [Health.OK, Health.OK]
    # UAV 2 stops reporting at t = 4.9: half the timeout later it is LAGGING, past it LOST
    for t in np.arange(5.0, 8.0, 0.1):
        h.pose(0, t, [0, 0, 50])
    assert h.classify(5.8).health[1] == Health.OK
    assert h.classify(6.0).health[1] == Health.LAGGING
    out = h.classify(6.95)
    assert out.health[1] == Health.LOST and "old" in out.reasons[1] and out.health[0] == Health.OK
    h.pose(1, 7.0, [10, 0, 50])
    assert h.classify(7.0).health[1] == Health.OK  # recovered: the supervisor decides on re-admission


def test_tracking_error_lags_then_loses_after_error_timeout_and_a_break_restarts_the_count():
    h = HealthMonitor(1, S)
    expected = np.array([[0.0, 0.0, 50.0]])
    for t in np.arange(0.0, 10.0, 0.1):
        off = 30.0 if not (4.0 <= t < 4.5) else 0.0  # 30 m off track, back on track for 0.5 s at t = 4
        h.pose(0, t, expected[0] + [off, 0, 0])
        h.measure(t, lambda _t: expected)
        state = h.classify(t).health[0]
        if t < 2.95:
            assert state == Health.LAGGING, t
        elif 3.05 < t < 4.0:
            assert state == Health.LOST, t
        elif 4.0 <= t < 4.5:
            assert state == Health.OK, t
        elif 4.55 < t < 7.45:
            assert state == Health.LAGGING, t
        elif t > 7.55:
            assert state == Health.LOST, t


def test_a_uav_that_never_reports_is_lost_once_the_others_have_for_the_timeout():
    h = HealthMonitor(3, S)
    h.pose(0, 10.0, [0, 0, 50])
    h.pose(1, 10.0, [1, 0, 50])
    assert h.classify(11.2).health[2] == Health.LAGGING
    assert h.classify(12.5).health[2] == Health.LOST
    assert "no pose" in h.classify(12.5).reasons[2]


def test_the_error_is_measured_at_the_pose_stamp_not_at_its_late_arrival():
    """A pose delivered 2 s late (a loaded link, a fast simulation) of a UAV exactly on its
    moving setpoint is on track; with a clock off by more than the timeout, arrival time is used."""
    h = HealthMonitor(1, S)
    moving = lambda t: np.array([[10.0 * t, 0.0, 50.0]])  # noqa: E731  10 m/s
    for t in np.arange(0.0, 10.0, 0.1):
        h.pose(0, t + 1.9, moving(t)[0], stamp=t)
        h.measure(t + 1.9, moving)
        assert h.classify(t + 1.9).health[0] == Health.OK
    h2 = HealthMonitor(1, S)
    for t in np.arange(0.0, 10.0, 0.1):
        h2.pose(0, t, moving(t - 3.0)[0], stamp=t - 1000.0)  # 30 m behind, stamps from another epoch
        h2.measure(t, moving)
    assert h2.classify(10.0).health[0] == Health.LOST


def test_nan_poses_count_as_missing():
    h = HealthMonitor(1, S)
    h.pose(0, 0.0, [0, 0, 50])
    for t in np.arange(0.1, 3.0, 0.1):
        h.pose(0, t, [math.nan, 0, 50])
    assert h.classify(3.0).health[0] == Health.LOST


# --- the line of N - 1 (exact) --------------------------------------------------------------


@pytest.mark.parametrize(("n", "lost"), [(3, 0), (5, 2), (7, 6), (7, 3)])
def test_the_active_uavs_tile_the_swath_edge_to_edge_at_eqs_10_13_altitudes(n, lost):
    swath = 240.0
    active = np.ones(n, bool)
    active[lost] = False
    layout = surveillance_layout(n, swath, 0, active)
    iv = footprint_intervals(layout.targets, swath, 0)[active]
    assert iv[0, 0] == pytest.approx(-swath / 2, abs=1e-9) and iv[-1, 1] == pytest.approx(swath / 2, abs=1e-9)
    np.testing.assert_allclose(iv[1:, 0], iv[:-1, 1], atol=1e-9)  # edge to edge, no gap, no overlap
    np.testing.assert_allclose(np.diff(iv, axis=1)[:, 0], swath / (n - 1))
    plan = mission(**{"fleet.size": n, "quality.coverage_length": swath})
    off = formation_offsets(plan.flight, 100.0, layout.targets, layout.assigned, 0)
    cam = plan.config.camera
    np.testing.assert_allclose(off.altitudes[active], swath / (n - 1) / (2 * math.tan(cam.horizontal_fov / 2)))
    # centres L/(N-1) apart across track (eqs. 10-13 with N - 1)
    across = np.array([math.sin(off.formation_yaw), -math.cos(off.formation_yaw)])
    x = off.positions[active, :2] @ across
    np.testing.assert_allclose(np.abs(np.diff(x)), swath / (n - 1), atol=1e-6)


# --- the supervisor with poses -------------------------------------------------------------


def _fly(sup, t0, t1, dt=0.1, drop=None, at=math.inf, offset=None):
    """Advance with perfect tracking (poses = the formation's positions) except UAV ``drop``
    (0-based), whose poses stop at ``at``; returns the positions sampled (k, N, 3)."""
    h = HealthMonitor(len(sup.active), S)
    if offset is not None:
        h.closed_since = t0
    samples = []
    for t in np.arange(t0, t1, dt):
        t = float(t)
        pos = sup.positions(t)
        for i in range(len(pos)):
            if i != drop or t < at:
                h.pose(i, t, pos[i] if offset is None else offset[i])
        h.measure(t, lambda when, t=t, pos=pos: pos if abs(when - t) < 1e-9 else sup.positions(when))
        sup.observe(t, h.classify(t), h.position.copy())
        sup.update(t)
        samples.append(pos)
    return np.array(samples), h


def _started(**overrides):
    plan = mission(**overrides)
    sup = supervisor(plan, now=10.0)
    sup.execute(10.0)
    _fly(sup, 10.0, 60.0)
    assert sup.phase is Phase.EXECUTING and sup.join is None, sup.reason
    return plan, sup


def test_a_lost_uav_leaves_the_line_and_the_rest_re_spread_without_a_jump():
    plan, sup = _started()
    n = plan.config.fleet_size
    samples, _ = _fly(sup, 60.0, 200.0, drop=2, at=70.0)
    assert not sup.active[2] and sup.active.sum() == n - 1
    assert "re-forming" in sup.reason or "lost" in sup.reason
    tau = sup.tau(200.0)
    lengths = sup.transition.lengths(tau)
    np.testing.assert_allclose(lengths[sup.active], plan.config.swath / (n - 1))
    assert lengths[2] == 0.0
    steps = np.linalg.norm(np.diff(samples, axis=0), axis=2)
    assert steps.max() < 0.1 * plan.config.trajectory.max_speed * 1.5  # no jump at any 0.1 s step
    held = samples[-1][2]
    np.testing.assert_allclose(samples[-200:, 2], np.broadcast_to(held, (200, 3)))  # the lost one holds
    snap = sup.snapshot(200.0)
    assert snap.fleet.health[2] == Health.LOST and not snap.fleet.active[2]
    f = formation_at(plan.flight, snap, 200.0)
    assert list(f.active) == list(sup.active)


def test_a_loss_heard_late_takes_the_lost_setpoint_to_its_hold_within_v_i_never_a_jump():
    """The distance computer hears of a loss a delivery's latency after the supervisor decided it
    (0.15 s here; 0.13 s on a loaded machine failed the DDS fleet test with a 1.33 m step): it
    streamed the law meanwhile, so the hold, where the law had the UAV at the supervisor's tick,
    is behind its last setpoint. ``slew_held`` takes the setpoint there at v_i: every step within
    v_i dt, the hold reached exactly, the others as the law has them."""
    from mission_manager.core.execution.reference import slew_held

    plan, sup = _started()
    before = sup.snapshot(60.0)  # the state the stream still has while the loss is on its way
    _fly(sup, 60.0, 80.0, drop=2, at=65.0)
    assert not sup.active[2]
    after = sup.snapshot(80.0)
    hold = sup.lost_hold[2]
    grid = np.arange(65.0, 80.0, 0.001)
    law = np.array([formation_at(plan.flight, before, float(t)).offsets.positions[2] for t in grid])
    t_lost = float(grid[np.argmin(np.linalg.norm(law - hold, axis=1))])  # the supervisor's tick
    speeds = plan.flight.agent_max_speeds
    latency, dt = 0.15, 0.05
    previous, raw_steps, steps, sent = None, [], [], []
    for t in np.arange(t_lost - 0.5, t_lost + 1.0, dt):
        snap = before if t < t_lost + latency else after
        raw = formation_at(plan.flight, snap, float(t))
        out = slew_held(raw, previous, speeds, dt)
        if previous is not None:
            raw_steps.append(np.linalg.norm(raw.offsets.positions[2] - previous[2]))
            steps.append(np.linalg.norm(out.offsets.positions - previous, axis=1))
        if snap is after:
            active = sup.active
            np.testing.assert_array_equal(out.offsets.positions[active], raw.offsets.positions[active])
        previous = out.offsets.positions
        sent.append(previous[2])
    steps = np.array(steps)
    assert max(raw_steps) > speeds[2] * dt + 0.5  # taken at once, the hold would be a jump (SPEC 8)
    assert steps[:, 2].max() <= speeds[2] * dt * (1 + 1e-9)
    np.testing.assert_array_equal(sent[-1], hold)  # there, exactly, within a few ticks
    assert steps[-5:, 2].max() == 0.0


def test_the_mission_pauses_when_n_minus_1_would_break_max_altitude():
    alt4 = float(mission().config.camera.altitude(mission().config.swath / 4))  # 4 UAVs over L
    plan = mission(**{"limits.max_altitude": round(alt4 - 1.0, 3)})
    sup = supervisor(plan, now=10.0)
    sup.execute(10.0)
    _fly(sup, 10.0, 60.0)
    _fly(sup, 60.0, 100.0, drop=0, at=65.0)
    assert sup.phase in (Phase.PAUSING, Phase.PAUSED) and "max_altitude" in sup.reason, sup.reason
    assert sup.active.sum() == 4
    with pytest.raises(CommandRefused) as info:
        for t in np.arange(100.0, 130.0, 0.5):
            sup.update(float(t))
        sup.resume(130.0)
    assert info.value.reason_code == Refusal.NO_FLEET
    # UAV 1 reports again at its hold, on track: the resume re-admits it and the five go on
    h = HealthMonitor(len(sup.active), S)
    for t in np.arange(130.0, 133.0, 0.1):
        pos = sup.positions(float(t))
        for i in range(len(pos)):
            h.pose(i, float(t), pos[i])
        h.measure(float(t), sup.positions)
        sup.observe(float(t), h.classify(float(t)), h.position.copy())
    line = sup.resume(133.0)
    assert sup.active.all() and "re-admitted" in line and sup.phase is Phase.EXECUTING


def _request_ahead(sup, t, distance=450.0, across=60.0, **kw):
    from mission_manager.core.formation.progress import ahead_of

    f = formation_at(sup.plan, sup.snapshot(t), t).offsets
    p = sup.progress(t)
    centre = ahead_of(f.leader[0], f.leader[1], f.formation_yaw, p.lane, distance, across)
    return sup.request(InspectionRequest(centre, 40.0, **kw), t)


def test_the_mission_pauses_when_n_minus_1_would_break_max_gsd():
    cam = mission().config.camera
    gsd4 = float(cam.gsd(mission().config.swath / 4))
    plan = mission(**{"quality.max_gsd": gsd4 * 0.99})  # 5 UAVs fit, 4 would image too coarse
    sup = supervisor(plan, now=10.0)
    sup.execute(10.0)
    _fly(sup, 10.0, 60.0)
    _fly(sup, 60.0, 80.0, drop=1, at=62.0)
    assert sup.phase in (Phase.PAUSING, Phase.PAUSED) and "max_gsd" in sup.reason, sup.reason


def test_an_inspection_that_loses_a_uav_ends_and_requests_use_the_line_left():
    plan, sup = _started()
    acc = _request_ahead(sup, 60.0, count=2)
    assert sup.inspection is not None and 4 in acc.inspection.assigned_ids
    _fly(sup, 60.0, 75.0, drop=4, at=62.0)
    assert not sup.active[4] and sup.inspection is None
    with pytest.raises(InspectionRejected) as info:
        _request_ahead(sup, 75.0, count=2)
    assert info.value.rule == Rejection.BUSY  # re-forming
    _fly(sup, 75.0, 120.0, drop=4, at=0.0)
    with pytest.raises(InspectionRejected) as info:
        _request_ahead(sup, 120.0, 300.0, agent_ids=(4, 5))
    assert info.value.rule == Rejection.AGENT_INACTIVE
    acc = _request_ahead(sup, 120.0, 300.0, 1.0, count=2)  # planned over the four left: UAV 5 covers nothing
    assert 5 not in acc.inspection.assigned_ids and acc.inspection.layout.targets[4] == 0.0
    lengths = acc.inspection.layout.targets
    assert lengths.sum() == pytest.approx(plan.config.swath)
    iv = footprint_intervals(lengths, plan.config.swath, acc.inspection.side)[sup.active]
    np.testing.assert_allclose(iv[1:, 0], iv[:-1, 1], atol=1e-9)


def test_scattered_start_poses_join_their_slots_layered_within_cruise_speed():
    plan = mission()
    sup = supervisor(plan, now=10.0)
    n = plan.config.fleet_size
    rng = np.random.default_rng(4)
    scattered = np.column_stack([rng.uniform(-300, 300, n), rng.uniform(-300, 300, n), rng.uniform(0, 5, n)])
    _fly(sup, 10.0, 12.0, offset=scattered)
    np.testing.assert_allclose(sup.hold, scattered)  # READY: holds where the fleet reports
    sup.execute(12.0)
    join = sup.join
    assert join is not None
    np.testing.assert_allclose(join.start, scattered)
    u = np.linspace(0, join.duration, 4001)
    pos, vel, _ = join.state(u)
    assert np.linalg.norm(vel[..., :2], axis=2).max() <= plan.config.trajectory.cruise_speed * (1 + 1e-9)
    start_sep = min(np.linalg.norm(scattered[i] - scattered[j]) for i in range(n) for j in range(i))
    goal_sep = min(np.linalg.norm(join.goal[i] - join.goal[j]) for i in range(n) for j in range(i))
    bound = min(start_sep, goal_sep, sup.settings.join_layer_spacing)
    for i in range(n):
        for j in range(i):
            assert np.linalg.norm(pos[:, i] - pos[:, j], axis=1).min() >= bound - 1e-6
    np.testing.assert_allclose(pos[-1], join.goal)


def test_the_clock_waits_for_the_slots_then_goes_on_without_the_late_one():
    plan = mission()
    sup = supervisor(plan, now=10.0, join_timeout=10.0)
    n = plan.config.fleet_size
    h = HealthMonitor(n, S)
    start = sup.positions(10.0) + np.array([0.0, 0.0, 0.0])
    start[:, 0] -= 100.0
    for i in range(n):
        h.pose(i, 10.0, start[i])
    sup.observe(10.0, h.classify(10.0), h.position.copy())
    sup.execute(10.0)
    end = 10.0 + sup.join.duration
    t = 10.0
    while t < end + 30.0:
        t += 0.1
        pos = sup.positions(t)
        for i in range(n):
            late = i == 1 and sup.join is not None and t >= end - 5.0
            h.pose(i, t, sup.join.goal[1] + [20.0, 0.0, 0.0] if late else pos[i])  # 20 m short: OK, not in its slot
        sup.observe(t, h.classify(t), h.position.copy())
        sup.update(t)
        if end + 1.0 < t < end + 9.0:
            assert sup.join is not None and sup.tau(t) == sup.join_mission_time and "waiting" in sup.reason
    assert sup.join is None and sup.phase is Phase.EXECUTING
    assert not sup.active[1] and sup.active.sum() == n - 1
    assert sup.tau(t) > 0.0


def test_a_recovered_uav_is_re_admitted_at_resume_through_a_join():
    plan, sup = _started()
    n = plan.config.fleet_size
    _, h = _fly(sup, 60.0, 120.0, drop=1, at=62.0)
    assert not sup.active[1]
    sup.pause(120.0)
    for t in np.arange(120.0, 160.0, 0.1):
        sup.update(float(t))
    assert sup.phase is Phase.PAUSED
    hold = sup.lost_hold[1].copy()
    for t in np.arange(160.0, 163.0, 0.1):  # UAV 2 reports again, at its hold
        pos = sup.positions(float(t))
        for i in range(n):
            h.pose(i, float(t), pos[i] if i != 1 else hold)
        h.measure(float(t), sup.positions)
        sup.observe(float(t), h.classify(float(t)), h.position.copy())
    assert not sup.active[1]  # never pulled back mid-pause
    line = sup.resume(163.0)
    assert sup.active.all() and "re-admitted" in line and sup.join is not None
    np.testing.assert_allclose(sup.join.start[1], hold)
    np.testing.assert_allclose(sup.transition.lengths(sup.tau(163.0)), plan.config.swath / n)
