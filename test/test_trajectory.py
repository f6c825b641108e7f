"""Trajectory optimiser: through every waypoint, continuous, within limits on a dense re-check,
and equal to independent minimum-jerk references when the limits do not bind."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse as sp

from mission_manager.core.trajectory import timing
from mission_manager.core.trajectory.knots import KnotConstraints, KnotProblem
from mission_manager.core.trajectory.optimiser import TrajectorySettings, optimise_trajectory
from mission_manager.core.trajectory.polynomial import PiecewisePolynomial
from mission_manager.errors import InvalidLimits, TrajectoryInfeasible

from conftest import l_shape, rectangle, rotated, slack, small_plan, u_shape
from reference_minjerk import min_jerk_coefficients


def dense_times(poly: PiecewisePolynomial, per_segment: int = 400) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per_segment)
    return (poly.starts[:, None] + poly.durations[:, None] * s[None, :]).ravel()


def continuity_jump(poly: PiecewisePolynomial, q: int) -> float:
    m = len(poly.durations)
    seg = np.arange(m - 1)
    left = poly.evaluate_local(seg, poly.durations[:-1], q)
    right = poly.evaluate_local(seg + 1, np.zeros(m - 1), q)
    return float(np.abs(left - right).max())


PLANS = {
    "rectangle": lambda: small_plan(),
    "rotated-L": lambda: small_plan(rotated(l_shape(), 0.4, (300, -100)), 180.0, 70.0),
    "U": lambda: small_plan(u_shape(), 150.0, 60.0),
}


@pytest.mark.parametrize("name", PLANS)
@pytest.mark.parametrize("merge", [True, False])
@pytest.mark.parametrize("degree", [5, 7, 9, 11])
def test_through_every_waypoint_continuous_and_within_limits(name, merge, degree):
    plan = PLANS[name]()
    settings = TrajectorySettings(degree=degree, merge_collinear=merge, max_speed=11.0, max_acceleration=1.5)
    traj = optimise_trajectory(plan, settings)
    at = traj.sample(traj.waypoint_times)["position"][:, :2]
    assert np.abs(at - plan.waypoints).max() < 1e-9 * max(1.0, np.abs(plan.waypoints).max())
    assert np.all(np.diff(traj.waypoint_times) > 0)
    r = (degree - 1) // 2
    for q in range(r + 1):
        assert continuity_jump(traj.polynomial, q) < 1e-6 * max(1.0, 10.0 ** (1 - q) * 100)
    # Independent re-check, 8x denser than the optimiser's own.
    t = dense_times(traj.polynomial)
    s = traj.sample(t)
    speed = np.linalg.norm(s["velocity"][:, :2], axis=1)
    accel = np.linalg.norm(s["acceleration"][:, :2], axis=1)
    assert speed.max() <= settings.max_speed * (1 + 1e-5)
    assert accel.max() <= settings.max_acceleration * (1 + 1e-5)
    assert traj.max_speed == pytest.approx(speed.max(), rel=1e-2)
    # At rest at both ends.
    for q in (1, 2, 3):
        ends = traj.polynomial.evaluate(np.array([0.0, traj.duration]), q)[:, :3]
        if q <= r:
            assert np.abs(ends).max() < 1e-9


@pytest.mark.parametrize("degree", [5, 7, 9, 11])
def test_slack_limits_equal_independent_sparse_kkt_optimum(degree):
    plan = small_plan(rotated(u_shape(), 0.2), 150.0, 60.0)
    settings = dataclasses.replace(slack(), degree=degree)
    traj = optimise_trajectory(plan, settings)
    assert traj.cuts == 0 and traj.stretch_rounds == 0
    poly = traj.polynomial
    along, across = plan.frame.to_local(plan.waypoints)
    cost = 0.0
    ref_axes = []
    for values in (along, across):
        coeffs, c = min_jerk_coefficients(values, poly.durations, settings.degree, settings.order)
        ref_axes.append(coeffs)
        cost += c
    ref = PiecewisePolynomial(poly.durations, np.stack(ref_axes, axis=2))
    t = dense_times(poly, 20)
    ours = np.stack(plan.frame.to_local(poly.evaluate(t)[:, :2]), axis=1)
    # The reference's monomial KKT system loses digits at degree 11 (our optimum then has the
    # lower cost of the two); below that both agree to a micrometre.
    assert np.abs(ours - ref.evaluate(t)).max() < (1e-6 if degree <= 9 else 1e-4)
    assert traj.jerk_cost == pytest.approx(cost, rel=1e-8)
    assert traj.jerk_cost <= cost * (1 + 1e-10)


def test_small_problem_matches_dense_solve():
    pts = np.array([[0, 0], [40, 10], [90, -5], [120, 30], [150, 30]], float)
    plan = dataclasses.replace(small_plan(), waypoints=pts, headings=np.zeros(5), lane_of=np.zeros(5, int), lanes=())
    settings = dataclasses.replace(slack(), degree=5)
    traj = optimise_trajectory(plan, settings)
    poly = traj.polynomial
    along, across = plan.frame.to_local(pts)
    for axis, values in enumerate((along, across)):
        coeffs, _ = min_jerk_coefficients(values, poly.durations, 5, 2, dense=True)
        t = dense_times(poly, 30)
        mine = plan.frame.to_local(poly.evaluate(t)[:, :2])[axis]
        theirs = PiecewisePolynomial(poly.durations, coeffs[:, :, None]).evaluate(t)[:, 0]
        assert np.abs(mine - theirs).max() < 1e-6


def test_binding_limits_cost_more_than_the_unconstrained_optimum():
    plan = small_plan(rectangle(900, 600), 200.0, 60.0)
    tight = TrajectorySettings(merge_collinear=False, max_speed=10.0, max_acceleration=0.5)
    traj = optimise_trajectory(plan, tight)
    assert traj.cuts > 0
    along, across = plan.frame.to_local(plan.waypoints)
    free_cost = sum(
        min_jerk_coefficients(v, traj.polynomial.durations, tight.degree, tight.order)[1] for v in (along, across)
    )
    assert traj.jerk_cost > free_cost * (1 + 1e-6)


def tight_l_shape():
    # No speed headroom above cruise on a concave path: the allocation alone cannot meet it.
    plan = small_plan(rotated(l_shape(), 0.4), 180.0, 70.0)
    return plan, TrajectorySettings(cruise_speed=10.0, max_speed=10.0, max_acceleration=2.5, merge_collinear=False)


def test_infeasible_limits_are_stretched_and_reported():
    plan, settings = tight_l_shape()
    traj = optimise_trajectory(plan, settings)
    assert traj.stretch_rounds >= 1
    assert traj.max_speed <= 10.0 * (1 + 1e-6)  # at the optimiser's own dense samples
    s = traj.sample(dense_times(traj.polynomial))
    # 8x denser: with no headroom (v_max = cruise) the bound can be exceeded between samples,
    # by at most a few 1e-5 relative.
    assert np.linalg.norm(s["velocity"][:, :2], axis=1).max() <= 10.0 * (1 + 1e-4)
    assert np.linalg.norm(s["acceleration"][:, :2], axis=1).max() <= 2.5 * (1 + 1e-5)


def test_gives_up_with_a_clear_error_after_bounded_rounds():
    plan, settings = tight_l_shape()
    settings = dataclasses.replace(settings, max_stretch_rounds=0)
    with pytest.raises(TrajectoryInfeasible, match="stretching rounds"):
        optimise_trajectory(plan, settings)


def test_heading_follows_lanes_unwrapped_and_smooth():
    plan = small_plan(rectangle(800, 800), 200.0, 100.0)
    traj = optimise_trajectory(plan, TrajectorySettings())
    t = dense_times(traj.polynomial, 100)
    yaw = traj.sample(t)["yaw"]
    assert np.abs(np.diff(yaw)).max() < 0.2  # no 2 pi jumps
    at_wp = traj.sample(traj.waypoint_times)["yaw"]
    assert np.allclose(np.cos(at_wp - plan.headings), 1.0, atol=1e-9)
    assert continuity_jump(dataclasses.replace(traj.polynomial), 2) < 1e-9


def test_merge_keeps_lane_middles_straight_at_cruise_speed():
    plan = small_plan(rectangle(3000, 600), 200.0, 50.0)
    traj = optimise_trajectory(plan, TrajectorySettings(merge_collinear=True))
    assert len(traj.polynomial.durations) < len(plan.waypoints) / 5
    long_seg = int(np.argmax(traj.polynomial.durations))
    s = np.linspace(0, traj.polynomial.durations[long_seg], 50)
    v = traj.polynomial.evaluate_local(np.full(50, long_seg), s, 1)[:, :2]
    assert np.linalg.norm(v, axis=1) == pytest.approx(10.0, rel=1e-9)


def test_matrices_are_sparse_and_banded():
    plan = small_plan(rectangle(2000, 1000), 100.0, 20.0)
    along, across = plan.frame.to_local(plan.waypoints)
    r = 3
    problem = KnotProblem(
        KnotConstraints.at_rest_ends(np.stack([along, across], 1), r),
        timing.allocate_times(plan.waypoints, TrajectorySettings()),
    )
    assert sp.issparse(problem.P)
    rows, cols = problem.P.nonzero()
    assert np.abs(rows - cols).max() <= 4 * r
    assert problem.P.nnz < 20 * problem.n_free * r


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"degree": 6}, "odd"),
        ({"degree": 3}, "odd"),
        ({"max_speed": 5.0}, "cruise_speed"),
        ({"max_acceleration": 0.0}, "max_acceleration"),
        ({"cruise_speed": float("nan")}, "cruise_speed"),
    ],
)
def test_bad_settings_rejected(kwargs, match):
    with pytest.raises(InvalidLimits, match=match):
        TrajectorySettings(**kwargs)


def test_time_allocation_slows_at_turns_and_ends():
    pts = np.array([[0, 0], [100, 0], [200, 0], [300, 0], [300, 100], [200, 100]], float)
    t = timing.allocate_times(pts, TrajectorySettings())
    assert t[1] == pytest.approx(10.0)  # straight at cruise
    assert t[0] > 10.0 and t[-1] > 10.0  # from / to rest
    assert t[3] > 10.0  # around the corner
    assert math.isfinite(t.sum())


def test_one_pass_derivatives_equal_separate_evaluation():
    plan = small_plan(u_shape(), 150.0, 60.0)
    poly = optimise_trajectory(plan, TrajectorySettings(merge_collinear=False)).polynomial
    seg = np.repeat(np.arange(len(poly.durations)), 7)
    tau = np.tile(np.linspace(0, 1, 7), len(poly.durations)) * poly.durations[seg]
    together = poly.evaluate_derivatives(seg, tau, (0, 1, 2, 3))
    for q, value in enumerate(together):
        assert value == pytest.approx(poly.evaluate_local(seg, tau, q), rel=1e-12, abs=1e-9)


# --- stretching that converges (issue 19, defect 1) -------------------------------------------


def _smoothstep_peaks(r: int) -> tuple[float, float]:
    """Independent reference: the rest-to-rest polynomials written out (not from the Hermite
    basis), their speed and acceleration peaks on a fine grid."""
    s = np.linspace(0.0, 1.0, 200_001)
    if r == 2:  # 10 s^3 - 15 s^4 + 6 s^5
        v, a = 30 * s**2 * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s)
    else:  # r = 3: 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7
        v, a = 140 * s**3 * (1 - s) ** 3, 420 * s**2 * (1 - s) ** 2 * (1 - 2 * s)
    return float(v.max()), float(np.abs(a).max())


@pytest.mark.parametrize("r", [2, 3])
def test_rest_to_rest_peaks_equal_the_written_out_smoothstep(r):
    from mission_manager.core.trajectory.hermite import rest_to_rest_peaks

    c_v, c_a = rest_to_rest_peaks(r)
    ref_v, ref_a = _smoothstep_peaks(r)
    assert c_v == pytest.approx(ref_v, rel=1e-9)
    assert c_a == pytest.approx(ref_a, rel=1e-8)
    if r == 2:  # the closed forms: 15/8 and 10/sqrt(3)
        assert (c_v, c_a) == pytest.approx((15 / 8, 10 / math.sqrt(3)), rel=1e-12)


@pytest.mark.parametrize("degree", [5, 7, 9, 11])
@pytest.mark.parametrize("length", [20.0, 400.0, 3000.0])
def test_a_leg_from_rest_to_rest_meets_the_limits_without_stretching(degree, length):
    """A rest-to-rest segment has no free derivative: its closed-form duration meets both
    limits at once, for every degree (before, degrees 9 and 11 peaked at 1.17 and 1.41 a_max and
    long legs above v_max, each costing stretching rounds)."""
    from mission_manager.core.coverage.lanes import plan_from_waypoints

    plan = plan_from_waypoints(np.array([[0.0, 0.0], [length, 0.0]]), np.zeros(2))
    settings = TrajectorySettings(degree=degree)
    traj = optimise_trajectory(plan, settings)
    assert traj.stretch_rounds == 0 and traj.cuts == 0
    s = traj.sample(dense_times(traj.polynomial, 4000))
    assert np.linalg.norm(s["velocity"][:, :2], axis=1).max() <= settings.cruise_speed * (1 + 1e-9)
    assert np.linalg.norm(s["acceleration"][:, :2], axis=1).max() <= settings.max_acceleration * (1 - 0.01)


def test_the_conflict_of_infeasible_cuts_is_their_farkas_core():
    """Three cuts on one unknown: z <= -1 and -z <= -1 cannot hold together; z <= 100 can hold
    with either, so it is no part of the conflict."""
    from mission_manager.core.trajectory.qp import BandedQP

    g = sp.csr_matrix(np.array([[1.0], [-1.0], [1.0]]))
    h = np.array([-1.0, -1.0, 100.0])
    assert BandedQP.conflict(g, h).tolist() == [0, 1]


def test_each_stretching_round_lengthens_every_offending_segment_by_the_factor():
    """The allocation is slowed where the optimiser found it too fast: every waypoint segment of
    an offending (unmerged) knot segment takes at least stretch_factor times as long in the next
    round, and the speed profile stays reachable at a_max / 2 (so the round converges where the
    old direct stretching, next to a merged run pinned at cruise, forced a dip and diverged)."""
    from mission_manager.core.trajectory.allocation import allocate

    plan = small_plan(rotated(l_shape(), 0.4), 180.0, 70.0)
    settings = TrajectorySettings()
    rest = np.zeros(0, dtype=int)
    caps = np.full(len(plan.waypoints), np.inf)
    longer = np.ones(len(plan.waypoints) - 1)
    first = allocate(plan, settings, rest, caps, longer)
    before = timing.segment_durations(*timing.speed_profile(plan.waypoints, settings, rest, caps), settings) * longer
    offending = np.flatnonzero(~first.merged)[::3]
    first.slow_down(offending, settings.stretch_factor, caps, longer)
    speeds, arc = timing.speed_profile(plan.waypoints, settings, rest, caps)
    after = timing.segment_durations(speeds, arc, settings) * longer
    for j in offending:
        a, b = first.knots[j], first.knots[j + 1]
        assert np.all(after[a:b] >= settings.stretch_factor * before[a:b] * (1 - 1e-12))
    assert np.all(after >= before * (1 - 1e-12))  # nothing anywhere got faster
    gain = settings.max_acceleration * arc
    assert np.all(np.abs(np.diff(speeds**2)) <= gain * (1 + 1e-9))


def test_one_instant_is_located_and_evaluated_to_the_bits_of_the_vectorised_path():
    """``locate_one`` and ``evaluate`` of one instant (the tick's plain-float paths) against the
    vectorised ones, at random times, every knot and both ends and beyond them."""
    plan = small_plan(rectangle(1200.0, 600.0), 200.0, 50.0)
    poly = optimise_trajectory(plan, TrajectorySettings()).polynomial
    rng = np.random.default_rng(0)
    times = np.concatenate([rng.uniform(-10.0, poly.duration + 10.0, 400), poly.starts, [poly.duration]])
    seg, tau = poly.locate(times)
    values, rates = poly.evaluate(times), poly.evaluate(times, 1)
    for k, t in enumerate(times.tolist()):
        assert poly.locate_one(t) == (int(seg[k]), float(tau[k]))
        assert np.array_equal(poly.evaluate(t), values[k]) and np.array_equal(poly.evaluate(t, 1), rates[k])
