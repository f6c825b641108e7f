"""The one-dimensional minimum-jerk move from rest to rest, s(u) = 10u^3 - 15u^4 + 6u^5 on
u in [0, 1] (the smoothstep of degree 5): the shape of every short join leg, re-spacing and
turning hold, and of the export's altitude chords. A move of D in T peaks at PEAK_SPEED D / T
and PEAK_ACCEL D / T^2 (exact: ``hermite.rest_to_rest_peaks(2)``, 15/8 and 10/sqrt(3)).
``cruise_shape``, the shape of a long join leg, uses s as its speed ramps."""

from __future__ import annotations

import numpy as np

from .hermite import rest_to_rest_peaks

PEAK_SPEED, PEAK_ACCEL = rest_to_rest_peaks(2)  # max of s'(u) and |s''(u)|


def minimum_jerk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk shape and its first two derivatives at normalised times u in [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    u2 = u * u
    return u2 * u * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - u) ** 2, 60 * u * (1 - u) * (1 - 2 * u)


def minimum_jerk_inverse(s: np.ndarray) -> np.ndarray:
    """u in [0, 1] with s(u) = ``s`` for the minimum-jerk s (monotone): Newton's method on the
    lower half, the upper half by the symmetry s(1 - u) = 1 - s(u). On [0, 1/2] s is convex and
    s(u) <= 10u^3, so the start (s / 10)^(1/3) is at or below the root, every iterate after the
    first at or above it, and the iterates fall to it quadratically: 8 steps reach the last bit
    from any s in [0, 1/2] (a bisection needs 42 of numpy's calls for 1e-12)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    upper = s > 0.5
    t = np.where(upper, 1.0 - s, s)
    u = np.cbrt(t / 10.0)
    for _ in range(8):
        u2 = u * u
        f = u2 * u * (10.0 - 15.0 * u + 6.0 * u2) - t
        slope = 30.0 * u2 * (1.0 - u) ** 2
        u = np.where(slope > 0.0, u - f / np.where(slope > 0.0, slope, 1.0), u)
        u = np.clip(u, 0.0, 0.5)
    return np.where(upper, 1.0 - u, u)


#: the integral over [0, 1] of s'(u)^2 for the minimum-jerk s: a move of D in T has the integral
#: of v^2 = MIN_JERK_SPEED_SQUARED D^2 / T
MIN_JERK_SPEED_SQUARED = 10.0 / 7.0
#: the integral over [0, 1] of s(u)^2 (the minimum-jerk shape used as a speed ramp)
RAMP_SQUARED = 100.0 / 7 - 300.0 / 8 + 345.0 / 9 - 180.0 / 10 + 36.0 / 11


def cruise_shape(u: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A move from rest to rest with a cruise: the speed ramps up over the first ``rho`` of the
    time along the minimum-jerk s (so the acceleration starts and ends at 0), holds, and ramps
    down over the last ``rho`` (0 < rho <= 1/2); the shape S(u) from 0 to 1 and its first two
    derivatives at normalised times u in [0, 1]. Peaks: S' = 1 / (1 - rho), |S''| =
    PEAK_SPEED / (rho (1 - rho)). A long move of D at speed v with the acceleration bound a
    takes T = D / v + PEAK_SPEED v / a, against PEAK_SPEED D / v as a minimum-jerk move."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    k = 1.0 / (1.0 - rho)
    up, down = u < rho, u > 1.0 - rho
    x_up = np.where(up, u / rho, 0.0)
    x_down = np.where(down, (1.0 - u) / rho, 0.0)
    (ramp_up, acc_up, _), (ramp_down, acc_down, _) = minimum_jerk(x_up), minimum_jerk(x_down)

    def area(x: np.ndarray) -> np.ndarray:  # the integral of s from 0 to x
        return x**4 * (2.5 - 3.0 * x + x * x)

    s = np.where(up, rho * area(x_up), 0.5 * rho + (u - rho)) * k
    s = np.where(down, 1.0 - rho * area(x_down) * k, s)
    ds = np.where(up, ramp_up, np.where(down, ramp_down, 1.0)) * k
    dds = np.where(up, acc_up, np.where(down, -acc_down, 0.0)) * k / rho
    return s, ds, dds


def cruise_speed_squared(rho: float | np.ndarray) -> float | np.ndarray:
    """The integral over [0, 1] of S'(u)^2 for ``cruise_shape(., rho)`` (elementwise for an
    array of shares): a move of D in T has the integral of v^2 = this D^2 / T."""
    return ((1.0 - 2.0 * rho) + 2.0 * rho * RAMP_SQUARED) / (1.0 - rho) ** 2
