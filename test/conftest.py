"""Factories shared by the tests, and the fixtures of the DDS tests (rclpy, started processes)."""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from mission_manager.core.coverage.lanes import plan_coverage
from mission_manager.core.mission.camera import Camera
from mission_manager.core.trajectory.optimiser import TrajectorySettings
from mission_manager.demo.processes import keep_local

# Hypothesis profiles. The default draws the same cases on every run and every machine
# (derandomised: a fresh CI never meets a case the last one did not); `random` draws new ones
# for an occasional deep run (HYPOTHESIS_PROFILE=random make check). A case a random run finds
# failing is kept as an explicit @example (or in test/config/holes_examples.json) before the fix.
settings.register_profile("derandomized", derandomize=True, database=None, print_blob=True)
settings.register_profile("random", derandomize=False, database=None, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "derandomized"))

PAPER_CAMERA = Camera(math.radians(42.0), 0.42, 1920, 1080)


def rectangle(width: float = 1000.0, height: float = 600.0) -> np.ndarray:
    return np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])


def rotated(poly: np.ndarray, angle: float, shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return poly @ np.array([[c, s], [-s, c]]) + np.array(shift)


def l_shape() -> np.ndarray:
    """A concave L: a strip through the notch meets the polygon in two intervals."""
    return np.array([[0, 0], [1200, 0], [1200, 400], [500, 400], [500, 1000], [0, 1000]], float)


def u_shape() -> np.ndarray:
    """A U whose arms make lanes with two intervals (transit over the notch)."""
    return np.array([[0, 0], [1500, 0], [1500, 900], [1100, 900], [1100, 300], [400, 300], [400, 900], [0, 900]], float)


def thin() -> np.ndarray:
    """Much thinner than one swath."""
    return np.array([[0, 0], [2000, 0], [2000, 30], [0, 30]], float)


def small_plan(polygon: np.ndarray | None = None, swath: float = 200.0, spacing: float = 100.0):
    return plan_coverage(rectangle(800.0, 500.0) if polygon is None else polygon, swath, spacing)


def slack() -> TrajectorySettings:
    """Limits far above anything the allocation produces."""
    return TrajectorySettings(max_speed=1e4, max_acceleration=1e4, cruise_speed=10.0, merge_collinear=False)


@pytest.fixture
def camera() -> Camera:
    return PAPER_CAMERA


def pytest_configure(config) -> None:
    """Keep DDS on this machine and on a domain of this run's own, before rclpy starts: with
    pytest-xdist every worker gets a domain of its own (the run's, shifted by an equal share of
    the 90 domains per worker), so two workers' graphs never see each other. Fast DDS's data
    goes over UDP on loopback only (``processes.PROFILE``): its shared-memory ports outlive a
    ``kill -9``, and a participant restarted onto its predecessor's port may never hear the
    others (eProsima/Fast-DDS#5053, #4728) - the fault tests kill."""
    keep_local(os.environ)
    os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    if worker.startswith("gw"):
        base = int(os.environ["ROS_DOMAIN_ID"])
        share = 90 // max(1, min(90, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "2"))))
        os.environ["ROS_DOMAIN_ID"] = str(10 + (base - 10 + share * int(worker[2:])) % 90)
    os.environ.setdefault("ROS_HOME", str(Path(__file__).resolve().parents[1] / "log" / "ros"))


#: Seconds each test file took in a recent full run (``MM_STORE_DURATIONS=1 make test`` rewrites
#: it): only the order of the files in a run comes from it, never a result.
DURATIONS = Path(__file__).with_name("durations.json")


def pytest_collection_modifyitems(session, config, items) -> None:
    """The longest test files first. ``--dist loadfile`` hands the files to the workers in
    collection order as each asks for more, so longest-first (the greedy LPT order) ends the run
    with short files on both workers instead of one worker alone on a long one. A file not in
    ``DURATIONS`` (new) counts as long, so it is not the one left running at the end; the tests
    of a file keep their order."""
    weights = json.loads(DURATIONS.read_text()) if DURATIONS.exists() else {}
    unknown = max(weights.values(), default=0.0)
    first: dict[str, int] = {}
    for i, item in enumerate(items):
        first.setdefault(_file(item.nodeid), i)
    items.sort(key=lambda it: (-weights.get(_file(it.nodeid), unknown), first[_file(it.nodeid)]))


def _file(nodeid: str) -> str:
    """The test file of a test id ("test/test_x.py::test_y[case]" -> "test/test_x.py")."""
    return nodeid.split("::")[0]


_took: Counter = Counter()


def pytest_runtest_logreport(report) -> None:
    """Sum each file's setup, call and teardown time (for ``DURATIONS``)."""
    _took[_file(report.nodeid)] += report.duration


def pytest_sessionfinish(session, exitstatus) -> None:
    """With MM_STORE_DURATIONS=1, a whole run that passed rewrites ``DURATIONS`` (on the
    controller: under xdist it sees every worker's reports)."""
    if os.environ.get("MM_STORE_DURATIONS") == "1" and exitstatus == 0 and not hasattr(session.config, "workerinput"):
        DURATIONS.write_text(json.dumps({f: round(t, 1) for f, t in _took.most_common()}, indent=1) + "\n")


@pytest.fixture(scope="session")
def rclpy_context():
    import rclpy

    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture
def probe(rclpy_context, request):
    """A test-side rclpy node (wall clock), with no QoS-event handlers (``ros.node.QuietNode``:
    the harness subscribes to every setpoint, and its executor polled two handlers a topic)."""
    from mission_manager.ros.node import QuietNode

    node = QuietNode("probe_" + request.node.name.replace("[", "_").replace("]", "").replace("-", "_")[:40])
    yield node
    executor = getattr(node, "test_executor", None)  # dds.spin_once's
    if executor is not None:
        executor.shutdown()
    node.destroy_node()


@pytest.fixture
def graph(tmp_path):
    from dds import Graph

    g = Graph(tmp_path)
    yield g
    g.stop()


SMALL_CONFIG = Path(__file__).resolve().parent / "config" / "small.yaml"


@pytest.fixture
def start_mission(probe, graph, tmp_path):
    """Start the four nodes as separate processes (wall clock) and return the Mission harness
    once they are up: ``start_mission(**params)`` with parameters for every node."""
    from dds import NODES, Mission

    def start(config: Path = SMALL_CONFIG, fleet_size: int = 5, nodes=NODES, wait_ready: bool = True, **params):
        state_file = tmp_path / "mission_state.json"
        params.setdefault("mission.state_file", str(state_file))
        # A fresh graph has no live stream to adopt: the supervisor's wait for one (3 s by
        # default) only delays the plan (mission-demo starts its graph with none either). A
        # test that restarts the supervisor gives the restart its own wait (RESTART_WAIT).
        params.setdefault("mission.restore_wait", 0.0)
        params.setdefault("coverage.refly_file", str(tmp_path / "refly.json"))
        args = [f"{k}:={v}" for k, v in params.items()]
        mission = Mission(probe, graph, config, fleet_size, state_file)
        mission.args = args
        for name in nodes:
            graph.start(name, config, args)
        if wait_ready:
            mission.spin_until(
                lambda: (
                    mission.state is not None
                    and mission.state.phase >= 1
                    and len(mission.offsets) > 2
                    and mission.trajectory is not None
                ),
                60,
                "the plan and a streaming formation",
            )
        return mission

    return start
