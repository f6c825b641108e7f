"""Minimum-jerk, time-parametrised leader trajectory under speed and acceleration limits
(SPEC section 3, paper IV.C).

Formulation. The trajectory is a piecewise polynomial of odd degree 2r + 1 written through
its knot states (position and derivatives 1..r, Hermite form, see ``hermite``): C^r by
construction, positions pinned to the waypoints, start and end at rest (derivatives 1..r
zero). The unknowns are the free knot derivatives; the jerk cost sum_j int ||x'''||^2 is a
banded quadratic in them, so the unconstrained optimum is one banded Cholesky solve.

Limits. ||v(t)|| <= v_max and ||a(t)|| <= a_max are imposed as cutting planes: wherever a dense
check (>= ``samples_per_segment`` samples per segment) finds a violation, the linear cut
n . v(t) <= (1 - margin) v_max with n = v(t)/||v(t)|| is added at that instant, and the sparse
QP is solved again with Clarabel (through qpsolvers). Cuts are inner constraints of the norm
ball's supporting half-planes, so the loop ends exactly when the dense check holds on the
norms. If the QP turns infeasible or the cuts do not settle, the offending segments are
stretched in time and the loop restarts (bounded rounds, reported).

Collinear merge (optional, default on). The interior of a straight lane needs no knot at each
waypoint: the lane's middle becomes one segment whose cross-track derivatives are zero at both
ends, so it is exactly straight and passes through every dropped waypoint. The turns keep
``keep_segments`` waypoint segments at each lane end, where the optimiser has its freedom.
The problem then scales with the number of lanes, not waypoints.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import qpsolvers
import scipy.linalg
import scipy.sparse as sp

from . import hermite
from .coverage import CoveragePlan
from .errors import InvalidLimits, TrajectoryInfeasible
from .polynomial import PiecewisePolynomial


@dataclass(frozen=True)
class TrajectorySettings:
    """Dynamics limits and solver settings of the leader trajectory."""

    degree: int = 7
    cruise_speed: float = 10.0
    max_speed: float = 12.0
    max_acceleration: float = 2.5
    altitude: float = 0.0  # z of the leader reference [m]
    samples_per_segment: int = 50  # dense check: at least this many per segment
    check_interval: float = 1.0  # ... and at most this far apart [s]
    merge_collinear: bool = True
    keep_segments: int = 2  # waypoint segments kept at each lane end when merging
    cut_margin: float = 0.02  # cuts sit at (1 - margin) of the limit
    max_cut_rounds: int = 30
    max_stretch_rounds: int = 8
    stretch_factor: float = 1.3

    def __post_init__(self) -> None:
        if int(self.degree) != self.degree or self.degree < 5 or self.degree % 2 == 0:
            raise InvalidLimits(f"trajectory degree = {self.degree!r}: must be odd and >= 5 (Hermite form 2r + 1)")
        positive = ("cruise_speed", "max_speed", "max_acceleration", "check_interval", "stretch_factor")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise InvalidLimits(f"limits.{name} = {value!r}: must be finite and > 0")
        if self.cruise_speed > self.max_speed:
            raise InvalidLimits(
                f"limits.cruise_speed = {self.cruise_speed} m/s exceeds limits.max_speed = {self.max_speed} m/s"
            )
        if self.stretch_factor <= 1.0:
            raise InvalidLimits(f"stretch_factor = {self.stretch_factor}: must be > 1")
        if not (0.0 <= self.cut_margin < 0.5):
            raise InvalidLimits(f"cut_margin = {self.cut_margin}: must be in [0, 0.5)")
        if self.samples_per_segment < 2:
            raise InvalidLimits(f"samples_per_segment = {self.samples_per_segment}: must be >= 2")
        if not math.isfinite(self.altitude):
            raise InvalidLimits(f"leader altitude = {self.altitude!r}: must be finite")

    @property
    def order(self) -> int:
        """r: continuity order imposed at every knot (derivatives 0..r)."""
        return (self.degree - 1) // 2


@dataclass(frozen=True)
class LeaderTrajectory:
    """The virtual leader's reference sigma(t) = [x, y, z, psi](t) and how it was obtained."""

    polynomial: PiecewisePolynomial  # axes x, y, z, psi (map frame)
    segment_lanes: np.ndarray  # (m,) lane each segment is on or leads to
    knot_waypoints: np.ndarray  # (m + 1,) waypoint index of each knot
    waypoint_times: np.ndarray  # (M,) time the leader passes each waypoint [s]
    lane_axis_yaw: float  # map-frame angle of the sweep direction [rad]
    max_speed: float  # dense check maxima [m/s], [m/s^2]
    max_acceleration: float
    jerk_cost: float  # sum_j int ||x'''||^2 dt over the plane [m^2/s^5]
    stretch_rounds: int
    cut_rounds: int
    cuts: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return self.polynomial.duration

    def sample(self, t: np.ndarray | float) -> dict[str, np.ndarray]:
        """Position (k, 3), velocity (k, 3), acceleration (k, 3), jerk (k, 3) and yaw (k,)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        pose = self.polynomial.evaluate(t, 0)
        out = {"position": pose[:, :3], "yaw": pose[:, 3]}
        for q, name in enumerate(("velocity", "acceleration", "jerk"), start=1):
            out[name] = self.polynomial.evaluate(t, q)[:, :3]
        return out


# --------------------------------------------------------------------------------------------
# Time allocation and knot selection


def _arcs(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chord d, turn angle phi and radius of every segment seen as a circular arc.

    The kink at each waypoint is shared between its two segments in proportion to their
    lengths: the turn is flown where there is room (a lane's short last segment stays straight,
    the long transit to the next lane carries the whole U-turn).
    """
    seg = np.diff(xy, axis=0)
    d = np.linalg.norm(seg, axis=1)
    if np.any(d <= 0.0):
        raise TrajectoryInfeasible("two consecutive waypoints coincide: every segment needs length > 0")
    u = seg / d[:, None]
    kink = np.arccos(np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1.0, 1.0))
    share = d[:-1] / (d[:-1] + d[1:])
    phi = np.zeros(len(d))
    phi[:-1] += kink * share
    phi[1:] += kink * (1.0 - share)
    half = 0.5 * np.minimum(phi, math.pi)
    with np.errstate(divide="ignore"):
        radius = np.where(half > 1e-6, d / (2.0 * np.sin(half)), np.inf)
    return d, phi, radius


