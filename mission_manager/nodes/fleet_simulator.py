"""fleet_simulator: N point-mass quadcopters tracking uav_<i>/setpoint; owns simulated time.

Publishes /clock (every other node runs with use_sim_time) and uav_<i>/pose (map frame). Until
every UAV has received its first setpoint (it spawns there), every pose topic has
`sim.pose_subscribers` subscribers and mission/state has said EXECUTING once, time runs at
real speed; then it
advances by `sim.period` per wall tick of `sim.period / sim.speed_up`, in physics steps of
`sim.step`, in lock-step: it waits for the setpoints of the last tick, and for every pose
consumer named in `sim.lockstep` to have processed the last tick's poses (sim/ack,
``sim.lockstep``), before advancing, so a slow machine slows the simulation instead of ageing
or dropping poses. `demo.faults` injects faults at simulated times (``sim.faults``): drop,
freeze, slow. In photo mode (SPEC section 13) it is the cameras too: on each
uav_<i>/camera_trigger it takes the frame at the vehicle's pose at the trigger's stamp
(``sim.camera``) and says so on uav_<i>/image_captured (the trigger's fields, the position where
the camera was), as a camera's CAMERA_IMAGE_CAPTURED does.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState

from formation_msgs.msg import CameraTrigger, FormationOffsets, MissionState, PoseAck

from ..core.mission.terrain import GridTerrain
from ..core.planning.config import energy_model
from ..dem import read_dem_extent
from ..errors import InvalidParameter
from ..geo import GeoOrigin
from ..parameters import SIMULATOR
from ..ros import params
from ..ros.node import QuietNode
from ..ros.qos import LATCHED, POSES, STREAM, TRIGGERS, family_publisher, uav_subscriptions
from ..ros.stamps import from_time, header, quaternion_yaw, to_time, yaw_quaternion
from ..sim.battery import Batteries
from ..sim.camera import PoseHistory
from ..sim.faults import FaultSpecError, fault_epoch, fault_state, parse_faults
from ..sim.fleet import Fleet, TrackingGains
from ..sim.ground import ground_contacts
from ..sim.lockstep import LockstepGate, lockstep_offset
from ._main import run

NAME = SIMULATOR


def world_ground(p: dict[str, Any]) -> GridTerrain | None:
    """The simulated world's ground: the whole DEM of area.terrain_file about area.origin
    (SPEC section 14), or None on flat ground (vehicles then land and take off at z = 0)."""
    path = str(p["area.terrain_file"])
    if not path:
        return None
    origin = list(p["area.origin"])
    return GridTerrain.of(read_dem_extent(path, GeoOrigin(*(float(v) for v in origin)) if origin else None))


class FleetSimulator(QuietNode):
    NAME = NAME
    EVENTS_EXECUTOR = True  # subscriptions, services, steady timers only (nodes/_main._executor)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NAME, **kwargs)
        p = params.declare(self, NAME)
        params.on_change(self, NAME)  # read at start-up: a change while running is refused
        self._n = int(p["fleet.size"])
        self._period, self._step = float(p["sim.period"]), float(p["sim.step"])
        self._stall = float(p["sim.stall_timeout"])
        self._pose_subscribers = int(p["sim.pose_subscribers"])
        gains = TrackingGains(
            float(p["sim.omega"]), float(p["sim.zeta"]), float(p["sim.max_speed"]), float(p["sim.max_acceleration"])
        )
        self._fleet = Fleet(self._n, gains)
        model = energy_model(p)
        self._batteries = None if model.unlimited else Batteries(model, self._n)
        self._fresh_pack = np.zeros(self._n, dtype=bool)  # swapped after its battery fault began
        try:
            self._faults = parse_faults(list(p["demo.faults"]), self._n)
        except FaultSpecError as exc:
            raise InvalidParameter(str(exc)) from exc
        self._announced: set = set()
        # The ground (SPEC section 14): a vehicle that reaches it has crashed, stops and is silent.
        self._ground = world_ground(p)
        self._crashed = np.zeros(self._n, dtype=bool)
        self._time = float(p["sim.start_time"])
        self._setpoint_stamp = np.full(self._n, -np.inf)
        self._last_progress = time.monotonic()
        self._stalled = False
        self._gate = LockstepGate(tuple(str(n) for n in p["sim.lockstep"]), float(p["sim.ack_timeout"]))
        self._published: list[int] = []  # UAVs whose pose went out at the last step (stamped self._time)
        self._locked = False  # lock-step running (the simulation left real time)
        self._epoch: float | None = None  # the first mission's clock start: faults count from it
        self._next_step = self._period  # the next lock-step advance (the first aligns the grid)
        self._is_ready = False
        if self._gate.consumers:
            from ..ros.lockstep import ACK_QOS

            self.create_subscription(PoseAck, "sim/ack", self._on_ack, ACK_QOS)
        self._clock_pub = self.create_publisher(Clock, "/clock", 10)
        self._pose_pubs = [
            self.create_publisher(PoseStamped, f"uav_{i}/pose", POSES, event_callbacks=family_publisher(i - 1))
            for i in range(1, self._n + 1)
        ]
        self._battery_pubs = (
            [
                self.create_publisher(BatteryState, f"uav_{i}/battery", STREAM, event_callbacks=family_publisher(i - 1))
                for i in range(1, self._n + 1)
            ]
            if self._batteries is not None
            else []
        )
        # With formation/offsets as input, lock-step also waits until the offsets reflect the
        # latest mission/state revision (a command): at a high speed-up, simulated time must not
        # outrun the state's way to the distance computer.
        self._revision_seen = self._revision_used = 0
        self._offsets_input = p["sim.input"] == "offsets"
        # Simulated time runs fast only once a mission has executed: before the first goal it
        # runs at real speed, so demo.faults' times count from about the mission's start.
        self._mission_started = False
        self.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)
        # the cameras (photo mode): a frame at the vehicle's pose when its trigger fell due
        self._history = PoseHistory()
        self._captured_pubs = [
            self.create_publisher(
                CameraTrigger, f"uav_{i}/image_captured", TRIGGERS, event_callbacks=family_publisher(i - 1)
            )
            for i in range(1, self._n + 1)
        ]
        uav_subscriptions(self, CameraTrigger, "camera_trigger", self._on_trigger, TRIGGERS, range(self._n))
        if p["sim.input"] == "offsets":
            self.create_subscription(FormationOffsets, "formation/offsets", self._on_offsets, STREAM)
        else:
            uav_subscriptions(self, PoseStamped, "setpoint", self._on_setpoint, STREAM, range(self._n))
        self._wall_period = self._period / float(p["sim.speed_up"])
        self._due = time.monotonic()  # wall time the next lock-step tick may run
        self._last_wall = time.monotonic()
        # Housekeeping (start-up at real speed, stalls); lock-step ticks run as soon as the last
        # setpoint of a tick arrives (``_on_setpoint``), so no timer has to spin faster.
        self.create_timer(max(self._wall_period, 0.005), self._tick, clock=RclClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"simulating {self._n} UAVs at up to {p['sim.speed_up']:g}x real time")

    def _on_setpoint(self, i: int, msg: PoseStamped) -> None:
        p = msg.pose.position
        self._set(i, np.array([p.x, p.y, p.z]), quaternion_yaw(msg.pose.orientation), from_time(msg.header.stamp))
        self._step_if_due()

    def _on_state(self, msg: MissionState) -> None:
        if self._offsets_input:
            self._revision_seen = max(self._revision_seen, msg.revision)
        if self._epoch is None:
            self._epoch = fault_epoch(msg.phase, from_time(msg.clock_start))
        if msg.phase >= MissionState.PHASE_EXECUTING:
            self._mission_started = True

    def _on_offsets(self, msg: FormationOffsets) -> None:
        """Every agent's setpoint at once: the same positions and yaw as uav_<i>/setpoint."""
        self._revision_used = max(self._revision_used, msg.state_revision)
        stamp = from_time(msg.header.stamp)
        for i, p in enumerate(msg.positions[: self._n]):
            self._set(i, np.array([p.x, p.y, p.z]), msg.formation_yaw, stamp)
        self._step_if_due()

    def _on_trigger(self, i: int, msg: CameraTrigger) -> None:
        """UAV i's camera takes the frame where the vehicle was at the trigger's stamp."""
        taken = self._history.at(i, from_time(msg.header.stamp))
        if taken is None:
            self.get_logger().warning(f"UAV {i + 1}: trigger {msg.sequence} for a time it was not flying: no frame")
            return
        position, _ = taken
        x, y, z = (float(v) for v in position)
        self._captured_pubs[i].publish(
            CameraTrigger(
                header=msg.header,
                plan_id=msg.plan_id,
                sequence=msg.sequence,
                mission_time=msg.mission_time,
                position=Point(x=x, y=y, z=z),
            )
        )

    def _on_ack(self, msg: PoseAck) -> None:
        if self._gate.ack(msg.node, list(msg.pose_stamps), time.monotonic()):
            self.get_logger().info(f"{msg.node} acknowledges poses again: lock-step with it again")
        self._step_if_due()

    def _set(self, i: int, position: np.ndarray, yaw: float, stamp: float) -> None:
        self._fleet.set_setpoint(i, position, yaw, stamp)
        self._setpoint_stamp[i] = max(self._setpoint_stamp[i], stamp)

    def _step_if_due(self) -> None:
        if self._ready() and self._lock() and self._caught_up() and time.monotonic() >= self._due:
            self._advance(self._take_step())

    def _lock(self) -> bool:
        """Lock-step begins with the first fast step: the consumers' silence counts from then.
        The setpoints held now count as the current step's: the streaming node's last ones are
        stamped at most one of its periods of real-speed time earlier, and its timer, on this
        clock, fires again only once the clock moves (waiting for a fresher stamp would stand
        until sim.stall_timeout). The first step, which aligns the steps on the mission's start
        (``lockstep_offset``), may be shorter than a period and end before that timer's next
        period: the held setpoints count for its end too, and the next step, a whole period,
        reaches the timer. From then on each step waits for its own."""
        if not self._locked:
            self._locked = True
            self._gate.start(time.monotonic())
            self._next_step = lockstep_offset(self._time, self._epoch, self._period)
            aligning = self._next_step < self._period * (1.0 - 1e-9)
            spawned = self._fleet.spawned
            held_until = self._time + (self._next_step if aligning else 0.0)
            self._setpoint_stamp[spawned] = np.maximum(self._setpoint_stamp[spawned], held_until)
        return True

    def _ready(self) -> bool:
        """Fast (lock-step) time may begin: a mission has executed, every UAV has spawned and
        every pose topic has its subscribers. Once true it stays true (checked every tick, the
        graph queries were a good part of the simulator's work)."""
        self._is_ready = self._is_ready or (
            self._mission_started
            and bool(self._fleet.spawned.all())
            and all(pub.get_subscription_count() >= self._pose_subscribers for pub in self._pose_pubs)
        )
        return self._is_ready

    def _caught_up(self) -> bool:
        fresh = self._revision_used >= self._revision_seen
        return fresh and bool(np.all(self._setpoint_stamp >= self._time - 1e-6)) and not self._consumers_late()

    def _consumers_late(self) -> list[str]:
        """The lock-step consumers that have not processed the last step's poses yet (one
        silent for sim.ack_timeout of wall time is given up, and said so once)."""
        if not self._gate.consumers:
            return []
        before = set(self._gate.given_up)
        late = self._gate.waiting_for(self._published, self._time, time.monotonic())
        for name in sorted(self._gate.given_up - before):
            self.get_logger().error(
                f"{name} has acknowledged no pose for {self._gate.timeout:g} s of wall time (sim.ack_timeout): "
                "simulated time runs on without it"
            )
        return late

    def _tick(self) -> None:
        now = time.monotonic()
        if not self._ready():
            # Until every UAV has its first setpoint (and its pose its subscribers) the graph is
            # still starting: real time, so the mission does not run away before all are there.
            self._advance(min(now - self._last_wall, 0.1))
            return
        self._lock()
        if now < self._due:
            return
        if self._caught_up():
            if self._stalled:
                self.get_logger().info("setpoints are back: lock-step again")
                self._stalled = False
            self._advance(self._take_step())
        elif now - self._last_progress >= self._stall and not self._consumers_late():
            if not self._stalled:
                late = np.flatnonzero(self._setpoint_stamp < self._time - 1e-6) + 1
                self.get_logger().warning(
                    f"no setpoints for UAVs {late.tolist()} for {self._stall:g} s of wall time: "
                    "simulated time runs on without them (they keep their last setpoint)"
                )
                self._stalled = True
            self._advance(self._take_step())

    def _take_step(self) -> float:
        step, self._next_step = self._next_step, self._period
        return step

    def _advance(self, advance: float) -> None:
        fleet = self._fleet
        now = time.monotonic()
        since = -np.inf if self._epoch is None else self._time - self._epoch + 1e-9
        faults = fault_state(self._faults, self._n, since)
        for f in self._faults:
            if since >= f.time and f not in self._announced:
                self._announced.add(f)
                self.get_logger().warning(
                    f"fault injected at t = {self._time:.1f} s ({since:.1f} s after the mission's start): "
                    f"{f.kind} UAV {f.uav}"
                )
        if advance > 0.0:
            substeps = max(1, round(advance / self._step))
            running = fleet.spawned & ~faults.stopped
            for _ in range(substeps):
                fleet.step(advance / substeps, faults.stopped | self._crashed, faults.speed_factor)
                if self._batteries is not None:
                    # a battery fault is the pack's: the one swapped in after it drains normally
                    factor = np.where(self._fresh_pack, 1.0, faults.drain_factor)
                    for i, left in self._batteries.drain(
                        fleet.position, fleet.velocity, advance / substeps, running, factor
                    ):
                        self._fresh_pack[i] |= faults.drain_factor[i] != 1.0
                        self.get_logger().info(
                            f"UAV {i + 1} landed with {left / 1000:.1f} kJ left "
                            f"({100 * left / self._batteries.full:.1f} %): battery swapped"
                        )
            self._time += advance
            self._check_ground()
        self._last_wall = now
        self._last_progress = now
        self._due = max(self._due + self._wall_period, now - self._wall_period)
        self._clock_pub.publish(Clock(clock=to_time(self._time)))
        self._history.record(self._time, fleet.position, fleet.yaw, fleet.spawned)
        self._published = []
        for i, pub in enumerate(self._pose_pubs):
            if not fleet.spawned[i] or faults.silent[i] or self._crashed[i]:
                continue
            self._published.append(i)
            msg = PoseStamped(header=header(self._time))
            x, y, z = fleet.position[i]
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
            msg.pose.orientation = yaw_quaternion(float(fleet.yaw[i]))
            pub.publish(msg)
            if self._batteries is not None:
                self._battery_pubs[i].publish(self._battery(i))

    def _check_ground(self) -> None:
        """A flying vehicle at or below the ground has crashed: it stops and reports no more
        poses (its pose stream ends, as a real one's would)."""
        if self._ground is None:
            return
        fleet = self._fleet
        hit = ground_contacts(self._ground, fleet.position, fleet.spawned & ~self._crashed)
        for i in np.flatnonzero(hit):
            x, y, z = fleet.position[i]
            below = float(self._ground.height(fleet.position[i : i + 1, :2])[0])
            self.get_logger().error(
                f"UAV {i + 1} hit the ground at t = {self._time:.1f} s at ({x:.1f}, {y:.1f}, {z:.1f}) m, ground at "
                f"{below:.1f} m: crashed"
            )
        self._crashed |= hit

    def _battery(self, i: int) -> BatteryState:
        """UAV i's battery (0-based) at this step: the remaining share, the charge at the pack's
        nominal voltage; what a simulator does not measure (voltage, current, cells) is NaN."""
        b = self._batteries
        share = float(b.percentage[i])
        nan = float("nan")
        return BatteryState(
            header=header(self._time),
            voltage=nan,
            temperature=nan,
            current=nan,
            charge=b.capacity_ah * share,
            capacity=b.capacity_ah,
            design_capacity=b.capacity_ah,
            percentage=share,
            power_supply_status=BatteryState.POWER_SUPPLY_STATUS_DISCHARGING,
            power_supply_health=BatteryState.POWER_SUPPLY_HEALTH_GOOD,
            power_supply_technology=BatteryState.POWER_SUPPLY_TECHNOLOGY_LIPO,
            present=True,
            location=f"uav_{i + 1}",
        )


def main(args: list[str] | None = None) -> None:
    run(FleetSimulator, args)
