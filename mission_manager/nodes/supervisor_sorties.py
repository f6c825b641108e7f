"""The supervisor node's sortie half (SPEC section 12): the trajectory optimiser's split of the
plan (mission/sorties, paired with the plan by its id), the batteries' reports
(uav_<i>/battery), the energy metered over the setpoints every tick, and mission.autostart once
the plan and its split are both in. The rules live in ``core.execution.sorties``. A part of
``ModeSupervisor``, which holds the state these methods read and set."""

from __future__ import annotations

import json
import math
import time

import numpy as np
from sensor_msgs.msg import BatteryState
from std_msgs.msg import String

from ..core.execution.schedule import BATTERY_FRESH, SortieSchedule, schedule_from_document
from ..core.execution.snapshot import Phase
from ..errors import CommandRefused
from ..ros.qos import LATCHED, LATEST_POSE, uav_subscriptions
from ..ros.stamps import from_time


class SupervisorSorties:
    """The sortie half of ``ModeSupervisor`` (a mixin: it uses the node's fields)."""

    def _listen_to_sorties(self) -> None:
        self._split: tuple[str, SortieSchedule | None] | None = None  # (plan id, its schedule)
        self._battery_subs: list = []
        self._battery_reports: dict[int, tuple[float, float]] = {}  # agent -> (stamp, share left)
        self._battery_new: set[int] = set()  # agents with a report the core has not taken yet
        self._autostarted = ""
        self.create_subscription(String, "mission/sorties", self._on_sorties, LATCHED)

    def _on_sorties(self, msg: String) -> None:
        try:
            doc = json.loads(msg.data)
            plan = self._sup.plan if self._sup.plan is not None else self._pending_plan
            size = plan.geometry.fleet_size if plan is not None else len(doc.get("home_spots") or [])
            self._split = (doc["plan_id"], schedule_from_document(doc, size))
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            self.get_logger().error(f"ignored mission/sorties: {exc}")
            return
        self._attach_split(self._now())

    def _attach_split(self, now: float) -> None:
        """The split in hand, to the plan in hand when they belong together (once per plan)."""
        sup = self._sup
        if sup.plan is None or self._split is None or self._split[0] != sup.plan.plan_id or sup.split_known:
            return
        if now <= 0.0:
            return  # use_sim_time before the first /clock: the tick attaches it
        try:
            self.get_logger().info(sup.sorties(now, self._split[1], self._split[0]))
        except CommandRefused as exc:
            self.get_logger().error(str(exc))
            return
        self._publish()

    def _listen_to_batteries(self, size: int) -> None:
        self._battery_subs += uav_subscriptions(
            self, BatteryState, "battery", self._on_battery, LATEST_POSE, range(len(self._battery_subs), size)
        )

    def _on_battery(self, agent: int, msg: BatteryState) -> None:
        share = float(msg.percentage)
        stamp = from_time(msg.header.stamp)
        last = self._battery_reports.get(agent)
        if math.isfinite(share) and 0.0 <= share <= 1.0 and (last is None or stamp > last[0]):
            self._battery_reports[agent] = (stamp, share)
            self._battery_new.add(agent)

    def _batteries(self, now: float, capacity: float, size: int) -> np.ndarray:
        """(N,) [J] left per the reports that came since the last call (NaN where none came);
        one stamped more than BATTERY_FRESH before now is said and left out."""
        out = np.full(size, np.nan)
        for agent in sorted(self._battery_new):
            stamp, share = self._battery_reports[agent]
            if agent >= size:
                continue
            if now - stamp <= BATTERY_FRESH:
                out[agent] = share * capacity
            else:
                self.get_logger().warning(
                    f"uav_{agent + 1}/battery: a report {now - stamp:.1f} s old is left out (the model's "
                    "prediction counts on)",
                    throttle_duration_sec=10.0,
                )
        self._battery_new.clear()
        return out

    def _sorties_tick(self, now: float) -> None:
        """Pair the split with the plan in hand, meter the energy, autostart when both are in."""
        sup = self._sup
        if sup.plan is None:
            return
        self._listen_to_batteries(sup.plan.geometry.fleet_size)
        self._attach_split(now)  # a restore or an adoption loaded the plan
        schedule = sup.schedule
        if schedule is not None:
            n = sup.plan.geometry.fleet_size
            sup.meter(now, sup.positions(now), self._batteries(now, schedule.capacity, n))
        if self._autostart and sup.phase is Phase.READY and sup.split_known and self._autostarted != sup.plan.plan_id:
            self._autostarted = sup.plan.plan_id
            try:
                self.get_logger().info(f"mission.autostart: {sup.execute(now)}")
            except CommandRefused as exc:
                self.get_logger().error(f"mission.autostart refused: {exc}")
            self._stream_heard(time.monotonic())  # grace: the stream follows the new state
            self._publish()

    def _cancel_requested(self, now: float) -> None:
        """The goal was cancelled: abort (once) whatever is under way."""
        sup = self._sup
        if sup.phase in (Phase.EXECUTING, Phase.PAUSED, Phase.LANDED):
            self.get_logger().info(sup.abort(now, "aborted: ExecuteMission goal cancelled"))
        elif (
            sup.phase is Phase.PAUSING
            and sup.stop_target is not Phase.ABORTED
            and sup.landing_phase is not Phase.ABORTED
        ):
            self.get_logger().info(sup.abort(now, "aborted: ExecuteMission goal cancelled"))
        elif sup.phase is Phase.RETURNING and sup.landing_phase is not Phase.ABORTED:
            self.get_logger().info(sup.abort(now, "aborted: ExecuteMission goal cancelled"))
