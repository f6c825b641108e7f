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

    def __len__(self) -> int:
        return len(self.offsets)


def block_ends(block: LaneBlock, reverse: bool, parity: int) -> tuple[np.ndarray, np.ndarray]:
    """(along, across) of the first and last point of ``block`` flown in ``reverse`` cross-track
    order with its first lane of direction parity ``parity`` (0: along +, 1: along -)."""
    idx = np.arange(len(block))[::-1] if reverse else np.arange(len(block))
    first, last = idx[0], idx[-1]
    d_first = 1 if parity == 0 else -1
    d_last = d_first if (len(idx) - 1) % 2 == 0 else -d_first
    start = np.array([block.extents[first][0 if d_first > 0 else 1], block.offsets[first]])
    end = np.array([block.extents[last][1 if d_last > 0 else 0], block.offsets[last]])
    return start, end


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
    count = [len(b) for b in blocks]
    best: dict[tuple[int, int, bool], tuple[float, tuple[int, int, bool] | None]] = {}
    for i, rev in itertools.product(range(k), (False, True)):
        first, _ = block_ends(blocks[i], rev, 0)
        best[(1 << i, i, rev)] = (0.0 if start is None else float(np.hypot(*(first - start))), None)
    for size in range(1, k):
        for (mask, i, rev), (cost, _) in [item for item in best.items() if bin(item[0][0]).count("1") == size]:
            parity = sum(count[j] for j in range(k) if mask >> j & 1) % 2
            _, end = block_ends(blocks[i], rev, (parity - count[i]) % 2)
            for j, rj in itertools.product(range(k), (False, True)):
                if mask >> j & 1:
                    continue
                first, _ = block_ends(blocks[j], rj, parity)
                key = (mask | 1 << j, j, rj)
                c = cost + float(np.hypot(*(first - end)))
                if key not in best or c < best[key][0]:
                    best[key] = (c, (mask, i, rev))
    full = (1 << k) - 1
    key = min((s for s in best if s[0] == full), key=lambda s: best[s][0])
    order = []
    while key is not None:
        order.append((key[1], key[2]))
        key = best[key][1]
    return order[::-1]


def _greedy(blocks: list[LaneBlock], start: np.ndarray | None) -> Order:
    """Nearest next block (and orientation) from the end of the last, from every first block."""
    best, best_cost = None, math.inf
    for first, rev0 in itertools.product(range(len(blocks)), (False, True)):
        order, left = [(first, rev0)], set(range(len(blocks))) - {first}
        parity = len(blocks[first]) % 2
        end = block_ends(blocks[first], rev0, 0)[1]
        while left:
            j, rj = min(
                ((j, r) for j in sorted(left) for r in (False, True)),
                key=lambda jr: float(np.hypot(*(block_ends(blocks[jr[0]], jr[1], parity)[0] - end))),
            )
            order.append((j, rj))
            end = block_ends(blocks[j], rj, parity)[1]
            parity = (parity + len(blocks[j])) % 2
            left.discard(j)
        cost = transit(order, blocks, start)
        if cost < best_cost:
            best, best_cost = order, cost
    return best


def order_blocks(blocks: list[LaneBlock], start: np.ndarray | None = None) -> Order:
    """The visiting order with the shortest transit found (see the module docstring)."""
    if not blocks:
        return []
    given = [(i, False) for i in range(len(blocks))]
    found = _exact(blocks, start) if len(blocks) <= EXACT_BLOCKS else _greedy(blocks, start)
    return found if transit(found, blocks, start) <= transit(given, blocks, start) else given
