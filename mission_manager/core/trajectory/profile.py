"""The one-dimensional minimum-jerk move from rest to rest, s(u) = 10u^3 - 15u^4 + 6u^5 on
u in [0, 1] (the smoothstep of degree 5): the shape of every join leg, re-spacing and turning
hold, and of the export's altitude chords. A move of D in T peaks at PEAK_SPEED D / T and
PEAK_ACCEL D / T^2 (exact: ``hermite.rest_to_rest_peaks(2)``, 15/8 and 10/sqrt(3))."""

from __future__ import annotations

import numpy as np

from .hermite import rest_to_rest_peaks

PEAK_SPEED, PEAK_ACCEL = rest_to_rest_peaks(2)  # max of s'(u) and |s''(u)|


def minimum_jerk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk shape and its first two derivatives at normalised times u in [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    u2 = u * u
    return u2 * u * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - u) ** 2, 60 * u * (1 - u) * (1 - 2 * u)
