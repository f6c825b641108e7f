"""The mission supervisor's state machine (SPEC sections 5 and 8): the execution phase, the
mission clock tau it owns, joining, and the surveillance / inspection mode scheduled in tau.

    IDLE --plan--> READY --execute--> EXECUTING --pause--> PAUSING --> PAUSED --resume--> EXECUTING
                                        |  ^                  \\--abort--> ABORTED
                                        |  '-- join ends (tau starts)
                                        '-- tau = T --> COMPLETE

Every command that does not apply raises CommandRefused with the reason and a code; nothing
changes then. Ramps of the clock keep the leader's acceleration (the agents' while joining)
within its limit; inspections are scheduled in tau (transition start, near edge, far edge), so
they hold while paused and complete on mission time, not wall time.

The fleet (SPEC section 9): ``observe`` takes every UAV's health and last pose; a UAV newly
LOST leaves the line (its setpoint holds, the others re-spread over L through a tiling
transition, or the mission pauses when they cannot cover it); a recovered one rejoins only
through the join of the next start or resume; after a join, tau starts when every active UAV
reports in its slot (or the late ones are declared lost after ``join_timeout``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import AboveMaxAltitude, AboveMaxGsd, BelowMinAltitude, CommandRefused, InspectionRejected, Rejection
from ..coverage.lanes import SweepFrame
from ..coverage.route import NoRoute, Router
from ..formation.inspection import InspectionArea, InspectionRequest, inspection_area
from ..formation.join import Join, plan_join
from ..formation.law import Layout, across_axis, expand_layout, inspection_layout, surveillance_layout
from ..formation.progress import (
    LeaderProgress,
    along_crossing,
    formation_yaw,
    lane_at,
    lane_frame,
    lane_span,
    leader_progress,
    reference_frame,
)
from ..formation.transition import LayoutTransition, Pace, Profile, pace
from .clock import MissionClock, plan_ramp
from .health import FleetHealth, Health
from .reference import FlightPlan, formation_at, join_breaches, join_router, no_fly_breach, surveillance_slots
from .snapshot import LOCKED, FleetStatus, Inspection, Mode, Phase, Snapshot, TransitionMode


class Refusal:
    """Codes of refused commands (formation_msgs/action/ExecuteMission CODE_*)."""

    NONE = 0
    NO_PLAN = 1
    UNKNOWN_PLAN = 2
    BUSY = 3
    BAD_START_TIME = 4
    ENDED = 5
    NOT_APPLICABLE = 6  # pause / resume / abort in a phase where they mean nothing
    NO_FLEET = 7  # the active UAVs cannot cover the swath within the envelope, or none is active
    NO_FLY = 8  # no join path keeps a UAV out of the margin of the no-fly holes (SPEC section 11)


@dataclass(frozen=True)
class SupervisorSettings:
    """The supervisor's own parameters (everything else comes with the plan)."""

    gap_rule: bool = True
    transition: str = "smooth"  # or "paper"
    lead_distance: float = 50.0  # the schema default (inspection.lead_distance)
    join_layer_spacing: float = 5.0
    slot_tolerance: float = 5.0  # fleet.slot_tolerance: a joined UAV is in its slot within this [m]
    join_timeout: float = 30.0  # fleet.join_timeout: wait this long for the slots, then go without the late ones [s]


@dataclass(frozen=True)
class Acceptance:
    """An accepted inspection and the predictions the caller gets back."""

    inspection: Inspection
    altitudes: np.ndarray
    gsd: np.ndarray
    message: str


