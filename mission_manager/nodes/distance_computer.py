"""distance_computer: leader trajectory + mission state -> formation offsets and setpoints.

On a timer on the node's clock (`formation.rate`, works with use_sim_time) it evaluates the
formation law (``core.reference``) for the plan and the last mission/state: the mission clock
tau(t) is extrapolated exactly from the state (never from a trajectory stamp plus wall time),
the layout follows the state's transition, joins and holds come from the state too. So the
setpoints are a pure function of the two latched messages and the clock: this node keeps no
state a restart could lose. It publishes formation/offsets and uav_<i>/setpoint (i = 1..N, written
as CDR bytes from one array) every tick, also while the mission holds (an autopilot in offboard
mode needs the stream), formation/footprints at most FOOTPRINT_RATE, and warns when its timer
falls behind. In photo mode (SPEC section 13) it lays the plan's frames once, in a worker
thread (``core.planning.frames``), and publishes uav_<i>/camera_trigger (CameraTrigger) in the
tick in which the mission clock passes each frame (``core.execution.triggers``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from visualization_msgs.msg import MarkerArray

from formation_msgs.msg import CameraTrigger, FormationOffsets, MissionState, PolynomialTrajectory

from ..core.execution.reference import (
    FlightPlan,
    Formation,
    formation_at,
    formation_offsets,
    line_scale,
    slew_held,
    with_fleet,
)
from ..core.execution.snapshot import Phase, Snapshot, TransitionMode
from ..core.execution.triggers import FlownFrames
from ..core.formation import law as formation
from ..core.formation.terrain import on_terrain
from ..core.planning.config import DISTANCE
from ..core.planning.frames import Exposures, frame_schedule
from ..errors import MissionError
from ..ros import params
from ..ros.background import Background
from ..ros.conversions import msg_to_plan
from ..ros.markers import footprints
from ..ros.mission_state import msg_to_snapshot
from ..ros.node import QuietNode
from ..ros.qos import LATCHED, STREAM, TRIGGERS, family_publisher
from ..ros.stamps import header
from ..ros.stream import formation_cdr, setpoints
from ._main import run

NAME = DISTANCE
KEEP_PLANS = 4  # plans kept by id: the executing one survives a newer one arriving
# [Hz] formation/footprints at most this often (every k-th tick): RViz draws no faster, and 50
# markers cost 2 ms to build and serialise, a fifth of a tick at 100 Hz
FOOTPRINT_RATE = 10.0


class DistanceComputer(QuietNode):
    NAME = NAME

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        values = params.declare(self, NAME)
        self._plans: dict[str, FlightPlan] = {}
        self._snapshot: Snapshot | None = None
        self._paper: tuple[str, formation.FormationState, float] | None = None  # plan, state, tau
        self._sent: tuple[str, float, np.ndarray] | None = None  # plan, stamp, positions last streamed
        self._offsets_pub = self.create_publisher(FormationOffsets, "formation/offsets", STREAM)
        self._footprint_pub = self.create_publisher(MarkerArray, "formation/footprints", STREAM)
        self._setpoint_pubs: list = []
        self._trigger_pubs: list = []
        self._frames: dict[str, tuple[FlownFrames, tuple[Exposures, ...]]] = {}  # by plan id
        self._laying: dict[str, object] = {}  # plan id -> the worker's future
        self._layer = Background(self, "frames", self._take_frames)
        self.create_subscription(PolynomialTrajectory, "mission/leader_trajectory", self._on_trajectory, LATCHED)
        self.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        self._timer = None
        self._ticks = 0
        self._last_tick = None
        self._late_warned = 0.0
        self._values: dict[str, Any] = {}
        self._apply(values)
        params.on_change(self, NAME, apply=self._apply)

    def _apply(self, changed: dict[str, Any]) -> None:
        """Take parameter values (all at start-up, the changed ones later): the gains and the
        footprints from the next tick, a new rate by a new timer (the stream goes on: the next
        tick is a new period after the last)."""
        self._values.update(changed)
        v = self._values
        self._gains = formation.Gains(
            v["formation.k_p"], v["formation.k_alpha"], v["formation.k_beta"], v["formation.leader_feedforward"]
        )
        self._footprints = bool(v["formation.footprints"])
        period = 1.0 / float(v["formation.rate"])
        self._footprint_every = max(1, math.ceil(float(v["formation.rate"]) / FOOTPRINT_RATE - 1e-9))
        if self._timer is None or period != self._period:
            if self._timer is not None:
                self.destroy_timer(self._timer)
            self._period = period
            self._timer = self.create_timer(self._period, self._on_timer)

    def _on_trajectory(self, msg: PolynomialTrajectory) -> None:
        try:
            plan = msg_to_plan(msg)
        except MissionError as exc:
            self.get_logger().error(f"ignored leader trajectory: {exc}")
            return
        if plan.plan_id not in self._plans:
            self.get_logger().info(
                f"plan {plan.plan_id[:12]} received: {plan.duration:.1f} s, {plan.geometry.fleet_size} UAVs"
            )
        self._plans[plan.plan_id] = plan
        while len(self._plans) > KEEP_PLANS:
            self._plans.pop(next(iter(self._plans)))
        while len(self._frames) > KEEP_PLANS:
            self._frames.pop(next(iter(self._frames)))
        for i in range(len(self._setpoint_pubs) + 1, plan.geometry.fleet_size + 1):
            self._setpoint_pubs.append(
                self.create_publisher(PoseStamped, f"uav_{i}/setpoint", STREAM, event_callbacks=family_publisher(i - 1))
            )
        if plan.geometry.photo is not None and plan.plan_id not in self._frames:
            # follows the clock before they are laid
            self._frames[plan.plan_id] = (FlownFrames(plan.geometry.photo.trigger_interval), ())
            self._laying[plan.plan_id] = self._layer.submit(frame_schedule, plan.geometry, plan)
            for i in range(len(self._trigger_pubs) + 1, plan.geometry.fleet_size + 1):
                self._trigger_pubs.append(
                    self.create_publisher(
                        CameraTrigger, f"uav_{i}/camera_trigger", TRIGGERS, event_callbacks=family_publisher(i - 1)
                    )
                )

    def _take_frames(self) -> None:
        """A plan's frames laid (in the worker): from the next tick, triggers fall due."""
        for plan_id, future in list(self._laying.items()):
            if not future.done():
                continue
            del self._laying[plan_id]
            try:
                frames = future.result()
            except (MissionError, ValueError) as exc:
                self.get_logger().error(f"no camera triggers for plan {plan_id[:12]}: {exc}")
                self._frames.pop(plan_id, None)
                continue
            if plan_id not in self._frames:
                continue  # dropped meanwhile (KEEP_PLANS newer plans came)
            cursor = self._frames[plan_id][0]
            cursor.lay([e.samples[:, 0] for e in frames])
            self._frames[plan_id] = (cursor, frames)
            self.get_logger().info(
                f"plan {plan_id[:12]}: {sum(e.count for e in frames)} frames laid, "
                f"triggers on uav_<i>/camera_trigger as they fall due"
            )

    def _trigger(self, plan: FlightPlan, snap: Snapshot, out: Formation, now: float) -> None:
        """CameraTrigger for every frame whose planned time this tick's mission clock passed."""
        laid = self._frames.get(plan.plan_id)
        if laid is None:
            return
        flown, frames = laid
        flown.follow(snap.slowdowns)  # an inspection's slow-down lays a stretch of frames anew
        running = snap.phase not in (Phase.IDLE, Phase.READY) and not snap.joining
        for i, due in enumerate(flown.cursor.advance(float(out.mission_time), running)):
            if out.active is not None and not out.active[i]:
                continue  # a UAV out of the line takes no frame
            for k in due:
                tau = flown.time(i, int(k))
                # stamped when it fell due (the node time tau reached the frame's), in this
                # tick's period: a camera with the stamp takes it where planned, not a tick late
                stamp = min(now, float(snap.clock.time_of(tau)))
                planned = int(flown.planned[i][k])
                if planned >= 0:
                    x, y, z = (float(v) for v in frames[i].samples[planned, 1:4])
                else:  # laid by a slow-down: where the formation has the camera then
                    x, y, z = (float(v) for v in formation_at(plan, snap, stamp).offsets.positions[i])
                self._trigger_pubs[i].publish(
                    CameraTrigger(
                        header=header(stamp),
                        plan_id=plan.plan_id,
                        sequence=int(k),
                        mission_time=tau,
                        position=Point(x=x, y=y, z=z),
                    )
                )

    def _on_state(self, msg: MissionState) -> None:
        try:
            snap = msg_to_snapshot(msg)
        except (MissionError, ValueError) as exc:
            self.get_logger().error(f"ignored mission state: {exc}")
            return
        changed = self._snapshot is None or snap.revision != self._snapshot.revision
        self._snapshot = snap
        if changed:
            self._tick()  # a change takes effect now, not a period later

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _tick(self) -> None:
        snap = self._snapshot
        if snap is None or snap.phase is Phase.IDLE:
            return
        plan = self._plans.get(snap.plan_id)
        if plan is None:
            return  # the state names a plan not received (yet): stream nothing rather than guess
        now = self._now()
        if now <= 0.0:
            return  # use_sim_time and no /clock yet: no stamp to give
        if snap.transition_mode is TransitionMode.PAPER and snap.join is None and snap.hold is None:
            out = self._paper_formation(plan, snap, now)
        else:
            self._paper = None
            out = formation_at(plan, snap, now)
        sent = self._sent
        if sent is not None and sent[0] == plan.plan_id:
            out = slew_held(out, sent[2], plan.agent_max_speeds, now - sent[1])
        self._sent = (plan.plan_id, now, out.offsets.positions)
        self._offsets_pub.publish(formation_cdr(out, now, plan.plan_id, snap.revision))
        for pub, raw in zip(self._setpoint_pubs, setpoints(out.offsets, now), strict=False):
            pub.publish(raw)
        self._trigger(plan, snap, out, now)
        self._ticks += 1
        if self._footprints and self._ticks >= self._footprint_every:
            self._ticks = 0
            self._footprint_pub.publish(footprints(out.offsets, now, 3.0 * self._period * self._footprint_every))

    def _on_timer(self) -> None:
        self._watch_rate()
        self._tick()

    def _paper_formation(self, plan: FlightPlan, snap: Snapshot, now: float) -> Formation:
        """The paper's first-order dynamics s' = -k (s - s^d) towards the target layout,
        integrated in mission time (so it holds while paused)."""
        tau, rate = snap.mission_time(now), snap.time_rate(now)
        tr = snap.transition
        lam, _ = tr.lam(tau)
        geo = plan.geometry
        scale, swath = line_scale(plan, tau)  # a fitted cell's narrower line
        target = formation.Layout(
            scale * (tr.lengths_from + lam * (tr.lengths_to - tr.lengths_from)), tr.assigned_at(tau), tr.side
        )
        ref = plan.reference.polynomial.evaluate(tau)[:3]
        yaw = float(formation_offsets(plan, tau, target.targets, target.assigned, target.side).formation_yaw)
        if self._paper is None or self._paper[0] != plan.plan_id:
            state = formation.initial_state(tau, ref, target, swath, yaw)
        else:
            _, prev, prev_tau = self._paper
            prev_ref = plan.reference.polynomial.evaluate(prev_tau)[:3]
            prev_yaw = float(
                formation_offsets(plan, prev_tau, prev.lengths, target.assigned, target.side).formation_yaw
            )
            state = formation.step(prev, tau, ref, prev_ref, prev_yaw, yaw, target, self._gains, swath)
        self._paper = (plan.plan_id, state, tau)
        off = on_terrain(formation.offsets(state, target, geo.line, yaw, swath), geo.terrain, geo.line)
        velocity = plan.reference.polynomial.evaluate(tau, 1)[:3] * rate
        return with_fleet(Formation(off, velocity, snap.mode, snap.phase, tau, rate), snap)

    def _watch_rate(self) -> None:
        """Warn (at most every 10 s) when the timer runs late by more than a period."""
        wall = time.monotonic()
        if self._last_tick is not None and not self.get_parameter("use_sim_time").value:
            late = wall - self._last_tick - self._period
            if late > self._period and wall - self._late_warned > 10.0:
                self._late_warned = wall
                self.get_logger().warning(
                    f"setpoint timer fell behind: {(wall - self._last_tick) * 1000:.0f} ms between ticks "
                    f"(period {self._period * 1000:.0f} ms)"
                )
        self._last_tick = wall

    def destroy_node(self) -> None:
        self._layer.shutdown()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run(DistanceComputer, args)
