"""The line's swath schedule (core/respace.py): holds, the minimum-jerk re-spacing, its bounds."""

from dataclasses import replace

import numpy as np
import pytest

from mission_manager.core.join import PEAK_ACCEL, PEAK_SPEED
from mission_manager.core.polynomial import PiecewisePolynomial
from mission_manager.core.respace import hold_duration, insert_holds, respacing, segment_swaths, swath_at, swath_rate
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
    sw = segment_swaths(200.0, which, np.array([120.0]))
    assert list(sw) == [200.0, 120.0, 120.0]
    assert swath_at(poly, sw, 10.0) == 200.0 and swath_at(poly, sw, 35.0) == 120.0
    assert swath_at(poly, sw, 24.0) == pytest.approx(160.0)  # half way, s(1/2) = 1/2
    t = np.linspace(0.0, poly.duration, 20001)
    w = swath_at(poly, sw, t)
    assert np.abs(np.diff(w)).max() <= 80.0 * PEAK_SPEED / 8.0 * (t[1] - t[0]) * 1.001
    rate = swath_rate(poly, sw, t)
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
