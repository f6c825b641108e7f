"""Hermite basis of odd degree 2r + 1 on [0, 1]: a segment fixed by r derivatives at each end.

A piecewise polynomial whose segments are written through their end states
(x, x', ..., x^(r)) at the knots is C^r by construction. With the knot positions fixed, the
free knot derivatives are the optimiser's only unknowns and each segment couples just two
neighbouring knots: the minimum-jerk problem becomes a banded system.
"""

from __future__ import annotations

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


@lru_cache(maxsize=8)
def basis(r: int) -> np.ndarray:
    """B (2r+2, 2r+2): polynomial coefficients (ascending powers of s) = B @ end states.

    End states are ordered [x(0), x'(0), ..., x^(r)(0), x(1), ..., x^(r)(1)] in normalised time.
    """
    n = 2 * r + 2
    k = np.arange(n)
    a = np.zeros((n, n))
    for d in range(r + 1):
        a[d, d] = factorial(d)
        a[r + 1 + d, :] = falling(k, d)
    b = np.linalg.inv(a)
    b.setflags(write=False)
    return b


@lru_cache(maxsize=8)
def cost_matrix(r: int, q: int = 3) -> np.ndarray:
    """K with int_0^1 (d^q x / ds^q)^2 ds = e^T K e for end states e in normalised time."""
    n = 2 * r + 2
    k = np.arange(n)
    f = falling(k, q)
    expo = k[:, None] + k[None, :] - 2 * q + 1
    with np.errstate(divide="ignore", invalid="ignore"):
        qmat = np.where((k[:, None] >= q) & (k[None, :] >= q), np.outer(f, f) / expo, 0.0)
    b = basis(r)
    out = b.T @ qmat @ b
    out.setflags(write=False)
    return out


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
