"""Hermite basis of odd degree 2r + 1 on [0, 1]: a segment fixed by r derivatives at each end.

A piecewise polynomial whose segments are written through their end states
(x, x', ..., x^(r)) at the knots is C^r by construction. With the knot positions fixed, the
free knot derivatives are the optimiser's only unknowns and each segment couples just two
neighbouring knots: the minimum-jerk problem becomes a banded system.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from math import factorial

import numpy as np


def falling(k: np.ndarray | int, q: int) -> np.ndarray:
    """k (k - 1) ... (k - q + 1): the factor d^q/ds^q brings down from s^k (0 when k < q)."""
    k = np.asarray(k, dtype=float)
    out = np.ones_like(k)
    for d in range(q):
        out = out * (k - d)
    return out


def _falling_int(k: int, q: int) -> int:
    out = 1
    for d in range(q):
        out *= k - d
    return out


def _inverse(a: list[list[Fraction]]) -> list[list[Fraction]]:
    """Exact inverse by Gauss-Jordan elimination on rationals (the matrices are 2r+2 square)."""
    n = len(a)
    m = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(a)]
    for col in range(n):
        pivot = next(i for i in range(col, n) if m[i][col] != 0)
        m[col], m[pivot] = m[pivot], m[col]
        inv = 1 / m[col][col]
        m[col] = [v * inv for v in m[col]]
        for i in range(n):
            if i != col and m[i][col] != 0:
                f = m[i][col]
                m[i] = [vi - f * vc for vi, vc in zip(m[i], m[col], strict=True)]
    return [row[n:] for row in m]


@lru_cache(maxsize=8)
def _exact_basis(r: int) -> tuple[tuple[Fraction, ...], ...]:
    n = 2 * r + 2
    a = [[Fraction(0)] * n for _ in range(n)]
    for d in range(r + 1):
        a[d][d] = Fraction(factorial(d))
        a[r + 1 + d] = [Fraction(_falling_int(k, d)) for k in range(n)]
    return tuple(tuple(row) for row in _inverse(a))


@lru_cache(maxsize=8)
def basis(r: int) -> np.ndarray:
    """B (2r+2, 2r+2): polynomial coefficients (ascending powers of s) = B @ end states.

    End states are ordered [x(0), x'(0), ..., x^(r)(0), x(1), ..., x^(r)(1)] in normalised time.
    Computed in exact rational arithmetic (its condition number grows fast with r: 5e8 at
    r = 5), then rounded once.
    """
    b = np.array([[float(v) for v in row] for row in _exact_basis(r)])
    b.setflags(write=False)
    return b


@lru_cache(maxsize=8)
def cost_matrix(r: int, q: int = 3) -> np.ndarray:
    """K with int_0^1 (d^q x / ds^q)^2 ds = e^T K e for end states e in normalised time
    (exact rationals, rounded once)."""
    n = 2 * r + 2
    qmat = [
        [
            Fraction(_falling_int(i, q) * _falling_int(j, q), i + j - 2 * q + 1) if i >= q and j >= q else Fraction(0)
            for j in range(n)
        ]
        for i in range(n)
    ]
    b = _exact_basis(r)
    qb = [[sum(qmat[i][k] * b[k][j] for k in range(n)) for j in range(n)] for i in range(n)]
    out = np.array([[float(sum(b[k][i] * qb[k][j] for k in range(n))) for j in range(n)] for i in range(n)])
    out.setflags(write=False)
    return out


@lru_cache(maxsize=8)
def rest_to_rest_peaks(r: int) -> tuple[float, float]:
    """(c_v, c_a): the peak speed and acceleration of the segment from rest to rest over unit
    distance in unit time (x(0) = 0, x(1) = 1, derivatives 1..r zero at both ends: the smoothstep
    of degree 2r + 1). A rest-to-rest segment of length d and duration T peaks at c_v d / T and
    c_a d / T^2 (r = 3: 35/16 and 7.513); it has no free derivative, so these are exact and its
    duration can be chosen in closed form (``timing.segment_durations``)."""
    p = np.polynomial.Polynomial(basis(r)[:, r + 1])
    velocity, acceleration = p.deriv(1), p.deriv(2)
    # The acceleration's extrema are where the jerk vanishes (or at the ends, where it is 0).
    roots = [float(x.real) for x in p.deriv(3).roots() if abs(x.imag) < 1e-9 and 0.0 <= x.real <= 1.0]
    return float(velocity(0.5)), float(max(abs(acceleration(x)) for x in [0.0, 1.0, *roots]))


def state_orders(r: int) -> np.ndarray:
    """Derivative order of each end state: [0, 1, ..., r, 0, 1, ..., r]."""
    return np.tile(np.arange(r + 1), 2)


def rows(r: int, s: np.ndarray, q: int) -> np.ndarray:
    """phi (k, 2r+2): d^q x/ds^q at normalised times s = phi @ normalised end states."""
    n = 2 * r + 2
    k = np.arange(n)
    f = falling(k, q)
    expo = np.clip(k - q, 0, None)
    mono = np.where(k >= q, f * np.power(np.asarray(s, dtype=float)[:, None], expo), 0.0)
    return mono @ basis(r)
