"""What the MAVLink bridge knows about one vehicle, and what it may do with it (SPEC §10).

Plain state with explicit times (seconds of a monotonic clock), so the rules are tested without
a socket:

- **Link**: a vehicle is ``never`` heard, ``alive`` (a HEARTBEAT within the timeout) or ``lost``.
- **Setpoints**: the last uav_<i>/setpoint is streamed while fresh; once older than the setpoint
  timeout the bridge keeps sending that position with no velocity (a hold: the autopilot stays
  in its offboard mode instead of its failsafe, and the position never jumps). Nothing is sent
  before the first setpoint.
- **Engagement** (only with ``mavlink.auto_offboard``): once the vehicle is alive and has had a
  fresh stream for ENGAGE_AFTER seconds (PX4 refuses OFFBOARD without one), ask for the offboard
  mode (PX4 OFFBOARD, ArduPilot GUIDED), then for arming, at most every COMMAND_RETRY seconds.
  When the vehicle has been seen offboard and armed the bridge is done: if the operator later
  switches mode or disarms, the bridge never takes the vehicle back (it reports the takeover).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InvalidParameter

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
PX4_CUSTOM_MAIN_MODE_OFFBOARD = 6
COPTER_MODE_GUIDED = 4
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_IMAGE_START_CAPTURE = 2000

ENGAGE_AFTER = 1.0  # [s] of fresh setpoints before asking for the offboard mode
COMMAND_RETRY = 1.0  # [s] between repeated mode / arm requests


class Link(enum.Enum):
    NEVER = "never heard"
    ALIVE = "alive"
    LOST = "lost"


@dataclass(frozen=True)
class Command:
    """A COMMAND_LONG to send: command id and its seven parameters."""

    command: int
    params: tuple[float, float, float, float, float, float, float]


def image_capture(sequence: int) -> Command:
    """MAV_CMD_IMAGE_START_CAPTURE of one frame (SPEC section 13's trigger): every camera of the
    vehicle (param1 0), no interval, one image, capture sequence number ``sequence`` + 1 (MAVLink
    counts from 1; a camera reports it back in CAMERA_IMAGE_CAPTURED, so a lost frame shows)."""
    nan = math.nan
    return Command(MAV_CMD_IMAGE_START_CAPTURE, (0.0, 0.0, 1.0, float(sequence + 1), nan, nan, nan))


def offboard_mode(autopilot: int) -> tuple[float, float] | None:
    """(base mode, custom mode) of MAV_CMD_DO_SET_MODE for the offboard mode of ``autopilot``."""
    if autopilot == MAV_AUTOPILOT_PX4:
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(PX4_CUSTOM_MAIN_MODE_OFFBOARD)
    if autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(COPTER_MODE_GUIDED)
    return None


def in_offboard(autopilot: int, custom_mode: int) -> bool:
    """Whether a HEARTBEAT's custom mode is the offboard mode of its autopilot."""
    if autopilot == MAV_AUTOPILOT_PX4:
        return (custom_mode >> 16) & 0xFF == PX4_CUSTOM_MAIN_MODE_OFFBOARD
    if autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return custom_mode == COPTER_MODE_GUIDED
    return False


@dataclass
class Setpoint:
    """One uav_<i>/setpoint as received: map position, yaw, its stamp and when it arrived."""

    position: np.ndarray
    yaw: float
    stamp: float  # header stamp [s] (node clock)
    received: float  # monotonic [s]


class VehicleState:
    """Link health, the setpoint to stream and the engagement of one vehicle."""

    def __init__(self, heartbeat_timeout: float, setpoint_timeout: float, auto_offboard: bool) -> None:
        self.heartbeat_timeout = heartbeat_timeout
        self.setpoint_timeout = setpoint_timeout
        self.auto_offboard = auto_offboard
        self.last_heartbeat: float | None = None
        self.autopilot = 0
        self.custom_mode = 0
        self.armed = False
        self.setpoint: Setpoint | None = None
        self.previous: Setpoint | None = None
        self.fresh_since: float | None = None
        self.engaged = False  # seen offboard and armed after our requests
        self.taken_over = False
        self.last_command = -math.inf

    # --- inputs -------------------------------------------------------------------------------
    def on_heartbeat(self, now: float, autopilot: int, base_mode: int, custom_mode: int) -> None:
        self.last_heartbeat = now
        self.autopilot, self.custom_mode = int(autopilot), int(custom_mode)
        self.armed = bool(base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
        offboard = in_offboard(self.autopilot, self.custom_mode)
        if self.auto_offboard and offboard and self.armed:
            self.engaged = True
        elif self.engaged and not (offboard and self.armed):
            self.taken_over = True

    def on_setpoint(self, now: float, position: np.ndarray, yaw: float, stamp: float) -> None:
        if not self.fresh(now):
            self.fresh_since = now
        self.previous, self.setpoint = self.setpoint, Setpoint(np.asarray(position, dtype=float), yaw, stamp, now)

    # --- what holds now -------------------------------------------------------------------------
    def link(self, now: float) -> Link:
        if self.last_heartbeat is None:
            return Link.NEVER
        return Link.ALIVE if now - self.last_heartbeat <= self.heartbeat_timeout else Link.LOST

    def fresh(self, now: float) -> bool:
        return self.setpoint is not None and now - self.setpoint.received <= self.setpoint_timeout

    def setpoint_velocity(self) -> np.ndarray | None:
        """The agent's own setpoint rate from the last two setpoints' stamps (None if unknown)."""
        a, b = self.previous, self.setpoint
        if a is None or b is None:
            return None
        dt = b.stamp - a.stamp
        if not (0.0 < dt <= 1.0):
            return None
        return (b.position - a.position) / dt

    def next_command(self, now: float) -> Command | None:
        """The mode or arm request to send now (auto_offboard only), else None."""
        if not self.auto_offboard or self.engaged or self.taken_over or self.link(now) is not Link.ALIVE:
            return None
        if not self.fresh(now) or self.fresh_since is None or now - self.fresh_since < ENGAGE_AFTER:
            return None
        if now - self.last_command < COMMAND_RETRY:
            return None
        mode = offboard_mode(self.autopilot)
        if mode is None:
            return None
        self.last_command = now
        if not in_offboard(self.autopilot, self.custom_mode):
            return Command(MAV_CMD_DO_SET_MODE, (mode[0], mode[1], 0.0, 0.0, 0.0, 0.0, 0.0))
        if not self.armed:
            return Command(MAV_CMD_COMPONENT_ARM_DISARM, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        return None

    def describe(self, now: float) -> tuple[str, str]:
        """(level, message) for /diagnostics: level one of OK, WARN, ERROR, STALE."""
        link = self.link(now)
        if link is Link.NEVER:
            return "STALE", "no HEARTBEAT from the vehicle yet"
        if link is Link.LOST:
            return "ERROR", f"vehicle lost: no HEARTBEAT for {now - self.last_heartbeat:.1f} s"
        if self.taken_over:
            return "WARN", "operator took the vehicle out of offboard control; the bridge will not take it back"
        if self.setpoint is None:
            return "OK", "alive; no setpoint yet (nothing streamed)"
        if not self.fresh(now):
            return "WARN", f"setpoint stream stale for {now - self.setpoint.received:.1f} s: holding the last position"
        return "OK", "alive; streaming setpoints"


def vehicle_table(urls: list[str], system_ids: list[int], offsets: list[float]) -> list[tuple[str, int, np.ndarray]]:
    """(url, system id, local-origin offset) per UAV from the bridge's parameters, checked
    against each other (the number of UAVs is the number of connections)."""
    n = len(urls)
    if n == 0:
        raise InvalidParameter("mavlink.urls is empty: give one connection per UAV (e.g. udpout:127.0.0.1:14541)")
    ids = list(system_ids) or list(range(1, n + 1))
    if len(ids) != n:
        raise InvalidParameter(
            f"mavlink.system_ids has {len(ids)} ids for {n} mavlink.urls: one per UAV (or none: 1..N)"
        )
    twice = sorted({u for u in urls if urls.count(u) > 1})
    if twice:
        raise InvalidParameter(f"mavlink.urls lists {', '.join(twice)} more than once: one connection per UAV")
    if offsets and len(offsets) != 3 * n:
        raise InvalidParameter(
            f"mavlink.origin_offsets has {len(offsets)} numbers for {n} UAVs: 3 per UAV [x, y, z] (or none)"
        )
    table = np.asarray(offsets, dtype=float).reshape(n, 3) if offsets else np.zeros((n, 3))
    return [(urls[i], int(ids[i]), table[i]) for i in range(n)]
