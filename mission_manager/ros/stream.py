"""The setpoint stream's messages (the distance computer's every tick): Formation <->
formation_msgs/FormationOffsets, and the uav_<i>/setpoint PoseStamped. What is published every
tick is written as CDR bytes straight from the arrays (``formation_cdr``, ``setpoints``);
``formation_to_msg`` builds the same message as objects (the reference a test reads back the
bytes against, and for callers off the hot path)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, Vector3

from formation_msgs.msg import FormationOffsets

from ..core.execution.reference import Formation
from ..core.execution.snapshot import Mode, Phase
from ..core.formation.law import Offsets
from . import path_cdr
from .cdr import CdrWriter
from .conversions import from_points, to_points
from .stamps import FRAME, from_time, header, yaw_quaternion

# --- formation (Formation <-> FormationOffsets, setpoints) ------------------------------------


def formation_to_msg(f: Formation, stamp: float, plan_id: str, revision: int = 0) -> FormationOffsets:
    off = f.offsets
    lv = f.leader_velocity
    return FormationOffsets(
        header=header(stamp),
        mode=int(f.mode),
        phase=int(f.phase),
        plan_id=plan_id,
        state_revision=int(revision) % 2**32,
        mission_time=float(f.mission_time),
        time_rate=float(f.time_rate),
        formation_yaw=float(off.formation_yaw),
        leader_position=Point(x=float(off.leader[0]), y=float(off.leader[1]), z=float(off.leader[2])),
        leader_velocity=Vector3(x=float(lv[0]), y=float(lv[1]), z=float(lv[2])),
        length_unassigned=off.length_unassigned,
        length_assigned=off.length_assigned,
        length_surveillance=float(off.swath),
        chain_offsets=[Vector3(x=float(d[0]), y=float(d[1]), z=float(d[2])) for d in off.chain],
        coverage_lengths=off.lengths.tolist(),
        footprint_widths=off.widths.tolist(),
        altitudes=off.altitudes.tolist(),
        gsd=off.gsd.tolist(),
        assigned=[bool(a) for a in off.assigned],
        positions=to_points(off.positions),
        active=[True] * len(off.lengths) if f.active is None else [bool(a) for a in f.active],
    )


def formation_cdr(f: Formation, stamp: float, plan_id: str, revision: int = 0) -> bytes:
    """``formation_to_msg`` serialised, written straight from the arrays (``ros.cdr``): what the
    distance computer publishes every tick (rclpy reads back the same message, a test checks)."""
    off, lv = f.offsets, f.leader_velocity
    n = len(off.lengths)
    w = CdrWriter()
    w.stamp(stamp, FRAME)
    w.u8(int(f.mode))
    w.u8(int(f.phase))
    w.string(plan_id)
    w.f64(float(f.mission_time), float(f.time_rate))
    w.u32(int(revision) % 2**32)
    w.f64(float(off.formation_yaw), *(float(v) for v in off.leader[:3]), *(float(v) for v in lv[:3]))
    w.f64(float(off.length_unassigned), float(off.length_assigned), float(off.swath))
    w.f64_array(np.asarray(off.chain, dtype=float).reshape(-1, 3), 3)
    w.f64_array(off.lengths)
    w.f64_array(off.widths)
    w.f64_array(off.altitudes)
    w.f64_array(off.gsd)
    w.bool_array(off.assigned)
    w.f64_array(np.asarray(off.positions, dtype=float).reshape(-1, 3), 3)
    w.bool_array(np.ones(n, dtype=bool) if f.active is None else f.active)
    return w.bytes()


def msg_to_formation(msg: FormationOffsets) -> tuple[Formation, float, str]:
    """The formation of a received message, its stamp and plan id."""
    lp = msg.leader_position
    footprints = np.asarray(msg.coverage_lengths, dtype=float)
    total = float(footprints.sum())
    line = float(msg.length_unassigned) + float(msg.length_assigned)  # the shares' sum: (1 - s) of the footprints'
    off = Offsets(
        formation_yaw=float(msg.formation_yaw),
        leader=np.array([lp.x, lp.y, lp.z]),
        lengths=footprints,
        widths=np.asarray(msg.footprint_widths, dtype=float),
        altitudes=np.asarray(msg.altitudes, dtype=float),
        gsd=np.asarray(msg.gsd, dtype=float),
        assigned=np.asarray(msg.assigned, dtype=bool),
        chain=np.array([[d.x, d.y, d.z] for d in msg.chain_offsets], dtype=float).reshape(-1, 3),
        positions=from_points(msg.positions),
        swath=float(msg.length_surveillance),
        shares=footprints * (line / total) if total > 0.0 else footprints,
    )
    v = msg.leader_velocity
    active = np.asarray(msg.active, dtype=bool) if len(msg.active) else None
    f = Formation(
        off, np.array([v.x, v.y, v.z]), Mode(msg.mode), Phase(msg.phase), msg.mission_time, msg.time_rate, active
    )
    return f, from_time(msg.header.stamp), msg.plan_id


def setpoints(off: Offsets, stamp: float) -> list[bytes]:
    """uav_<i>/setpoint: camera-centre position and the formation yaw, map frame, serialised
    (geometry_msgs/PoseStamped CDR, written from the positions array in one go: rclpy publishes
    bytes as they are)."""
    q = yaw_quaternion(off.formation_yaw)
    return path_cdr.pose_stamped_cdr(off.positions, (q.x, q.y, q.z, q.w), stamp, FRAME)
