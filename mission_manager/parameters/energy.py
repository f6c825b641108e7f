"""The endurance parameters (SPEC section 12): the energy model, the battery and the home the
fleet takes off from and lands at. The trajectory optimiser owns the split into sorties (it
has the timed plan); ``mission-plan`` reads the same values."""

from __future__ import annotations

from .spec import SIMULATOR, TRAJECTORY, ParamSpec, _p

_MODEL_READERS = (TRAJECTORY, SIMULATOR)  # the simulator drains its batteries by the same model

ENERGY: tuple[ParamSpec, ...] = (
    _p(
        "energy.battery_wh",
        0.0,
        "battery energy per UAV; 0 = unlimited (the paper: one flight, no sorties)",
        "Wh",
        0.0,
        1.0e5,
        nodes=_MODEL_READERS,
    ),
    _p(
        "energy.reserve",
        0.2,
        "share of the battery no sortie plans for (left on landing)",
        "",
        0.0,
        0.9,
        nodes=_MODEL_READERS,
    ),
    _p(
        "energy.hover_power",
        300.0,
        "electrical power hovering (a 2-3 kg survey quadcopter: ~120 W/kg)",
        "W",
        1.0,
        1.0e5,
        nodes=_MODEL_READERS,
    ),
    _p(
        "energy.drag_power",
        0.6,
        "added power per (m/s)^2 of horizontal speed (parasitic drag: +20 % of hover at 10 m/s)",
        "W/(m/s)^2",
        0.0,
        1.0e4,
        nodes=_MODEL_READERS,
    ),
    _p(
        "energy.climb_power",
        35.0,
        "added power per m/s of climb (m g / efficiency: 2.5 kg at 70 %)",
        "W/(m/s)",
        0.0,
        1.0e5,
        nodes=_MODEL_READERS,
    ),
    _p(
        "energy.swap_time",
        300.0,
        "time on the ground between two sorties (battery swap)",
        "s",
        0.0,
        86400.0,
        nodes=_MODEL_READERS,
    ),
    _p(
        "fleet.home",
        [],
        "[x, y] map metres where the fleet takes off, lands and swaps batteries; empty = the plan's first waypoint",
        "m",
        group=(0, 2),
        nodes=(TRAJECTORY,),
    ),
    _p(
        "fleet.home_lla",
        [],
        "[lat, lon] degrees WGS84 of home instead of fleet.home, placed by the map frame's origin (area.origin or "
        "area.file); empty = fleet.home",
        "deg",
        group=(0, 2),
        nodes=(TRAJECTORY,),
    ),
    _p(
        "fleet.home_spacing",
        5.0,
        "distance between neighbouring landing spots, in a row across the line's first heading",
        "m",
        0.5,
        100.0,
        nodes=(TRAJECTORY,),
    ),
)
