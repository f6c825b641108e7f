"""The knot problem's quadratic programme: the unconstrained optimum by one banded Cholesky
solve, and the cut-constrained QP by qpsolvers + Clarabel, through its dual while cuts are few.
"""

from __future__ import annotations

import warnings
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

from .knots import KnotProblem

# The QP goes through its dual while it has at most DUAL_CUTS cuts and P^-1 G' at most
# DUAL_LIMIT entries (160 MB); past that the sparse primal QP goes to Clarabel as it is.
DUAL_CUTS = 400
DUAL_LIMIT = 20_000_000
# A cut belongs to an infeasibility's core when its weight in the Farkas certificate is at least
# this fraction of the largest (the certificates seen hold the core at 1e-2 .. 1, the rest far below).
CONFLICT_WEIGHT = 1e-2


class BandedQP:
    """min 1/2 z'Pz + q'z (subject to cuts G z <= h) for a knot problem's banded P."""

    def __init__(self, problem: KnotProblem) -> None:
        self.problem = problem

    @cached_property
    def _scale(self) -> np.ndarray:
        """D = diag(P)^-1/2: the knot derivatives span many orders of magnitude (T^(d_i + d_j - 5)
        for derivative orders up to r), so P is factored as D^-1 (D P D) D^-1, well conditioned."""
        p = self.problem
        diag = np.bincount(p.P_rows[p.P_rows == p.P_cols], weights=p.P_data[p.P_rows == p.P_cols], minlength=p.n_free)
        return 1.0 / np.sqrt(diag)

    @cached_property
    def _cholesky(self) -> np.ndarray:
        """Banded Cholesky factor of D P D (lower form): P is SPD and banded in knot order."""
        import scipy.linalg  # here: scipy's first import is a fifth of a second of start-up

        p = self.problem
        below = p.P_rows >= p.P_cols
        rr, cc, dd = p.P_rows[below], p.P_cols[below], p.P_data[below]
        dd = dd * self._scale[rr] * self._scale[cc]
        bw = int((rr - cc).max())
        flat = np.bincount((rr - cc) * p.n_free + cc, weights=dd, minlength=(bw + 1) * p.n_free)
        return scipy.linalg.cholesky_banded(flat.reshape(bw + 1, p.n_free), lower=True, check_finite=False)

    def solve_p(self, rhs: np.ndarray) -> np.ndarray:
        """P^-1 rhs (one or several right-hand sides) with the banded factor of D P D."""
        import scipy.linalg

        d = self._scale if np.ndim(rhs) == 1 else self._scale[:, None]
        return d * scipy.linalg.cho_solve_banded((self._cholesky, True), d * rhs, check_finite=False)

    def solve_unconstrained(self) -> np.ndarray:
        """The unconstrained optimum z0 = -P^-1 q: one banded Cholesky solve."""
        if self.problem.n_free == 0:
            return np.zeros(0)
        return self.solve_p(-self.problem.q)

    def solve_with_cuts(self, g: sp.csr_matrix, h: np.ndarray, z0: np.ndarray) -> np.ndarray | None:
        """min 1/2 z'Pz + q'z subject to G z <= h (None if infeasible, ``conflict`` then says
        which cuts), by qpsolvers + Clarabel.

        With few cuts k the QP is solved exactly through its dual in the k multipliers:
        z = z0 - P^-1 G' lambda, where lambda >= 0 minimises 1/2 lambda' (G P^-1 G') lambda -
        lambda' (G z0 - h). P^-1 G' costs k banded solves, so the whole solve stays linear in the
        number of waypoints. With many cuts (``DUAL_CUTS``, ``DUAL_LIMIT``) the sparse primal QP
        is handed to Clarabel instead.
        """
        import qpsolvers  # here: a sixth of a second of start-up, for the nodes that solve
        import scipy.sparse as sp

        k = g.shape[0]
        p = self.problem
        with warnings.catch_warnings():
            # qpsolvers warns on Clarabel's AlmostSolved; the dense check that follows decides.
            warnings.simplefilter("ignore", UserWarning)
            if k <= DUAL_CUTS and k * p.n_free <= DUAL_LIMIT:
                y = self.solve_p(g.T.toarray())
                m = np.asarray(g @ y)
                m = 0.5 * (m + m.T)
                dual = qpsolvers.solve_problem(
                    qpsolvers.Problem(sp.csc_matrix(m), -(g @ z0 - h), lb=np.zeros(k)), solver="clarabel", verbose=False
                )
                if dual.found and dual.x is not None:
                    return z0 - y @ np.maximum(dual.x, 0.0)
            primal = qpsolvers.solve_problem(
                qpsolvers.Problem(p.P, p.q, g.tocsc(), h), solver="clarabel", verbose=False
            )
        return primal.x if primal.found and primal.x is not None else None

    @staticmethod
    def conflict(g: sp.csr_matrix, h: np.ndarray) -> np.ndarray:
        """The cuts that cannot hold together: the support of the Farkas certificate that
        proves it most strongly, min h'y over y >= 0 with G'y = 0 and sum(y) = 1 (an LP; h'y < 0
        is the proof), each cut at >= CONFLICT_WEIGHT of the largest weight. These are the
        segments that need more time, which the last dense check's violations need not be.
        Without a certificate (the solver gave up), every cut is a suspect."""
        import qpsolvers
        import scipy.sparse as sp

        k = g.shape[0]
        gt = sp.csc_matrix(g.T)
        nz = np.flatnonzero(np.diff(gt.tocsr().indptr))  # unknowns that some cut involves
        eq = sp.vstack([gt.tocsr()[nz], sp.csr_matrix(np.ones((1, k)))]).tocsc()
        rhs = np.zeros(eq.shape[0])
        rhs[-1] = 1.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            res = qpsolvers.solve_problem(
                qpsolvers.Problem(sp.csc_matrix((k, k)), np.asarray(h, float), A=eq, b=rhs, lb=np.zeros(k)),
                solver="clarabel",
                verbose=False,
            )
        y = None if res.x is None else np.asarray(res.x, dtype=float)
        if not res.found or y is None or not np.isfinite(y).all() or float(h @ y) >= 0.0:
            return np.arange(k)
        return np.flatnonzero(y >= CONFLICT_WEIGHT * y.max())