def speed_profile(xy: np.ndarray, settings: TrajectorySettings) -> tuple[np.ndarray, np.ndarray]:
    """Passing speed at every waypoint and the arc length of every segment.

    Speeds are cruise where possible, zero at the ends, and on a turning segment at most what
    the lateral acceleration a_max / 2 allows on its radius. They are then made reachable from
    their neighbours at a_max / 2 in both directions (v_b^2 <= v_a^2 + a_max s), a min-plus
    recurrence that ``minimum.accumulate`` solves without a Python loop.
    """
    d, phi, radius = _arcs(xy)
    arc = d.copy()
    bent = np.isfinite(radius)
    arc[bent] = radius[bent] * phi[bent]
    seg_cap = np.minimum(settings.cruise_speed, np.sqrt(0.5 * settings.max_acceleration * radius))
    cap = np.concatenate([[0.0], np.minimum(seg_cap[:-1], seg_cap[1:]), [0.0]]) ** 2
    gain = settings.max_acceleration * arc
    fwd = np.concatenate([[0.0], np.cumsum(gain)])
    w = fwd + np.minimum.accumulate(cap - fwd)
    bwd = np.concatenate([np.cumsum(gain[::-1])[::-1], [0.0]])
    w = np.minimum(w, bwd + np.minimum.accumulate((w - bwd)[::-1])[::-1])
    return np.sqrt(np.maximum(w, 0.0)), arc


