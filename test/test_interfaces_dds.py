"""formation_msgs over real DDS between two processes, and package resolution like `ros2 run`."""

import configparser
import importlib
import json
import os
import re
import sys
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from formation_msgs.msg import FormationOffsets, MissionGeometry, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from dds import ROOT, TEST_DIR, call, executable, spin_until

pytestmark = pytest.mark.dds


def fill(msg, seed: float = 1.0):
    """Every field of ``msg`` set to a non-default value (recursively, arrays of 3)."""
    for i, (name, kind) in enumerate(msg.get_fields_and_field_types().items()):
        value = _value(kind, seed + i, getattr(msg, name))
        setattr(msg, name, value)
    return msg


def _value(kind: str, seed: float, current):
    seq = re.match(r"sequence<(.+)>", kind)
    if seq:
        return [_value(seq.group(1), seed + k * 0.25, None) for k in range(3)]
    if kind in ("double", "float"):
        return seed + 0.5
    if kind == "boolean":
        return True
    if kind == "string":
        return f"value-{seed}"
    if kind.startswith("uint") or kind.startswith("int") or kind in ("octet", "char"):
        return int(seed * 4) % 100 + 1
    cls = current.__class__ if current is not None else _message_class(kind)
    return fill(cls(), seed * 2.0)


def _message_class(kind: str):
    pkg, name = kind.split("/")
    module = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(module, name)


@pytest.mark.parametrize("msg_type", [FormationOffsets, MissionGeometry, MissionState, PolynomialTrajectory])
def test_message_round_trip_between_processes(probe, graph, msg_type):
    graph.start("echo", exe=Path(sys.executable), argv=[str(TEST_DIR / "echo_node.py")])
    name = msg_type.__name__
    received = []
    pub = probe.create_publisher(msg_type, f"echo/{name}/in", 10)
    probe.create_subscription(msg_type, f"echo/{name}/out", received.append, 10)
    sent = fill(msg_type())
    spin_until(
        probe,
        lambda: pub.get_subscription_count() > 0 and probe.count_publishers(f"echo/{name}/out") > 0,
        20,
        "the echo process",
    )
    spin_until(probe, lambda: received or pub.publish(sent), 20, f"{name} back from the echo process")
    assert received[0] == sent
    for field in sent.get_fields_and_field_types():
        assert getattr(received[0], field) == getattr(sent, field), field


def test_service_round_trip_between_processes(probe, graph):
    graph.start("echo", exe=Path(sys.executable), argv=[str(TEST_DIR / "echo_node.py")])
    client = probe.create_client(RequestInspection, "echo/request_inspection")
    request = fill(RequestInspection.Request())
    response = call(probe, client, request, timeout=20)
    echoed = json.loads(response.message)
    assert echoed == {
        "center": [request.center.x, request.center.y, request.center.z],
        "length": request.length,
        "agent_ids": list(request.agent_ids),
        "count": request.count,
    }
    assert response.accepted is True
    assert list(response.assigned_ids) == [i + 100 for i in request.agent_ids]
    assert list(response.altitudes) == [request.length, request.center.x]
    assert list(response.gsd) == [float(request.count), request.center.y]


def declared_entry_points() -> dict[str, str]:
    """console_scripts of setup.py: executable name -> "module:callable"."""
    text = (ROOT / "setup.py").read_text()
    return dict(re.findall(r'"([\w-]+) = (mission_manager[\w.]*:\w+)"', text))


def declared_executables() -> list[str]:
    return list(declared_entry_points())


def test_every_executable_resolves_like_ros2_run():
    prefix = Path(get_package_prefix("mission_manager"))
    names = declared_executables()
    assert {"coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor", "bringup"} <= set(names)
    for name in names:
        path = prefix / "lib" / "mission_manager" / name
        assert path == executable(name)
        assert path.is_file() and os.access(path, os.X_OK), path
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    assert cfg["install"]["install_scripts"] == "$base/lib/mission_manager"
    for name, target in declared_entry_points().items():  # every entry point names a callable
        module, attr = target.split(":")
        assert callable(getattr(importlib.import_module(module), attr)), name


def test_packages_are_in_the_ament_index():
    share = Path(get_package_share_directory("mission_manager"))
    assert (share / "package.xml").is_file()
    assert (share / "config" / "mission.yaml").is_file()
    msgs = Path(get_package_share_directory("formation_msgs"))
    for name in (
        "msg/FormationOffsets.msg",
        "msg/MissionGeometry.msg",
        "msg/MissionState.msg",
        "msg/PolynomialTrajectory.msg",
        "srv/RequestInspection.srv",
        "action/ExecuteMission.action",
    ):
        assert (msgs / name).is_file(), name
