"""Helpers for the DDS tests: start executables the way `ros2 run` does (the demo's own process
helpers), talk to them with rclpy, wait on facts instead of sleeping. Every process gets this
run's ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (set in conftest)."""

from __future__ import annotations

import json
import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.srv import SetParameters
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection
from mission_manager.demo.processes import ProcessGroup, executable
from mission_manager.demo.recorder import ContinuityRecorder
from mission_manager.ros.qos import LATCHED, POSES
from mission_manager.ros.stamps import from_time, to_time

EVERY_STATE = QoSProfile(
    depth=200, history=HistoryPolicy.KEEP_LAST, reliability=LATCHED.reliability, durability=LATCHED.durability
)

TEST_DIR = Path(__file__).resolve().parent
ROOT = TEST_DIR.parent
NODES = ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor")

__all__ = [
    "LEAD_WALL",
    "NODES",
    "ROOT",
    "TEST_DIR",
    "Graph",
    "Mission",
    "ProbeClock",
    "call",
    "demo_fixture",
    "executable",
    "run_demo",
    "set_param",
    "spin_once",
    "spin_until",
    "start_on_sim_time",
]


class Graph(ProcessGroup):
    """The processes of one test (stopped at its end by the fixture)."""


def spin_once(node: Node, timeout_sec: float = 0.02) -> None:
    """One spin of ``node`` on an executor of its own, made at the first spin and kept (the
    probe fixture shuts it down): ``rclpy.spin_once(node)`` adds and removes the node on the
    global executor at every call, rebuilding its wait set for each message it takes."""
    executor = getattr(node, "test_executor", None)
    if executor is None:
        executor = node.test_executor = SingleThreadedExecutor()
        executor.add_node(node)
    executor.spin_once(timeout_sec=timeout_sec)


