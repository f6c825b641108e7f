"""The content hash of the plan id and of the ground: the same inputs give the same digest on
every machine."""

from __future__ import annotations

import hashlib

import numpy as np


def digest(*arrays: np.ndarray | float | str) -> str:
    """sha256 (hex) of a canonical serialisation: float64 arrays by their bytes, strings UTF-8.
    The same inputs give the same digest on every machine (little-endian float64)."""
    h = hashlib.sha256()
    for a in arrays:
        if isinstance(a, str):
            data = a.encode()
        else:
            data = np.ascontiguousarray(np.asarray(a, dtype="<f8")).tobytes()
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()
