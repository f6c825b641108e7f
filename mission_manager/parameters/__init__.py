"""The one parameter schema of mission_manager: every parameter of every node (and of the
demo's own nodes) once, with its default, unit, range, meaning and the nodes that read it.

Pure data and generic checks (type, range, choices, unknown names): nothing here imports the
planning core or rclpy, so the independent coverage monitor can declare its parameters from the
same table. ``core.config`` adds the rules that need the core (a polygon's geometry, L from the
GSD, the envelope) and builds core types; ``ros.params`` declares them on the nodes.
"""

from __future__ import annotations

import difflib
from typing import Any

from .energy import ENERGY
from .execution import EXECUTION
from .planning import PLANNING
from .spec import (  # noqa: F401  (the vocabulary, one import for the schema's users)
    AT_ONCE,
    AT_START,
    BETWEEN_MISSIONS,
    BRIDGE,
    CHANGES,
    COVERAGE,
    DEMO,
    DISTANCE,
    FORMATION_FRAMES,
    MONITOR,
    PLAN_TOOL,
    PRODUCT,
    REPLANS,
    SIMULATOR,
    SUPERVISOR,
    SWEEPS,
    TRAJECTORY,
    TRANSITIONS,
    ParamSpec,
    check_value,
    coerce,
)
from .tools import TOOLS

PARAMETERS: tuple[ParamSpec, ...] = PLANNING + ENERGY + EXECUTION + TOOLS

SPECS: dict[str, ParamSpec] = {p.name: p for p in PARAMETERS}
# Names any ROS node may be given besides its own (rclpy's and rcl's).
ROS_RESERVED = ("use_sim_time", "start_type_description_service")
ROS_RESERVED_PREFIXES = ("qos_overrides.",)


def default(name: str) -> Any:
    """The schema's default of parameter ``name``: the core's settings types take their defaults
    from here, so each default has one owner."""
    return SPECS[name].default


def specs_for(node: str) -> tuple[ParamSpec, ...]:
    """The parameters node ``node`` declares (and reads)."""
    return tuple(p for p in PARAMETERS if node in p.nodes)


def nearest_name(name: str) -> str | None:
    """The known parameter name closest to ``name`` (for "did you mean")."""
    found = difflib.get_close_matches(name, list(SPECS), n=1, cutoff=0.6)
    return found[0] if found else None


def unknown_names(names: list[str] | tuple[str, ...] | set[str]) -> list[str]:
    """One message per name the schema does not know, with the nearest known name."""
    out = []
    for name in sorted(names):
        if name in SPECS or name in ROS_RESERVED or name.startswith(ROS_RESERVED_PREFIXES):
            continue
        near = nearest_name(name)
        out.append(f"unknown parameter '{name}'" + (f" (did you mean '{near}'?)" if near else ""))
    return out


def markdown_table(nodes: tuple[str, ...] = (*PRODUCT, MONITOR, BRIDGE)) -> str:
    """The README's parameter table, generated from this schema (a test keeps them equal): the
    product's nodes and the MAVLink bridge (the demo's own nodes are documented with the demo).
    "when set" is when a change on the running node takes effect (``ParamSpec.change_in``: in
    the first of its readers listed; the monitor and the bridge read theirs at start-up)."""
    rows = [
        "| name | node | default | unit | range | when set | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in PARAMETERS:
        readers = [n for n in p.nodes if n in nodes]
        if not readers:
            continue
        default = _show(p.default)
        rng = f"{_show(p.low)} … {_show(p.high)}" if p.low is not None else (" / ".join(p.choices) if p.choices else "")
        when = p.change_in(readers[0])
        rows.append(f"| `{p.name}` | {', '.join(readers)} | {default} | {p.unit} | {rng} | {when} | {p.description} |")
    return "\n".join(rows)


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, str):
        return f"`{value}`" if value else '""'
    if isinstance(value, list):
        return "[]" if not value else str(value)
    return str(value)
