"""The ground as the coverage monitor sees it (SPEC section 14), from the DEM it reads itself
(``mission_manager.dem``): nothing of the planner's terrain model, so the ledger measures where
the footprints really fall, not where the planner meant them to.

A camera's footprint on the ground is found by casting its four edge rays (across and along
track, through the image's centre lines) to where they first meet the ground: a march along
each ray in steps of a tenth of the camera's height above the ground, then bisection on the
first step that ends below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The march: steps of this fraction of the height above ground, up to this many heights.
MARCH_STEP, MARCH_REACH = 0.1, 12.0
#: Bisection steps on the bracketing march step (2^-32 of it: sub-micrometre).
BISECTIONS = 32


@dataclass(frozen=True, eq=False)
class Ground:
    """Bilinear heights on a regular `map` grid: ``heights[j, i]`` at (x0 + i step, y0 + j step),
    the edge height held outside it."""

    x0: float
    y0: float
    step: float
    heights: np.ndarray

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        h = self.heights
        ny, nx = h.shape
        fx = np.clip((np.asarray(x, dtype=float) - self.x0) / self.step, 0.0, nx - 1.0)
        fy = np.clip((np.asarray(y, dtype=float) - self.y0) / self.step, 0.0, ny - 1.0)
        i = np.minimum(fx.astype(int), nx - 2)
        j = np.minimum(fy.astype(int), ny - 2)
        u, v = fx - i, fy - j
        bottom = h[j, i] + u * (h[j, i + 1] - h[j, i])
        top = h[j + 1, i] + u * (h[j + 1, i + 1] - h[j + 1, i])
        return bottom + v * (top - bottom)

    def reach(self, x, y, z, dirs: np.ndarray, tans: np.ndarray) -> np.ndarray:
        """Horizontal distance along each level unit direction ``dirs`` (k, 2) at which the ray
        from the camera (x, y, z) (scalars, or (k,) one per ray) leaning ``tans`` (k,) (tan of
        its angle off nadir) meets the ground; inf where it does not within MARCH_REACH
        heights (or the camera is not above the ground)."""
        k = len(dirs)
        x, y, z = (np.broadcast_to(np.asarray(v, dtype=float), (k,)) for v in (x, y, z))
        agl = z - self.height(x, y)
        above = agl > 0.0
        steps = np.arange(0.0, MARCH_REACH + MARCH_STEP / 2, MARCH_STEP)
        t = np.where(above, agl, 0.0)[:, None] * steps[None, :]  # depth below the camera
        lean = tans[:, None] * t
        under = (z[:, None] - t) <= self.height(
            x[:, None] + lean * dirs[:, 0, None], y[:, None] + lean * dirs[:, 1, None]
        )
        first = np.argmax(under, axis=1)
        rows = np.arange(k)
        hit = under[rows, first] & above
        lo, hi = t[rows, np.maximum(first - 1, 0)], t[rows, first]
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            below = (z - mid) <= self.height(x + tans * mid * dirs[:, 0], y + tans * mid * dirs[:, 1])
            hi, lo = np.where(below, mid, hi), np.where(below, lo, mid)
        return np.where(hit, tans * 0.5 * (lo + hi), math.inf)
