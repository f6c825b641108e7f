"""Line formation across the direction of travel: coverage lengths, chain offsets, altitudes
and the first-order formation dynamics (SPEC section 4, paper IV.A and IV.D).

Formation frame F: +y along the lane axis, +x across it to the right of +y, +z up. The agents
1..N stand along +x in id order; their shares of the line tile it edge to edge, and their
footprints with them (edge to edge with no side overlap, overlapping by it otherwise:
``LineCamera``); the lengths l_i below are the shares. The state is
s = [p_0, l_1 ... l_N]: the leader position and every agent's coverage length. The paper's
group lengths are sums of it (l_alpha = sum over unassigned, l_beta = sum over assigned), and
with uniform lengths inside a group its dynamics are exactly the paper's
s' = -k_s (s - s^d); per-agent lengths keep every footprint continuous when an agent changes
group.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InspectionRejected, Rejection
from ..mission.camera import LineCamera


@dataclass(frozen=True)
class Layout:
    """Desired formation: target coverage length l_i^d per agent, which agents are assigned
    (lambda_i), and the inspection side eta (the line's far edge stays at -eta L/2)."""

    targets: np.ndarray
    assigned: np.ndarray
    side: int = 0

    @property
    def size(self) -> int:
        return len(self.targets)


def surveillance_layout(fleet_size: int, swath: float, side: int = 0, active: np.ndarray | None = None) -> Layout:
    """Surveillance: all agents unassigned, each covering L / N; with ``active`` (N,) bool,
    the active agents share L (L / (N - k) each, higher and coarser: SPEC section 9) and the
    others cover nothing, so their neighbours' footprints meet over their place in the line."""
    if active is None or bool(np.all(active)):
        return Layout(np.full(fleet_size, swath / fleet_size), np.zeros(fleet_size, dtype=bool), side)
    active = np.asarray(active, dtype=bool)
    count = int(active.sum())
    targets = np.where(active, swath / max(count, 1), 0.0)
    return Layout(targets, np.zeros(fleet_size, dtype=bool), side)


def expand_layout(layout: Layout, active: np.ndarray) -> Layout:
    """A layout planned for the active agents only (in line order) as a layout of all N: the
    inactive agents cover nothing and inspect nothing."""
    active = np.asarray(active, dtype=bool)
    targets = np.zeros(len(active))
    assigned = np.zeros(len(active), dtype=bool)
    targets[active] = layout.targets
    assigned[active] = layout.assigned
    return Layout(targets, assigned, layout.side)


def _reject(reason: str, rule: Rejection) -> None:
    raise InspectionRejected(reason, rule)


def _assigned_block(
    agent_ids: tuple[int, ...], count: int, n: int, side: int, near_share: float, far_share: float
) -> tuple[int, int]:
    """0-based first index and size of the contiguous assigned block along +x of F."""
    if agent_ids:
        ids = sorted(agent_ids)
        if len(set(ids)) != len(ids):
            _reject(f"agent_ids {list(agent_ids)} name an agent twice", Rejection.DUPLICATE_IDS)
        unknown = [i for i in ids if not 1 <= i <= n]
        if unknown:
            _reject(f"agent_ids {unknown} unknown: the fleet has agents 1..{n}", Rejection.UNKNOWN_IDS)
        if ids[-1] - ids[0] + 1 != len(ids):
            _reject(
                f"agent_ids {ids} are not contiguous: the assigned UAVs must be neighbours in the line",
                Rejection.NOT_CONTIGUOUS,
            )
        if len(ids) >= n:
            _reject(
                f"agent_ids assign all {n} UAVs: at least one must stay unassigned to close the gap",
                Rejection.ALL_ASSIGNED,
            )
        return ids[0] - 1, len(ids)
    size = int(count)
    if size < 1:
        _reject("neither agent_ids nor a count >= 1 given: nobody to assign", Rejection.NONE_ASSIGNED)
    if size >= n:
        _reject(
            f"count = {size} would assign all {n} UAVs: at least one must stay unassigned to close the gap",
            Rejection.ALL_ASSIGNED,
        )
    free = n - size
    if near_share > 0.0:
        if free < 2:
            _reject(
                f"the area lies inside the swath: closing the gaps on both sides needs 2 unassigned UAVs, "
                f"assigning {size} of {n} leaves {free}",
                Rejection.NEAR_SIDE_UNCOVERED,
            )
        n_near = int(np.clip(round(free * near_share / (near_share + far_share)), 1, free - 1))
    else:
        n_near = 0
    return (n_near if side < 0 else free - n_near), size


def inspection_layout(
    offset: float, length: float, fleet_size: int, swath: float, agent_ids: tuple[int, ...], count: int, gap_rule: bool
) -> Layout:
    """The layout of an inspection of ``length`` whose centre lies ``offset`` = d across track
    from the lane centre (paper eq. 9, with the gap rule). The assigned block covers the area at
    length / |V_beta| each; the unassigned UAVs on the far side cover from the swath's far edge
    to the area; with the gap rule and the area inside the swath, unassigned UAVs on the near
    side cover the strip between the area and the near edge. Raises InspectionRejected (with
    the rule) when the assignment cannot close the swath."""
    n, L = fleet_size, swath
    side = 1 if offset >= 0.0 else -1
    dist = abs(offset)
    far_share = dist - length / 2.0 + L / 2.0  # far edge -> area
    near_share = max(0.0, L / 2.0 - (dist + length / 2.0)) if gap_rule else 0.0
    first, size = _assigned_block(tuple(agent_ids), count, n, side, near_share, far_share)
    low, high = first, n - first - size  # agents left / right of the block
    n_far, n_near = (low, high) if side > 0 else (high, low)
    if n_far < 1:
        _reject(
            f"the assigned UAVs {list(range(first + 1, first + size + 1))} leave nobody on the far side of the area "
            "to cover the rest of the swath",
            Rejection.NO_FAR_SIDE,
        )
    if near_share > 1e-9 and n_near < 1:
        _reject(
            f"the area lies inside the swath ({near_share:.1f} m left beyond it): assign a block with at least one "
            "unassigned UAV on its inspection side, or let count choose",
            Rejection.NEAR_SIDE_UNCOVERED,
        )
    if near_share <= 1e-9 and n_near > 0:
        _reject(
            f"agent_ids are not contiguous at the inspection side ({'right' if side > 0 else 'left'}): the area reaches "
            f"the swath edge, so the assigned block must end at agent {n if side > 0 else 1}",
            Rejection.WRONG_SIDE,
        )
    targets = np.empty(n)
    assigned = np.zeros(n, dtype=bool)
    assigned[first : first + size] = True
    targets[assigned] = length / size
    far_idx = np.arange(0, first) if side > 0 else np.arange(first + size, n)
    near_idx = np.arange(first + size, n) if side > 0 else np.arange(0, first)
    targets[far_idx] = far_share / max(n_far, 1)
    if n_near:
        targets[near_idx] = near_share / n_near
    return Layout(targets, assigned, side)


@dataclass(frozen=True)
class Gains:
    """k_s = diag(k_p, k_alpha, k_beta) [1/s]; ``leader_feedforward`` adds d p_0^d/dt to the
    leader's control so it tracks sigma(t) without lag (off = the paper's pure feedback)."""

    k_p: float = 2.0
    k_alpha: float = 0.5
    k_beta: float = 0.5
    leader_feedforward: bool = True


@dataclass(frozen=True)
class FormationState:
    """s = [p_0, l_1..l_N] at time t."""

    time: float
    leader: np.ndarray  # p_0, map frame (3,)
    lengths: np.ndarray  # l_i (N,)


@dataclass(frozen=True)
class Offsets:
    """Everything a follower's controller needs at one instant (formation_msgs/FormationOffsets)."""

    formation_yaw: float
    leader: np.ndarray  # p_0 (3,)
    lengths: np.ndarray  # l_i, the footprints across track (shares / (1 - s))
    widths: np.ndarray  # w_i
    altitudes: np.ndarray  # h_i
    gsd: np.ndarray
    assigned: np.ndarray
    chain: np.ndarray  # delta_{i-1,i} in F (N, 3)
    positions: np.ndarray  # p_i map frame (N, 3)
    swath: float  # l_alpha^s = L
    shares: np.ndarray  # what each UAV adds to the line, (1 - s) l_i (the state's lengths)

    @property
    def length_unassigned(self) -> float:
        """l_alpha: the line the unassigned UAVs cover (their shares; with the assigned ones', L)."""
        return float(self.shares[~self.assigned].sum())

    @property
    def length_assigned(self) -> float:
        return float(self.shares[self.assigned].sum())


def rotate(yaw: float | np.ndarray, vec: np.ndarray) -> np.ndarray:
    """R(psi_f): formation-frame vectors (..., 3) into map; psi_f is the map angle of F's +y
    (a scalar, or an array broadcasting against vec[..., 0])."""
    s, c = np.sin(yaw), np.cos(yaw)
    x, y = vec[..., 0], vec[..., 1]
    return np.stack([x * s + y * c, -x * c + y * s, vec[..., 2]], axis=-1)


def across_axis(yaw: float) -> np.ndarray:
    """Map-frame unit vector of F's +x (right of the lane axis)."""
    return np.array([math.sin(yaw), -math.cos(yaw)])


def line_start(lengths: np.ndarray, swath: float, side: int) -> float:
    """x in F of the line's left end, relative to the reference sigma on the lane centre line.

    eta = +1 keeps the left (far) edge at -L/2, eta = -1 the right edge at +L/2, eta = 0
    centres the line. With sum(l) = L the three coincide.
    """
    total = float(lengths.sum())
    if side > 0:
        return -0.5 * swath
    if side < 0:
        return 0.5 * swath - total
    return -0.5 * total


def shift(lengths: np.ndarray, swath: float, side: int) -> float:
    """p_shift along x of F: eta [(l_alpha + l_beta)/2 - l_alpha^s/2] (paper eq. 8)."""
    return line_start(lengths, swath, side) + 0.5 * float(lengths.sum())


def offsets(state: FormationState, layout: Layout, line: LineCamera, formation_yaw: float, swath: float) -> Offsets:
    """Chain offsets delta (eqs. 10-13), altitudes and absolute positions for a state. The
    state's lengths are the UAVs' shares of the line: neighbours stand the mean of their shares
    apart, (1 - s)(l_{i-1} + l_i)/2 for footprints l overlapping by s (SPEC section 13); the
    offsets carry the footprints themselves."""
    shares = state.lengths
    alt = np.asarray(line.altitude(shares), dtype=float)
    chain = np.zeros((len(shares), 3))
    total = float(shares.sum())
    chain[0, 0] = -(total - shares[0]) / 2.0
    chain[1:, 0] = (shares[:-1] + shares[1:]) / 2.0
    chain[0, 2] = alt[0] - state.leader[2]
    chain[1:, 2] = np.diff(alt)
    positions = state.leader + rotate(formation_yaw, np.cumsum(chain, axis=0))
    return Offsets(
        formation_yaw=formation_yaw,
        leader=state.leader,
        lengths=np.asarray(line.footprint(shares), dtype=float),
        widths=np.asarray(line.footprint_width(shares), dtype=float),
        altitudes=alt,
        gsd=np.asarray(line.gsd(shares), dtype=float),
        assigned=layout.assigned,
        chain=chain,
        positions=positions,
        swath=swath,
        shares=shares,
    )


def desired_leader(reference: np.ndarray, lengths: np.ndarray, swath: float, side: int, yaw: float) -> np.ndarray:
    """p_0^d = sigma^d + R(psi_f) p_shift (paper eq. 7)."""
    return reference + rotate(yaw, np.array([shift(lengths, swath, side), 0.0, 0.0]))


def initial_state(time: float, reference: np.ndarray, layout: Layout, swath: float, yaw: float) -> FormationState:
    """The formation in place at the start: lengths at their targets, leader at p_0^d."""
    lengths = layout.targets.astype(float).copy()
    return FormationState(time, desired_leader(reference, lengths, swath, layout.side, yaw), lengths)


def step(
    state: FormationState,
    time: float,
    reference: np.ndarray,
    previous_reference: np.ndarray,
    previous_yaw: float,
    yaw: float,
    layout: Layout,
    gains: Gains,
    swath: float,
) -> FormationState:
    """Integrate s' = -k_s (s - s^d) exactly from state.time to ``time``, targets held constant
    over the step (zero-order hold): s(t + dt) = s^d + (s - s^d) exp(-k dt).

    With feed-forward the leader's error to p_0^d decays the same way while p_0^d itself moves
    with sigma(t), i.e. the leader tracks without lag.
    """
    dt = max(0.0, time - state.time)
    k_len = np.where(layout.assigned, gains.k_beta, gains.k_alpha)
    lengths = layout.targets + (state.lengths - layout.targets) * np.exp(-k_len * dt)
    decay = math.exp(-gains.k_p * dt)
    if gains.leader_feedforward:
        before = desired_leader(previous_reference, state.lengths, swath, layout.side, previous_yaw)
        after = desired_leader(reference, lengths, swath, layout.side, yaw)
        leader = after + (state.leader - before) * decay
    else:
        target = desired_leader(previous_reference, state.lengths, swath, layout.side, previous_yaw)
        leader = target + (state.leader - target) * decay
    return FormationState(time, leader, lengths)


def footprint_intervals(lengths: np.ndarray, swath: float, side: int) -> np.ndarray:
    """[x_lo, x_hi] in F of every footprint across track, relative to the lane centre (N, 2)."""
    start = line_start(lengths, swath, side)
    right = start + np.cumsum(lengths)
    return np.stack([right - lengths, right], axis=1)