def spin_until(node: Node, predicate: Callable[[], bool], timeout: float, what: str) -> None:
    """Spin ``node`` until ``predicate()`` holds; fail with ``what`` after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")
        spin_once(node)


def spin_for(node: Node, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        spin_once(node)


def call(node: Node, client, request, timeout: float = 10.0, resend: float | None = None):
    """Call a service and wait for the answer. A service just discovered gets half a second
    more: wait_for_service sees the server's request reader, but the server may not have matched
    this client's response reader yet, and a response sent before that is lost (DDS, volatile).
    ``resend`` [s]: for a request that may safely be made twice (``set_parameters`` of the same
    value), send it again when no answer came in that time; the first answer is taken."""
    if not client.service_is_ready():
        assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
        spin_for(node, 0.5)
    futures = [client.call_async(request)]
    now = time.monotonic()
    deadline = now + timeout
    send_again = now + resend if resend is not None else math.inf
    while not any(f.done() for f in futures):
        now = time.monotonic()
        if now > deadline:
            raise AssertionError(f"timed out after {timeout:.0f} s waiting for the answer of {client.srv_name}")
        if now >= send_again:
            futures.append(client.call_async(request))
            send_again = now + resend
        spin_once(node)
    return next(f for f in futures if f.done()).result()


def run_demo(config: Path, out: Path, timeout: float) -> subprocess.CompletedProcess:
    """``mission-demo CONFIG --out OUT`` as a user runs it; fails with its output if it fails."""
    done = subprocess.run(
        [str(executable("mission-demo")), str(config), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done


def demo_fixture(tmp_path_factory, name: str, timeout: float) -> tuple[Path, dict]:
    """A module fixture's run of ``test/config/<name>.yaml`` through mission-demo: its output
    directory and run.json."""
    out = tmp_path_factory.mktemp(name)
    run_demo(TEST_DIR / "config" / f"{name}.yaml", out, timeout)
    return out, json.loads((out / "run.json").read_text())


TICK = 0.0125  # [s] of wall time between the /clock ticks of ``start_on_sim_time``
#: [s] of wall time a change is announced ahead on the probe's clock (supervisor.clock_lead =
#: LEAD_WALL x speed): the probe's clock does not wait for the nodes, so the lead must cover the
#: state's way to the distance computer on a loaded machine, not only on an idle one (0.3 s, the
#: default's, was once overrun under load: a climb step of 4.4 m/s)
LEAD_WALL = 0.8


def start_on_sim_time(probe: Node, start_mission, speed: float, lockstep: bool = False, **params) -> Mission:
    """The graph of ``start_mission(**params)`` on simulated time that this test's probe drives
    (/clock every TICK of wall time, ``speed`` times real time, while the test spins the probe):
    minutes of mission time in seconds, with no simulator in the loop. supervisor.clock_lead is
    LEAD_WALL of wall time in simulated seconds: the nodes' clocks differ by the delivery of
    /clock, and every change must reach the stream before it takes effect.

    ``lockstep``: the clock waits for the setpoint stream (``stream_current``), so a stalled or
    starved distance computer (a loaded machine) slows the simulation instead of hearing of a
    change after it took effect. Not for a test that stops the stream: its clock would stop."""
    params.setdefault("supervisor.clock_lead", LEAD_WALL * speed)
    clock = ProbeClock(speed, lockstep=lockstep)
    mission: list[Mission] = []
    pub = probe.create_publisher(Clock, "/clock", 10)

    def tick() -> None:
        step = clock.speed * TICK
        if clock.lockstep and mission and not stream_current(mission[0], clock.t, step):
            return
        clock.t += step
        pub.publish(Clock(clock=to_time(clock.t)))

    probe.create_timer(TICK, tick)
    mission.append(start_mission(use_sim_time="true", **params))
    mission[0].clock = clock
    return mission[0]


@dataclass
class ProbeClock:
    """The simulated time ``start_on_sim_time``'s probe publishes: ``t`` [s], advancing ``speed``
    simulated seconds per wall second, waiting for the stream with ``lockstep``. A test may fly
    a stretch it checks nothing in faster and go back to ``speed`` before the next check (the
    clock lead stays ``speed``'s: change the speed only while nothing is announced ahead, with
    the clock running steadily); a test that stops the stream flies such a stretch lock-step
    (the stream then keeps up at any speed) and goes back to its own clock before the stop."""

    speed: float
    t: float = 100.0
    lockstep: bool = False


def stream_current(m: Mission, now: float, step: float) -> bool:
    """The setpoint stream has caught up with the clock at ``now``: its last offsets were
    computed from the newest mission/state this probe heard (``state_revision``) and stamped
    within two clock steps of ``now``. True while nothing streams yet (before the plan's state)."""
    if not m.offsets or m.state is None:
        return True
    last = m.offsets[-1]
    if last.state_revision != m.state.revision:
        return False
    return from_time(last.header.stamp) >= now - 2.0 * step - 1e-9


def set_param(m: Mission, node_name: str, param: Parameter):
    """``ros2 param set`` of one parameter on a running node; the SetParametersResult."""
    client = m.node.create_client(SetParameters, f"/{node_name}/set_parameters")
    result = call(
        m.node, client, SetParameters.Request(parameters=[param.to_parameter_msg()]), timeout=20.0, resend=3.0
    )
    m.node.destroy_client(client)
    return result.results[0]


class Mission:
    """The running graph as an operator's tools see it: the latest state, every offsets message
    and every setpoint (in deep queues, through a continuity recorder), the action and services."""

    def __init__(self, node: Node, graph: Graph, config: Path, fleet_size: int, state_file: Path) -> None:
        self.node, self.graph, self.config, self.state_file = node, graph, config, state_file
        self.clock: ProbeClock | None = None  # on simulated time: the probe's /clock (start_on_sim_time)
        self.state: MissionState | None = None
        self.states: list[MissionState] = []
        self.trajectory: PolynomialTrajectory | None = None
        self.offsets: list[FormationOffsets] = []
        self.recorder = ContinuityRecorder()
        self.setpoint_log: dict[int, list[tuple[float, np.ndarray]]] = {i: [] for i in range(1, fleet_size + 1)}
        # every state, however fast they come (the writer keeps one for late joiners; a reader
        # of depth 1 keeps only the last of those that arrived between two spins of this test)
        node.create_subscription(MissionState, "mission/state", self._on_state, EVERY_STATE)
        node.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        node.create_subscription(FormationOffsets, "formation/offsets", self.offsets.append, POSES)
        for i in range(1, fleet_size + 1):
            node.create_subscription(PoseStamped, f"uav_{i}/setpoint", lambda m, i=i: self._on_setpoint(i, m), POSES)
        self.action = ActionClient(node, ExecuteMission, "mission/execute")
        self.inspect = node.create_client(RequestInspection, "mission/request_inspection")
        self.cancel_client = node.create_client(Trigger, "mission/cancel_inspection")
        self.pause_client = node.create_client(Trigger, "mission/pause")
        self.resume_client = node.create_client(Trigger, "mission/resume")
        self.abort_client = node.create_client(Trigger, "mission/abort")

    def _on_state(self, msg: MissionState) -> None:
        self.state = msg
        self.states.append(msg)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        self.trajectory = msg
        self.recorder.set_speeds(list(msg.agent_max_speeds))

    def _on_setpoint(self, i: int, msg: PoseStamped) -> None:
        p = msg.pose.position
        stamp = from_time(msg.header.stamp)
        position = np.array([p.x, p.y, p.z])
        self.recorder.add(i, stamp, position)
        self.setpoint_log[i].append((stamp, position))

    # --- waiting ------------------------------------------------------------------------------

    def spin_until(self, predicate, timeout: float, what: str) -> None:
        spin_until(self.node, predicate, timeout, what)

    def spin_for(self, seconds: float) -> None:
        spin_for(self.node, seconds)

    def wait_phase(self, phase: int, timeout: float = 30.0) -> MissionState:
        self.spin_until(lambda: self.state is not None and self.state.phase == phase, timeout, f"phase {phase}")
        return self.state

    def fresh_offsets(self, n: int = 3) -> FormationOffsets:
        start = len(self.offsets)
        self.spin_until(lambda: len(self.offsets) >= start + n, 20, "fresh formation offsets")
        return self.offsets[-1]

    # --- commands -----------------------------------------------------------------------------

    def execute(self, timeout: float = 20.0, resend: float = 5.0, **goal):
        """Send an ExecuteMission goal; returns (goal handle, result future). A goal request
        with no response after ``resend`` seconds is sent again (twice CI saw one never reach a
        live supervisor whose ticks ran on: a lost DDS request, as ``call`` guards services
        against; a second goal while the first runs is refused BUSY, so the first answer wins)."""
        assert self.action.wait_for_server(timeout_sec=timeout), "no mission/execute action server"
        futures = [self.action.send_goal_async(ExecuteMission.Goal(**goal))]
        deadline = time.monotonic() + timeout
        while not any(f.done() for f in futures):
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out after {timeout:.0f} s waiting for the goal response")
            if time.monotonic() > deadline - timeout + resend * len(futures):
                futures.append(self.action.send_goal_async(ExecuteMission.Goal(**goal)))
            spin_once(self.node)
        handle = next(f for f in futures if f.done()).result()
        assert handle.accepted
        return handle, handle.get_result_async()

    def result(self, future, timeout: float = 30.0) -> ExecuteMission.Result:
        self.spin_until(future.done, timeout, "the ExecuteMission result")
        return future.result().result

    def trigger(self, client) -> Trigger.Response:
        return call(self.node, client, Trigger.Request())

    def ask(self, **fields) -> RequestInspection.Response:
        return call(self.node, self.inspect, RequestInspection.Request(**fields))

    def mission_times(self) -> np.ndarray:
        """tau of every offsets message received, in order (the setpoint stream's clock)."""
        return np.array([o.mission_time for o in self.offsets])
