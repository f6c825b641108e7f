"""The demo's rclpy side: start the mission with a real ExecuteMission goal, pause and resume it
once, request the scenario's inspection, with `demo.refly` call mission/plan_refly after the
mission and fly the re-fly too, and record what the report needs (leader speed, altitudes,
every setpoint for the continuity check, the monitor's summaries, the fleet's health)."""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import CameraTrigger, CoverageSummary, FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.execution.snapshot import Phase
from ..core.formation.progress import ahead_of
from ..core.mission.holes import no_fly_union
from ..monitor.ground import Ground
from ..ros.conversions import msg_to_geometry
from ..ros.qos import LATCHED, POSES, TRIGGERS, uav_subscriptions
from ..ros.stamps import from_time
from ..sim.faults import fault_epoch
from .recorder import ContinuityRecorder, GroundRecorder, NoFlyRecorder
from .run import POSE_READERS

PHASES = {p.value: p.name.lower() for p in Phase}  # MissionState.PHASE_*
MODES = {0: "idle", 1: "surveillance", 2: "inspection", 3: "complete"}
#: [s] of wall time the demo waits after the monitor's final summary for it to hold every frame
FRAMES_WAIT = 30.0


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
    no_fly: NoFlyRecorder = field(default_factory=NoFlyRecorder)
    ground: GroundRecorder = field(default_factory=GroundRecorder)
    start_wall: float = field(default_factory=time.monotonic)
    events: list[tuple[float, float, str, list[bool]]] = field(default_factory=list)  # t, tau, reason, active
    mission_start_t: float | None = None  # the first mission's clock start: demo.faults count from it
    coverage_log: list[tuple[float, float, float, int]] = field(default_factory=list)  # t, imaged, gap m^2, gaps
    refly: dict = field(default_factory=dict)
    goals: list[dict] = field(default_factory=list)  # every goal's plan and result
    sorties: list[dict] = field(default_factory=list)  # every landing of a sortie (SPEC section 12)
    split: dict = field(default_factory=dict)  # the plan's sorties as its owner published them (mission/sorties)
    # photo mode: the triggers' planned positions and where the simulator's cameras took them
    triggered: dict = field(default_factory=dict)  # (uav, sequence) -> planned position
    captured: dict = field(default_factory=dict)  # (uav, sequence) -> position taken

    def camera(self) -> dict:
        """The triggers and the frames the cameras took: counts, and how far from its planned
        position each frame was taken (the vehicle's tracking error at the exposure)."""
        both = [k for k in self.captured if k in self.triggered]
        offsets = [float(np.linalg.norm(np.subtract(self.captured[k], self.triggered[k]))) for k in both]
        worst = both[int(np.argmax(offsets))] if offsets else None
        return {
            "triggers": len(self.triggered),
            "captured": len(self.captured),
            "worst": None
            if worst is None
            else {
                "uav": worst[0],
                "sequence": worst[1],
                "planned": self.triggered[worst],
                "taken": self.captured[worst],
            },
            "max_offset_m": max(offsets, default=0.0),
            "median_offset_m": float(np.median(offsets)) if offsets else 0.0,
        }


#: a reader of the first poses only (the demo starts once every UAV has reported): volatile, the newest
FIRST_POSES = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def _frame(into: dict, i: int, msg: CameraTrigger) -> None:
    p = msg.position
    into[i + 1, int(msg.sequence)] = (p.x, p.y, p.z)