def allocate_times(xy: np.ndarray, settings: TrajectorySettings) -> np.ndarray:
    """Segment durations: arc length over the mean of the end speeds (constant acceleration);
    the paper's d / cruise on straight runs."""
    return _durations(*speed_profile(xy, settings), settings)


def _durations(v: np.ndarray, arc: np.ndarray, settings: TrajectorySettings) -> np.ndarray:
    va, vb = v[:-1], v[1:]
    both_rest = (va + vb) <= 1e-9
    t_rest = 2.0 * np.sqrt(2.0 * arc / settings.max_acceleration)  # a lone segment from rest to rest
    return np.where(both_rest, t_rest, 2.0 * arc / np.maximum(va + vb, 1e-12))


def select_knots(plan: CoveragePlan, settings: TrajectorySettings, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Waypoint indices kept as knots, and which knot gaps are merged straight lane runs.

    A lane's waypoint is dropped only if its neighbours on the same lane are flown at cruise
    speed (the whole run is then one constant-speed segment) and it is more than
    ``keep_segments`` from the lane's ends. ``speeds`` is the waypoints' speed profile.
    """
    m_total = len(plan.waypoints)
    if not settings.merge_collinear:
        return np.arange(m_total), np.zeros(m_total - 1, dtype=bool)
    at_cruise = speeds >= settings.cruise_speed * (1.0 - 1e-12)
    keep = ~(at_cruise & np.roll(at_cruise, 1) & np.roll(at_cruise, -1))
    keep[[0, -1]] = True
    k = settings.keep_segments
    for lane in plan.lanes:
        lo, hi = lane.first, lane.first + lane.count - 1
        keep[lo : min(lo + k, hi) + 1] = True
        keep[max(hi - k, lo) : hi + 1] = True
    knots = np.flatnonzero(keep)
    merged = np.diff(knots) > 1
    return knots, merged


# --------------------------------------------------------------------------------------------
# The knot-state problem

# The QP goes through its dual while it has at most _DUAL_CUTS cuts and P^-1 G' at most
# _DUAL_LIMIT entries (160 MB); past that the sparse primal QP goes to Clarabel as it is.
_DUAL_CUTS = 400
_DUAL_LIMIT = 20_000_000


class _KnotProblem:
    """Free knot derivatives z of a two-axis (along, across) Hermite trajectory."""

    def __init__(
        self,
        pos: np.ndarray,
        durations: np.ndarray,
        fixed: np.ndarray,
        r: int,
        fixed_values: np.ndarray | None = None,
    ) -> None:
        self.r = r
        self.n_local = 2 * r + 2
        self.durations = durations
        n_knots = len(pos)
        self.values = np.zeros((n_knots, 2, r + 1))
        if fixed_values is not None:
            self.values[:, :, 1:] = np.where(fixed, fixed_values, 0.0)
        self.values[:, :, 0] = pos
        free = np.ones((n_knots, 2, r + 1), dtype=bool)
        free[:, :, 0] = False
        free[:, :, 1:] &= ~fixed
        self.index = np.full((n_knots, 2, r + 1), -1)
        self.index[free] = np.arange(int(free.sum()))
        self.n_free = int(free.sum())
        # Local end states of every segment: (m, 2 axes, 2r + 2) gathered from knots j and j+1.
        self.seg_index = np.concatenate([self.index[:-1], self.index[1:]], axis=2)
        self.orders = hermite.state_orders(r)
        self._assemble_cost()

    @cached_property
    def _powers(self) -> np.ndarray:
        """T^k for k = -7 .. 2r + 2 by repeated products (column k + 7): no float pow."""
        t = self.durations
        lo, hi = 7, 2 * self.r + 2
        table = np.empty((len(t), lo + hi + 1))
        table[:, lo] = 1.0
        for k in range(1, hi + 1):
            table[:, lo + k] = table[:, lo + k - 1] * t
        inv = 1.0 / t
        for k in range(1, lo + 1):
            table[:, lo - k] = table[:, lo - k + 1] * inv
        return table

    def _pow(self, expo: np.ndarray) -> np.ndarray:
        return self._powers[:, np.asarray(expo) + 7]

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
            rr = np.broadcast_to(g[:, :, None], h.shape)[pair]
            cc = np.broadcast_to(g[:, None, :], h.shape)[pair]
            rows_.append(rr)
            cols_.append(cc)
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
        return sp.csc_matrix((self.P_data, (self.P_rows, self.P_cols)), shape=(self.n_free,) * 2)

    @cached_property
    def _cholesky(self) -> np.ndarray:
        """Banded Cholesky factor of P (lower form): P is SPD and banded in knot order."""
        below = self.P_rows >= self.P_cols
        rr, cc, dd = self.P_rows[below], self.P_cols[below], self.P_data[below]
        bw = int((rr - cc).max())
        flat = np.bincount((rr - cc) * self.n_free + cc, weights=dd, minlength=(bw + 1) * self.n_free)
        return scipy.linalg.cholesky_banded(flat.reshape(bw + 1, self.n_free), lower=True, check_finite=False)

    def solve_p(self, rhs: np.ndarray) -> np.ndarray:
        """P^-1 rhs (one or several right-hand sides) with the banded factor."""
        return scipy.linalg.cho_solve_banded((self._cholesky, True), rhs, check_finite=False)

    def solve_unconstrained(self) -> np.ndarray:
        """The unconstrained optimum z0 = -P^-1 q: one banded Cholesky solve."""
        if self.n_free == 0:
            return np.zeros(0)
        return self.solve_p(-self.q)

    def solve_with_cuts(self, g: sp.csr_matrix, h: np.ndarray, z0: np.ndarray) -> np.ndarray | None:
        """min 1/2 z'Pz + q'z subject to G z <= h (None if infeasible), by qpsolvers + Clarabel.

        With few cuts k the QP is solved exactly through its dual in the k multipliers:
        z = z0 - P^-1 G' lambda, where lambda >= 0 minimises 1/2 lambda' (G P^-1 G') lambda -
        lambda' (G z0 - h). P^-1 G' costs k banded solves, so the whole solve stays linear in the
        number of waypoints. With many cuts (``_DUAL_CUTS``, ``_DUAL_LIMIT``) the sparse primal QP
        is handed to Clarabel instead.
        """
        k = g.shape[0]
        with warnings.catch_warnings():
            # qpsolvers warns on Clarabel's AlmostSolved; the dense check that follows decides.
            warnings.simplefilter("ignore", UserWarning)
            if k <= _DUAL_CUTS and k * self.n_free <= _DUAL_LIMIT:
                y = self.solve_p(g.T.toarray())
                m = np.asarray(g @ y)
                m = 0.5 * (m + m.T)
                dual = qpsolvers.solve_problem(
                    qpsolvers.Problem(sp.csc_matrix(m), -(g @ z0 - h), lb=np.zeros(k)), solver="clarabel", verbose=False
                )
                if not dual.found or dual.x is None:
                    return None
                return z0 - y @ np.maximum(dual.x, 0.0)
            primal = qpsolvers.solve_problem(
                qpsolvers.Problem(self.P, self.q, g.tocsc(), h), solver="clarabel", verbose=False
            )
        return primal.x if primal.found and primal.x is not None else None

    def states(self, z: np.ndarray) -> np.ndarray:
        """Physical knot states (knots, 2, r + 1) for free derivatives z."""
        out = self.values.copy()
        mask = self.index >= 0
        out[mask] = z[self.index[mask]]
        return out

    def coefficients(self, states: np.ndarray) -> np.ndarray:
        """Polynomial coefficients in local time tau, (m, 2r + 2, axes)."""
        local = self.segment_states(states)  # (m, axes, n)
        scaled = local * self._pow(self.orders)[:, None, :]
        cs = np.matmul(scaled, hermite.basis(self.r).T).transpose(0, 2, 1)  # (m, k, axes)
        return cs * self._pow(-np.arange(self.n_local))[:, :, None]

    def cost(self, states: np.ndarray) -> float:
        local = self.segment_states(states)
        return float((np.matmul(local, self.segment_hessian) * local).sum())

    def cut_matrix(
        self, seg: np.ndarray, s: np.ndarray, q: np.ndarray, normal: np.ndarray, bound: np.ndarray
    ) -> tuple[sp.csr_matrix, np.ndarray]:
        """Rows G z <= h of the cuts normal . d^q x/dt^q (seg, s) <= bound."""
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


# --------------------------------------------------------------------------------------------
# Dense check


def _dense_samples(durations: np.ndarray, settings: TrajectorySettings) -> tuple[np.ndarray, np.ndarray]:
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
    seg, s = _dense_samples(poly.durations, settings)
    vel, acc = poly.evaluate_derivatives(seg, s * poly.durations[seg], (1, 2), slice(0, 2))
    return seg, s, vel, acc


def _worst_per_segment(seg: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """Index of the largest positive excess in every segment that has one."""
    bad = np.flatnonzero(excess > 0.0)
    if bad.size == 0:
        return bad
    order = np.lexsort((-excess[bad], seg[bad]))
    ranked = bad[order]
    first = np.concatenate([[True], seg[ranked][1:] != seg[ranked][:-1]])
    return ranked[first]


# --------------------------------------------------------------------------------------------
# The optimiser


def _solve_with_cuts(
    problem: _KnotProblem, settings: TrajectorySettings, tol: float, clock: dict[str, float]
) -> tuple[np.ndarray | None, np.ndarray, int, int]:
    """Cutting-plane loop; returns (z or None, offending segments, rounds, cuts). The time spent
    in its dense checks is added to ``clock["loop_checks"]``."""
    z0 = z = problem.solve_unconstrained()
    g_blocks: list[sp.csr_matrix] = []
    h_blocks: list[np.ndarray] = []
    offending = np.zeros(0, dtype=int)
    n_cuts = 0
    # A speed cut below the cruise speed would make straight runs infeasible: keep the margin
    # within half the gap between cruise and the limit.
    gap = 0.5 * (settings.max_speed - settings.cruise_speed) / settings.max_speed
    v_bound = settings.max_speed * (1.0 - min(settings.cut_margin, gap))
    a_bound = settings.max_acceleration * (1.0 - settings.cut_margin)
    for rounds in range(settings.max_cut_rounds + 1):
        t_check = time.perf_counter()
        coeffs = problem.coefficients(problem.states(z))
        poly = PiecewisePolynomial(problem.durations, coeffs)
        seg, s, vel, acc = dense_check(poly, settings)
        clock["loop_checks"] = clock.get("loop_checks", 0.0) + time.perf_counter() - t_check
        speed = np.linalg.norm(vel, axis=1)
        accel = np.linalg.norm(acc, axis=1)
        iv = _worst_per_segment(seg, speed - settings.max_speed * (1.0 + tol))
        ia = _worst_per_segment(seg, accel - settings.max_acceleration * (1.0 + tol))
        if iv.size == 0 and ia.size == 0:
            return z, offending, rounds, n_cuts
        offending = np.union1d(seg[iv], seg[ia])
        if rounds == settings.max_cut_rounds:
            break
        c_seg = np.concatenate([seg[iv], seg[ia]])
        c_s = np.concatenate([s[iv], s[ia]])
        c_q = np.concatenate([np.ones(iv.size, int), np.full(ia.size, 2)])
        vec = np.concatenate([vel[iv], acc[ia]])
        normal = vec / np.linalg.norm(vec, axis=1)[:, None]
        bound = np.concatenate([np.full(iv.size, v_bound), np.full(ia.size, a_bound)])
        g, h = problem.cut_matrix(c_seg, c_s, c_q, normal, bound)
        g_blocks.append(g)
        h_blocks.append(h)
        n_cuts += len(h)
        z = problem.solve_with_cuts(sp.vstack(g_blocks).tocsr(), np.concatenate(h_blocks), z0)
        if z is None:
            return None, offending, rounds + 1, n_cuts
    return None, offending, settings.max_cut_rounds, n_cuts


def _headings(plan: CoveragePlan, knots: np.ndarray) -> np.ndarray:
    """Knot headings: the lane direction, unwrapped so each lane change turns by +-pi towards
    the next lane (left if the next lane lies to the left of the direction of travel)."""
    psi = plan.headings[knots]
    xy = plan.waypoints[knots]
    out = np.empty_like(psi)
    out[0] = psi[0]
    step = np.diff(psi)
    step = (step + math.pi) % (2.0 * math.pi) - math.pi
    travel = np.stack([np.cos(psi[:-1]), np.sin(psi[:-1])], axis=1)
    move = np.diff(xy, axis=0)
    left = travel[:, 0] * move[:, 1] - travel[:, 1] * move[:, 0] > 0.0
    reversal = np.abs(np.abs(step) - math.pi) < 1e-6
    step = np.where(reversal, np.where(left, math.pi, -math.pi), step)
    out[1:] = psi[0] + np.cumsum(step)
    return out


def _passage_times(
    plan: CoveragePlan, knots: np.ndarray, coeffs_along: np.ndarray, durations: np.ndarray
) -> np.ndarray:
    """Time the leader passes every waypoint: knot times, and for waypoints inside a merged
    straight run the root of along(tau) = along_w (bisection, the run being monotone)."""
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    times = np.empty(len(plan.waypoints))
    times[knots] = starts
    inner = np.setdiff1d(np.arange(len(plan.waypoints)), knots)
    if inner.size:
        seg = np.searchsorted(knots, inner) - 1
        target, _ = plan.frame.to_local(plan.waypoints[inner])
        c = coeffs_along[seg]

        def along(tau: np.ndarray) -> np.ndarray:
            out = c[:, -1].copy()
            for k in range(c.shape[1] - 2, -1, -1):
                out = out * tau + c[:, k]
            return out

        rising = along(durations[seg]) >= c[:, 0]

        lo, hi = np.zeros(inner.size), durations[seg].copy()
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            below = (along(mid) < target) == rising
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        times[inner] = starts[seg] + 0.5 * (lo + hi)
    return times


def optimise_trajectory(plan: CoveragePlan, settings: TrajectorySettings) -> LeaderTrajectory:
    """Constrained minimum-jerk leader trajectory through every waypoint of ``plan``."""
    if len(plan.waypoints) < 2:
        raise TrajectoryInfeasible(
            "the coverage plan has a single waypoint: the polygon fits in one footprint, no "
            "trajectory is needed (lower the coverage length or enlarge the area)"
        )
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    r = settings.order
    speeds, arc = speed_profile(plan.waypoints, settings)
    knots, merged = select_knots(plan, settings, speeds)
    base = _durations(speeds, arc, settings)
    cum = np.concatenate([[0.0], np.cumsum(base)])
    durations = np.diff(cum[knots])
    along, across = plan.frame.to_local(plan.waypoints[knots])
    pos = np.stack([along, across], axis=1)
    fixed = np.zeros((len(knots), 2, r), dtype=bool)
    fixed[0] = fixed[-1] = True  # start and end at rest
    # Merged straight runs are flown at constant speed: at both ends the cross-track
    # derivatives are zero and the along-track velocity is the run's mean, so the run's single
    # segment is an exact straight line at cruise speed through every dropped waypoint.
    runs = np.flatnonzero(merged)
    fixed[runs] = fixed[runs + 1] = True
    timings["allocation"] = time.perf_counter() - t0

    tol = 1e-6
    z = None
    assembly = solve = 0.0
    cut_rounds = n_cuts = 0
    for stretch in range(settings.max_stretch_rounds + 1):
        ta = time.perf_counter()
        values = np.zeros((len(knots), 2, r))
        run_speed = np.diff(along)[runs] / durations[runs]
        values[runs, 0, 0] = run_speed
        values[runs + 1, 0, 0] = run_speed
        problem = _KnotProblem(pos, durations, fixed, r, values)
        tb = time.perf_counter()
        z, offending, rounds, cuts = _solve_with_cuts(problem, settings, tol, timings)
        tc = time.perf_counter()
        assembly += tb - ta
        solve += tc - tb
        cut_rounds += rounds
        n_cuts += cuts
        if z is not None:
            break
        if stretch == settings.max_stretch_rounds:
            raise TrajectoryInfeasible(
                f"limits v_max = {settings.max_speed} m/s, a_max = {settings.max_acceleration} m/s^2 "
                f"still violated on {offending.size} segment(s) after {stretch} stretching rounds "
                f"(first at segment {int(offending[0]) if offending.size else -1}); raise the limits, "
                "lower the cruise speed or allow more rounds"
            )
        grow = np.zeros(len(durations), dtype=bool)
        grow[offending] = True
        grow[np.clip(offending - 1, 0, None)] = True
        grow[np.clip(offending + 1, None, len(durations) - 1)] = True
        durations = np.where(grow, durations * settings.stretch_factor, durations)
    timings["assembly"] = assembly
    timings["solve"] = solve  # includes the loop's dense checks, timings["loop_checks"]

    tc = time.perf_counter()
    states = problem.states(z)
    plane = problem.coefficients(states)  # (m, n, 2) along / across
    # Heading: the lane direction at every knot with zero derivatives, same Hermite form.
    psi_states = np.zeros((len(knots), 1, r + 1))
    psi_states[:, 0, 0] = _headings(plan, knots)
    psi_coeffs = problem.coefficients(psi_states)[:, :, 0]
    coeffs = np.zeros((len(durations), 2 * r + 2, 4))
    frame = plan.frame
    for axis in range(2):
        coeffs[:, :, axis] = plane[:, :, 0] * frame.along[axis] + plane[:, :, 1] * frame.across[axis]
        coeffs[:, 0, axis] += frame.origin[axis]
    coeffs[:, 0, 2] = settings.altitude
    coeffs[:, :, 3] = psi_coeffs
    poly = PiecewisePolynomial(durations, coeffs)
    _, _, vel, acc = dense_check(poly, settings)
    lanes = plan.lane_of[knots[1:]]
    times = _passage_times(plan, knots, plane[:, :, 0], durations)
    timings["check"] = time.perf_counter() - tc
    timings["total"] = time.perf_counter() - t0
    return LeaderTrajectory(
        polynomial=poly,
        segment_lanes=lanes,
        knot_waypoints=knots,
        waypoint_times=times,
        lane_axis_yaw=frame.yaw,
        max_speed=float(np.linalg.norm(vel, axis=1).max()),
        max_acceleration=float(np.linalg.norm(acc, axis=1).max()),
        jerk_cost=problem.cost(states),
        stretch_rounds=stretch,
        cut_rounds=cut_rounds,
        cuts=n_cuts,
        timings=timings,
    )


def unconstrained_reference(plan: CoveragePlan, settings: TrajectorySettings) -> tuple[PiecewisePolynomial, float]:
    """The unconstrained minimum-jerk spline through every waypoint (no merge, no limits): one
    banded solve, the lower bound the constrained solve is measured against."""
    r = settings.order
    durations = allocate_times(plan.waypoints, settings)
    along, across = plan.frame.to_local(plan.waypoints)
    fixed = np.zeros((len(along), 2, r), dtype=bool)
    fixed[0] = fixed[-1] = True
    problem = _KnotProblem(np.stack([along, across], axis=1), durations, fixed, r)
    states = problem.states(problem.solve_unconstrained())
    return PiecewisePolynomial(durations, problem.coefficients(states)), problem.cost(states)
