"""The mission clock: tau(t) exact on a ramp, monotone, invertible; ramps that keep the leader's
acceleration within its limit, proved on finite differences of sigma(tau(t))."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission_manager.core.execution.clock import MissionClock, plan_ramp, ramp_acceleration
from mission_manager.core.formation.progress import LeaderReference
from mission_manager.core.trajectory.optimiser import TrajectorySettings, optimise_trajectory

from conftest import rectangle, small_plan


@pytest.fixture(scope="module")
def leader():
    plan = small_plan(rectangle(1200.0, 600.0), 200.0, 50.0)
    settings = TrajectorySettings()
    traj = optimise_trajectory(plan, settings)
    poly = traj.polynomial

    def derivatives(tau):
        return poly.evaluate(tau, 1)[:, :3], poly.evaluate(tau, 2)[:, :3]

    return LeaderReference(poly, traj.segment_lanes, traj.lane_axis_yaw), derivatives, settings


def test_tau_integrates_the_rate_exactly():
    clock = MissionClock(10.0, 5.0, 0.2, 0.9, 4.0)
    t = np.linspace(10.0, 20.0, 100001)
    tau = clock.tau(t)
    rate = clock.rate(t)
    # Trapezoid rule of the rate against the closed form, and the rate against d tau / dt.
    integral = 5.0 + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    assert np.abs(tau - integral).max() < 1e-8
    assert np.abs(np.gradient(tau, t) - rate)[1:-1].max() < 1e-5  # central differences: the kink at the ramp end
    assert clock.tau(14.0) == pytest.approx(5.0 + 4.0 * (0.2 + 0.9) / 2)
    assert clock.rate(20.0) == pytest.approx(0.9)


def test_before_its_start_a_segment_runs_at_its_first_rate():
    clock = MissionClock(10.0, 5.0, 1.0, 0.0, 4.0)
    assert clock.tau(8.0) == pytest.approx(3.0)
    assert clock.rate(8.0) == 1.0


@settings(max_examples=200, deadline=None)
@given(
    st.floats(0, 100),
    st.floats(0, 1),
    st.floats(0, 1),
    st.floats(0, 30),
    st.floats(0.01, 200),
)
def test_time_of_inverts_tau_and_tau_never_decreases(tau0, r0, r1, ramp, target_offset):
    clock = MissionClock(3.0, tau0, r0, r1, ramp, limit=math.inf)
    t = np.linspace(0.0, 300.0, 3001)
    assert np.all(np.diff(clock.tau(t)) >= -1e-12)
    target = tau0 + target_offset
    when = clock.time_of(target)
    if math.isfinite(when):
        assert clock.tau(when) == pytest.approx(target, abs=1e-7)
    else:
        assert clock.tau(1e9) < target  # the rate runs out first


def test_limit_holds_tau_at_the_end():
    clock = MissionClock(0.0, 90.0, 1.0, 1.0, 0.0, limit=100.0)
    assert clock.tau(50.0) == 100.0 and clock.rate(50.0) == 0.0


@pytest.mark.parametrize(("tau0", "r0", "r1"), [(30.0, 1.0, 0.0), (30.0, 0.0, 1.0), (0.0, 0.0, 1.0), (55.0, 0.4, 0.0)])
def test_ramp_keeps_the_leader_within_its_acceleration_on_a_dense_check(leader, tau0, r0, r1):
    ref, derivatives, settings = leader
    poly = ref.polynomial
    delay, duration, peak = plan_ramp(derivatives, tau0, r0, r1, settings.max_acceleration, poly.duration)
    assert peak <= settings.max_acceleration * (1 + 1e-6)
    # Independent check: positions p(t) = sigma(tau(t)) sampled every 5 ms, second differences.
    clock = MissionClock(delay, tau0 + r0 * delay, r0, r1, duration, poly.duration)
    t = np.arange(0.0, delay + duration + 2.0, 0.005)
    p = poly.evaluate(clock.tau(t))[:, :2]
    acc = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / 0.005**2
    assert acc.max() <= settings.max_acceleration * 1.01
    if r0 == 1.0 and r1 == 0.0:
        # A stop from cruise takes about v / a_max (SPEC: 12 m/s at 2.5 m/s^2 takes ~5 s).
        speed = np.linalg.norm(derivatives(np.array([tau0]))[0])
        assert duration == pytest.approx(speed / settings.max_acceleration, rel=0.6)


def test_ramp_acceleration_is_the_norm_of_both_terms(leader):
    ref, derivatives, _ = leader
    # On a straight lane at cruise (sigma'' = 0) a linear stop decelerates at |sigma'| / T.
    tau0 = 40.0
    v, a = derivatives(np.array([tau0]))
    assert np.linalg.norm(a) < 1e-9
    peak = ramp_acceleration(derivatives, tau0, 1.0, 0.0, 5.0, ref.duration)
    assert peak == pytest.approx(np.linalg.norm(v) / 5.0, rel=1e-6)


def test_one_instant_gives_the_bits_of_the_vectorised_clock():
    """The tick's path (plain floats, one instant) against the vectorised one on random clocks
    (ramping up and down, steady, stopped, limited or not) at random times and at the segment's
    own edges (its start, the ramp's end): tau, the rate and the raw tau agree to the bit."""
    rng = np.random.default_rng(1)
    for _ in range(500):
        rates = [0.0, 1.0, float(rng.uniform())]
        clock = MissionClock(
            float(rng.uniform(0.0, 100.0)),
            float(rng.uniform(0.0, 500.0)),
            rates[int(rng.integers(3))],
            rates[int(rng.integers(3))],
            float(rng.choice([0.0, rng.uniform(0.0, 10.0)])),
            float(rng.choice([math.inf, rng.uniform(0.0, 600.0)])),
        )
        times = np.concatenate([rng.uniform(-10.0, 200.0, 20), [clock.start, clock.ramp_end]])
        tau, rate, raw = clock.tau(times), clock.rate(times), clock._raw(times)
        for k, t in enumerate(times.tolist()):
            assert (clock.tau(t), clock.rate(t), clock._raw(t)) == (tau[k], rate[k], raw[k])
            assert type(clock.tau(t)) is float and type(clock.rate(t)) is float
