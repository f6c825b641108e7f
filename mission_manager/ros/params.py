"""Declare a node's parameters from the core schema, and validate changes with its rules."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.config import ParamSpec, check_value, specs_for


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


def declare(node: Node, name: str) -> dict[str, Any]:
    """Declare every parameter of node ``name`` with its descriptor; return their values."""
    values = {}
    for spec in specs_for(name):
        node.declare_parameter(spec.name, spec.default, descriptor(spec))
        values[spec.name] = node.get_parameter(spec.name).value
    return values


def current(node: Node, name: str) -> dict[str, Any]:
    return {spec.name: node.get_parameter(spec.name).value for spec in specs_for(name)}


def on_change(node: Node, name: str, validate: Callable[[dict[str, Any]], None]) -> None:
    """Reject parameter changes that break a single parameter's rule or ``validate`` (which
    gets all values as they would be and raises with the reason); the old values then stay."""
    specs = {s.name: s for s in specs_for(name)}

    def callback(params: list[Parameter]) -> SetParametersResult:
        values = current(node, name)
        for p in params:
            spec = specs.get(p.name)
            if spec is None:
                continue
            value = list(p.value) if p.type_ in (Parameter.Type.DOUBLE_ARRAY, Parameter.Type.INTEGER_ARRAY) else p.value
            if isinstance(spec.default, float) and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            problem = check_value(spec, value)
            if problem:
                node.get_logger().warning(f"rejected: {problem}")
                return SetParametersResult(successful=False, reason=problem)
            values[p.name] = value
        try:
            validate(values)
        except Exception as exc:  # the reason goes back to `ros2 param set`
            node.get_logger().warning(f"rejected parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)


def declare_plain(node: Node, table: dict[str, tuple[Any, str]]) -> dict[str, Any]:
    """Declare read-only parameters {name: (default, description)} of the demo's own nodes."""
    for name, (default, text) in table.items():
        node.declare_parameter(name, default, ParameterDescriptor(name=name, description=text, read_only=True))
    return {name: node.get_parameter(name).value for name in table}
