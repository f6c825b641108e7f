"""The schema's vocabulary: the node names, one parameter's spec (``ParamSpec``), when a change
takes effect on a running node, and the generic checks of a value against its spec (type,
range, choices, list shape). Pure data and checks: no core, no rclpy."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

FORMATION_FRAMES = ("lane_axis", "heading")
SWEEPS = ("longest_edge", "best")
COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR = (
    "coverage_planner",
    "trajectory_optimiser",
    "distance_computer",
    "mode_supervisor",
)
PRODUCT = (COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR)
SIMULATOR, MONITOR, DEMO = "fleet_simulator", "coverage_monitor", "mission_demo"
BRIDGE = "mavlink_bridge"
PLAN_TOOL = "mission_plan"  # the offline planner (mission-plan), for what only it reads (--export)
TRANSITIONS = ("smooth", "paper")


# When a change of a running node's parameter (``ros2 param set``) takes effect.
REPLANS = "replans"  # the plan is rebuilt; refused while a mission executes or is paused (the lock)
AT_ONCE = "at once"  # applied at once, to what the node decides from then on
BETWEEN_MISSIONS = "between missions"  # applied at once, but refused while a mission executes or is paused
AT_START = "start-up"  # read at start-up only: refused while the node runs (restart it with the new value)
CHANGES = (REPLANS, AT_ONCE, BETWEEN_MISSIONS, AT_START)


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: its default, unit, admissible range, the nodes that read it and when a
    change on a running node takes effect (``change``; see ``change_in``)."""

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    nodes: tuple[str, ...] = (COVERAGE,)
    item: str = "float"  # lists: the element type, "float", "int" or "str"
    group: tuple[int, ...] = ()  # lists of numbers: admissible lengths modulo / exactly (see check_value)
    change: str = ""  # "" = REPLANS for the planning nodes' parameters, else AT_START

    def change_in(self, node: str) -> str:
        """When a change takes effect in ``node``: the product's nodes as ``change`` says (the
        planning nodes replan by default); the demo's nodes and the bridge read theirs at start-up."""
        if node not in PRODUCT:
            return AT_START
        if self.change:
            return self.change
        return REPLANS if node in (COVERAGE, TRAJECTORY) else AT_START


def _p(
    name,
    default,
    description,
    unit="",
    low=None,
    high=None,
    choices=(),
    nodes=(COVERAGE,),
    item="float",
    group=(),
    change="",
) -> ParamSpec:
    assert change in ("", *CHANGES), change
    return ParamSpec(
        name, default, description, unit, low, high, tuple(choices), tuple(nodes), item, tuple(group), change
    )


_CAMERA_READERS = (COVERAGE, MONITOR)
# The optimiser's settings; coverage_planner reads them too, to time candidate sweeps (coverage.sweep: best).
_SWEEP_READERS = (TRAJECTORY, COVERAGE)


def coerce(spec: ParamSpec, value: Any) -> Any:
    """``value`` in the spec's type where that loses nothing: an integer where a float is
    expected (YAML ``500``) is the number it is; lists become lists of floats."""
    if isinstance(spec.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(spec.default, list) and isinstance(value, (list, tuple)):
        if spec.item == "int":
            return [int(v) if isinstance(v, float) and v.is_integer() else v for v in value]
        if spec.item == "float":
            return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
        return list(value)
    return value


def check_value(spec: ParamSpec, value: Any) -> str | None:
    """Why ``value`` is not admissible for ``spec`` (None if it is)."""
    value = coerce(spec, value)
    default = spec.default
    if isinstance(default, bool):
        return None if isinstance(value, bool) else f"{spec.name} = {value!r}: must be true or false"
    if isinstance(default, str):
        if not isinstance(value, str):
            return f"{spec.name} = {value!r}: must be a string"
        if spec.choices and value not in spec.choices:
            return f"{spec.name} = {value!r}: must be one of {', '.join(spec.choices)}"
        return None
    if isinstance(default, list):
        return _check_list(spec, value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{spec.name} = {value!r}: must be a number"
    if isinstance(default, int) and int(value) != value:
        return f"{spec.name} = {value!r}: must be a whole number"
    if not math.isfinite(float(value)):
        return f"{spec.name} = {value!r}: must be finite"
    if (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high):
        return f"{spec.name} = {value!r}: must be in [{spec.low:g}, {spec.high:g}] {spec.unit}".rstrip()
    return None


def _check_list(spec: ParamSpec, value: Any) -> str | None:
    """A list's element type, and its length: ``group`` (k,) means flat k-tuples (a multiple
    of k), (a, b, ...) with more than one entry means exactly one of those lengths."""
    if not isinstance(value, (list, tuple)):
        return f"{spec.name} = {value!r}: must be a list"
    if spec.item == "str":
        return None if all(isinstance(v, str) for v in value) else f"{spec.name} must be a list of strings"
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return f"{spec.name} must be a list of numbers"
    if not all(math.isfinite(float(v)) for v in value):
        return f"{spec.name} must hold finite numbers"
    if spec.item == "int" and not all(float(v).is_integer() for v in value):
        return f"{spec.name} must be a list of whole numbers"
    if (spec.low is not None and any(v < spec.low for v in value)) or (
        spec.high is not None and any(v > spec.high for v in value)
    ):
        return f"{spec.name}: every entry must be in [{spec.low:g}, {spec.high:g}] {spec.unit}".rstrip()
    if len(spec.group) == 1 and len(value) % spec.group[0]:
        k = spec.group[0]
        shape = (
            "pairs [x1, y1, x2, y2, ...]"
            if k == 2
            else f"{k}-tuples [x1, y1, z1, x2, ...]"
            if k == 3
            else f"{k}-tuples"
        )
        return f"{spec.name} has {len(value)} numbers: it must be flat {shape}"
    if len(spec.group) > 1 and len(value) not in spec.group:
        sizes = ", ".join(str(k) for k in spec.group)
        return f"{spec.name} has {len(value)} numbers: it must have one of {sizes} ({spec.description.split(';')[0]})"
    return None
