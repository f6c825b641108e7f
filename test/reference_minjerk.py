"""Independent minimum-jerk reference in the paper's own form (eqs. 1-4): every polynomial
coefficient is a variable, waypoints / continuity / rest are equality constraints A x = b, and
the KKT system is solved directly (sparse or dense). Shares no code with the optimiser.

Each segment's coefficients are taken in its normalised time s = tau / T_j in [0, 1] (so the
KKT system stays well conditioned up to degree 11) and converted to powers of tau at the end."""

from __future__ import annotations

from math import factorial

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def _deriv_row(degree: int, s: float, q: int, t: float) -> np.ndarray:
    """d^q x / d tau^q at normalised time s of a segment of duration t, as a row on a_k."""
    row = np.zeros(degree + 1)
    for k in range(q, degree + 1):
        row[k] = factorial(k) / factorial(k - q) * s ** (k - q) / t**q
    return row


def _jerk_hessian(degree: int, t: float) -> np.ndarray:
    """int_0^T (x''')^2 d tau = a' H a for the normalised coefficients a."""
    h = np.zeros((degree + 1, degree + 1))
    for i in range(3, degree + 1):
        for j in range(3, degree + 1):
            ci = factorial(i) / factorial(i - 3)
            cj = factorial(j) / factorial(j - 3)
            h[i, j] = ci * cj / (i + j - 5) / t**5
    return h


def min_jerk_coefficients(points: np.ndarray, durations: np.ndarray, degree: int, continuity: int, dense: bool = False):
    """Coefficients (m, degree + 1) in powers of tau of the min-jerk spline of one axis through
    ``points``, and its jerk cost."""
    m = len(durations)
    n = degree + 1
    rows, rhs = [], []

    def row_for(seg: int, vec: np.ndarray) -> np.ndarray:
        r = np.zeros(m * n)
        r[seg * n : (seg + 1) * n] = vec
        return r

    for j in range(m):
        t = durations[j]
        rows.append(row_for(j, _deriv_row(degree, 0.0, 0, t)))
        rhs.append(points[j])
        rows.append(row_for(j, _deriv_row(degree, 1.0, 0, t)))
        rhs.append(points[j + 1])
    for j in range(m - 1):
        for q in range(1, continuity + 1):
            rows.append(
                row_for(j, _deriv_row(degree, 1.0, q, durations[j]))
                - row_for(j + 1, _deriv_row(degree, 0.0, q, durations[j + 1]))
            )
            rhs.append(0.0)
    for q in range(1, continuity + 1):
        rows.append(row_for(0, _deriv_row(degree, 0.0, q, durations[0])))
        rhs.append(0.0)
        rows.append(row_for(m - 1, _deriv_row(degree, 1.0, q, durations[-1])))
        rhs.append(0.0)
    a = np.array(rows)
    b = np.array(rhs)
    h = sp.block_diag([_jerk_hessian(degree, t) for t in durations])
    kkt = sp.bmat([[2 * h, sp.csr_matrix(a).T], [sp.csr_matrix(a), None]]).tocsc()
    full_rhs = np.concatenate([np.zeros(m * n), b])
    sol = np.linalg.solve(kkt.toarray(), full_rhs) if dense else spla.spsolve(kkt, full_rhs)
    x = sol[: m * n]
    cost = float(x @ (h @ x))
    scaled = x.reshape(m, n) / np.power(np.asarray(durations, dtype=float)[:, None], np.arange(n)[None, :])
    return scaled, cost
