"""Transitions between layouts (SPEC section 8, physical envelope): footprints tile at every
instant, every agent within its climb, descent and horizontal speed bounds, the inspection
layout reached before the area, the paper's first-order dynamics still available."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission_manager.core.execution.reference import formation_at
from mission_manager.core.formation import law as formation
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.core.formation.transition import Profile

from factories import mission, paper_mission, run, supervisor


@settings(max_examples=300, deadline=None)
@given(
    st.floats(0.0, 1.0),
    st.floats(-0.05, 0.05),
    st.sampled_from([0.0, 1.0]),
    st.floats(0.005, 0.1),
    st.floats(0.0005, 0.02),
)
def test_profile_reaches_its_target_with_continuous_bounded_rate(value, rate, target, v_max, a_max):
    rate = max(-v_max, min(v_max, rate))
    p = Profile(0.0, value, rate, target, v_max, a_max)
    t = np.linspace(0.0, p.end + 5.0, 4001)
    lam, lam_rate = p.at(t)
    assert lam[-1] == pytest.approx(target) and lam_rate[-1] == 0.0
    assert np.abs(lam_rate).max() <= v_max * (1 + 1e-9)
    dt = t[1] - t[0]
    assert np.abs(np.diff(lam_rate)).max() <= a_max * dt * (1 + 1e-6) + 1e-12  # no jump in rate
    assert lam_rate[0] == pytest.approx(rate, abs=a_max * dt + 1e-12)
    # lambda is the integral of its rate (no jump in lambda either): exact for a constant
    # acceleration, within a_max dt^2 where a phase ends inside a sample interval.
    assert np.abs(np.diff(lam) - 0.5 * (lam_rate[1:] + lam_rate[:-1]) * dt).max() <= a_max * dt * dt + 1e-12


def schedule(plan, ahead=800.0, offset=80.0, count=3, length=60.0, **settings):
    """A supervisor flying ``plan`` with an inspection requested at node time 30 s."""
    sup = supervisor(plan, **settings)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f = sup.positions(30.0).mean(axis=0)
    p = sup.progress(30.0)
    centre = ahead_of(f[0], f[1], p.formation_yaw, p.lane, ahead, offset)
    acc = sup.request(InspectionRequest(centre, length, count=count), 30.0)
    return sup, acc.inspection


def sample(plan, sup, insp, dt=0.05, after=120.0):
    """Positions, lengths and mission times every dt from the request to the return."""
    t_end = sup.clock.time_of(insp.far_time) + after
    out = []
    t = 30.0
    while t < t_end:
        t += dt
        sup.update(t)
        f = formation_at(plan.flight, sup.snapshot(t), t)
        out.append((t, f.mission_time, f.offsets.positions.copy(), f.offsets.lengths.copy(), f.offsets.formation_yaw))
    return out


@pytest.mark.parametrize("which", ["edge", "inside"])
def test_footprints_tile_at_every_instant_of_both_transitions(which):
    plan = mission()
    L = plan.config.swath
    offset = 80.0 if which == "edge" else 20.0
    sup, insp = schedule(plan, offset=offset)
    samples = sample(plan, sup, insp)
    moving = 0
    for _, _, pos, lengths, yaw in samples:
        # Exact interval check from the published positions and lengths alone.
        across = formation.across_axis(yaw)
        x = pos[:, :2] @ across
        iv = np.stack([x - lengths / 2, x + lengths / 2], axis=1)
        assert np.allclose(iv[1:, 0], iv[:-1, 1], atol=1e-6)  # edge to edge
        assert iv[-1, 1] - iv[0, 0] >= L - 1e-6  # the whole swath
        moving += not np.allclose(lengths, L / len(lengths))
    assert moving > 100  # the transitions were sampled while they moved


def test_every_agent_within_its_climb_descent_and_speed_bounds():
    plan = mission()
    env = plan.config.geometry.envelope
    sup, insp = schedule(plan)
    samples = sample(plan, sup, insp)
    t = np.array([s[0] for s in samples])
    pos = np.array([s[2] for s in samples])
    vz = np.diff(pos[:, :, 2], axis=0) / np.diff(t)[:, None]
    assert vz.max() <= env.max_climb_rate * (1 + 1e-6)
    assert -vz.min() <= env.max_descent_rate * (1 + 1e-6)
    assert vz.max() >= 0.5 * env.max_climb_rate or -vz.min() >= 0.5 * env.max_descent_rate  # paced by them
    vh = np.linalg.norm(np.diff(pos[:, :, :2], axis=0), axis=2) / np.diff(t)[:, None]
    assert vh.max() <= env.max_agent_speed * (1 + 1e-3)
    z = pos[:, :, 2]
    assert z.min() >= env.min_altitude and z.max() <= env.max_altitude


@pytest.mark.parametrize(
    ("offset", "count", "length"),
    [(-60.0, 3, 150.0), (-120.0, 2, 60.0), (80.0, 3, 60.0)],  # the first two flew 12.52 and 11.95 m/s before
)
def test_no_layout_change_flies_an_agent_faster_than_its_v_i(offset, count, length):
    """The continuity bound's v_i (the plan's agent_max_speeds) holds through the way in and
    the return, in 3-D (the hardening issue: a return flew 15 m/s against v_i = 11.95)."""
    plan = mission()
    sup, insp = schedule(plan, offset=offset, count=count, length=length)
    samples = sample(plan, sup, insp, dt=0.05)
    t = np.array([s[0] for s in samples])
    pos = np.array([s[2] for s in samples])
    v = np.linalg.norm(np.diff(pos, axis=0), axis=2) / np.diff(t)[:, None]
    assert (v.max(axis=0) <= plan.flight.agent_max_speeds * (1 + 1e-3)).all(), v.max(axis=0)


def test_assigned_uavs_at_inspection_altitude_before_the_near_edge():
    plan = mission()
    sup, insp = schedule(plan)
    samples = sample(plan, sup, insp)
    taus = np.array([s[1] for s in samples])
    z = np.array([s[2][:, 2] for s in samples])
    target = plan.config.camera.altitude(insp.layout.targets)
    assigned = insp.layout.assigned
    over_area = (taus >= insp.near_time) & (taus <= insp.far_time)
    assert over_area.any()
    assert np.abs(z[over_area][:, assigned] - target[assigned]).max() < 1e-6
    # The transition starts no earlier than it has to: the lead distance (50 m) plus its duration.
    assert insp.transition_end <= insp.near_time
    assert insp.near_time - insp.transition_end == pytest.approx(50.0 / 10.0, abs=0.1)


def test_paper_case_transition_timed_by_the_slowest_climb():
    plan = paper_mission()
    _, insp = schedule(plan, ahead=1500.0, offset=202.5, count=5, length=135.0)
    # The 2 unassigned UAVs climb 93.04 -> 250.7 m at 3 m/s: the profile is at least 52.5 s long.
    climb = plan.config.camera.altitude(insp.layout.targets[0]) - plan.config.surveillance_altitude
    assert climb == pytest.approx(250.7 - 93.04, abs=0.1)
    assert insp.transition_end - insp.transition_start >= climb / 3.0


def test_cancel_mid_transition_returns_without_a_jump():
    plan = mission()
    sup, insp = schedule(plan)
    t_mid = sup.clock.time_of(0.5 * (insp.transition_start + insp.transition_end))
    run(sup, 30.0, t_mid)
    before = formation_at(plan.flight, sup.snapshot(t_mid), t_mid).offsets.positions
    sup.cancel(t_mid)
    after = formation_at(plan.flight, sup.snapshot(t_mid), t_mid).offsets.positions
    assert np.abs(after - before).max() < 1e-9
    samples = sample(plan, sup, insp, after=60.0)
    z = np.array([s[2][:, 2] for s in samples])
    t = np.array([s[0] for s in samples])
    vz = np.diff(z, axis=0) / np.diff(t)[:, None]
    env = plan.config.geometry.envelope
    assert vz.max() <= env.max_climb_rate * (1 + 1e-6) and -vz.min() <= env.max_descent_rate * (1 + 1e-6)
    assert np.allclose(samples[-1][3], plan.config.swath / plan.config.fleet_size)


def test_paper_mode_switches_the_targets_on_acceptance():
    plan = mission()
    sup, insp = schedule(plan, transition="paper", lead_distance=0.0)
    assert math.isinf(sup.transition.profile.max_rate)
    start = sup.tau(30.0 + sup.settings.clock_lead)  # announced ahead, as every change
    assert insp.transition_start == pytest.approx(start)
    assert sup.transition.lengths(start + 0.01) == pytest.approx(insp.layout.targets)


LONG_LANE = {"area.polygon": [0.0, 0.0, 5000.0, 0.0, 5000.0, 600.0, 0.0, 600.0]}


@settings(max_examples=12, deadline=None)
@given(st.floats(-95.0, 95.0), st.floats(20.0, 120.0), st.integers(1, 3))
def test_random_requests_are_refused_with_a_code_or_flown_within_the_envelope(offset, length, count):
    """The DDS test's requests, drawn at random (no assume: every draw checks something): 300 m
    ahead on a 5 km lane, each is refused with its code and nothing changes, or flown with every
    agent within its climb and descent rates and the altitude bounds, the line tiling."""
    from mission_manager.errors import InspectionRejected, Rejection

    plan = mission(**LONG_LANE)
    env = plan.config.geometry.envelope
    try:
        sup, insp = schedule(plan, ahead=300.0, offset=offset, count=count, length=length)
    except InspectionRejected as exc:
        assert exc.rule is not Rejection.ACCEPTED and str(exc)
        return
    samples = sample(plan, sup, insp, dt=0.2, after=30.0)
    t = np.array([s[0] for s in samples])
    pos = np.array([s[2] for s in samples])
    vz = np.diff(pos[:, :, 2], axis=0) / np.diff(t)[:, None]
    assert vz.max() <= env.max_climb_rate * (1 + 1e-6) and -vz.min() <= env.max_descent_rate * (1 + 1e-6)
    z = pos[:, :, 2]
    assert z.min() >= env.min_altitude - 1e-9 and z.max() <= env.max_altitude + 1e-9
    L = plan.config.swath
    for _, _, p, lengths, yaw in samples[::5]:
        x = p[:, :2] @ np.array([math.sin(yaw), -math.cos(yaw)])
        iv = np.stack([x - lengths / 2, x + lengths / 2], axis=1)
        assert np.allclose(iv[1:, 0], iv[:-1, 1], atol=1e-6) and iv[-1, 1] - iv[0, 0] >= L - 1e-6


@pytest.mark.parametrize(("offset", "length", "count"), [(-95.0, 20.0, 1), (10.0, 90.0, 3), (60.0, 60.0, 2)])
def test_the_dds_tests_requests_are_valid_where_they_are_asked(offset, length, count):
    """test_envelope_dds asserts these are accepted and flown as a change of layout: so they are,
    in the core, 300 m ahead (none is the surveillance layout again)."""
    plan = mission(**LONG_LANE)
    _, insp = schedule(plan, ahead=300.0, offset=offset, count=count, length=length)
    assert insp.assigned_ids
    uniform = plan.config.swath / plan.config.fleet_size
    assert not np.allclose(insp.layout.targets, uniform)


def test_the_return_after_the_far_edge_is_announced_ahead_and_never_rewrites_the_stream():
    """The state that ends a covered inspection reaches the stream supervisor.clock_lead before
    the return moves a setpoint: evaluated with the state before it and with it, every camera
    centre is the same until then (a return begun at the far edge itself, already passed when
    the supervisor's tick sees it, made the stream jump: the stream had flown that instant with
    the inspection's layout held)."""
    plan = mission()
    lead = 2.0
    sup, insp = schedule(plan, clock_lead=lead)
    t = 30.0
    while True:
        before = sup.snapshot(t)
        t += 0.05
        events = sup.update(t)
        if any("covered" in e for e in events):
            break
    after = sup.snapshot(t)
    assert after.revision != before.revision and sup.inspection is None
    assert before.mission_time(t) >= insp.far_time  # the tick that saw the far edge passed
    for u in np.linspace(t - 0.05, t + lead, 41):
        a = formation_at(plan.flight, before, u).offsets.positions
        b = formation_at(plan.flight, after, u).offsets.positions
        assert np.array_equal(a, b), u
    later = t + lead + 3.0
    moved = formation_at(plan.flight, after, later).offsets.positions
    assert not np.allclose(moved[:, 2], formation_at(plan.flight, before, later).offsets.positions[:, 2])


def test_the_profile_at_one_instant_gives_the_bits_of_the_vectorised_profile():
    """The tick's path of ``Profile.at`` (plain floats) against the vectorised one on random
    profiles (steps, from rest, moving away from the target) at random instants and at every
    phase's edge: lambda and lambda' agree to the bit."""
    rng = np.random.default_rng(2)
    for _ in range(500):
        profile = Profile(
            float(rng.uniform(0.0, 100.0)),
            float(rng.uniform(-1.0, 2.0)),
            float(rng.choice([0.0, rng.uniform(-0.5, 0.5)])),
            float(rng.uniform(0.0, 1.0)),
            float(rng.choice([math.inf, rng.uniform(0.01, 1.0)])),
            float(rng.uniform(0.001, 0.5)),
        )
        edges = np.cumsum([0.0, *(d for d, _ in profile.phases())]) + profile.start
        times = np.concatenate([rng.uniform(-10.0, 400.0, 20), edges, [profile.end]])
        lam, rate = profile.at(times)
        for k, t in enumerate(times.tolist()):
            one_lam, one_rate = profile.at(t)
            assert (one_lam.shape, one_rate.shape) == ((1,), (1,))
            assert (one_lam[0], one_rate[0]) == (lam[k], rate[k])
