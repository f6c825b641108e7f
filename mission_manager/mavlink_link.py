"""One vehicle's MAVLink 2 connection through pymavlink: what the bridge sends and receives.

Thin I/O over pymavlink's ``mavutil`` (no rclpy): a connection per URL as pymavlink spells them
(``udpout:HOST:PORT`` to an autopilot's MAVLink UDP port, ``udpin:0.0.0.0:PORT`` to listen,
``tcp:HOST:PORT``, ``/dev/ttyACM0,921600`` for serial), the bridge's own system / component
id, and the ``common`` dialect in MAVLink 2 framing. Sending never blocks; receiving drains
what has arrived.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from typing import Any

os.environ.setdefault("MAVLINK20", "1")  # MAVLink 2 framing; read by pymavlink when it loads a dialect
from pymavlink import mavutil

from .core.vehicle.ned import PositionTarget
from .core.vehicle.offboard import Command
from .errors import InvalidParameter

DIALECT = "common"
MAV_COMP_ID_AUTOPILOT1 = 1
MAV_TYPE_GCS = 6
MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4
#: messages the bridge reads; everything else is drained and dropped (a list: pymavlink's
#: recv_match takes a list or set of names, a tuple would be one name)
WANTED = ["HEARTBEAT", "LOCAL_POSITION_NED", "ATTITUDE", "COMMAND_ACK", "STATUSTEXT", "BATTERY_STATUS", "SYS_STATUS"]


REOPEN_EVERY = 2.0  # [s] between attempts to open a connection that could not be opened


class VehicleConnection:
    """The MAVLink connection of one vehicle (system id ``target_system``).

    A connection that cannot be opened yet (a TCP autopilot not listening, a serial device not
    plugged in) is tried again every REOPEN_EVERY seconds instead of ending the bridge: until
    then nothing is sent and the vehicle shows as never heard / lost. I/O errors of an open link
    are swallowed the same way; the missing HEARTBEATs report them."""

    def __init__(self, url: str, target_system: int, source_system: int, source_component: int) -> None:
        self.url = url
        self.target_system = int(target_system)
        self._source = (int(source_system), int(source_component))
        self._conn: Any = None
        self._next_open = 0.0
        self.error = ""
        self._open()

    def _open(self) -> bool:
        if self._conn is not None:
            return True
        now = time.monotonic()
        if now < self._next_open:
            return False
        self._next_open = now + REOPEN_EVERY
        try:
            self._conn = mavutil.mavlink_connection(
                self.url,
                source_system=self._source[0],
                source_component=self._source[1],
                dialect=DIALECT,
                autoreconnect=True,
                retries=0,
            )
            self.error = ""
        except OSError as exc:
            self.error = f"cannot open {self.url}: {exc}"
        except ValueError as exc:  # pymavlink's word for a URL it cannot parse
            raise InvalidParameter(f"mavlink.urls: {self.url!r} is not a pymavlink connection URL ({exc})") from exc
        return self._conn is not None

    def _send(self, name: str, *fields: Any) -> None:
        if not self._open():
            return
        try:
            getattr(self._conn.mav, name)(*fields)
        except OSError as exc:
            self.error = f"{self.url}: {exc}"

    def send_target(self, time_boot_ms: int, target: PositionTarget) -> None:
        """One SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED."""
        x, y, z = target.position
        vx, vy, vz = target.velocity
        self._send(
            "set_position_target_local_ned_send",
            time_boot_ms & 0xFFFFFFFF,
            self.target_system,
            MAV_COMP_ID_AUTOPILOT1,
            mavutil.mavlink.MAV_FRAME_LOCAL_NED,
            target.type_mask,
            x,
            y,
            z,
            vx,
            vy,
            vz,
            0.0,
            0.0,
            0.0,
            target.yaw,
            0.0,
        )

    def send_heartbeat(self) -> None:
        """The GCS heartbeat autopilots expect from a controlling ground station / companion."""
        self._send("heartbeat_send", MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE)

    def send_command(self, command: Command) -> None:
        """One COMMAND_LONG to the autopilot (nothing while the link is not open)."""
        self._send("command_long_send", self.target_system, MAV_COMP_ID_AUTOPILOT1, command.command, 0, *command.params)

    def received(self, limit: int = 1000) -> Iterator[Any]:
        """Messages that arrived from this vehicle's system (up to ``limit``), oldest first."""
        if not self._open():
            return
        for _ in range(limit):
            try:
                msg = self._conn.recv_match(type=WANTED, blocking=False)
            except OSError as exc:
                self.error = f"{self.url}: {exc}"
                return
            if msg is None:
                return
            if msg.get_srcSystem() == self.target_system and msg.get_type() != "BAD_DATA":
                yield msg

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
