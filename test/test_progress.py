"""Leader progress read off the published reference alone (what the supervisor sees)."""

import math

import numpy as np
import pytest

from mission_manager.core.formation.progress import LeaderReference, formation_yaw, leader_progress, reference_frame
from mission_manager.core.trajectory.optimiser import TrajectorySettings, optimise_trajectory

from conftest import rectangle, rotated, small_plan


@pytest.fixture(scope="module")
def flown():
    plan = small_plan(rotated(rectangle(1000, 600), 0.5, (200, 100)), 200.0, 50.0)
    traj = optimise_trajectory(plan, TrajectorySettings())
    ref = LeaderReference(traj.polynomial, traj.segment_lanes, traj.lane_axis_yaw)
    return plan, traj, ref


def test_lane_direction_and_along_track_progress(flown):
    plan, traj, ref = flown
    frame = reference_frame(ref)
    for w in (3, plan.lanes[1].first + 2, plan.lanes[2].first + 5):
        t = traj.waypoint_times[w]
        p = leader_progress(ref, t, "lane_axis", frame)
        lane = plan.lanes[plan.lane_of[w]]
        assert p.lane == lane.index and p.lane_direction == lane.direction
        along, across = frame.to_local(plan.waypoints[w][None, :])
        assert p.along == pytest.approx(along[0], abs=1e-6)
        assert p.lane_offset == pytest.approx(across[0], abs=1e-6)  # on the lane's centre line
        later = leader_progress(ref, t + 1.0, "lane_axis", frame)
        assert (later.along - p.along) * lane.direction > 0
    assert leader_progress(ref, traj.duration + 5.0, "lane_axis", frame).finished


def test_formation_frame_lane_axis_fixed_heading_follows_psi(flown):
    _, traj, ref = flown
    t = np.linspace(0.0, traj.duration, 500)
    assert np.allclose(formation_yaw(ref, t, "lane_axis"), traj.lane_axis_yaw)
    assert np.allclose(formation_yaw(ref, t, "heading"), traj.sample(t)["yaw"])
    assert traj.lane_axis_yaw == pytest.approx(0.5) or traj.lane_axis_yaw == pytest.approx(0.5 - math.pi)
