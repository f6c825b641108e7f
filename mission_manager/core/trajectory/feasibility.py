"""Dense feasibility check of a piecewise polynomial against speed and acceleration bounds
(mav_trajectory_generation's "feasibility" stage): at least ``samples_per_segment`` samples per
segment and at most ``check_interval`` apart."""

from __future__ import annotations

import numpy as np

from .polynomial import PiecewisePolynomial
from .settings import TrajectorySettings


def dense_samples(durations: np.ndarray, settings: TrajectorySettings) -> tuple[np.ndarray, np.ndarray]:
    """Sample segments and normalised times s in [0, 1] of the dense check."""
    counts = np.maximum(settings.samples_per_segment, np.ceil(durations / settings.check_interval).astype(int) + 1)
    seg = np.repeat(np.arange(len(durations)), counts)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pos_in = np.arange(counts.sum()) - np.repeat(first, counts)
    s = pos_in / np.repeat(counts - 1, counts)
    return seg, s


def dense_check(
    poly: PiecewisePolynomial, settings: TrajectorySettings
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Samples (seg, s) with their velocity and acceleration vectors (planar axes)."""
    seg, s = dense_samples(poly.durations, settings)
    vel, acc = poly.evaluate_derivatives(seg, s * poly.durations[seg], (1, 2), slice(0, 2))
    return seg, s, vel, acc


def worst_per_segment(seg: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """Index of the largest positive excess in every segment that has one."""
    bad = np.flatnonzero(excess > 0.0)
    if bad.size == 0:
        return bad
    order = np.lexsort((-excess[bad], seg[bad]))
    ranked = bad[order]
    first = np.concatenate([[True], seg[ranked][1:] != seg[ranked][:-1]])
    return ranked[first]
