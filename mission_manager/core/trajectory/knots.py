"""The knot-state problem of a two-axis Hermite trajectory (mav_trajectory_generation's
"vertices"): which knot derivatives are pinned, and the banded jerk cost in the free ones.

Every segment j is written through the end states of its two knots (position and derivatives
1..r, see ``hermite``), so the trajectory is C^r by construction. Positions are always pinned;
``KnotConstraints.pinned`` names the derivatives that are too (rest at the ends, the constant
speed of merged straight runs). The free derivatives z are the only unknowns: the jerk cost is
1/2 z'Pz + q'z with P banded in knot order.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

from . import hermite


@dataclass(frozen=True)
class KnotConstraints:
    """Positions of every knot and the derivatives pinned there.

    positions: (K, 2) along / across; pinned: (K, 2, r) whether derivative d = 1..r of each axis
    is fixed; values: (K, 2, r) the value it is fixed to (ignored where not pinned).
    """

    positions: np.ndarray
    pinned: np.ndarray
    values: np.ndarray

    @classmethod
    def at_rest_ends(cls, positions: np.ndarray, r: int) -> KnotConstraints:
        """Start and end at rest, every interior derivative free."""
        pinned = np.zeros((len(positions), 2, r), dtype=bool)
        pinned[0] = pinned[-1] = True
        return cls(np.asarray(positions, dtype=float), pinned, np.zeros(pinned.shape))

    @property
    def order(self) -> int:
        return self.pinned.shape[2]


class KnotProblem:
    """Free knot derivatives z of a two-axis (along, across) Hermite trajectory."""

    def __init__(self, constraints: KnotConstraints, durations: np.ndarray) -> None:
        r = constraints.order
        self.r = r
        self.n_local = 2 * r + 2
        self.durations = np.asarray(durations, dtype=float)
        n_knots = len(constraints.positions)
        self.values = np.zeros((n_knots, 2, r + 1))
        self.values[:, :, 1:] = np.where(constraints.pinned, constraints.values, 0.0)
        self.values[:, :, 0] = constraints.positions
        free = np.ones((n_knots, 2, r + 1), dtype=bool)
        free[:, :, 0] = False
        free[:, :, 1:] &= ~constraints.pinned
        self.index = np.full((n_knots, 2, r + 1), -1)
        self.index[free] = np.arange(int(free.sum()))
        self.n_free = int(free.sum())
        # Local end states of every segment: (m, 2 axes, 2r + 2) gathered from knots j and j+1.
        self.seg_index = np.concatenate([self.index[:-1], self.index[1:]], axis=2)
        self.orders = hermite.state_orders(r)
        self._assemble_cost()

    # Exponents of T needed: coefficients down to -(2r + 1), cost down to -5, cut rows to -2.
    @cached_property
    def _low(self) -> int:
        return max(2 * self.r + 1, 5)

    @cached_property
    def _powers(self) -> np.ndarray:
        """T^k for k = -low .. 2r + 2 by repeated products (column k + low): no float pow."""
        t = self.durations
        lo, hi = self._low, 2 * self.r + 2
        table = np.empty((len(t), lo + hi + 1))
        table[:, lo] = 1.0
        for k in range(1, hi + 1):
            table[:, lo + k] = table[:, lo + k - 1] * t
        inv = 1.0 / t
        for k in range(1, lo + 1):
            table[:, lo - k] = table[:, lo - k + 1] * inv
        return table

    def _pow(self, expo: np.ndarray) -> np.ndarray:
        expo = np.asarray(expo)
        if expo.size and (expo.min() < -self._low or expo.max() > 2 * self.r + 2):
            raise ValueError(f"exponent {int(expo.min())}..{int(expo.max())} outside the powers table")
        return self._powers[:, expo + self._low]

    def _scale(self, q: int) -> np.ndarray:
        """T^(d_i - q) per segment and local state: physical d^q/dt^q from phi rows."""
        return self._pow(self.orders - q)

    @staticmethod
    def segment_states(states: np.ndarray) -> np.ndarray:
        """End states of every segment (m, axes, 2r + 2) from knot states (knots, axes, r + 1)."""
        return np.concatenate([states[:-1], states[1:]], axis=2)

    @cached_property
    def _local_values(self) -> np.ndarray:
        """Fixed values (positions, pinned derivatives) at every segment's end states."""
        return self.segment_states(self.values)

    def _assemble_cost(self) -> None:
        kmat = hermite.cost_matrix(self.r)
        expo = self.orders[:, None] + self.orders[None, :] - 5
        h = kmat[None, :, :] * self._pow(expo.ravel()).reshape(-1, *expo.shape)  # (m, n, n)
        self.segment_hessian = h
        gi = self.seg_index  # (m, 2, n)
        vals = self._local_values
        rows_, cols_, data_ = [], [], []
        lin = np.zeros(self.n_free)
        for axis in range(2):
            g = gi[:, axis, :]
            fi = g >= 0
            pair = fi[:, :, None] & fi[:, None, :]
            rows_.append(np.broadcast_to(g[:, :, None], h.shape)[pair])
            cols_.append(np.broadcast_to(g[:, None, :], h.shape)[pair])
            data_.append(2.0 * h[pair])
            fixed_vals = np.where(fi, 0.0, vals[:, axis, :])
            contrib = 2.0 * np.matmul(h, fixed_vals[:, :, None])[:, :, 0]
            lin += np.bincount(g[fi], weights=contrib[fi], minlength=self.n_free)
        self.P_rows = np.concatenate(rows_)
        self.P_cols = np.concatenate(cols_)
        self.P_data = np.concatenate(data_)
        self.q = lin

    @cached_property
    def P(self) -> sp.csc_matrix:
        """Hessian of 1/2 z^T P z + q^T z (sparse; only built when the QP needs it)."""
        import scipy.sparse as sp  # here: a fifth of a second of start-up, for the nodes that solve

        return sp.csc_matrix((self.P_data, (self.P_rows, self.P_cols)), shape=(self.n_free,) * 2)

    def states(self, z: np.ndarray) -> np.ndarray:
        """Physical knot states (knots, 2, r + 1) for free derivatives z."""
        out = self.values.copy()
        mask = self.index >= 0
        out[mask] = z[self.index[mask]]
        return out

    def coefficients(self, states: np.ndarray) -> np.ndarray:
        """Polynomial coefficients in local time tau, (m, 2r + 2, axes), for knot states of any
        number of axes (the heading uses the same Hermite conversion)."""
        local = self.segment_states(states)  # (m, axes, n)
        scaled = local * self._pow(self.orders)[:, None, :]
        cs = np.matmul(scaled, hermite.basis(self.r).T).transpose(0, 2, 1)  # (m, k, axes)
        return cs * self._pow(-np.arange(self.n_local))[:, :, None]

    def cost(self, states: np.ndarray) -> float:
        """sum_j int ||x'''||^2 dt over both axes."""
        local = self.segment_states(states)
        return float((np.matmul(local, self.segment_hessian) * local).sum())

    def cut_matrix(
        self, seg: np.ndarray, s: np.ndarray, q: np.ndarray, normal: np.ndarray, bound: np.ndarray
    ) -> tuple[sp.csr_matrix, np.ndarray]:
        """Rows G z <= h of the cuts normal . d^q x/dt^q (seg, s) <= bound."""
        import scipy.sparse as sp

        n_cut = len(seg)
        phi = np.empty((n_cut, self.n_local))
        for order in (1, 2):
            sel = q == order
            if sel.any():
                phi[sel] = hermite.rows(self.r, s[sel], order) * self._scale(order)[seg[sel]]
        vals = self._local_values[seg]  # (c, 2, n)
        g = self.seg_index[seg]  # (c, 2, n)
        coef = phi[:, None, :] * normal[:, :, None]  # (c, 2, n)
        free = g >= 0
        const = np.where(free, 0.0, coef * vals).sum(axis=(1, 2))
        rows_ = np.broadcast_to(np.arange(n_cut)[:, None, None], g.shape)[free]
        mat = sp.csr_matrix((coef[free], (rows_, g[free])), shape=(n_cut, self.n_free))
        return mat, bound - const
