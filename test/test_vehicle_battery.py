"""A vehicle's battery reports (MAVLink BATTERY_STATUS and SYS_STATUS) in sensor_msgs/BatteryState's
units and signs, each of MAVLink's "unknown" markers giving NaN."""

import math

import pytest

from mission_manager.core.vehicle.battery import UINT16_UNKNOWN, from_battery_status, from_sys_status

UNKNOWN_CELLS = [UINT16_UNKNOWN] * 10


def test_a_six_cell_pack_is_the_sum_of_its_cells_discharging_at_a_negative_current():
    r = from_battery_status([3800, 3810, 3790, 3800, 3805, 3795, *UNKNOWN_CELLS[6:]], 1250, 2530, 64)
    assert r.voltage == pytest.approx(22.8) and r.cells == pytest.approx((3.8, 3.81, 3.79, 3.8, 3.805, 3.795))
    assert r.current == pytest.approx(-12.5) and r.temperature == pytest.approx(25.3) and r.percentage == 0.64


def test_a_pack_voltage_alone_is_in_cell_0_and_one_above_65_v_continues_in_cell_1():
    r = from_battery_status([22200, *UNKNOWN_CELLS[1:]], -1, 32767, -1)
    assert r.voltage == pytest.approx(22.2) and r.cells == ()
    assert math.isnan(r.current) and math.isnan(r.temperature) and math.isnan(r.percentage)
    high = from_battery_status([UINT16_UNKNOWN - 1, 5000, *UNKNOWN_CELLS[2:]], 0, 0, 100)
    assert high.voltage == pytest.approx(70.534) and high.cells == () and high.percentage == 1.0


@pytest.mark.parametrize(
    ("args", "field"),
    [
        ((UINT16_UNKNOWN, 100, 50), "voltage"),
        ((22000, -1, 50), "current"),
        ((22000, 100, -1), "percentage"),
    ],
)
def test_each_unknown_sys_status_field_is_nan_and_only_that_one(args, field):
    r = from_sys_status(*args)
    for name in ("voltage", "current", "percentage"):
        assert math.isnan(getattr(r, name)) is (name == field), name
    assert math.isnan(r.temperature)
