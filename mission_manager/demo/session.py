"""The demo's rclpy side: start the mission with a real ExecuteMission goal, pause and resume it
once, request the scenario's inspection, and record what the report needs (leader speed,
altitudes, every setpoint for the continuity check, the monitor's summaries)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import rclpy
from nav_msgs.msg import Path as PathMsg
from rclpy.action import ActionClient
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..ros.qos import LATCHED, POSES
from ..ros.stamps import from_time
from .geometry import ahead_of
from .recorder import ContinuityRecorder

PHASES = {0: "idle", 1: "ready", 2: "executing", 3: "pausing", 4: "paused", 5: "complete", 6: "aborted"}
MODES = {0: "idle", 1: "surveillance", 2: "inspection", 3: "complete"}


@dataclass
class Record:
    """Everything the report is made of."""

    waypoints: PathMsg | None = None
    trajectory: PolynomialTrajectory | None = None
    state: MissionState | None = None
    offsets: FormationOffsets | None = None
    summary: dict = field(default_factory=dict)
    speed_log: list[tuple[float, float, float, int]] = field(default_factory=list)  # t, tau, |v|, phase
    altitude_log: list[tuple[float, int, list[float]]] = field(default_factory=list)  # tau, mode, altitudes
    inspection: dict = field(default_factory=dict)
    pause: dict = field(default_factory=dict)
    goal: dict = field(default_factory=dict)
    continuity: ContinuityRecorder = field(default_factory=ContinuityRecorder)
    start_wall: float = field(default_factory=time.monotonic)


class DemoSession:
    """Drive the mission from the outside, as an operator's tools would."""

    def __init__(self, node: Node, settings: dict[str, Any], fleet_size: int) -> None:
        self.node, self.s, self.n = node, settings, fleet_size
        self.rec = Record()
        r = self.rec
        node.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        # A deep queue: the continuity check must see every tick, also when this process is busy.
        # The offsets carry every agent's setpoint position of the tick (the DDS tests check the
        # uav_<i>/setpoint topics themselves), one message instead of N.
        node.create_subscription(FormationOffsets, "formation/offsets", self._on_offsets, POSES)
        node.create_subscription(
            String, "monitor/summary", lambda m: setattr(r, "summary", json.loads(m.data)), LATCHED
        )
        node.create_subscription(PathMsg, "mission/waypoints", lambda m: setattr(r, "waypoints", m), LATCHED)
        node.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self.action = ActionClient(node, ExecuteMission, "mission/execute")
        self.inspect = node.create_client(RequestInspection, "mission/request_inspection")
        self.pause_client = node.create_client(Trigger, "mission/pause")
        self.resume_client = node.create_client(Trigger, "mission/resume")
        self._goal_future = None
        self._result_future = None
        self._pending: list[tuple[str, Any]] = []
        self.result: ExecuteMission.Result | None = None

    # --- callbacks ----------------------------------------------------------------------------

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        self.rec.trajectory = msg
        self.rec.continuity.set_speeds(list(msg.agent_max_speeds))

    def _on_state(self, msg: MissionState) -> None:
        self.rec.state = msg

    def _on_offsets(self, msg: FormationOffsets) -> None:
        r = self.rec
        r.offsets = msg
        v = msg.leader_velocity
        t = from_time(msg.header.stamp)
        for i, p in enumerate(msg.positions, start=1):
            r.continuity.add(i, t, np.array([p.x, p.y, p.z]))
        if not r.speed_log or t - r.speed_log[-1][0] >= 1.0:
            r.speed_log.append((t, msg.mission_time, float(np.hypot(v.x, v.y)), int(msg.phase)))
        if msg.phase >= 2 and (not r.altitude_log or msg.mission_time - r.altitude_log[-1][0] >= 5.0):
            r.altitude_log.append((msg.mission_time, int(msg.mode), list(msg.altitudes)))

    # --- the script ---------------------------------------------------------------------------

    def step(self) -> None:
        """One pass of the operator's script; call between spins. Mission time comes from the
        newest formation/offsets (every tick), the phase and the join from mission/state."""
        state = self.rec.state
        if state is None:
            return
        self._collect()
        tau = self.rec.offsets.mission_time if self.rec.offsets is not None else state.mission_time
        now = (
            from_time(self.rec.offsets.header.stamp) if self.rec.offsets is not None else from_time(state.header.stamp)
        )
        if self._goal_future is None and state.phase == MissionState.PHASE_READY and self._fleet_ready():
            if self.action.server_is_ready():
                self._goal_future = self.action.send_goal_async(ExecuteMission.Goal(plan_id=state.plan_id))
                self.rec.goal["sent_wall_s"] = time.monotonic() - self.rec.start_wall
                print(f"demo: ExecuteMission goal sent for plan {state.plan_id[:12]}", flush=True)
        executing = state.phase == MissionState.PHASE_EXECUTING and not state.joining
        pause_at = float(self.s["demo.pause.time"])
        p = self.rec.pause
        if pause_at > 0 and executing and "requested_tau" not in p and tau >= pause_at:
            p["requested_tau"] = tau
            p["requested_t"] = now
            self._call(self.pause_client, Trigger.Request(), "pause")
        if "paused_t" not in p and state.phase == MissionState.PHASE_PAUSED and "requested_tau" in p:
            p["paused_t"] = now
            p["paused_tau"] = tau
        if "paused_t" in p and "resume_sent" not in p and now - p["paused_t"] >= float(self.s["demo.pause.duration"]):
            p["resume_sent"] = now
            self._call(self.resume_client, Trigger.Request(), "resume")
        insp_at = float(self.s["demo.inspection.time"])
        if insp_at > 0 and executing and not self.rec.inspection and tau >= insp_at and self.rec.offsets:
            self._request_inspection(state, tau)

    def _fleet_ready(self) -> bool:
        """The simulated fleet spawns at its first setpoints: wait for them before starting."""
        return self.rec.offsets is not None and len(self.rec.offsets.positions) >= self.n

    def _request_inspection(self, state: MissionState, tau: float) -> None:
        off = self.rec.offsets
        cx, cy = ahead_of(
            off.leader_position.x,
            off.leader_position.y,
            off.formation_yaw,
            state.lane,
            float(self.s["demo.inspection.ahead"]),
            float(self.s["demo.inspection.offset"]),
        )
        req = RequestInspection.Request(
            length=float(self.s["demo.inspection.length"]), count=int(self.s["demo.inspection.count"])
        )
        req.center.x, req.center.y = cx, cy
        self.rec.inspection = {
            "mission_time_s": tau,
            "lane": int(state.lane),
            "center": [cx, cy],
            "length": req.length,
            "count": req.count,
            "lane_axis_yaw": float(self.rec.trajectory.lane_axis_yaw) if self.rec.trajectory else 0.0,
        }
        self._call(self.inspect, req, "inspection")

    def _call(self, client, request, what: str) -> None:
        if not client.service_is_ready():
            client.wait_for_service(timeout_sec=5.0)
        self._pending.append((what, client.call_async(request)))

    def _collect(self) -> None:
        """Take the answers that have arrived."""
        for what, future in list(self._pending):
            if not future.done():
                continue
            self._pending.remove((what, future))
            answer = future.result()
            if what == "inspection":
                self.rec.inspection.update(
                    accepted=answer.accepted,
                    code=int(answer.code),
                    message=answer.message,
                    assigned_ids=list(answer.assigned_ids),
                    altitudes=list(answer.altitudes),
                    gsd=list(answer.gsd),
                    transition_start=answer.transition_start,
                    transition_end=answer.transition_end,
                    near_edge_time=answer.near_edge_time,
                    far_edge_time=answer.far_edge_time,
                )
            else:
                self.rec.pause[f"{what}_answer"] = answer.message
                self.rec.pause[f"{what}_ok"] = bool(answer.success)
            print(f"demo: {what} -> {getattr(answer, 'message', answer)}", flush=True)
        if self._goal_future is not None and self._goal_future.done() and self._result_future is None:
            handle = self._goal_future.result()
            if not handle.accepted:
                self.result = ExecuteMission.Result(
                    outcome=ExecuteMission.Result.OUTCOME_REJECTED, message="goal not accepted"
                )
                return
            self._result_future = handle.get_result_async()
        if self._result_future is not None and self._result_future.done() and self.result is None:
            self.result = self._result_future.result().result
            self.rec.goal.update(outcome=int(self.result.outcome), message=self.result.message)
            print(f"demo: ExecuteMission result {self.result.outcome}: {self.result.message}", flush=True)

    def finished(self) -> bool:
        return self.result is not None and bool(self.rec.summary.get("final"))

    def progress_line(self) -> str:
        s = self.rec.state
        covered = self.rec.summary.get("imaged_fraction", 0.0) * 100
        return (
            f"tau {s.mission_time:8.0f} s / {s.duration:.0f} s | {PHASES.get(s.phase, '?'):9s} "
            f"{MODES.get(s.mode, '?'):12s} | lane {s.lane:3d} | covered {covered:7.3f} % | "
            f"wall {time.monotonic() - self.rec.start_wall:5.0f} s"
        )


def spin_for(node: Node, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
