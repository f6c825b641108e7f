"""The simulated cameras (``sim.camera``, SPEC section 13): a frame is taken at the vehicle's pose
interpolated at the trigger's stamp between the simulator's steps (exact on a straight, steady
flight), the newest pose for a stamp beyond the last step, the heading the short way round."""

import math

import numpy as np
import pytest

from mission_manager.sim.camera import PoseHistory


def test_a_frame_is_taken_where_the_vehicle_was_at_the_stamp():
    history = PoseHistory(size=8)
    assert history.at(0, 1.0) is None
    velocity = np.array([[4.0, -1.0, 0.5], [0.0, 2.0, 0.0]])
    for k in range(12):  # steps of 0.25 s, a steady flight
        t = 10.0 + 0.25 * k
        history.record(
            t, np.array([[1.0, 2.0, 30.0], [5.0, 0.0, 40.0]]) + velocity * (t - 10.0), np.zeros(2), [True, True]
        )
    for t in (11.0, 11.1, 12.3, 12.75):
        position, _ = history.at(0, t)
        assert position == pytest.approx(np.array([1.0, 2.0, 30.0]) + velocity[0] * (t - 10.0))
    newest, _ = history.at(1, 99.0)  # beyond the last step: the newest pose
    assert newest == pytest.approx(np.array([5.0, 0.0, 40.0]) + velocity[1] * 2.75)
    oldest, _ = history.at(1, 0.0)  # older than what is kept (8 steps): the oldest kept
    assert oldest == pytest.approx(np.array([5.0, 0.0, 40.0]) + velocity[1] * 1.0)


def test_the_heading_is_interpolated_the_short_way_round_and_a_repeated_step_replaces():
    history = PoseHistory()
    history.record(0.0, np.zeros((1, 3)), np.array([math.pi - 0.1]), [True])
    history.record(1.0, np.ones((1, 3)), np.array([-math.pi + 0.1]), [True])
    _, yaw = history.at(0, 0.5)
    assert math.cos(yaw) == pytest.approx(-1.0) and math.sin(yaw) == pytest.approx(0.0, abs=1e-12)
    history.record(1.0, np.full((1, 3), 3.0), np.array([0.0]), [True])  # the same step again: replaced
    position, _ = history.at(0, 0.5)
    assert position == pytest.approx([1.5, 1.5, 1.5])


def test_no_frame_of_a_vehicle_not_flying_at_the_stamp():
    history = PoseHistory()
    history.record(0.0, np.zeros((2, 3)), np.zeros(2), [True, False])  # UAV 2 spawns at t = 1
    history.record(1.0, np.ones((2, 3)), np.zeros(2), [True, True])
    assert history.at(0, 0.5) is not None
    assert history.at(1, 0.5) is None and history.at(1, -1.0) is None
    assert history.at(1, 1.0) is not None and history.at(1, 5.0) is not None
