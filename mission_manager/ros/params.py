"""Declare a node's parameters from the core schema, and validate changes with its rules.

At start-up every value given (``--params-file``, ``-p``) is checked before it is declared: an
integer where a float is expected is taken as the number it is, a bad value or an unknown name
raises InvalidParameter with one line naming the parameter and the rule (the executable then
exits with status 2, see ``_main``). Later changes (``ros2 param set``) go through the same
rules, the node's own check (``validate``) and the schema's rule of when each may change
(``ParamSpec.change``): applied at once, replanned (refused while a mission is executing or
paused, with the reason) or read-only while running.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..errors import InvalidParameter, MissionError
from ..parameters import (
    AT_ONCE,
    AT_START,
    BETWEEN_MISSIONS,
    REPLANS,
    ParamSpec,
    check_value,
    coerce,
    specs_for,
    unknown_names,
)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    text = f"{spec.description}" + (f" [{spec.unit}]" if spec.unit else "")
    if spec.choices:
        text += f" (one of: {', '.join(spec.choices)})"
    d = ParameterDescriptor(name=spec.name, description=text)
    if isinstance(spec.default, bool) or spec.low is None:
        return d
    if isinstance(spec.default, int):
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=0)]
    elif isinstance(spec.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    return d


def _plain(param: Parameter) -> Any:
    value = param.value
    if param.type_ in (Parameter.Type.DOUBLE_ARRAY, Parameter.Type.INTEGER_ARRAY, Parameter.Type.BOOL_ARRAY):
        return list(value)
    if param.type_ is Parameter.Type.STRING_ARRAY:
        return list(value)
    return value


_ARRAY_TYPES = {
    "float": Parameter.Type.DOUBLE_ARRAY,
    "int": Parameter.Type.INTEGER_ARRAY,
    "str": Parameter.Type.STRING_ARRAY,
}


def _as_parameter(spec: ParamSpec, value: Any) -> Parameter:
    if isinstance(value, list):
        return Parameter(spec.name, _ARRAY_TYPES[spec.item], value)
    return Parameter(spec.name, value=value)


def declare(node: Node, name: str) -> dict[str, Any]:
    """Declare every parameter of node ``name`` with its descriptor; return their values.
    Raises InvalidParameter for a bad value or an unknown parameter name given to the node."""
    overrides: dict[str, Parameter] = getattr(node, "_parameter_overrides", {})
    problems = unknown_names(set(overrides))
    if problems:
        raise InvalidParameter("; ".join(problems))
    values = {}
    for spec in specs_for(name):
        if spec.name in overrides:
            given = _plain(overrides[spec.name])
            problem = check_value(spec, given)
            if problem:
                raise InvalidParameter(problem)
            # rclpy would refuse an INTEGER override of a DOUBLE parameter: give it the float.
            overrides[spec.name] = _as_parameter(spec, coerce(spec, given))
        node.declare_parameter(spec.name, _declared_default(spec), descriptor(spec))
        values[spec.name] = _value(node, spec)
    return values


def _declared_default(spec: ParamSpec) -> Any:
    """An empty list has no type of its own: declare it with the spec's element type."""
    return _ARRAY_TYPES[spec.item] if isinstance(spec.default, list) and not spec.default else spec.default


def _value(node: Node, spec: ParamSpec) -> Any:
    try:
        return coerce(spec, _plain(node.get_parameter(spec.name)))
    except ParameterUninitializedException:
        return spec.default  # declared with a type but no value (an empty polygon)


def current(node: Node, name: str) -> dict[str, Any]:
    return {spec.name: _value(node, spec) for spec in specs_for(name)}


def on_change(
    node: Node,
    name: str,
    validate: Callable[[dict[str, Any]], None] = lambda _values: None,
    locked: Callable[[], str | None] = lambda: None,
    apply: Callable[[dict[str, Any]], None] | None = None,
) -> None:
    """Check parameter changes on node ``name`` (``ros2 param set``), then apply them. Each value
    is checked against its rule; then when it may change (``ParamSpec.change_in``): a start-up
    parameter is refused ("read-only while running"), a plan-shaping or between-missions one
    while ``locked`` says why not (a mission executing or paused); then ``validate`` sees all
    values as they would be (it raises MissionError with the reason). A refused change leaves
    every value as it was; `ros2 param set` prints the reason. Once set, ``apply`` gets the new
    values of the parameters applied at once (``AT_ONCE``, ``BETWEEN_MISSIONS``): no change is
    accepted and then ignored."""
    specs = {s.name: s for s in specs_for(name)}

    def coerce_ints(params: list[Parameter]) -> list[Parameter]:
        out = []
        for p in params:
            spec = specs.get(p.name)
            if spec is not None and isinstance(spec.default, float) and p.type_ is Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            out.append(p)
        return out

    def callback(params: list[Parameter]) -> SetParametersResult:
        values = current(node, name)
        changed = []
        for p in params:
            spec = specs.get(p.name)
            if spec is None:
                continue
            value = coerce(spec, _plain(p))
            problem = check_value(spec, value)
            if problem:
                return _refuse(node, problem)
            if values.get(p.name) != value:
                changed.append(p.name)
            values[p.name] = value
        problem = change_problem(name, changed, locked())
        if problem:
            return _refuse(node, problem)
        try:
            validate(values)
        except MissionError as exc:
            return _refuse(node, f"{exc} [{exc.code}]")
        return SetParametersResult(successful=True)

    def applied(params: list[Parameter]) -> None:
        live = {p.name: coerce(specs[p.name], _plain(p)) for p in params if p.name in specs}
        live = {k: v for k, v in live.items() if specs[k].change_in(name) in (AT_ONCE, BETWEEN_MISSIONS)}
        if live and apply is not None:
            apply(live)
            node.get_logger().info("applied: " + ", ".join(f"{k} = {v!r}" for k, v in live.items()))

    node.add_pre_set_parameters_callback(coerce_ints)
    node.add_on_set_parameters_callback(callback)
    node.add_post_set_parameters_callback(applied)


def change_problem(name: str, changed: list[str], why_locked: str | None) -> str | None:
    """Why node ``name`` may not change the parameters ``changed`` now (None if it may):
    start-up parameters never while it runs, the plan-shaping and between-missions ones not
    while ``why_locked`` (the mission's reason, None when no mission runs)."""
    specs = {s.name: s for s in specs_for(name)}
    fixed = [n for n in changed if specs[n].change_in(name) == AT_START]
    if fixed:
        return f"{', '.join(fixed)}: read-only while running (read at start-up): restart {name} with the new value"
    held = [n for n in changed if specs[n].change_in(name) in (REPLANS, BETWEEN_MISSIONS)]
    if held and why_locked:
        return f"{', '.join(held)} not changed: {why_locked}"
    return None


def _refuse(node: Node, reason: str) -> SetParametersResult:
    node.get_logger().warning(f"parameter change refused: {reason}")
    return SetParametersResult(successful=False, reason=reason)
