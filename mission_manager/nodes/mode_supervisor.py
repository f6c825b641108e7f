"""mode_supervisor: owner of the execution phase, the mission clock tau and the mode.

- Action mission/execute (formation_msgs/action/ExecuteMission): start the plan (join the
  start slots, then run tau), feedback at supervisor.rate, cancel = abort (decelerate, hold).
- Services mission/pause, mission/resume, mission/abort (std_srvs/Trigger; abort ends any
  executing or paused mission, with a goal attached or none), mission/request_inspection
  (formation_msgs/srv/RequestInspection, a code per rejection rule), mission/cancel_inspection.
- mission/state (transient local, at supervisor.rate and on every change): everything a
  consumer needs to compute the formation at any time (see MissionState.msg).
- The setpoint stream (formation/offsets) silent for supervisor.stream_timeout (steady clock;
  on use_sim_time also past its period on the simulated clock, which a lock-step simulator
  stops while it waits) pauses the mission; it resumes by itself when the stream is back (supervisor.resume_after_fault).
- uav_<i>/pose (i = 1..N, when any arrives): per-UAV health (OK, LAGGING, LOST from the pose age
  and the distance to where the formation law has the UAV; fleet.* parameters) in mission/state;
  a LOST UAV leaves the line and the others re-spread over L (SPEC section 9). No pose at all:
  open loop, as the paper, and mission/state says so (closed_loop false).
- Sorties (SPEC section 12): the split from mission/sorties, uav_<i>/battery, the energy in
  mission/state; RETURNING and LANDED between sorties, mission/resume or mission.auto_swap.
- The execution state is written atomically to mission.state_file on every change and at 10 Hz.
  After a restart the recorded mission goes on if the setpoint stream is still live (only this
  node restarted), else it comes back PAUSED at the recorded tau; mission/resume continues.

Everything that decides lives in ``core.supervisor``; this node converts and schedules.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.serialization import deserialize_message
from rclpy.task import Future
from std_srvs.srv import Trigger

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import FormationOffsets, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection

from ..core.execution.health import HealthMonitor
from ..core.execution.reference import FlightPlan
from ..core.execution.restore import (
    record_problem,
    stream_cadence,
    stream_heard_at,
    stream_silence,
    watch_stream,
    watchdog_due,
)
from ..core.execution.snapshot import LOCKED, Phase, Snapshot
from ..core.execution.supervisor import MissionSupervisor, SupervisorSettings
from ..core.planning.config import SUPERVISOR, supervisor_settings
from ..errors import CommandRefused, InspectionRejected, MissionError, Refusal, Rejection
from ..ros import params
from ..ros.conversions import acceptance_to_response, msg_to_plan, msg_to_request
from ..ros.files import LatestWriter, mission_file
from ..ros.lockstep import PoseAcknowledger
from ..ros.mission_state import snapshot_to_msg
from ..ros.node import QuietNode
from ..ros.path_cdr import header_stamp
from ..ros.qos import LATCHED, STREAM
from ._main import run
from .supervisor_fleet import SupervisorFleet
from .supervisor_restart import FILE_PERIOD, SupervisorRestart
from .supervisor_sorties import SupervisorSorties

NAME = SUPERVISOR
STREAM_READ_PERIOD = 0.2  # [s] between reads of the stream's plan id (its arrivals count every time)
RECENT_OFFSETS = 64  # offsets messages kept (serialised) to match poses with
STATE_PERIOD = 0.5  # [s] of steady time between republished mission/state (and feedback) when nothing changes
WATCH_PERIOD = 0.05  # [s] of steady time between runs of the setpoint-stream watchdog
REFLY_WAIT = 10.0  # [s] for coverage_planner's answer to a re-fly
REFLY_RESEND = 1.0  # [s] between repeats of the re-fly request while no answer has come


class ModeSupervisor(SupervisorRestart, SupervisorFleet, SupervisorSorties, QuietNode):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        v = params.declare(self, NAME)
        self._health: HealthMonitor | None = None
        self._tick_timer = None
        self._values: dict[str, Any] = {}
        self._sup = MissionSupervisor(SupervisorSettings(), self._now())
        self._apply(v)
        self._pose_subs: list = []
        self._ack = PoseAcknowledger(self, 0, bool(v["sim.ack"]))
        self._recent_offsets: deque[tuple[float, bytes]] = deque(maxlen=RECENT_OFFSETS)
        self._fleet_tick = -1e9  # node time of the last health check
        self._restore_wait = float(v["mission.restore_wait"])
        self._goal: ServerGoalHandle | None = None
        self._goal_done: Future | None = None
        self._stream_wall = -1e9  # steady time of the last offsets of the current plan
        self._stream_clock = -1e9  # node time of the same (the stream's clock on use_sim_time)
        self._stream_back_since: float | None = None
        self._stream_live_plan = ""  # plan id of the live stream (for a restore decision)
        self._stream_read_wall = -1e9
        self._file_wall = -1e9
        self._published_revision = -1
        self._published_wall = -1e9
        self._feedback_wall = -1e9
        self._written_signature: tuple | None = None
        self._record: Snapshot | None = None
        self._no_record: str | None = None  # why no record was usable: the live stream decides (adopt)
        self._pending_plan: FlightPlan | None = None
        self._unloaded: FlightPlan | None = None
        self._restoring_since: float | None = None
        self._file = mission_file(str(v["mission.state_file"]), "mission_state.json")
        self._writer: LatestWriter | None = None
        self._load_record()
        self._listen_to_sorties()
        self._state_pub = self.create_publisher(MissionState, "mission/state", LATCHED)
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        # The stream watchdog needs the arrival of every offsets message but the content of only a
        # few: take them serialised, read the plan id a few times a second.
        self.create_subscription(FormationOffsets, "formation/offsets", self._on_offsets, STREAM, raw=True)
        self.create_service(RequestInspection, "mission/request_inspection", self._on_request)
        self.create_service(Trigger, "mission/cancel_inspection", self._on_cancel_inspection)
        self.create_service(Trigger, "mission/pause", self._on_pause)
        self.create_service(Trigger, "mission/resume", self._on_resume)
        self.create_service(Trigger, "mission/abort", self._on_abort)
        # mission/plan_refly is decided here, where the phase is owned; the planner plans it. Its
        # handler awaits the planner's answer: in a callback group of its own, so the suspended
        # call holds nothing else (the default group is mutually exclusive).
        self.create_service(
            Trigger, "mission/plan_refly", self._on_plan_refly, callback_group=MutuallyExclusiveCallbackGroup()
        )
        self._refly_client = self.create_client(Trigger, "coverage_planner/plan_refly")
        self._action = ActionServer(
            self,
            ExecuteMission,
            "mission/execute",
            execute_callback=self._execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT,
        )
        self._start_ticks()
        params.on_change(self, NAME, locked=self._mission_runs, apply=self._apply)
        # The stream watchdog runs on the steady clock (on sim time see ``stream_silence``).
        self._watch_wall = time.monotonic()
        self.create_timer(WATCH_PERIOD, self._watch_stream, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if not self._restoring:
            self._publish()

    # --- parameters ----------------------------------------------------------------------------

    def _apply(self, changed: dict[str, Any]) -> None:
        """Take parameter values (all at start-up, the changed ones later, see ``params.on_change``):
        the settings of every decision from now on, the health thresholds, the stream watchdog's
        timeout, autostart for the next plan, a new supervisor.rate by a new timer."""
        self._values.update(changed)
        v = self._values
        self._settings, self._health_settings = supervisor_settings(v)
        if self._health is not None:
            self._health.settings = self._health_settings
        self._sup.settings = self._settings
        self._autostart = bool(v["mission.autostart"])
        self._stream_timeout = float(v["supervisor.stream_timeout"])
        self._resume_after_fault = bool(v["supervisor.resume_after_fault"])
        period = 1.0 / float(v["supervisor.rate"])
        if self._tick_timer is not None and period != self._tick_period:
            self._tick_period = period
            self._start_ticks()
        self._tick_period = period

    def _start_ticks(self) -> None:
        if self._tick_timer is not None:
            self.destroy_timer(self._tick_timer)
        self._tick_timer = self.create_timer(self._tick_period, self._tick)

    def _mission_runs(self) -> str | None:
        """Why the between-missions parameters may not change now (None when no mission runs)."""
        phase = self._sup.phase
        if phase in LOCKED:
            return f"a mission is {phase.name.lower()}: change it once the mission completes or is aborted"
        return None

    # --- clocks, files ---------------------------------------------------------------------

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # --- inputs -------------------------------------------------------------------------------

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        try:
            plan = msg_to_plan(msg)
        except MissionError as exc:
            self.get_logger().error(f"ignored leader trajectory: {exc}")
            return
        self._listen_to_fleet(plan.geometry.fleet_size)
        if self._record is not None:
            problem = record_problem(self._record, plan) if self._record.plan_id == plan.plan_id else None
            if problem is not None:
                self.get_logger().error(f"the recorded state in {self._file} is unusable: {problem}")
                self._record, self._no_record = None, f"the recorded state is unusable: {problem}"
            elif self._record.plan_id != plan.plan_id:
                self.get_logger().warning(
                    f"the recorded state is for plan {self._record.plan_id[:12]}, the current plan is "
                    f"{plan.plan_id[:12]}: record discarded"
                )
                self._record, self._no_record = None, f"the recorded state is for plan {self._record.plan_id[:12]}"
        if self._restoring:  # the record, or without one the live stream, decides: _try_restore
            self._pending_plan = plan
            self._restoring_since = time.monotonic()
            return
        self._load(plan)

    def _load(self, plan: FlightPlan) -> None:
        self._listen_to_fleet(plan.geometry.fleet_size)
        now = self._now()
        if now <= 0.0:
            self._unloaded = plan  # loaded by the tick once the clock runs (use_sim_time)
            return
        try:
            line = self._sup.load(plan, now)
        except CommandRefused as exc:
            self.get_logger().error(str(exc))
            return
        self.get_logger().info(line)  # mission.autostart once its split is in too: _sorties_tick
        self._attach_split(now)
        self._publish()

    def _on_offsets(self, raw: bytes) -> None:
        stamp = header_stamp(raw)
        self._recent_offsets.append((stamp, raw))
        wall = time.monotonic()
        if wall - self._stream_read_wall >= STREAM_READ_PERIOD or not self._stream_live_plan:
            self._stream_read_wall = wall
            self._stream_live_plan = deserialize_message(raw, FormationOffsets).plan_id
        plan = self._sup.plan
        restoring = self._record is not None or self._no_record is not None
        if (plan is not None and self._stream_live_plan == plan.plan_id) or restoring:
            self._stream_heard(wall, stamp)
        if self._no_record is not None and self._pending_plan is not None:
            self._try_adopt()  # right on a fresh message: the hold is where the stream is now

    def _stream_heard(self, wall: float, stamp: float = -float("inf")) -> None:
        self._stream_wall = wall
        self._stream_clock = stream_heard_at(self._now(), stamp)

    # --- commands -----------------------------------------------------------------------------

    async def _execute(self, handle: ServerGoalHandle) -> ExecuteMission.Result:
        goal = handle.request
        now = self._now()
        if now <= 0.0:
            return self._refuse(
                handle,
                CommandRefused("the node clock has not started yet (use_sim_time: no /clock received)", Refusal.BUSY),
            )
        if self._goal is not None:
            return self._refuse(
                handle, CommandRefused("another ExecuteMission goal is running: cancel it first", Refusal.BUSY)
            )
        try:
            line = self._sup.execute(now, goal.plan_id, goal.start_time, goal_attached=False)
        except CommandRefused as exc:
            return self._refuse(handle, exc)
        self.get_logger().info(f"ExecuteMission goal accepted at t = {now:.2f} s: {line}")
        self._goal = handle
        self._goal_done = Future()
        self._stream_heard(time.monotonic())  # grace: the stream follows the new state
        self._publish()
        result: ExecuteMission.Result = await self._goal_done
        return result

    def _refuse(self, handle: ServerGoalHandle, exc: CommandRefused) -> ExecuteMission.Result:
        self.get_logger().warning(f"ExecuteMission goal refused: {exc}")
        handle.abort()
        return ExecuteMission.Result(
            outcome=ExecuteMission.Result.OUTCOME_REJECTED,
            code=int(exc.reason_code),
            message=str(exc),
            mission_time=self._sup.tau(self._now()),
        )

    def _finish_goal(self, outcome: int, message: str) -> None:
        handle, done = self._goal, self._goal_done
        self._goal = self._goal_done = None
        if handle is None:
            return
        if outcome == ExecuteMission.Result.OUTCOME_COMPLETED:
            handle.succeed()
        elif handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.abort()
        done.set_result(
            ExecuteMission.Result(outcome=outcome, message=message, mission_time=self._sup.tau(self._now()))
        )

    def _trigger(self, response: Trigger.Response, command) -> Trigger.Response:
        try:
            if self._now() <= 0.0:
                raise CommandRefused("the node clock has not started yet (use_sim_time: no /clock received)")
            response.message = command(self._now())
            response.success = True
        except CommandRefused as exc:
            response.success, response.message = False, str(exc)
        self.get_logger().info(f"{'done' if response.success else 'refused'}: {response.message}")
        self._publish()
        return response

    def _on_pause(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._trigger(response, self._sup.pause)

    def _on_resume(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._trigger(response, self._sup.resume)

    def _on_abort(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._trigger(response, lambda now: self._sup.abort(now, "aborted by mission/abort"))

    async def _on_plan_refly(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Refused while a mission runs; else the planner is asked (without blocking this node)
        and, until its plan arrives, no goal starts the plan in hand."""
        try:
            self._sup.begin_refly(self._now())
        except CommandRefused as exc:
            response.success, response.message = False, f"re-fly refused: {exc}"
            self.get_logger().warning(response.message)
            return response
        answer = await self._ask_planner()
        if answer is None:
            response.success = False
            response.message = f"re-fly refused: coverage_planner did not answer within {REFLY_WAIT:g} s"
        else:
            response.success, response.message = answer.success, answer.message
        if not response.success:
            self._sup.end_refly(self._now(), response.message)
        self.get_logger().info(f"mission/plan_refly: {response.message}")
        self._publish()
        return response

    async def _ask_planner(self) -> Trigger.Response | None:
        """coverage_planner/plan_refly's answer, or None after REFLY_WAIT (steady); sent again every
        REFLY_RESEND (a request before discovery is lost silently; a repeat plans the same plan)."""
        done = Future()
        calls = []
        steady = Clock(clock_type=ClockType.STEADY_TIME)

        def send() -> None:
            if done.done() or not self._refly_client.service_is_ready():
                return
            call = self._refly_client.call_async(Trigger.Request())
            call.add_done_callback(lambda f: done.done() or done.set_result(f.result()))
            calls.append(call)

        deadline = self.create_timer(REFLY_WAIT, lambda: done.done() or done.set_result(None), clock=steady)
        resend = self.create_timer(REFLY_RESEND, send, clock=steady)
        send()
        try:
            return await done
        finally:
            for timer in (deadline, resend):
                timer.cancel()
                self.destroy_timer(timer)
            for call in calls:
                if not call.done():
                    self._refly_client.remove_pending_request(call)

    def _on_cancel_inspection(self, _req: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        return self._trigger(response, self._sup.cancel)

    def _on_request(self, request: RequestInspection.Request, response: RequestInspection.Response):
        try:
            if self._now() <= 0.0:
                raise InspectionRejected("the node clock has not started yet (use_sim_time)", Rejection.NO_MISSION)
            accepted = self._sup.request(msg_to_request(request), self._now())
        except InspectionRejected as exc:
            response.accepted = False
            response.code = int(exc.rule)
            response.message = str(exc)
            self.get_logger().warning(f"inspection request rejected [{exc.rule.name}]: {exc}")
            self._publish()
            return response
        acceptance_to_response(accepted, response)
        self.get_logger().info(response.message)
        self._publish()
        return response

    # --- time ---------------------------------------------------------------------------------

    def _watch_stream(self) -> None:
        """Pause when the setpoint stream is silent; resume when it is back after such a pause
        (the rule: ``core.execution.restore.watch_stream``)."""
        if self._restoring:
            return
        sup = self._sup
        wall = time.monotonic()
        on_sim_time = self.get_clock().ros_time_is_active
        clock_silent = self._now() - self._stream_clock if on_sim_time else None
        silent = stream_silence(
            wall - self._stream_wall, clock_silent, stream_cadence([s for s, _ in self._recent_offsets])
        )
        late = not watchdog_due(wall - self._watch_wall, WATCH_PERIOD, self._stream_timeout)
        self._watch_wall = wall
        action, self._stream_back_since = watch_stream(
            sup.phase,
            sup.fault,
            silent,
            self._stream_back_since,
            wall,
            self._stream_timeout,
            self._resume_after_fault,
            late,
        )
        try:
            if action == "pause":
                self.get_logger().error(
                    sup.pause(self._now(), f"setpoint stream silent for {silent:.2f} s", fault=True)
                )
            elif action == "resume":
                self.get_logger().warning(f"setpoint stream back: {sup.resume(self._now())}")
        except CommandRefused as exc:  # the phase table refused it: a defect, the state is kept
            self.get_logger().error(f"stream watchdog: {exc}")
        if action is not None:
            self._publish()

    def _tick(self) -> None:
        if self._unloaded is not None and self._now() > 0.0:
            plan, self._unloaded = self._unloaded, None
            self._load(plan)
        if self._restoring:
            self._try_restore()
            return
        now = self._now()
        try:
            self._watch_fleet(now)
            self._sorties_tick(now)
            for line in self._sup.update(now):
                self.get_logger().info(line)
        except MissionError as exc:  # a defect refused by the phase table: the state is kept, the stream goes on
            self.get_logger().error(str(exc))
        if self._goal is not None:
            handle = self._goal
            if handle.is_cancel_requested:
                self._cancel_requested(now)
            # mission/state says it before the goal's result does (a client that reads the state
            # on the result sees the phase the result names)
            self._publish(periodic=True)
            phase = self._sup.phase
            if phase is Phase.COMPLETE:
                self._finish_goal(ExecuteMission.Result.OUTCOME_COMPLETED, self._sup.reason)
            elif phase is Phase.ABORTED:
                self._finish_goal(ExecuteMission.Result.OUTCOME_ABORTED, self._sup.reason)
            elif phase in (Phase.READY, Phase.IDLE):
                self._finish_goal(ExecuteMission.Result.OUTCOME_FAILED, f"the plan was replaced: {self._sup.reason}")
            elif time.monotonic() - self._feedback_wall >= STATE_PERIOD:
                self._feedback_wall = time.monotonic()
                snap = self._sup.snapshot(now)
                handle.publish_feedback(
                    ExecuteMission.Feedback(
                        phase=int(snap.phase),
                        mode=int(snap.mode),
                        mission_time=snap.mission_time(now),
                        duration=snap.duration,
                        progress=snap.mission_time(now) / snap.duration if snap.duration else 0.0,
                        lane=int(snap.lane),
                    )
                )
        self._publish(periodic=True)
        if not self._restoring and time.monotonic() - self._file_wall >= FILE_PERIOD:
            self._write_file(self._sup.snapshot(now))

    def _publish(self, force_file: bool = False, periodic: bool = False) -> None:
        """mission/state on every change, and at least every STATE_PERIOD of steady time (the
        message extrapolates exactly, so consumers need no faster republishing)."""
        if self._restoring:
            return  # nothing is said until the recorded state is restored or the live stream adopted
        wall = time.monotonic()
        fresh = self._sup.revision == self._published_revision and not self._sup.health_changed
        if periodic and fresh and wall - self._published_wall < STATE_PERIOD:
            return
        self._sup.health_changed = False
        snap = self._sup.snapshot(self._now())
        self._state_pub.publish(snapshot_to_msg(snap))
        self._published_revision, self._published_wall = snap.revision, wall
        self._write_file(snap, force_file)

    def destroy_node(self) -> None:
        if self._writer is not None:
            self._writer.flush(1.0)  # the last record on disk before the process ends
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run(ModeSupervisor, args)
