"""Piecewise polynomials in segment-local time: the leader reference sigma(t) (paper eq. 1).

Segment j covers [t_j, t_j + T_j); its coefficients are ascending powers of the local time
tau = t - t_j. This is exactly the layout of formation_msgs/PolynomialTrajectory, so any
consumer evaluates the reference the same way.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np


@cache
def _falling_floats(degree: int, derivative: int) -> list[float]:
    return _falling(degree, derivative).tolist()


@cache
def _falling(degree: int, derivative: int) -> np.ndarray:
    """k (k - 1) ... (k - q + 1) for k = q .. degree: what d^q/dtau^q brings down from tau^k."""
    powers = np.arange(derivative, degree + 1)
    falling = np.ones(powers.size)
    for d in range(derivative):
        falling *= powers - d
    falling.setflags(write=False)
    return falling


@dataclass(frozen=True)
class PiecewisePolynomial:
    """m segments of degree ``degree`` over ``n_axes`` axes.

    ``coefficients`` has shape (m, degree + 1, n_axes). Before t = 0 the value is the start
    point at rest, after the end the end point at rest.
    """

    durations: np.ndarray
    coefficients: np.ndarray

    def __post_init__(self) -> None:
        if self.coefficients.ndim != 3 or self.coefficients.shape[0] != self.durations.shape[0]:
            raise ValueError("coefficients must be (segments, degree + 1, axes)")
        if not np.all(self.durations > 0.0):
            raise ValueError("every segment duration must be > 0")

    @property
    def degree(self) -> int:
        return self.coefficients.shape[1] - 1

    @cached_property
    def starts(self) -> np.ndarray:
        """Start time t_j of every segment [s] (computed once: the setpoint law reads it per tick)."""
        out = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        out.setflags(write=False)
        return out

    @cached_property
    def duration(self) -> float:
        return float(self.durations.sum())

    def locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and local time tau for every time t (clamped to the trajectory)."""
        t = np.asarray(t, dtype=float)
        starts = self.starts
        seg = np.minimum(np.maximum(np.searchsorted(starts, t, side="right") - 1, 0), len(starts) - 1)
        tau = np.minimum(np.maximum(t - starts[seg], 0.0), self.durations[seg])
        return seg, tau

    def locate_one(self, t: float) -> tuple[int, float]:
        """``locate`` of one time in plain floats (the same bits): segment index and local time."""
        starts = self._starts_list
        seg = min(max(bisect.bisect_right(starts, t) - 1, 0), len(starts) - 1)
        return seg, min(max(t - starts[seg], 0.0), self._durations_list[seg])

    def evaluate(self, t: np.ndarray | float, derivative: int = 0) -> np.ndarray:
        """Value (or derivative) at times t, shape t.shape + (n_axes,)."""
        if np.ndim(t) == 0:  # one instant (the setpoint law's every tick): plain floats, same bits
            tf = float(t)
            seg, tau = self.locate_one(tf)
            out = self._evaluate_one(seg, tau, derivative)
            if derivative > 0 and (tf < 0.0 or tf > self.duration):
                out[:] = 0.0
            return out[0]
        t = np.asarray(t, dtype=float)
        seg, tau = self.locate(t.ravel())
        out = self.evaluate_local(seg, tau, derivative)
        if derivative > 0:
            outside = (t.ravel() < 0.0) | (t.ravel() > self.duration)
            out[outside] = 0.0
        return out.reshape((*t.shape, self.coefficients.shape[2]))

    def evaluate_derivatives(
        self, seg: np.ndarray, tau: np.ndarray, derivatives: tuple[int, ...], axes: slice = slice(None)
    ) -> list[np.ndarray]:
        """Several derivatives of segments ``seg`` at local times ``tau`` in one Horner pass:
        each coefficient is gathered once for all of them (the dense check's hot path)."""
        deg = self.degree
        c = self.coefficients[:, :, axes]
        tau = tau[:, None]
        k_all = np.arange(deg + 1)
        factors = {q: np.prod([k_all - d for d in range(q)], axis=0) if q else np.ones(deg + 1) for q in derivatives}
        outs = {q: np.zeros((len(seg), c.shape[2])) for q in derivatives}
        for k in range(deg, -1, -1):
            ck = c[seg, k, :]
            for q in derivatives:
                if k >= q:
                    outs[q] = outs[q] * tau + ck * factors[q][k]
        return [outs[q] for q in derivatives]

    def crossing_times(self, seg: np.ndarray, direction: np.ndarray, targets: np.ndarray, origin=None) -> np.ndarray:
        """Time at which segment ``seg[k]`` reaches ``direction . (p - origin) = targets[k]`` on its
        planar axes, for segments along which that coordinate is monotone (e.g. the straight
        runs of a lane): Newton steps from the linear guess, bisection where they do not settle
        to 1e-9 m; vectorised over the queries."""
        seg = np.asarray(seg, dtype=int)
        targets = np.asarray(targets, dtype=float)
        direction = np.asarray(direction, dtype=float)
        offset = 0.0 if origin is None else float(np.dot(direction, origin))
        c = self.coefficients[seg][:, :, : direction.size] @ direction  # (k, degree + 1)
        c[:, 0] -= offset + targets
        length = self.durations[seg]
        k_all = np.arange(c.shape[1])

        def value(tau: np.ndarray, cc: np.ndarray) -> np.ndarray:
            out = cc[:, -1].copy()
            for k in range(cc.shape[1] - 2, -1, -1):
                out = out * tau + cc[:, k]
            return out

        dc = c[:, 1:] * k_all[1:]
        end_value = value(length, c)
        span = end_value - c[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = np.clip(np.where(span != 0.0, -c[:, 0] / span * length, 0.0), 0.0, length)
        for _ in range(6):
            f, df = value(tau, c), value(tau, dc)
            with np.errstate(divide="ignore", invalid="ignore"):
                tau = np.clip(np.where(df != 0.0, tau - f / df, tau), 0.0, length)
        bad = ~(np.abs(value(tau, c)) <= 1e-9 * np.maximum(1.0, np.abs(span)))
        if bad.any():  # bisection for the rest
            cb, lb = c[bad], length[bad]
            rising = value(lb, cb) >= cb[:, 0]
            lo, hi = np.zeros(lb.size), lb.copy()
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                below = (value(mid, cb) < 0.0) == rising
                lo = np.where(below, mid, lo)
                hi = np.where(below, hi, mid)
            tau[bad] = 0.5 * (lo + hi)
        return self.starts[seg] + tau

    def evaluate_local(self, seg: np.ndarray, tau: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Derivative ``derivative`` of segments ``seg`` at local times ``tau`` (Horner), (k, n_axes)."""
        deg = self.degree
        if derivative > deg:
            return np.zeros((len(seg), self.coefficients.shape[2]))
        falling = _falling(deg, derivative)
        if len(seg) == 1:
            return self._evaluate_one(int(seg[0]), float(np.asarray(tau).ravel()[0]), derivative)
        c = self.coefficients[seg]  # gathered once: (k, degree + 1, axes)
        out = c[:, deg, :] * falling[-1]
        tau = tau[:, None]
        for k in range(deg - 1, derivative - 1, -1):
            out = out * tau + c[:, k, :] * falling[k - derivative]
        return out

    def _evaluate_one(self, seg: int, tau: float, derivative: int) -> np.ndarray:
        """``evaluate_local`` of one sample (1, n_axes) in plain floats (the setpoint law
        evaluates one instant per tick, where numpy's per-call cost is most of the work): the
        same Horner steps in the same order, so the same bits."""
        deg = self.degree
        if derivative > deg:
            return np.zeros((1, self.coefficients.shape[2]))
        # one segment's block as floats (2 us); the whole table as lists once would hold the
        # interpreter 0.3 s at 18 000 segments: the first tick of a new plan, a gap in the stream
        rows = self.coefficients[seg].tolist()
        f = _falling_floats(deg, derivative)
        out = [v * f[-1] for v in rows[deg]]
        for k in range(deg - 1, derivative - 1, -1):
            fk = f[k - derivative]
            out = [o * tau + v * fk for o, v in zip(out, rows[k], strict=True)]
        return np.array([out])

    @cached_property
    def _starts_list(self) -> list[float]:
        return self.starts.tolist()

    @cached_property
    def _durations_list(self) -> list[float]:
        return np.asarray(self.durations, dtype=float).tolist()
