"""The line's swath schedule (core/respace.py): holds, the minimum-jerk re-spacing, its bounds."""

from dataclasses import replace

import numpy as np
import pytest

from mission_manager.core.trajectory.polynomial import PiecewisePolynomial
from mission_manager.core.trajectory.profile import PEAK_ACCEL, PEAK_SPEED
from mission_manager.core.trajectory.respace import (
    blend_at,
    blend_derivatives,
    hold_duration,
    insert_holds,
    respacing,
    segment_values,
)
from mission_manager.errors import InvalidPolygon

from factories import mission


def _line() -> PiecewisePolynomial:
    """Two rest-to-rest quintic segments along x (0 -> 100 -> 200 m, 20 s each)."""
    u = np.array([0.0, 0.0, 0.0, 10.0, -15.0, 6.0])  # s(u) in powers of u
    coeffs = np.zeros((2, 6, 4))
    for j in range(2):
        coeffs[j, :, 0] = 100.0 * u / 20.0 ** np.arange(6)
        coeffs[j, 0, 0] += 100.0 * j
    return PiecewisePolynomial(np.array([20.0, 20.0]), coeffs)


def test_a_hold_keeps_the_leader_still_and_the_reference_as_smooth():
    poly = _line()
    held, which = insert_holds(poly, np.array([1]), np.array([7.0]))
    assert list(which) == [-1, 0, -1] and held.duration == pytest.approx(poly.duration + 7.0)
    t = np.linspace(20.0, 27.0, 50)
    assert np.allclose(held.evaluate(t)[:, 0], 100.0) and np.abs(held.evaluate(t, 1)).max() == 0.0
    # the same curve before and after, shifted by the hold
    s = np.linspace(0.0, 20.0, 41)
    assert np.allclose(held.evaluate(s), poly.evaluate(s))
    assert np.allclose(held.evaluate(s + 27.0), poly.evaluate(s + 20.0))
    for q in (1, 2):  # derivatives continuous across both ends of the hold
        for edge in (20.0, 27.0):
            assert np.allclose(held.evaluate(edge - 1e-9, q), held.evaluate(edge + 1e-9, q), atol=1e-6)


def test_the_swath_goes_from_one_to_the_other_on_the_hold_only_with_the_minimum_jerk_shape():
    poly, which = insert_holds(_line(), np.array([1]), np.array([8.0]))
    sw = segment_values(200.0, which, np.array([120.0]))
    assert list(sw) == [200.0, 120.0, 120.0]
    assert blend_at(poly, sw, 10.0) == 200.0 and blend_at(poly, sw, 35.0) == 120.0
    assert blend_at(poly, sw, 24.0) == pytest.approx(160.0)  # half way, s(1/2) = 1/2
    t = np.linspace(0.0, poly.duration, 20001)
    w = blend_at(poly, sw, t)
    assert np.abs(np.diff(w)).max() <= 80.0 * PEAK_SPEED / 8.0 * (t[1] - t[0]) * 1.001
    rate = blend_derivatives(poly, sw, t)[0]
    assert np.abs(rate).max() == pytest.approx(80.0 * PEAK_SPEED / 8.0, rel=1e-3)
    assert np.allclose(np.gradient(w, t)[100:-100], rate[100:-100], atol=1e-2)


def test_the_hold_is_the_shortest_within_every_bound():
    """The end camera moves (N-1)/(2N) dL; every camera's altitude with its footprint: peak
    speed 1.875 D/T and acceleration 5.77 D/T^2 of the minimum-jerk move within the bounds,
    one of them met."""
    plan = mission()
    geo = plan.flight.geometry
    cam, env, n = geo.camera, geo.envelope, geo.fleet_size
    for a, b in ((200.0, 120.0), (120.0, 200.0), (200.0, 190.0)):
        t = hold_duration(a, b, n, cam, env)
        dx = 0.5 * (n - 1) / n * abs(b - a)
        dz = abs(float(cam.altitude(b / n)) - float(cam.altitude(a / n)))
        rate = env.max_climb_rate if b > a else env.max_descent_rate
        used = [
            PEAK_SPEED * dx / t / env.max_agent_speed,
            PEAK_ACCEL * dx / t**2 / env.max_agent_acceleration,
            PEAK_SPEED * dz / t / rate,
            PEAK_ACCEL * dz / t**2 / (0.5 * env.max_agent_acceleration),
        ]
        assert max(used) <= 1.0 + 1e-9
        assert max(used) == pytest.approx(1.0) or t == pytest.approx(1.0)


def test_lane_swaths_that_do_not_fit_the_path_are_refused_with_their_code():
    geo = mission().flight.geometry
    lane_of = np.repeat(np.arange(3), 4)
    with pytest.raises(InvalidPolygon) as info:  # two swaths for three lanes
        respacing(replace(geo, lane_swaths=(200.0, 100.0)), lane_of)
    assert info.value.code == "INVALID_POLYGON"
    with pytest.raises(InvalidPolygon) as info:  # lane 1 narrower, no re-space point before it
        respacing(replace(geo, lane_swaths=(200.0, 100.0, 100.0)), lane_of)
    assert info.value.code == "INVALID_POLYGON" and "re-space" in str(info.value)
    ok = respacing(replace(geo, lane_swaths=(200.0, 100.0, 100.0), respace=(4,)), lane_of)
    assert list(ok.waypoints) == [4] and list(ok.swaths) == [100.0] and ok.holds[0] > 0.0