class DemoSession:
    """Drive the mission from the outside, as an operator's tools would."""

    def __init__(self, node: Node, settings: dict[str, Any], fleet_size: int) -> None:
        self._final_wall: float | None = None  # when the monitor's first final summary came
        self.node, self.s, self.n = node, settings, fleet_size
        self.rec = Record()
        self._why_home = ""  # the reason the last return home began with
        self.out: Path | None = None  # the output folder (the first mission's gaps are kept there)
        r = self.rec
        node.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        # A deep queue: the continuity check must see every tick, also when this process is busy.
        # The offsets carry every agent's setpoint position of the tick (the DDS tests check the
        # uav_<i>/setpoint topics themselves), one message instead of N.
        node.create_subscription(FormationOffsets, "formation/offsets", self._on_offsets, POSES)
        node.create_subscription(
            String, "monitor/summary", lambda m: setattr(r, "summary", json.loads(m.data)), LATCHED
        )
        node.create_subscription(PathMsg, "mission/waypoints", self._on_waypoints, LATCHED)
        node.create_subscription(CoverageSummary, "coverage/summary", self._on_coverage, LATCHED)
        self.refly_client = node.create_client(Trigger, "mission/plan_refly")
        node.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        node.create_subscription(String, "mission/sorties", self._on_split, LATCHED)
        self._posed: set[int] = set()
        self._pose_subs = uav_subscriptions(
            node, PoseStamped, "pose", lambda i, _m: self._posed.add(i), FIRST_POSES, range(fleet_size)
        )
        for topic, into in (("camera_trigger", r.triggered), ("image_captured", r.captured)):
            uav_subscriptions(
                node, CameraTrigger, topic, lambda i, m, into=into: _frame(into, i, m), TRIGGERS, range(fleet_size)
            )
        self.action = ActionClient(node, ExecuteMission, "mission/execute")
        self.inspect = node.create_client(RequestInspection, "mission/request_inspection")
        self.pause_client = node.create_client(Trigger, "mission/pause")
        self.resume_client = node.create_client(Trigger, "mission/resume")
        self._goal_future = None
        self._result_future = None
        self._pending: list[tuple[str, Any]] = []
        self.result: ExecuteMission.Result | None = None
        self.results: list[ExecuteMission.Result] = []  # results of the goals before the last

    # --- callbacks ----------------------------------------------------------------------------

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        if self.rec.refly.get("requested"):
            self.rec.refly["trajectory"] = msg  # the report's tables stay the first mission's
        else:
            self.rec.trajectory = msg
        self.rec.continuity.set_speeds(list(msg.agent_max_speeds))
        geometry = msg_to_geometry(msg.geometry)
        self.rec.no_fly.set_holes(no_fly_union(geometry.holes), geometry.hole_margin)
        t = geometry.terrain
        ground = None if t.flat else Ground(t.x0, t.y0, t.step, t.heights)
        self.rec.ground.set_ground(ground, 0.5 * geometry.camera.length_per_altitude)

    def _on_split(self, msg: String) -> None:
        """The first mission's split (the report's sorties map and its planned energies)."""
        if self.rec.refly.get("requested"):
            return
        doc = json.loads(msg.data)
        self.rec.split = {
            "home_spots": doc.get("home_spots", []),
            "planned": [
                {"tau_end": s["tau_end"], "energy_j": [a["energy_j"] for a in s["agents"]]} for s in doc["sorties"]
            ],
        }

    def _on_waypoints(self, msg: PathMsg) -> None:
        if self.rec.refly.get("requested"):
            self.rec.refly["waypoints"] = [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
        else:
            self.rec.waypoints = msg

    def _on_coverage(self, msg: CoverageSummary) -> None:
        self.rec.coverage_log.append(
            (from_time(msg.header.stamp), msg.imaged_fraction, msg.gap_area, int(msg.gap_count))
        )

    def _on_state(self, msg: MissionState) -> None:
        r = self.rec
        if r.mission_start_t is None:
            r.mission_start_t = fault_epoch(msg.phase, from_time(msg.clock_start))
        if r.state is None or msg.reason != r.state.reason or list(msg.active) != list(r.state.active):
            r.events.append((from_time(msg.header.stamp), msg.mission_time, msg.reason, [bool(a) for a in msg.active]))
        self._sortie_step(msg)
        r.state = msg

    def _sortie_step(self, msg: MissionState) -> None:
        """A sortie's landing (its energy, the mission time reached) and the take-off after it."""
        r, before = self.rec, self.rec.state
        if msg.sortie_count == 0 or before is None or before.phase == msg.phase:
            return
        t = from_time(msg.header.stamp)
        landed = (MissionState.PHASE_LANDED, MissionState.PHASE_COMPLETE, MissionState.PHASE_ABORTED)
        if msg.phase in landed and before.phase == MissionState.PHASE_RETURNING:
            r.sorties.append(
                {
                    "sortie": int(msg.sortie),
                    "landed_t": t,
                    "tau": float(msg.mission_time),
                    "reason": self._why_home,
                    "energy_used_j": list(msg.energy_used),
                    "energy_remaining_j": list(msg.energy_remaining),
                    "measured": [bool(m) for m in msg.energy_measured],
                }
            )
        elif msg.phase == MissionState.PHASE_EXECUTING and before.phase == MissionState.PHASE_LANDED and r.sorties:
            r.sorties[-1]["took_off_again_t"] = t
        elif msg.phase == MissionState.PHASE_RETURNING:
            self._why_home = msg.reason  # why the sortie ended: its seam, a battery, the plan's end, an abort

    def _on_offsets(self, msg: FormationOffsets) -> None:
        r = self.rec
        r.offsets = msg
        v = msg.leader_velocity
        t = from_time(msg.header.stamp)
        for i, p in enumerate(msg.positions, start=1):
            r.continuity.add(i, t, np.array([p.x, p.y, p.z]))
        r.no_fly.add(np.array([[p.x, p.y] for p in msg.positions]))
        if msg.phase == MissionState.PHASE_EXECUTING and msg.mode == FormationOffsets.MODE_SURVEILLANCE:
            active = list(msg.active) or [True] * len(msg.positions)
            r.ground.add(
                np.array([[p.x, p.y, p.z] for p in msg.positions]),
                msg.formation_yaw,
                np.asarray(msg.coverage_lengths),
                np.asarray(active, dtype=bool),
            )
        if not r.speed_log or t - r.speed_log[-1][0] >= 1.0:
            r.speed_log.append((t, msg.mission_time, float(np.hypot(v.x, v.y)), int(msg.phase)))
        if r.refly.get("requested"):
            return  # the timelines below are the first mission's (tau starts again in a re-fly)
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
        flown = [g["plan_id"] for g in self.rec.goals]
        ready = state.phase == MissionState.PHASE_READY and state.plan_id not in flown
        if self._goal_future is None and ready and self._fleet_ready() and self._may_start(state):
            if self.action.server_is_ready():
                self._goal_future = self.action.send_goal_async(ExecuteMission.Goal(plan_id=state.plan_id))
                self.rec.goals.append({"plan_id": state.plan_id, "sent_t": now})
                if len(self.rec.goals) == 1:
                    self.rec.goal["sent_wall_s"] = time.monotonic() - self.rec.start_wall
                print(f"demo: ExecuteMission goal sent for plan {state.plan_id[:12]}", flush=True)
        self._refly_step(state, now)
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

    def _may_start(self, state: MissionState) -> bool:
        """The first plan any time; a re-fly once mission/plan_refly has answered; either only
        once its trajectory is here (the continuity check needs its speeds v_i)."""
        r = self.rec
        traj = r.refly.get("trajectory") if r.goals else r.trajectory
        if traj is None or traj.plan_id != state.plan_id:
            return False
        return not r.goals or bool(r.refly.get("accepted"))

    def _refly_step(self, state: MissionState, now: float) -> None:
        """After the first mission: once the monitor has written its gaps, ask for the re-fly."""
        r = self.rec
        if not self.s["demo.refly"] or r.refly.get("requested") or len(r.goals) != 1 or self.result is None:
            return
        if self.result.outcome != ExecuteMission.Result.OUTCOME_COMPLETED:
            return
        if not (r.summary.get("final") and r.summary.get("plan_id") == r.goals[0]["plan_id"]):
            return
        r.refly.update(requested=True, requested_t=now, before=dict(r.summary))
        gaps = self.out / "monitor.gaps.json" if self.out is not None else None
        if gaps is not None and gaps.exists():
            shutil.copyfile(gaps, self.out / "first_mission.gaps.json")
        r.refly["before_ledger"] = dict(r.summary.get("ledger", {}))
        self.results.append(self.result)
        self.result = None
        self._goal_future = self._result_future = None
        self._call(self.refly_client, Trigger.Request(), "refly")

    def _fleet_ready(self) -> bool:
        """The simulated fleet spawns at its first setpoints; an operator starts once every
        vehicle reports its pose, and so does the demo: every UAV's pose heard here, each pose
        topic read by the monitor and the supervisor too (a frame triggered before a reader
        had a pose of its UAV would be a frame without a pose)."""
        if self.rec.offsets is None or len(self.rec.offsets.positions) < self.n:
            return False
        if self._pose_subs:
            readers = all(
                self.node.count_subscribers(f"uav_{i}/pose") >= POSE_READERS + 1 for i in range(1, self.n + 1)
            )
            if not (readers and len(self._posed) == self.n):
                return False
            for sub in self._pose_subs:  # heard: not needed while the mission flies
                self.node.destroy_subscription(sub)
            self._pose_subs = []
        return True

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
            "lane_axis_yaw": float(off.formation_yaw),  # the square's axis: its lane's (a square: +-pi alike)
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
            if what == "refly":
                self.rec.refly.update(accepted=bool(answer.success), message=answer.message)
            elif what == "inspection":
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
                    time_rate=answer.time_rate,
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
            if len(self.rec.goals) == 1:
                self.rec.goal.update(outcome=int(self.result.outcome), message=self.result.message)
            self.rec.goals[-1].update(outcome=int(self.result.outcome), message=self.result.message)
            print(f"demo: ExecuteMission result {self.result.outcome}: {self.result.message}", flush=True)

    def finished(self) -> bool:
        """The last goal has its result and the monitor has written its summary of that plan
        (with demo.refly: of the re-fly, or the re-fly was refused)."""
        r = self.rec
        if self.s["demo.refly"] and r.refly.get("accepted") is False:
            return True
        if self.s["demo.refly"] and len(r.goals) < 2:
            return False
        last = r.goals[-1]["plan_id"] if r.goals else ""
        done = self.result is not None and bool(r.summary.get("final")) and r.summary.get("plan_id", last) == last
        if not done:
            return False
        # Photo mode: the monitor rewrites its summary when a trigger of the mission comes after
        # it (a busy machine delays the last ones): wait until it holds every trigger sent, or
        # FRAMES_WAIT of wall time after its first final summary (the verdict then says what is missing).
        frames = r.summary.get("frames")
        if frames is None:
            return True
        if self._final_wall is None:
            self._final_wall = time.monotonic()
        held = int(frames.get("frames", 0)) + int(frames.get("triggers_without_pose", 0))
        return held >= len(r.triggered) or time.monotonic() - self._final_wall > FRAMES_WAIT

    def progress_line(self) -> str:
        s = self.rec.state
        covered = self.rec.summary.get("imaged_fraction", 0.0) * 100
        return (
            f"tau {s.mission_time:8.0f} s / {s.duration:.0f} s | {PHASES.get(s.phase, '?'):9s} "
            f"{MODES.get(s.mode, '?'):12s} | lane {s.lane:3d} | covered {covered:7.3f} % | "
            f"wall {time.monotonic() - self.rec.start_wall:5.0f} s"
        )
