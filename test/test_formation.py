"""Formation: footprints tile the line edge to edge in both modes; exact first-order dynamics."""

import math

import numpy as np
import pytest

from mission_manager.core.formation.law import (
    FormationState,
    Gains,
    Layout,
    footprint_intervals,
    initial_state,
    offsets,
    rotate,
    shift,
    step,
    surveillance_layout,
)
from mission_manager.core.mission.camera import LineCamera

from conftest import PAPER_CAMERA


def assert_tiles(intervals: np.ndarray, lo: float, hi: float) -> None:
    """Edge to edge: no gap, no overlap, from lo to hi."""
    assert intervals[0, 0] == pytest.approx(lo, abs=1e-9)
    assert intervals[-1, 1] == pytest.approx(hi, abs=1e-9)
    assert np.allclose(intervals[1:, 0], intervals[:-1, 1], atol=1e-9)
    assert np.all(intervals[:, 1] > intervals[:, 0])


def test_surveillance_uniform_tiling_and_altitude():
    layout = surveillance_layout(7, 500.0)
    state = initial_state(0.0, np.array([10.0, 20.0, 93.0]), layout, 500.0, 0.3)
    off = offsets(state, layout, LineCamera(PAPER_CAMERA), 0.3, 500.0)
    assert_tiles(footprint_intervals(state.lengths, 500.0, 0), -250.0, 250.0)
    assert off.altitudes == pytest.approx(np.full(7, 93.04), abs=0.01)
    assert off.gsd * 1000 == pytest.approx(np.full(7, 37.20), abs=0.01)
    assert shift(state.lengths, 500.0, 0) == 0.0
    # Positions are the chain of offsets: p_i = p_{i-1} + R delta_{i-1,i}, across track only.
    across = np.array([math.sin(0.3), -math.cos(0.3)])
    rel = off.positions[:, :2] - state.leader[:2]
    expected = np.outer(-250.0 + 500.0 / 7 * (np.arange(7) + 0.5), across)
    assert rel == pytest.approx(expected, abs=1e-9)
    assert off.positions[:, 2] == pytest.approx(off.altitudes)


def test_chain_offsets_follow_paper_equations():
    lengths = np.array([201.25, 201.25, 27.0, 27.0, 27.0, 27.0, 27.0])
    layout = Layout(lengths, np.array([0, 0, 1, 1, 1, 1, 1], bool), side=1)
    state = FormationState(0.0, np.array([0.0, 0.0, 50.0]), lengths)
    off = offsets(state, layout, LineCamera(PAPER_CAMERA), 0.0, 500.0)
    l_a, l_b = off.length_unassigned, off.length_assigned
    assert l_a == pytest.approx(402.5) and l_b == pytest.approx(135.0)
    tan = math.tan(PAPER_CAMERA.horizontal_fov / 2)
    assert off.chain[0, 0] == pytest.approx(-(l_a + l_b - lengths[0]) / 2)  # eq. (11)
    assert off.chain[1:, 0] == pytest.approx((lengths[:-1] + lengths[1:]) / 2)  # eq. (12)
    assert off.chain[0, 2] == pytest.approx(lengths[0] / (2 * tan) - 50.0)  # eq. (13)
    assert off.chain[1:, 2] == pytest.approx(np.diff(lengths) / (2 * tan))
    assert shift(lengths, 500.0, 1) == pytest.approx((l_a + l_b) / 2 - 250.0)  # eq. (8), eta = +1


def test_rotation_maps_formation_axes_into_map():
    yaw = 0.8
    y_axis = rotate(yaw, np.array([0.0, 1.0, 0.0]))
    x_axis = rotate(yaw, np.array([1.0, 0.0, 0.0]))
    assert y_axis[:2] == pytest.approx([math.cos(yaw), math.sin(yaw)])
    assert np.cross(np.append(x_axis[:2], 0), np.append(y_axis[:2], 0))[2] == pytest.approx(1.0)  # x right of y


@pytest.mark.parametrize("side", [1, -1])
def test_inspection_layout_tiles_from_far_edge(side):
    lengths = np.array([201.25, 201.25, 27, 27, 27, 27, 27], float)
    if side < 0:
        lengths = lengths[::-1]
    intervals = footprint_intervals(lengths, 500.0, side)
    if side > 0:
        assert_tiles(intervals, -250.0, 287.5)
    else:
        assert_tiles(intervals, -287.5, 250.0)


def test_dynamics_exact_exponential_and_step_invariant():
    gains = Gains(k_p=2.0, k_alpha=0.5, k_beta=0.25)
    start = surveillance_layout(7, 500.0)
    target = Layout(np.array([100, 100, 100, 40, 40, 40, 80], float), np.array([0, 0, 0, 1, 1, 1, 0], bool), 1)
    ref = np.array([0.0, 0.0, 93.0])
    s0 = initial_state(0.0, ref, start, 500.0, 0.0)
    one = step(s0, 4.0, ref, ref, 0.0, 0.0, target, gains, 500.0)
    half = step(s0, 2.0, ref, ref, 0.0, 0.0, target, gains, 500.0)
    two = step(half, 4.0, ref, ref, 0.0, 0.0, target, gains, 500.0)
    k = np.where(target.assigned, 0.25, 0.5)
    expected = target.targets + (s0.lengths - target.targets) * np.exp(-k * 4.0)
    assert one.lengths == pytest.approx(expected, rel=1e-12)
    assert two.lengths == pytest.approx(one.lengths, rel=1e-12)
    far = step(s0, 200.0, ref, ref, 0.0, 0.0, target, gains, 500.0)
    assert far.lengths == pytest.approx(target.targets, abs=1e-9)


@pytest.mark.parametrize(("feedforward", "lag"), [(True, 0.0), (False, 10.0 / 2.0)])
def test_leader_tracks_moving_reference(feedforward, lag):
    """Pure feedback lags a reference at 10 m/s by v / k_p (closed form); feed-forward does not."""
    gains = Gains(k_p=2.0, leader_feedforward=feedforward)
    layout = surveillance_layout(3, 300.0)
    state = initial_state(0.0, np.zeros(3), layout, 300.0, 0.0)
    dt = 0.01
    for i in range(1, 2001):
        prev = np.array([10.0 * (i - 1) * dt, 0.0, 0.0])
        ref = np.array([10.0 * i * dt, 0.0, 0.0])
        state = step(state, i * dt, ref, prev, 0.0, 0.0, layout, gains, 300.0)
    # ZOH of a ramp adds half a step of lag to the continuous v / k_p.
    assert ref[0] - state.leader[0] == pytest.approx(lag + (0.5 * 10.0 * dt if lag else 0.0), abs=0.06)
