"""formation/footprints: the camera footprints as RViz markers."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Duration as DurationMsg
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..core.formation.law import Offsets
from .conversions import header, yaw_quaternion

ASSIGNED_COLOUR = ColorRGBA(r=1.0, g=0.55, b=0.0, a=0.45)
UNASSIGNED_COLOUR = ColorRGBA(r=0.1, g=0.45, b=0.95, a=0.35)


def footprints(off: Offsets, stamp: float, lifetime: float) -> MarkerArray:
    """One flat box per camera footprint on the ground (l_i across track, w_i along it),
    orange when assigned to an inspection, blue otherwise."""
    out = MarkerArray()
    # The marker's x axis is F's +x (across track): its map angle is psi_f - pi/2.
    q = yaw_quaternion(off.formation_yaw - math.pi / 2.0)
    life = DurationMsg(sec=int(lifetime), nanosec=int((lifetime % 1.0) * 1e9))
    for i, (p, length, width, assigned) in enumerate(
        zip(off.positions, off.lengths, off.widths, off.assigned, strict=True)
    ):
        m = Marker(header=header(stamp), ns="footprints", id=i + 1, type=Marker.CUBE, action=Marker.ADD)
        m.pose.position = Point(x=float(p[0]), y=float(p[1]), z=0.0)
        m.pose.orientation = q
        m.scale = Vector3(x=float(length), y=float(width), z=0.2)
        m.color = ASSIGNED_COLOUR if assigned else UNASSIGNED_COLOUR
        m.lifetime = life
        out.markers.append(m)
    return out
