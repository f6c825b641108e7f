"""Joining (SPEC sections 8, 9): from scattered poses every UAV reaches its slot, within the
cruise speed and its climb and descent rates, each on its own layer."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission_manager.core.formation.join import MIN_MOVE, plan_join
from mission_manager.core.mission.envelope import Envelope

ENV = Envelope()
SPACING = 5.0


def scattered(n, seed):
    rng = np.random.default_rng(seed)
    start = np.column_stack([rng.uniform(-2000, 2000, n), rng.uniform(-2000, 2000, n), rng.uniform(12, 110, n)])
    goal = np.column_stack([np.linspace(0, 300, n), np.full(n, 50.0), np.full(n, 93.0)])
    return start, goal


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 12), st.integers(0, 10_000))
def test_every_uav_reaches_its_slot_within_its_bounds(n, seed):
    start, goal = scattered(n, seed)
    join = plan_join(start, goal, ENV, cruise_speed=10.0, spacing=SPACING)
    u = np.linspace(0.0, join.duration, 4001)
    pos, vel, acc = join.state(u)
    assert np.allclose(pos[0], start) and np.allclose(pos[-1], goal)
    assert np.abs(vel[0]).max() == 0.0 and np.abs(vel[-1]).max() < 1e-9  # from rest to rest
    horizontal = np.linalg.norm(vel[:, :, :2], axis=2)
    assert horizontal.max() <= 10.0 * (1 + 1e-9)  # no faster than cruise
    assert vel[:, :, 2].max() <= ENV.max_climb_rate * (1 + 1e-9)
    assert -vel[:, :, 2].min() <= ENV.max_descent_rate * (1 + 1e-9)
    assert np.linalg.norm(acc, axis=2).max() <= ENV.max_agent_acceleration * (1 + 1e-9)
    assert pos[:, :, 2].min() >= ENV.min_altitude - 1e-9 and pos[:, :, 2].max() <= ENV.max_altitude + 1e-9


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 12), st.integers(0, 10_000))
def test_no_two_transit_paths_closer_than_the_layer_spacing_at_one_height(n, seed):
    """While anybody moves horizontally, every agent is on a layer of its own, SPACING apart."""
    start, goal = scattered(n, seed)
    join = plan_join(start, goal, ENV, cruise_speed=10.0, spacing=SPACING)
    u = np.linspace(0.0, join.duration, 3001)
    pos, vel, _ = join.state(u)
    level = np.linalg.norm(vel[:, :, :2], axis=2).max(axis=1) > 0.0
    z = pos[level][:, :, 2]
    gaps = np.abs(z[:, :, None] - z[:, None, :]) + np.eye(n)[None] * 1e9
    assert gaps.min() >= SPACING - 1e-9
    assert len(np.unique(np.round(join.layers, 6))) == n


def test_already_in_place_needs_no_join():
    _, goal = scattered(5, 1)
    assert plan_join(goal + MIN_MOVE / 4, goal, ENV, 10.0) is None


def test_layers_fit_between_the_altitude_bounds():
    start, goal = scattered(12, 3)
    env = Envelope(min_altitude=80.0, max_altitude=110.0)
    goal[:, 2] = 100.0
    join = plan_join(start, goal, env, 10.0, spacing=5.0)
    assert join.layers.min() >= 80.0 and join.layers.max() <= 110.0
    assert np.diff(np.sort(join.layers)).min() == pytest.approx(30.0 / 11)


def test_a_join_never_flies_faster_than_the_continuity_bound_v_i():
    """The join is part of the setpoint stream: no agent faster than its v_i
    (agent_max_speeds), even where the plan's cruise speed is higher (test/config/nofly_join.yaml:
    cruise 15 m/s, v_i 11.44 m/s; the join reached 15 m/s before)."""
    from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
    from mission_manager.core.planning.config import load_parameters, mission_config
    from mission_manager.core.planning.plan import plan_mission

    from dds import TEST_DIR
    from factories import load

    f = plan_mission(mission_config(load_parameters(TEST_DIR / "config" / "nofly_join.yaml"))).flight
    assert f.cruise_speed > f.agent_max_speeds.max()  # the case that broke the bound
    taus = np.linspace(0.0, f.duration * 0.999, 4000)
    xy = f.reference.polynomial.evaluate(taus)[:, :2]
    beyond = float(taus[np.argmin(np.hypot(xy[:, 0] - 150.0, xy[:, 1] - 50.0))])
    sup = MissionSupervisor(SupervisorSettings(), 0.0)
    load(sup, f, 100.0)
    sup.execute(100.5, f.plan_id, beyond)
    assert sup.join is not None
    dt = 0.01
    ts = np.arange(100.5, 100.5 + sup.join.duration + 1.0, dt)
    positions = []
    for t in ts:
        sup.update(float(t))
        positions.append(sup.positions(float(t)))
    speed = np.linalg.norm(np.diff(np.array(positions), axis=0), axis=2) / dt
    assert (speed.max(axis=0) <= f.agent_max_speeds * (1 + 1e-9)).all(), speed.max(axis=0)


@pytest.mark.parametrize("rho", [0.05, 0.2, 0.5])
def test_the_cruise_shape_is_smooth_from_rest_to_rest_with_its_stated_peaks_and_integral(rho):
    from mission_manager.core.trajectory.profile import PEAK_SPEED, cruise_shape, cruise_speed_squared

    u = np.linspace(0.0, 1.0, 400_001)
    s, ds, dds = cruise_shape(u, rho)
    du = u[1] - u[0]
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0, abs=1e-15)
    assert ds[0] == 0.0 and ds[-1] == 0.0 and dds[0] == 0.0 and abs(dds[-1]) < 1e-12  # rest, no jolt
    # each derivative is the dense slope of the one before (trapezoids), so nothing jumps
    assert np.allclose(np.diff(s) / du, 0.5 * (ds[1:] + ds[:-1]), atol=1e-8)
    assert np.allclose(np.diff(ds) / du, 0.5 * (dds[1:] + dds[:-1]), atol=1e-5)
    assert ds.max() == pytest.approx(1.0 / (1.0 - rho))
    assert np.abs(dds).max() == pytest.approx(PEAK_SPEED / (rho * (1.0 - rho)), rel=1e-6)
    assert np.trapezoid(ds**2, u) == pytest.approx(cruise_speed_squared(rho), rel=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_cruise_join_keeps_every_bound_and_beats_the_rest_to_rest_one_on_a_long_transit(seed):
    rng = np.random.default_rng(seed)
    n = 5
    start = np.column_stack([rng.uniform(-30, 30, n), rng.uniform(-30, 30, n), np.zeros(n)])
    goal = np.column_stack([np.full(n, 3000.0) + np.arange(n) * 40.0, np.full(n, 1500.0), np.full(n, 60.0)])
    cruise, slow = (plan_join(start, goal, ENV, 10.0, SPACING, cruise=c) for c in (True, False))
    assert cruise.ramps is not None and cruise.ramps[1] > 0.0
    d = np.linalg.norm(goal[:, :2] - start[:, :2], axis=1).max()
    a = ENV.max_agent_acceleration
    # the level leg: D / v + 1.875 v / a, against 1.875 D / v rest to rest
    assert cruise.durations[1] == pytest.approx(d / 10.0 + 1.875 * 10.0 / a)
    assert slow.durations[1] == pytest.approx(1.875 * d / 10.0)
    u = np.linspace(0.0, cruise.duration, 200_001)
    pos, vel, acc = cruise.state(u)
    assert np.allclose(pos[0], start) and np.allclose(pos[-1], goal)
    assert np.abs(vel[0]).max() == 0.0 and np.abs(vel[-1]).max() < 1e-9
    assert np.linalg.norm(vel[:, :, :2], axis=2).max() <= 10.0 * (1 + 1e-9)
    assert np.linalg.norm(acc, axis=2).max() <= a * (1 + 1e-9)
    step = np.linalg.norm(np.diff(pos, axis=0), axis=2).max()
    assert step <= 10.0 * (u[1] - u[0]) * (1 + 1e-6)  # no jump
    # at the cruise the longest agent flies at the cruise speed
    assert np.linalg.norm(vel[:, :, :2], axis=2).max() == pytest.approx(10.0, rel=1e-6)


def test_a_short_leg_stays_rest_to_rest_with_or_without_cruise():
    start = np.array([[0.0, 0.0, 50.0], [10.0, 0.0, 50.0]])
    goal = np.array([[40.0, 0.0, 50.0], [50.0, 0.0, 50.0]])  # 40 m: below 1.875 v^2 / a = 75 m
    a, b = (plan_join(start, goal, ENV, 10.0, SPACING, cruise=c) for c in (True, False))
    assert a.ramps is None and np.array_equal(a.durations, b.durations)


@pytest.mark.parametrize("s", [0.0, 1e-300, 1e-12, 0.004, 0.2, 0.5, 0.5 + 1e-12, 0.73, 1.0 - 1e-9, 1.0])
def test_the_minimum_jerk_inverse_is_the_root_of_the_shape_and_a_bisections(s):
    """Newton's u against a 60-step bisection of the shape (the reference), and s(u) = s."""
    from mission_manager.core.trajectory.profile import minimum_jerk, minimum_jerk_inverse

    u = float(minimum_jerk_inverse(np.array([s]))[0])
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(minimum_jerk(np.array([mid]))[0][0]) < s else (lo, mid)
    assert 0.0 <= u <= 1.0
    assert abs(float(minimum_jerk(np.array([u]))[0][0]) - s) <= 1e-15  # a few units of the last place
    if 1e-6 <= s <= 1.0 - 1e-6:  # near 0 and 1 many u give the same s in floating point
        assert u == pytest.approx(0.5 * (lo + hi), abs=1e-9)
