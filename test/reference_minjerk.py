"""Independent minimum-jerk reference in the paper's own form (eqs. 1-4): every polynomial
coefficient is a variable, waypoints / continuity / rest are equality constraints A x = b, and
the KKT system is solved directly (sparse or dense). Shares no code with the optimiser."""

from __future__ import annotations

from math import factorial

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def _deriv_row(degree: int, tau: float, q: int) -> np.ndarray:
    row = np.zeros(degree + 1)
    for k in range(q, degree + 1):
        row[k] = factorial(k) / factorial(k - q) * tau ** (k - q)
    return row


def _jerk_hessian(degree: int, t: float) -> np.ndarray:
    h = np.zeros((degree + 1, degree + 1))
    for i in range(3, degree + 1):
        for j in range(3, degree + 1):
            ci = factorial(i) / factorial(i - 3)
            cj = factorial(j) / factorial(j - 3)
            h[i, j] = ci * cj * t ** (i + j - 5) / (i + j - 5)
    return h


def min_jerk_coefficients(points: np.ndarray, durations: np.ndarray, degree: int, continuity: int, dense: bool = False):
    """Coefficients (m, degree + 1) of the min-jerk spline of one axis through ``points``."""
    m = len(durations)
    n = degree + 1
    rows, rhs = [], []

    def row_for(seg: int, vec: np.ndarray) -> np.ndarray:
        r = np.zeros(m * n)
        r[seg * n : (seg + 1) * n] = vec
        return r

    for j in range(m):
        rows.append(row_for(j, _deriv_row(degree, 0.0, 0)))
        rhs.append(points[j])
        rows.append(row_for(j, _deriv_row(degree, durations[j], 0)))
        rhs.append(points[j + 1])
    for j in range(m - 1):
        for q in range(1, continuity + 1):
            rows.append(row_for(j, _deriv_row(degree, durations[j], q)) - row_for(j + 1, _deriv_row(degree, 0.0, q)))
            rhs.append(0.0)
    for q in range(1, continuity + 1):
        rows.append(row_for(0, _deriv_row(degree, 0.0, q)))
        rhs.append(0.0)
        rows.append(row_for(m - 1, _deriv_row(degree, durations[-1], q)))
        rhs.append(0.0)
    a = np.array(rows)
    b = np.array(rhs)
    h = sp.block_diag([_jerk_hessian(degree, t) for t in durations])
    kkt = sp.bmat([[2 * h, sp.csr_matrix(a).T], [sp.csr_matrix(a), None]]).tocsc()
    full_rhs = np.concatenate([np.zeros(m * n), b])
    if dense:
        sol = np.linalg.solve(kkt.toarray(), full_rhs)
    else:
        sol = spla.spsolve(kkt, full_rhs)
    x = sol[: m * n]
    return x.reshape(m, n), float(x @ (h @ x))