class MissionSupervisor:
    """Owner of the phase, the mission clock and the mode; all times are node-clock seconds."""

    def __init__(self, settings: SupervisorSettings, now: float = 0.0) -> None:
        self.settings = settings
        self.plan: FlightPlan | None = None
        self.phase = Phase.IDLE
        self.reason = "no plan received yet"
        self.clock = MissionClock.hold(now, 0.0)
        self.hold: np.ndarray | None = None
        self.join: Join | None = None
        self.join_mission_time = 0.0
        self.transition: LayoutTransition | None = None
        self.inspection: Inspection | None = None
        self.inspections = 0
        self.last_rejection = ""
        self.last_rejection_code = 0
        self.stop_target = Phase.PAUSED
        self.fault = ""  # reason of a pause the supervisor made for a fault (cleared on resume)
        self._stop_reason = ""
        self.revision = 0  # bumped by every change of what the snapshot describes
        self._sweep: SweepFrame | None = None
        self._join_router: Router | None = None  # the level paths of joins, round the no-fly holes
        # The fleet (SPEC section 9): who shares the swath, where the others hold, their health.
        self.active: np.ndarray = np.ones(0, dtype=bool)
        self.lost_hold: np.ndarray = np.zeros((0, 3))
        self.health: FleetHealth | None = None
        self.poses: np.ndarray | None = None
        self._respread_pending = False  # re-spread the line over the active UAVs when the layout rests
        self._waiting_since: float | None = None  # the join has ended, waiting for the UAVs in their slots
        self._posed_hold = np.zeros(0, dtype=bool)  # READY: agents whose hold was checked against their pose
        self.health_changed = False  # health changed since the node last published the state
        self._loss_note = ""  # the last loss, said again in the reason of the re-spread it causes

    # --- reading ------------------------------------------------------------------------------

    @property
    def mode(self) -> Mode:
        if self.plan is None:
            return Mode.IDLE
        if self.phase is Phase.COMPLETE:
            return Mode.COMPLETE
        return Mode.INSPECTION if self.inspection is not None else Mode.SURVEILLANCE

    def tau(self, now: float) -> float:
        return self.join_mission_time if self.join is not None else float(self.clock.tau(now))

    def rate(self, now: float) -> float:
        return 0.0 if self.join is not None else float(self.clock.rate(now))

    def progress(self, now: float) -> LeaderProgress | None:
        if self.plan is None:
            return None
        return leader_progress(self.plan.reference, self.tau(now), self.plan.formation_frame, self._sweep)

    def snapshot(self, now: float) -> Snapshot:
        lane = lane_at(self.plan.reference, self.tau(now)) if self.plan is not None else 0
        return Snapshot(
            stamp=now,
            phase=self.phase,
            mode=self.mode,
            reason=self.reason,
            plan_id=self.plan.plan_id if self.plan else "",
            duration=self.plan.duration if self.plan else 0.0,
            lane=lane,
            clock=self.clock,
            hold=self.hold,
            join=self.join,
            join_mission_time=self.join_mission_time,
            transition=self.transition,
            transition_mode=TransitionMode.PAPER if self.settings.transition == "paper" else TransitionMode.SMOOTH,
            inspection=self.inspection,
            inspections=self.inspections,
            last_rejection=self.last_rejection,
            last_rejection_code=self.last_rejection_code,
            revision=self.revision,
            fleet=self.fleet_status(),
        )

    def fleet_status(self) -> FleetStatus | None:
        if self.plan is None:
            return None
        n = len(self.active)
        h = self.health
        if h is None or len(h.health) != n:
            return FleetStatus(self.active.copy(), self.lost_hold.copy(), np.zeros(n, np.uint8), ("",) * n, False)
        return FleetStatus(self.active.copy(), self.lost_hold.copy(), h.health.copy(), h.reasons, h.closed_loop)

    def positions(self, now: float) -> np.ndarray | None:
        """Where the formation law puts every agent now (None without a plan)."""
        if self.plan is None:
            return None
        return formation_at(self.plan, self.snapshot(now), now).offsets.positions

    # --- plans ----------------------------------------------------------------------------

    def load(self, plan: FlightPlan, now: float) -> str:
        """Take a new plan (READY); the same plan again changes nothing. Refused while a
        mission is executing or paused: the parameter lock's last line of defence."""
        if self.plan is not None and plan.plan_id == self.plan.plan_id:
            return f"plan {plan.plan_id[:12]} again: nothing changes"
        if self.phase in LOCKED:
            raise CommandRefused(
                f"plan {plan.plan_id[:12]} ignored: mission {self.plan.plan_id[:12]} is {self.phase.name.lower()} "
                "(abort it or let it complete before changing the plan)",
                Refusal.BUSY,
            )
        held = self.positions(now)
        n = plan.geometry.fleet_size
        if len(self.active) != n:
            self.active, self.lost_hold = np.ones(n, dtype=bool), np.zeros((n, 3))
            held = None if held is None or len(held) != n else held
        self.plan = plan
        self._sweep = reference_frame(plan.reference)
        self._join_router = join_router(plan.geometry)
        self._respread_pending = not bool(self.active.all())
        self._waiting_since = None
        self._posed_hold = np.zeros(n, dtype=bool)
        self.phase = Phase.READY
        self.clock = MissionClock.hold(now, 0.0, plan.duration)
        self.hold = held
        self.join = None
        self.join_mission_time = 0.0
        self.transition = self._surveillance()
        self.inspection = None
        self.fault = ""
        self.reason = f"plan {plan.plan_id[:12]} ready: waiting for an ExecuteMission goal"
        self.revision += 1
        return self.reason

    def _surveillance(self, side: int = 0) -> LayoutTransition:
        return LayoutTransition.steady(self._targets(), side)

    def _targets(self) -> np.ndarray:
        """Surveillance lengths over the active UAVs: L / (number active) each, 0 elsewhere."""
        geo = self.plan.geometry
        return surveillance_layout(geo.fleet_size, geo.swath, 0, self.active).targets

    def _check_line(self) -> None:
        """CommandRefused (NO_FLEET) when the active UAVs cannot cover L within the envelope."""
        geo = self.plan.geometry
        count = int(self.active.sum())
        if count == 0:
            raise CommandRefused("no UAV is active: every one is lost", Refusal.NO_FLEET)
        try:
            geo.envelope.check_layout(self._targets(), geo.camera, f"covering L with {count} UAVs", self.active)
        except (AboveMaxAltitude, BelowMinAltitude, AboveMaxGsd) as exc:
            raise CommandRefused(str(exc), Refusal.NO_FLEET) from exc

    def _line_fits(self) -> bool:
        try:
            self._check_line()
        except CommandRefused:
            return False
        return True

    def _new_line(self) -> list[int]:
        """Re-admit the recovered UAVs and check that the line covers L; when it cannot, nothing
        changes (CommandRefused, NO_FLEET). Returns the ids re-admitted."""
        before = self.active.copy()
        back = self._readmit()
        try:
            self._check_line()
        except CommandRefused:
            self.active = before
            raise
        return back

    def _join(self, here: np.ndarray, tau: float) -> Join | None:
        """The join from ``here`` to the surveillance slots of the active UAVs at tau (an
        inactive UAV stays where it holds)."""
        slots = surveillance_slots(self.plan, tau, self.active)
        slots[~self.active] = here[~self.active]
        geo = self.plan.geometry
        try:
            join = plan_join(
                here, slots, geo.envelope, self.plan.cruise_speed, self.settings.join_layer_spacing, self._join_router
            )
        except NoRoute as exc:
            raise CommandRefused(
                f"{exc} (area.hole_margin = {geo.hole_margin:g} m): fly it clear of the hole first", Refusal.NO_FLY
            ) from None
        if join is not None:
            for agent, dist in join_breaches(geo, join.level_paths()):  # the router's promise, checked
                raise CommandRefused(
                    f"the join of UAV {agent} to its slot passes {dist:.1f} m from a no-fly hole (area.hole_margin = "
                    f"{geo.hole_margin:g} m)",
                    Refusal.NO_FLY,
                )
        return join

    def _readmit(self) -> list[int]:
        """Inactive UAVs whose health is OK again rejoin the line (re-admission rule, SPEC 9):
        only here, when a join is about to lead them to their slots (start or resume)."""
        h = self.health
        if h is None or not h.closed_loop or len(h.health) != len(self.active):
            return []
        back = ~self.active & (h.health == Health.OK)
        self.active = self.active | back
        return [int(i) + 1 for i in np.flatnonzero(back)]

    # --- commands -----------------------------------------------------------------------------

    def execute(self, now: float, plan_id: str = "", start_time: float = 0.0, goal_attached: bool = False) -> str:
        """Start (or, when PAUSED with no goal attached, take over and resume) the mission."""
        if self.plan is None:
            raise CommandRefused("no plan has been received yet", Refusal.NO_PLAN)
        if plan_id and plan_id != self.plan.plan_id:
            raise CommandRefused(
                f"plan_id {plan_id[:12]} is not the current plan {self.plan.plan_id[:12]}", Refusal.UNKNOWN_PLAN
            )
        if self.phase in (Phase.EXECUTING, Phase.PAUSING) or (self.phase is Phase.PAUSED and goal_attached):
            raise CommandRefused(
                f"the mission is {self.phase.name.lower()} under another goal: cancel it first", Refusal.BUSY
            )
        start_time = float(start_time)
        if self.phase is Phase.PAUSED:
            tau = self.tau(now)
            if start_time not in (0.0, tau):
                raise CommandRefused(
                    f"the mission is paused at tau = {tau:.2f} s: send start_time 0 to resume there, or abort it first",
                    Refusal.BAD_START_TIME,
                )
            return self.resume(now)
        if not (math.isfinite(start_time) and 0.0 <= start_time < self.plan.duration):
            raise CommandRefused(
                f"start_time = {start_time} s is outside the plan [0, {self.plan.duration:.1f}) s",
                Refusal.BAD_START_TIME,
            )
        here = self.positions(now)
        before = self.active.copy()
        back = self._new_line()
        try:
            join = self._join(here, start_time)
        except CommandRefused:
            self.active = before
            raise
        self._respread_pending = False
        self._waiting_since = None
        self.hold = None
        self.inspection = None
        self.transition = self._surveillance()
        self.fault = ""
        self.phase = Phase.EXECUTING
        if join is not None:
            self.join = join
            self.join_mission_time = start_time
            self.clock = MissionClock(now, 0.0, 1.0, 1.0, 0.0, join.duration)
            self.reason = (
                f"joining: {join.duration:.1f} s to the start slots at tau = {start_time:.1f} s "
                f"(layers {join.layers.min():.1f}-{join.layers.max():.1f} m)"
            )
        else:
            self.join = None
            self.clock = self._ramp_from_rest(now, start_time)
            self.reason = f"executing from tau = {start_time:.1f} s"
        if back:
            self.reason += f"; UAVs {back} re-admitted"
        self.revision += 1
        return self.reason

    def _ramp_from_rest(self, now: float, tau: float) -> MissionClock:
        plan = self.plan
        _, duration, _ = plan_ramp(
            plan.leader_derivatives(), tau, 0.0, 1.0, plan.acceleration_limit, plan.duration, steady=False
        )
        return MissionClock(now, tau, 0.0, 1.0, duration, plan.duration)

    def _ramp(self, now: float, target: float) -> MissionClock:
        """The clock from its state now ramping to ``target`` within the acceleration limit."""
        steady = self.clock.rate_slope(now) == 0.0
        if self.join is not None:
            derivatives = self.join.derivatives
            limit, a_max = self.join.duration, self.plan.geometry.envelope.max_agent_acceleration
        else:
            derivatives = self.plan.leader_derivatives()
            limit, a_max = self.plan.duration, self.plan.acceleration_limit
        delay, duration, _ = plan_ramp(
            derivatives, float(self.clock.tau(now)), float(self.clock.rate(now)), target, a_max, limit, steady
        )
        return self.clock.ramped(now, target, duration, delay)

    def pause(self, now: float, reason: str = "paused by the operator", fault: bool = False) -> str:
        if self.phase is Phase.PAUSING:
            what = "aborting" if self.stop_target is Phase.ABORTED else "already pausing"
            raise CommandRefused(f"the mission is {what}", Refusal.NOT_APPLICABLE)
        if self.phase is Phase.PAUSED:
            raise CommandRefused("the mission is already paused", Refusal.NOT_APPLICABLE)
        if self.phase is not Phase.EXECUTING:
            raise CommandRefused(f"nothing is executing (phase {self.phase.name.lower()})", Refusal.NOT_APPLICABLE)
        self.clock = self._ramp(now, 0.0)
        self.phase = Phase.PAUSING
        self.stop_target = Phase.PAUSED
        self.fault = reason if fault else ""
        self._stop_reason = reason
        self.reason = f"{reason}: decelerating for {self.clock.ramp_end - now:.1f} s"
        self.revision += 1
        return self.reason

    def resume(self, now: float) -> str:
        if self.phase is Phase.PAUSING and self.stop_target is Phase.ABORTED:
            raise CommandRefused("the mission is aborting: it cannot be resumed", Refusal.NOT_APPLICABLE)
        if self.phase not in (Phase.PAUSED, Phase.PAUSING):
            raise CommandRefused(f"the mission is not paused (phase {self.phase.name.lower()})", Refusal.NOT_APPLICABLE)
        if self.phase is Phase.PAUSED and self.join is None:
            rejoin = self._rejoin(now)  # re-admits the recovered, refuses a line that cannot cover L
            if rejoin:
                return rejoin
        if self._respread_pending:
            self._check_line()  # a line that cannot cover L (a loss paused it) stays paused
        self.clock = self._ramp(now, 1.0)
        self.phase = Phase.EXECUTING
        self.fault = ""
        self.reason = f"resumed at tau = {self.tau(now):.1f} s"
        self.revision += 1
        return self.reason

    def _rejoin(self, now: float) -> str:
        """Resume with a changed line (UAVs re-admitted, or a re-spread the pause deferred): a
        join leads every UAV from its setpoint to its slot of the new line at the paused tau,
        then the clock starts from rest. Returns "" when the line is unchanged."""
        here = self.positions(now)  # the setpoints now (an inactive UAV at its hold)
        before = self.active.copy()
        back = self._new_line()
        if not back and not self._respread_pending:
            return ""
        tau = self.tau(now)
        try:
            join = self._join(here, tau)
        except CommandRefused:
            self.active = before
            raise
        dropped = self.inspection
        self.inspection = None
        self.transition = self._surveillance()
        self._respread_pending = False
        geo = self.plan.geometry
        self.phase = Phase.EXECUTING
        self.fault = ""
        self._waiting_since = None
        count = int(self.active.sum())
        what = f"{count} UAVs at {geo.swath / count:.1f} m each" + (f", UAVs {back} re-admitted" if back else "")
        if dropped is not None:
            what += f"; inspection {dropped.id} ended"
        if join is None:
            self.clock = self._ramp_from_rest(now, tau)
            self.reason = f"resumed at tau = {tau:.1f} s with {what}"
        else:
            self.join = join
            self.join_mission_time = tau
            self.clock = MissionClock(now, 0.0, 1.0, 1.0, 0.0, join.duration)
            self.reason = f"resuming at tau = {tau:.1f} s: joining for {join.duration:.1f} s, {what}"
        self.revision += 1
        return self.reason

    def abort(self, now: float, reason: str = "aborted by the operator") -> str:
        if self.phase not in LOCKED:
            raise CommandRefused(f"nothing to abort (phase {self.phase.name.lower()})", Refusal.NOT_APPLICABLE)
        if self.clock.rate(now) > 0.0 or self.clock.rate_to > 0.0:
            self.clock = self._ramp(now, 0.0)
            self.phase = Phase.PAUSING
        else:
            self.phase = Phase.ABORTED
        self.stop_target = Phase.ABORTED
        self._stop_reason = self.reason = reason
        self.revision += 1
        return reason

    # --- time ---------------------------------------------------------------------------------

    def update(self, now: float) -> list[str]:
        """Advance to ``now``: end of a join, of a ramp, of the plan, and the inspection schedule.
        Returns what changed, for the log."""
        events: list[str] = []
        if self.plan is None:
            return events
        if (
            self.join is not None
            and self.phase is Phase.EXECUTING
            and self._waiting_since is None
            and self.clock.tau(now) >= self.join.duration
        ):
            end = min(self.clock.time_of(self.join.duration), now)
            late = self._late(end)
            if late:
                self._waiting_since = end
                self.clock = MissionClock.hold(end, self.join.duration, self.join.duration)
                self.reason = f"joined: waiting for UAVs {late} to reach their slots (fleet.join_timeout)"
                events.append(self.reason)
            else:
                events.append(self._start_after_join(end, "joined"))
        if self._waiting_since is not None and self.phase is Phase.EXECUTING:
            late = self._late(now)
            if not late:
                events.append(self._start_after_join(now, "all UAVs in their slots"))
            elif now - self._waiting_since >= self.settings.join_timeout:
                for i in late:
                    events.append(self._deactivate(now, i - 1, "not in its slot at the end of the join"))
                if self.phase is Phase.EXECUTING and self.active.any():
                    events.append(self._start_after_join(now, f"join timeout: going on without UAVs {late}"))
        if self._respread_pending and self.phase in (Phase.EXECUTING, Phase.PAUSING) and self.join is None:
            tau = self.tau(now)
            _, lam_rate = self.transition.lam(tau)
            profile = self.transition.profile
            if lam_rate == 0.0 and (profile.is_step or tau >= profile.end) and self._line_fits():
                events.append(self._respread(now))
        if self.phase is Phase.PAUSING and now >= self.clock.ramp_end:
            self.phase = self.stop_target
            self.reason = self._stop_reason
            events.append(f"{self.phase.name.lower()} at tau = {self.tau(now):.1f} s")
        if self.join is None and self.phase is Phase.EXECUTING and self.clock.tau(now) >= self.plan.duration:
            end = self.clock.time_of(self.plan.duration)
            self.clock = MissionClock.hold(min(end, now), self.plan.duration, self.plan.duration)
            self.phase = Phase.COMPLETE
            self.reason = "the end of the plan was reached"
            events.append("mission complete")
        insp = self.inspection
        if insp is not None and (self.tau(now) >= insp.far_time or self.phase is Phase.COMPLETE):
            start = min(insp.far_time, self.tau(now))
            if self.settings.transition == "paper":
                self.transition = self.transition.toward(start, 0.0, math.inf, math.inf)
            else:
                self.transition = self.transition.toward(start, 0.0, insp.back_rate, insp.back_accel)
            self.inspection = None
            events.append(f"inspection {insp.id} covered at tau = {start:.1f} s: back to surveillance")
        if events:
            self.revision += 1
        return events

    def _start_after_join(self, now: float, why: str) -> str:
        tau = self.join_mission_time
        self.join = None
        self._waiting_since = None
        self.clock = self._ramp_from_rest(now, tau)
        self.reason = f"{why}: executing from tau = {tau:.1f} s"
        return self.reason

    def _late(self, now: float) -> list[int]:
        """1-based ids of the active UAVs not (known to be) within slot_tolerance of their join
        goal; none in open loop (the clock then starts on time, as it always did)."""
        h, poses = self.health, self.poses
        if h is None or not h.closed_loop or poses is None or self.join is None:
            return []
        dist = np.linalg.norm(poses - self.join.goal, axis=1)
        bad = self.active & ((h.health == Health.LOST) | ~(dist <= self.settings.slot_tolerance))
        return [int(i) + 1 for i in np.flatnonzero(bad)]

    # --- the fleet (SPEC section 9) -----------------------------------------------------------

    def observe(self, now: float, health: FleetHealth, poses: np.ndarray) -> list[str]:
        """Take the fleet's health and last reported camera centres (N, 3; NaN where none):
        the READY hold moves to where the fleet is when the loop first closes, a UAV newly
        LOST leaves the line (re-spread, or a pause when the rest cannot cover L)."""
        events: list[str] = []
        before = self.health
        self.health, self.poses = health, np.asarray(poses, dtype=float)
        if self.plan is None or len(health.health) != len(self.active):
            return events
        known = np.isfinite(self.poses).all(axis=1)
        if len(self._posed_hold) != len(known):
            self._posed_hold = np.zeros(len(known), dtype=bool)
        fresh = known & ~self._posed_hold
        if health.closed_loop and self.phase is Phase.READY and fresh.any():
            # A UAV not near its held setpoint (on the ground, say) is held where it is, once per
            # plan: the goal's join then starts from the vehicles, and nothing moves before it.
            hold = self.positions(now).copy()
            away = fresh & ~(np.linalg.norm(self.poses - hold, axis=1) <= self.settings.slot_tolerance)
            self._posed_hold = self._posed_hold | known
            if away.any():
                hold[away] = self.poses[away]
                self.hold = hold
                events.append(f"loop closed: holding where UAVs {[int(i) + 1 for i in np.flatnonzero(away)]} report")
        for i in np.flatnonzero((health.health == Health.LOST) & self.active):
            events.append(self._deactivate(now, int(i), health.reasons[int(i)]))
        changed = before is None or before.closed_loop != health.closed_loop
        self.health_changed = changed or not np.array_equal(before.health, health.health)
        if events:
            self.revision += 1  # the line changed; health alone changes no setpoint: no revision
        return events

    def _deactivate(self, now: float, agent: int, why: str) -> str:
        """UAV ``agent`` (0-based) leaves the line: its setpoint holds where it is now, and the
        others re-spread over L (now if executing, else at the next start or resume)."""
        held = self.positions(now)
        self.lost_hold = self.lost_hold.copy()
        self.lost_hold[agent] = held[agent]
        self.active = self.active.copy()
        self.active[agent] = False
        line = f"UAV {agent + 1} lost ({why})"
        if self.inspection is not None:
            line += f"; inspection {self.inspection.id} ended (request it again for the UAVs left)"
            self.inspection = None
        try:
            self._check_line()
        except CommandRefused as exc:
            self._respread_pending = True  # tried again at resume, refused there while it still fails
            line += f": the UAVs left cannot cover the swath ({exc})"
            if self.phase is Phase.EXECUTING:
                self.pause(now, line)  # not a stream fault: no automatic resume
            else:
                self.reason = line
            return line
        self._respread_pending = True
        self._loss_note = f"UAV {agent + 1} lost ({why}); "
        count = int(self.active.sum())
        if self.phase in (Phase.EXECUTING, Phase.PAUSING) and self.join is None:
            line += f"; re-forming with {count} UAVs"
        else:
            line += f"; the line of {count} re-spreads at the next start or resume"
        self.reason = line
        return line

    def _respread(self, now: float) -> str:
        """Transition from the lengths now to L shared by the active UAVs, paced by the
        envelope of the agents that fly it (the footprints tile at every instant)."""
        tau = self.tau(now)
        geo = self.plan.geometry
        current = self.transition.lengths(tau)
        layout = Layout(self._targets(), np.zeros(len(self.active), dtype=bool), self.transition.side)
        if self.settings.transition == "paper":
            profile = Profile(tau, 0.0, 0.0, 1.0, math.inf, math.inf)
        else:
            window = 60.0
            for _ in range(6):
                fwd = self._pace(current, layout, +1.0, tau, min(self.plan.duration, tau + window))
                duration = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
                if duration <= window:
                    break
                window = duration * 1.1
            profile = Profile(tau, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel)
        self.transition = LayoutTransition(current, layout.targets, layout.assigned, layout.side, profile)
        self._respread_pending = False
        count = int(self.active.sum())
        alt = float(geo.camera.altitude(geo.swath / count))
        out = [int(i) + 1 for i in np.flatnonzero(~self.active)]
        self.reason = self._loss_note + (
            f"re-forming without UAVs {out}: {count} UAVs cover L = {geo.swath:.1f} m at {geo.swath / count:.1f} m "
            f"each ({alt:.1f} m), tau {tau:.1f}-{profile.end:.1f} s"
        )
        self._loss_note = ""
        return self.reason

    # --- inspections --------------------------------------------------------------------------

    def _reject(self, message: str, rule: Rejection) -> None:
        self.last_rejection, self.last_rejection_code = message, int(rule)
        raise InspectionRejected(message, rule)

    def request(self, request: InspectionRequest, now: float) -> Acceptance:
        """Accept an inspection (mode INSPECTION) or raise InspectionRejected with the rule;
        nothing changes on rejection but ``last_rejection``."""
        try:
            accepted = self._plan_inspection(request, now)
        except InspectionRejected as exc:
            self.last_rejection, self.last_rejection_code = str(exc), int(exc.rule)
            raise
        self.last_rejection, self.last_rejection_code = "", 0
        return accepted

    def _plan_inspection(self, request: InspectionRequest, now: float) -> Acceptance:
        plan = self.plan
        if plan is None or self.phase is Phase.IDLE:
            raise InspectionRejected("no mission is running yet: no plan has arrived", Rejection.NO_MISSION)
        if self.phase in (Phase.COMPLETE, Phase.ABORTED):
            raise InspectionRejected(
                f"the mission has ended ({self.phase.name.lower()}): nothing left to inspect", Rejection.NO_MISSION
            )
        if self.inspection is not None:
            raise InspectionRejected(
                f"inspection {self.inspection.id} is still running: one at a time, cancel it "
                "(mission/cancel_inspection) or wait until it is covered",
                Rejection.BUSY,
            )
        tau = self.tau(now)
        transition = self.transition
        _, lam_rate = transition.lam(tau)
        if abs(lam_rate) > 0.0 or (transition.profile.end > tau and not transition.profile.is_step):
            raise InspectionRejected(
                f"the formation is still changing layout until tau = {transition.profile.end:.1f} s: request again then",
                Rejection.BUSY,
            )
        geo = plan.geometry
        prog = self.progress(now)
        if prog.finished:
            raise InspectionRejected(
                "the leader is at the end of the plan: nothing left to inspect", Rejection.NO_MISSION
            )
        area = inspection_area(
            request, geo.polygon, lane_frame(plan.reference, prog.lane, self._sweep), prog, geo.swath
        )
        layout = expand_layout(
            inspection_layout(
                area.offset,
                area.length,
                int(self.active.sum()),
                geo.swath,
                self._line_ids(request.agent_ids),
                request.count,
                self.settings.gap_rule,
            ),
            self.active,
        )
        try:
            geo.envelope.check_layout(layout.targets, geo.camera, "the inspection layout", self.active)
        except AboveMaxAltitude as exc:
            raise InspectionRejected(str(exc), Rejection.ABOVE_MAX_ALTITUDE) from exc
        except BelowMinAltitude as exc:
            raise InspectionRejected(str(exc), Rejection.BELOW_MIN_ALTITUDE) from exc
        except AboveMaxGsd as exc:
            raise InspectionRejected(str(exc), Rejection.ABOVE_MAX_GSD) from exc
        current = transition.lengths(tau)
        near_time = along_crossing(plan.reference, self._sweep, area.lane, area.near_edge, tau)
        far_time = along_crossing(plan.reference, self._sweep, area.lane, area.far_edge, tau)
        lane_end = min(lane_span(plan.reference, area.lane)[1], plan.duration)
        near_time, far_time = min(near_time, lane_end), min(far_time, lane_end)
        if self.settings.transition == "paper":
            start, end, back = self._paper_start(area, tau, near_time), None, None
            profile = Profile(start, 0.0, 0.0, 1.0, math.inf, math.inf)
            back_rate = back_accel = math.inf
        else:
            start, end, fwd, back = self._timed_start(area, current, layout, tau, near_time, far_time)
            profile = Profile(start, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel)
            back_rate, back_accel = back.max_rate, back.max_accel
        window_end = min(far_time + max(profile.end - start, 0.0) + 1.0, plan.duration)
        window = np.append(np.arange(tau, window_end, 0.5), window_end)
        scale = plan.reference.swath_scale(window, geo.swath)
        if np.abs(np.asarray(scale) - 1.0).max() > 1e-9:
            raise InspectionRejected(
                f"the inspection window (tau {tau:.1f}-{window_end:.1f} s) is flown by a line narrowed to "
                f"{geo.swath * float(np.min(scale)):.1f} m for a fitted cell (L = {geo.swath:g} m): request it on a "
                "lane flown at the full swath",
                Rejection.NARROWED,
            )
        yaw = np.asarray(formation_yaw(plan.reference, window, "lane_axis"))
        if np.ptp(yaw) > 1e-9:
            raise InspectionRejected(
                f"the inspection window (tau {tau:.1f}-{window_end:.1f} s) reaches a hold where the line turns by "
                f"{math.degrees(float(np.ptp(yaw))):.1f} deg to the next cell's direction: request it earlier on the "
                "lane, or on the next cell's",
                Rejection.NARROWED,
            )
        breach = no_fly_breach(plan, current, layout.targets, layout.assigned, area.side, tau, window_end)
        if breach is not None:
            at, agent, dist = breach
            raise InspectionRejected(
                f"the inspection layout would bring UAV {agent} within {dist:.1f} m of a no-fly hole at tau = "
                f"{at:.1f} s (area.hole_margin = {geo.hole_margin:g} m)",
                Rejection.NO_FLY,
            )
        ids = tuple(int(i) + 1 for i in np.flatnonzero(layout.assigned))
        self.inspections += 1
        insp = Inspection(
            id=self.inspections,
            center=area.center,
            length=area.length,
            side=area.side,
            offset=area.offset,
            assigned_ids=ids,
            lane=area.lane,
            layout=layout,
            near_time=near_time,
            far_time=far_time,
            transition_start=start,
            transition_end=profile.end if end is None else end,
            back_rate=back_rate,
            back_accel=back_accel,
        )
        self.inspection = insp
        self.transition = LayoutTransition(current, layout.targets, layout.assigned, area.side, profile)
        self.revision += 1
        altitudes = np.asarray(geo.camera.altitude(layout.targets), dtype=float)
        gsd = np.asarray(geo.camera.gsd(layout.targets), dtype=float)
        message = (
            f"inspection {insp.id} accepted on lane {insp.lane}: agents {list(ids)} at {altitudes[layout.assigned].min():.1f} m "
            f"({gsd[layout.assigned].min() * 1000:.2f} mm/px), side {insp.side:+d}; transition tau {start:.1f}-"
            f"{insp.transition_end:.1f} s, area {near_time:.1f}-{far_time:.1f} s"
        )
        return Acceptance(insp, altitudes, gsd, message)

    def _line_ids(self, agent_ids: tuple[int, ...]) -> tuple[int, ...]:
        """Fleet ids as 1-based places in the line of active UAVs (an inspection is planned
        over them); a lost or not re-admitted UAV named is rejected with its code."""
        if not agent_ids or self.active.all():
            return tuple(agent_ids)
        n = len(self.active)
        if all(1 <= i <= n for i in agent_ids):
            out = [int(i) for i in agent_ids if not self.active[int(i) - 1]]
            if out:
                raise InspectionRejected(
                    f"agent_ids name UAVs {out}, which are not in the line (lost or not re-admitted yet)",
                    Rejection.AGENT_INACTIVE,
                )
            place = np.cumsum(self.active)
            return tuple(int(place[int(i) - 1]) for i in agent_ids)
        return tuple(agent_ids)  # unknown ids: inspection_layout says which

    def _paper_start(self, area: InspectionArea, tau: float, near_time: float) -> float:
        lead = self.settings.lead_distance
        if lead <= 0.0:
            return tau
        t = along_crossing(self.plan.reference, self._sweep, area.lane, area.near_edge - area.direction * lead, tau)
        return min(t, near_time)

    def _timed_start(
        self,
        area: InspectionArea,
        current: np.ndarray,
        layout,
        tau: float,
        near_time: float,
        far_time: float,
    ) -> tuple[float, float, Pace, Pace]:
        """Start of the transition so the assigned UAVs reach the layout at the near edge (less
        the lead distance), paced by the envelope over the window the leader flies through."""
        plan = self.plan
        lead = self.settings.lead_distance
        reach = near_time
        if lead > 0.0:
            reach = min(
                near_time,
                along_crossing(plan.reference, self._sweep, area.lane, area.near_edge - area.direction * lead, tau),
            )
        window = 60.0
        fwd = None
        for _ in range(6):
            fwd = self._pace(current, layout, +1.0, max(0.0, reach - window), reach)
            window_new = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
            if window_new <= window:
                break
            window = window_new * 1.1
        duration = Profile(0.0, 0.0, 0.0, 1.0, fwd.max_rate, fwd.max_accel).duration
        start = reach - duration
        if start < tau - 1e-9:
            speed = float(np.linalg.norm(plan.reference.polynomial.evaluate(reach, 1)[:2]))
            raise InspectionRejected(
                f"too close ahead: the transition takes {duration:.1f} s ({duration * speed:.0f} m at {speed:.1f} m/s, "
                f"paced by {fwd.limited_by}) but the leader reaches the area in {reach - tau:.1f} s; "
                f"request it at least {(duration - (reach - tau)) * speed:.0f} m earlier",
                Rejection.TOO_CLOSE,
            )
        back = self._pace(current, layout, -1.0, far_time, min(plan.duration, far_time + duration * 2.0))
        return start, reach, fwd, back

    def _pace(self, current: np.ndarray, layout, direction: float, t0: float, t1: float) -> Pace:
        plan = self.plan
        geo = plan.geometry
        ref = plan.reference
        taus = np.linspace(t0, max(t1, t0 + 1e-3), 64)
        vel = ref.polynomial.evaluate(taus, 1)[:, :2]
        acc = float(np.linalg.norm(ref.polynomial.evaluate(taus, 2)[:, :2], axis=1).max())
        yaw = np.atleast_1d(formation_yaw(ref, taus, plan.formation_frame))
        axes = np.stack([across_axis(float(y)) for y in yaw])
        return pace(
            current,
            layout.targets,
            layout.side,
            direction,
            geo.camera,
            geo.swath,
            geo.envelope,
            vel,
            acc,
            axes,
            self.active if not self.active.all() else None,
        )

    def cancel(self, now: float) -> str:
        """End the running inspection: the formation returns to surveillance from where its
        transition is (decelerating first if it was moving)."""
        insp = self.inspection
        if insp is None:
            raise CommandRefused("no inspection is running", Refusal.NOT_APPLICABLE)
        tau = self.tau(now)
        if self.settings.transition == "paper":
            self.transition = self.transition.toward(tau, 0.0, math.inf, math.inf)
        else:
            rate = min(insp.back_rate, self.transition.profile.max_rate)
            accel = min(insp.back_accel, self.transition.profile.max_accel)
            self.transition = self.transition.toward(tau, 0.0, rate, accel)
        self.inspection = None
        self.revision += 1
        return f"inspection {insp.id} cancelled, back to surveillance"

    # --- restarts ---------------------------------------------------------------------------

    def restore(self, record: Snapshot, plan: FlightPlan, now: float, live: bool) -> str:
        """Take back a recorded state for the same plan after a restart. With the setpoint
        stream still live (only this node restarted) the mission goes on exactly; otherwise an
        executing mission comes back PAUSED at the recorded mission time."""
        if record.plan_id != plan.plan_id:
            self.load(plan, now)
            return (
                f"recorded state is for plan {record.plan_id[:12]}, the current plan is {plan.plan_id[:12]}: "
                "starting READY"
            )
        self.plan = plan
        self._sweep = reference_frame(plan.reference)
        self._join_router = join_router(plan.geometry)
        n = plan.geometry.fleet_size
        fleet = record.fleet
        if fleet is not None and len(fleet.active) == n:
            self.active, self.lost_hold = fleet.active.copy(), fleet.lost_hold.copy()
        else:
            self.active, self.lost_hold = np.ones(n, dtype=bool), np.zeros((n, 3))
        self.hold = record.hold
        self.join = record.join
        self.join_mission_time = record.join_mission_time
        self.transition = record.transition or self._surveillance()
        self.inspection = record.inspection
        self.inspections = record.inspections
        self.phase = record.phase
        self.stop_target = Phase.PAUSED
        self.revision = record.revision + 1
        if record.phase in (Phase.EXECUTING, Phase.PAUSING) and live:
            self.clock = record.clock
            self.reason = f"restored after a restart, mission goes on at tau = {self.tau(now):.1f} s"
            return self.reason
        recorded = float(record.clock.tau(record.stamp))
        limit = record.join.duration if record.join is not None else plan.duration
        self.clock = MissionClock.hold(now, recorded, limit)
        if record.phase in (Phase.EXECUTING, Phase.PAUSING):
            self.phase = Phase.PAUSED
            self.reason = (
                f"restored after a restart of the graph: paused at the recorded "
                f"{'join time' if record.join is not None else 'tau'} = {recorded:.1f} s; mission/resume continues"
            )
        else:
            self.reason = f"restored after a restart: {record.phase.name.lower()}"
        return self.reason
