"""Where the demo (and the tests) put an inspection area: ahead of the leader on its lane."""

from __future__ import annotations

import math


def ahead_of(
    leader_x: float, leader_y: float, formation_yaw: float, lane: int, distance: float, across: float
) -> tuple[float, float]:
    """A point ``distance`` ahead of the leader on its lane, ``across`` right of the lane axis
    (F's +x); lanes alternate, even ones flown along the lane axis."""
    direction = 1 if lane % 2 == 0 else -1
    return (
        leader_x + direction * distance * math.cos(formation_yaw) + across * math.sin(formation_yaw),
        leader_y + direction * distance * math.sin(formation_yaw) - across * math.cos(formation_yaw),
    )
