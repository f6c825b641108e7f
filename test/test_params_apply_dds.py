"""Every run-time parameter of the streaming and supervising nodes is applied or refused, never
accepted and ignored (`ros2 param set`, through the node's real parameter service path): the
node is made in this process and each parameter set to another admissible value. An "at once"
parameter must then be what the node decides with (its settings equal what the core builds from
the new values); a start-up one is refused with "read-only while running"; a between-missions one
is applied while no mission runs (the DDS lock test refuses it while one flies)."""

import math

import pytest
from rclpy.parameter import Parameter

from mission_manager.core.formation import law as formation
from mission_manager.core.planning.config import supervisor_settings
from mission_manager.parameters import AT_ONCE, AT_START, BETWEEN_MISSIONS, DISTANCE, SUPERVISOR, specs_for

pytestmark = pytest.mark.dds


def other_value(spec):
    """An admissible value other than the default."""
    d = spec.default
    if isinstance(d, bool):
        return not d
    if isinstance(d, str):
        others = [c for c in spec.choices if c != d]
        return others[0] if others else d + ".other"
    if isinstance(d, int):
        return int(d + 1 if spec.high is None or d + 1 <= spec.high else d - 1)
    high = spec.high if spec.high is not None and math.isfinite(spec.high) else 2.0 * d + 1.0
    return float(min(high, 2.0 * d + 1.0) if d < high else 0.5 * (d + spec.low))


def effective_supervisor(node) -> dict:
    settings, health = node._sup.settings, node._health_settings
    return {
        "settings": settings,
        "health": health,
        "stream_timeout": node._stream_timeout,
        "tick_period": node._tick_period,
        "timer_period": node._tick_timer.timer_period_ns * 1e-9,
        "autostart": node._autostart,
        "resume_after_fault": node._resume_after_fault,
    }


def expected_supervisor(values: dict) -> dict:
    settings, health = supervisor_settings(values)
    period = 1.0 / values["supervisor.rate"]
    return {
        "settings": settings,
        "health": health,
        "stream_timeout": values["supervisor.stream_timeout"],
        "tick_period": period,
        "timer_period": pytest.approx(period, abs=1e-9),
        "autostart": values["mission.autostart"],
        "resume_after_fault": values["supervisor.resume_after_fault"],
    }


def effective_distance(node) -> dict:
    return {
        "gains": node._gains,
        "footprints": node._footprints,
        "period": node._period,
        "timer_period": node._timer.timer_period_ns * 1e-9,
    }


def expected_distance(values: dict) -> dict:
    period = 1.0 / values["formation.rate"]
    return {
        "gains": formation.Gains(
            values["formation.k_p"],
            values["formation.k_alpha"],
            values["formation.k_beta"],
            values["formation.leader_feedforward"],
        ),
        "footprints": values["formation.footprints"],
        "period": period,
        "timer_period": pytest.approx(period, abs=1e-9),
    }


NODES = {SUPERVISOR: (effective_supervisor, expected_supervisor), DISTANCE: (effective_distance, expected_distance)}
CASES = [(node, spec) for node in NODES for spec in specs_for(node)]


@pytest.fixture(scope="module")
def nodes(rclpy_context, tmp_path_factory):
    from mission_manager.nodes.distance_computer import DistanceComputer
    from mission_manager.nodes.mode_supervisor import ModeSupervisor

    state = tmp_path_factory.mktemp("apply") / "state.json"
    made = {
        SUPERVISOR: ModeSupervisor(parameter_overrides=[Parameter("mission.state_file", value=str(state))]),
        DISTANCE: DistanceComputer(),
    }
    yield made
    for n in made.values():
        n.destroy_node()


@pytest.mark.parametrize(("node_name", "spec"), CASES, ids=[f"{n}:{s.name}" for n, s in CASES])
def test_a_run_time_change_is_applied_or_refused(nodes, node_name, spec):
    node = nodes[node_name]
    effective, expected = NODES[node_name]
    before = {p.name: node.get_parameter(p.name).value for p in specs_for(node_name)}
    value = other_value(spec)
    result = node.set_parameters([Parameter(spec.name, value=value)])[0]
    when = spec.change_in(node_name)
    if when == AT_START:
        assert not result.successful and "read-only while running" in result.reason
        assert node.get_parameter(spec.name).value == before[spec.name]
        return
    assert when in (AT_ONCE, BETWEEN_MISSIONS)
    assert result.successful, result.reason
    values = before | {spec.name: value}
    assert effective(node) == expected(values)
    # and back: the default is applied again
    assert node.set_parameters([Parameter(spec.name, value=spec.default)])[0].successful
    assert effective(node) == expected(before)


def test_the_tools_read_their_parameters_at_start_up(rclpy_context):
    """The simulator (and likewise the monitor and the bridge, which declare theirs the same way)
    refuses a change while running instead of ignoring it."""
    from mission_manager.nodes.fleet_simulator import FleetSimulator
    from mission_manager.parameters import SIMULATOR

    node = FleetSimulator()
    try:
        for spec in specs_for(SIMULATOR):
            if isinstance(spec.default, list):
                continue  # lists have rules of their own (checked first); one scalar of each kind is enough
            result = node.set_parameters([Parameter(spec.name, value=other_value(spec))])[0]
            assert not result.successful and "read-only while running" in result.reason, spec.name
    finally:
        node.destroy_node()
