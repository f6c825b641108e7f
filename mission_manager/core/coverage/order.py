"""The visiting order of blocks of lanes (re-fly gaps, cells of an area with holes).

A block is a few parallel lanes flown as a boustrophedon; lanes alternate direction over the
whole plan (that is what makes them lanes for the trajectory optimiser), so the direction of a
block's first lane is set by how many lanes were flown before it, and only its cross-track
order is free. The order and orientations minimise the straight-line transit between blocks
(and from a start point, when given): exactly (Held-Karp over subsets) up to ``EXACT_BLOCKS``
blocks, greedily beyond, and never longer than the blocks in the given order.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

EXACT_BLOCKS = 8

Order = list[tuple[int, bool]]  # [(block, reversed cross-track order), ...]


@dataclass(frozen=True)
class LaneBlock:
    """The lanes of one block in the sweep frame: centre lines across track and the along-track
    extent of each, in cross-track order."""

    offsets: np.ndarray  # (n,) cross-track centre of each lane
    extents: np.ndarray  # (n, 2) along-track [lo, hi]
    # A block swept in a frame of its own (a cell along its own longest edge): the affine map
    # (2, 3) of its (along, across) into the common frame's; None: the common frame itself.
    to_common: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.offsets)

    def common(self, point: np.ndarray) -> np.ndarray:
        """A point of the block's frame in the common frame."""
        if self.to_common is None:
            return point
        return self.to_common[:, :2] @ point + self.to_common[:, 2]


def block_ends(block: LaneBlock, reverse: bool, parity: int) -> tuple[np.ndarray, np.ndarray]:
    """(along, across) of the first and last point of ``block`` flown in ``reverse`` cross-track
    order with its first lane of direction parity ``parity`` (0: along +, 1: along -), in the
    common frame."""
    idx = np.arange(len(block))[::-1] if reverse else np.arange(len(block))
    first, last = idx[0], idx[-1]
    d_first = 1 if parity == 0 else -1
    d_last = d_first if (len(idx) - 1) % 2 == 0 else -d_first
    start = np.array([block.extents[first][0 if d_first > 0 else 1], block.offsets[first]])
    end = np.array([block.extents[last][1 if d_last > 0 else 0], block.offsets[last]])
    return block.common(start), block.common(end)


def transit(order: Order, blocks: list[LaneBlock], start: np.ndarray | None = None) -> float:
    """Straight-line transit between consecutive blocks of ``order`` (from ``start`` if given)."""
    total, parity, prev = 0.0, 0, start
    for b, rev in order:
        first, last = block_ends(blocks[b], rev, parity)
        if prev is not None:
            total += float(np.hypot(*(first - prev)))
        prev = last
        parity = (parity + len(blocks[b])) % 2
    return total


def _exact(blocks: list[LaneBlock], start: np.ndarray | None) -> Order:
    """Held-Karp: state (visited set, last block, its orientation); the parity of the next lane
    is the number of lanes visited so far, a function of the set."""
    k = len(blocks)
    first_pt, last_pt = _ends_table(blocks)
    sizes = np.array([len(b) for b in blocks])
    full = (1 << k) - 1
    cost = np.full((1 << k, k, 2), np.inf)
    back = np.full((1 << k, k, 2, 2), -1, dtype=int)  # (previous block, its orientation)
    for i, rev in itertools.product(range(k), (0, 1)):
        cost[1 << i, i, rev] = 0.0 if start is None else float(np.hypot(*(first_pt[i, rev, 0] - start)))
    member = (np.arange(1 << k)[:, None] >> np.arange(k)[None, :]) & 1  # (masks, k)
    parity_of = (member @ sizes) % 2
    for mask in sorted(range(1, full + 1), key=lambda m: bin(m).count("1")):
        parity = int(parity_of[mask])
        free = member[mask] == 0
        if not free.any():
            continue
        for i, rev in itertools.product(np.flatnonzero(member[mask]), (0, 1)):
            c = cost[mask, i, rev]
            if not np.isfinite(c):
                continue
            end = last_pt[i, rev, int((parity - sizes[i]) % 2)]
            step = c + np.linalg.norm(first_pt[:, :, parity] - end, axis=-1)  # (k, 2)
            for j in np.flatnonzero(free):
                nxt = mask | 1 << int(j)
                better = step[j] < cost[nxt, j]
                cost[nxt, j] = np.where(better, step[j], cost[nxt, j])
                back[nxt, j][better] = (i, rev)
    i, rev = np.unravel_index(int(np.argmin(cost[full])), (k, 2))
    order, mask = [], full
    while i >= 0:
        order.append((int(i), bool(rev)))
        pi, prev = back[mask, i, rev]
        mask &= ~(1 << int(i))
        i, rev = int(pi), int(prev)
    return order[::-1]


def _ends_table(blocks: list[LaneBlock]) -> tuple[np.ndarray, np.ndarray]:
    """First and last points of every block, orientation and parity: (k, 2, 2, 2) each."""
    first = np.empty((len(blocks), 2, 2, 2))
    last = np.empty((len(blocks), 2, 2, 2))
    for b, blk in enumerate(blocks):
        for rev in (0, 1):
            for parity in (0, 1):
                first[b, rev, parity], last[b, rev, parity] = block_ends(blk, bool(rev), parity)
    return first, last


def _greedy(blocks: list[LaneBlock], start: np.ndarray | None) -> Order:
    """Nearest next block (and orientation) from the end of the last, from every first block."""
    first_pt, last_pt = _ends_table(blocks)
    sizes = np.array([len(b) for b in blocks])
    k = len(blocks)
    best, best_cost = None, math.inf
    for b0, rev0 in itertools.product(range(k), (0, 1)):
        order = [(b0, bool(rev0))]
        left = np.ones(k, dtype=bool)
        left[b0] = False
        parity = int(sizes[b0] % 2)
        end = last_pt[b0, rev0, 0]
        for _ in range(k - 1):
            d = np.linalg.norm(first_pt[:, :, parity] - end, axis=-1)  # (k, 2)
            d[~left] = np.inf
            j, rj = np.unravel_index(int(np.argmin(d)), d.shape)
            order.append((int(j), bool(rj)))
            end = last_pt[j, rj, parity]
            parity = int((parity + sizes[j]) % 2)
            left[j] = False
        cost = transit(order, blocks, start)
        if cost < best_cost:
            best, best_cost = order, cost
    return best


def order_blocks(blocks: list[LaneBlock], start: np.ndarray | None = None, exact: bool = True) -> Order:
    """The visiting order with the shortest transit found (see the module docstring);
    ``exact`` False: greedy whatever the number of blocks (a sketch)."""
    if not blocks:
        return []
    given = [(i, False) for i in range(len(blocks))]
    found = _exact(blocks, start) if exact and len(blocks) <= EXACT_BLOCKS else _greedy(blocks, start)
    return found if transit(found, blocks, start) <= transit(given, blocks, start) else given