def _end_camera(rho0: float, rho1: float, psi0: float, psi1: float, duration: float, k: int = 20001):
    """The end camera's path about the still leader over a hold: rho and psi by the minimum-jerk
    law, sampled densely (independent of the closed-form bound under test)."""
    u = np.linspace(0.0, 1.0, k)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    rho, psi = rho0 + (rho1 - rho0) * s, psi0 + (psi1 - psi0) * s
    return np.stack([rho * np.sin(psi), -rho * np.cos(psi)], axis=1), duration / (k - 1)


@pytest.mark.parametrize(
    ("a", "b", "turn"),
    [(200.0, 200.0, np.pi / 2), (200.0, 200.0, np.pi / 12), (200.0, 120.0, 0.4), (80.0, 200.0, -1.2)],
)
def test_a_turning_hold_keeps_the_end_camera_within_the_agents_bounds(a, b, turn):
    """The end camera turning (and re-spacing) about the still leader: its speed and
    acceleration by finite differences of the sampled path stay within the agents' bounds, and
    the binding bound is used (speed within 1 %, acceleration within a factor 3: the bound sums
    the terms' peaks, which come at different times; or a vertical bound, or the shortest hold)."""
    geo = mission().flight.geometry
    cam, env, n = geo.camera, geo.envelope, geo.fleet_size
    T = hold_duration(a, b, n, cam, env, turn)
    k = 0.5 * (n - 1) / n
    xy, dt = _end_camera(k * a, k * b, 0.3, 0.3 + turn, T)
    v = np.linalg.norm(np.diff(xy, axis=0), axis=1) / dt
    acc = np.linalg.norm(xy[2:] - 2 * xy[1:-1] + xy[:-2], axis=1) / dt**2
    assert v.max() <= env.max_agent_speed * (1 + 1e-6) and acc.max() <= env.max_agent_acceleration * (1 + 1e-6)
    assert (
        hold_duration(a, b, n, cam, env, turn) >= hold_duration(a, b, n, cam, env) - 1e-12
    )  # turning never shortens it
    dz = abs(float(cam.altitude(b / n)) - float(cam.altitude(a / n)))
    rate = env.max_climb_rate if b > a else env.max_descent_rate
    vertical = max(PEAK_SPEED * dz / T / rate, PEAK_ACCEL * dz / T**2 / (0.5 * env.max_agent_acceleration))
    used = (v.max() / env.max_agent_speed * 1.01, acc.max() / env.max_agent_acceleration * 3.0, vertical)
    assert max(used) >= 1.0 - 1e-6 or T == pytest.approx(1.0), used


def test_lane_axes_that_do_not_fit_the_path_are_refused_with_their_code():
    """Lane axes for another lane count, or a lane reached at another axis (no re-space point
    where the line turns), are refused; with the point the turn's hold is timed."""
    geo = mission().flight.geometry
    lane_of = np.repeat(np.arange(3), 4)
    with pytest.raises(InvalidPolygon) as info:  # two axes for three lanes
        respacing(replace(geo, lane_axes=(0.0, 1.0)), lane_of)
    assert info.value.code == "INVALID_POLYGON" and "axes" in str(info.value)
    with pytest.raises(InvalidPolygon) as info:  # lane 1 turned, no re-space point before it
        respacing(replace(geo, lane_axes=(0.0, 1.0, 1.0)), lane_of)
    assert info.value.code == "INVALID_POLYGON" and "axis" in str(info.value)
    ok = respacing(replace(geo, lane_axes=(0.0, 1.0, 1.0), respace=(4,)), lane_of)
    assert list(ok.waypoints) == [4] and list(ok.axes) == [1.0] and ok.first_axis == 0.0
    assert ok.holds[0] == pytest.approx(
        hold_duration(geo.swath, geo.swath, geo.fleet_size, geo.camera, geo.envelope, 1.0)
    )
    same = respacing(replace(geo, lane_axes=(1.0, 1.0, 1.0)), lane_of)  # every lane turned alike: no hold
    assert same.waypoints.size == 0 and same.holds.size == 0 and same.first_axis == 1.0


def test_received_headings_are_replaced_by_the_lane_axes_or_refused():
    """Each lane's heading becomes its axis (odd lanes against it) exactly; a lane whose
    received heading is not its axis' is refused (waypoints and geometry of different plans)."""
    from mission_manager.core.coverage.lanes import plan_from_waypoints
    from mission_manager.core.trajectory.respace import with_lane_axes

    geo = mission().flight.geometry
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 50.0], [0.0, 50.0], [0.0, 100.0], [0.0, 200.0]])
    up = np.pi / 2 + 1e-12  # a heading rounded in transit
    received = plan_from_waypoints(xy, np.array([0.0, 0.0, np.pi, np.pi, up, up]))
    fixed = with_lane_axes(received, replace(geo, lane_axes=(0.0, 0.0, np.pi / 2), respace=(4,)))
    assert list(fixed.headings) == [0.0, 0.0, np.pi, np.pi, np.pi / 2, np.pi / 2]
    with pytest.raises(InvalidPolygon) as info:
        with_lane_axes(received, replace(geo, lane_axes=(0.0, 0.0, -np.pi / 2), respace=(4,)))
    assert info.value.code == "INVALID_POLYGON" and "different plans" in str(info.value)
