"""A vehicle's battery as MAVLink reports it (BATTERY_STATUS, or SYS_STATUS when no
BATTERY_STATUS comes), in the units and signs of sensor_msgs/BatteryState (SPEC section 12):
volts, amperes (negative while discharging), degrees Celsius, a share in [0, 1]; a value the
vehicle marks unknown is NaN. Plain Python: the bridge only copies the fields into the message."""

from __future__ import annotations

import math
from dataclasses import dataclass

UINT16_UNKNOWN = 65535  # MAVLink's "unknown" of a cell voltage or SYS_STATUS.voltage_battery [mV]
INT16_UNKNOWN = 32767  # of BATTERY_STATUS.temperature [cdegC]
NAN = math.nan


@dataclass(frozen=True)
class BatteryReading:
    voltage: float = NAN  # [V] the pack
    current: float = NAN  # [A], negative while discharging
    temperature: float = NAN  # [degC]
    percentage: float = NAN  # [0, 1]
    cells: tuple[float, ...] = ()  # [V] each cell, when the vehicle reports them


def _share(remaining: int) -> float:
    return remaining / 100.0 if 0 <= remaining <= 100 else NAN


def _current(centiamperes: int) -> float:
    return -centiamperes / 100.0 if centiamperes != -1 else NAN


def from_battery_status(voltages: list[int], current_battery: int, temperature: int, remaining: int) -> BatteryReading:
    """BATTERY_STATUS: ``voltages`` [mV] of cells 1..10 (UINT16_MAX above the cell count; the
    pack's voltage in cell 0 alone when the cells are not measured, and a pack above 65.534 V
    continued in cell 1), ``current_battery`` [cA] (-1 unknown), ``temperature`` [cdegC]
    (INT16_MAX unknown), ``battery_remaining`` [%] (-1 unknown)."""
    known = [v for v in voltages if v != UINT16_UNKNOWN]
    cells = tuple(v / 1000.0 for v in known) if len(known) > 1 and voltages[0] != UINT16_UNKNOWN - 1 else ()
    return BatteryReading(
        voltage=sum(known) / 1000.0 if known else NAN,
        current=_current(current_battery),
        temperature=temperature / 100.0 if temperature != INT16_UNKNOWN else NAN,
        percentage=_share(remaining),
        cells=cells,
    )


def from_sys_status(voltage_battery: int, current_battery: int, remaining: int) -> BatteryReading:
    """SYS_STATUS: ``voltage_battery`` [mV] (UINT16_MAX unknown), ``current_battery`` [cA] (-1
    unknown), ``battery_remaining`` [%] (-1 unknown)."""
    return BatteryReading(
        voltage=voltage_battery / 1000.0 if voltage_battery != UINT16_UNKNOWN else NAN,
        current=_current(current_battery),
        percentage=_share(remaining),
    )
