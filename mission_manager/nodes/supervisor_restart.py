"""The supervisor node's restarts (SPEC section 8): the state file it reads back and writes,
and the decision after a restart — take the record back, or without a usable one adopt the live
setpoint stream (the rules: ``core.execution.restore``). A part of ``ModeSupervisor``, which
holds the state these methods read and set."""

from __future__ import annotations

import json
import time

import numpy as np
from rclpy.serialization import deserialize_message

from formation_msgs.msg import FormationOffsets

from ..atomic import atomic_write
from ..core.execution import persistence
from ..core.execution.restore import LiveSetpoints, adopt_decision, restore_decision
from ..core.execution.snapshot import Phase, Snapshot
from ..ros.files import LatestWriter
from ..ros.stamps import from_time

FILE_PERIOD = 0.1  # [s] between state-file writes when nothing changes
# [s] a restore after a restart of the whole graph takes the recorded clock this far past the
# record: the fleet flew on until the graph died, at most FILE_PERIOD after the last write (with
# the supervisor on time), so the restored tau is never behind the last setpoint streamed
RESTORE_AHEAD = 2.0 * FILE_PERIOD


class SupervisorRestart:
    """The restart half of ``ModeSupervisor`` (a mixin: it uses the node's fields)."""

    def _load_record(self) -> None:
        if self._file is None:
            self._no_record = "mission.state_file is empty"
            return
        try:
            self._record = persistence.read(self._file)
        except persistence.StateFileError as exc:
            level = self.get_logger().info if not self._file.exists() else self.get_logger().error
            self._no_record = str(exc)
            level(
                f"no execution state restored: {exc}; once the plan arrives, a live setpoint stream (a restart "
                "of this node alone) is held where it is, otherwise the plan is READY"
            )
            return
        self.get_logger().info(
            f"recorded state of plan {self._record.plan_id[:12]} ({self._record.phase.name.lower()} at tau = "
            f"{self._record.clock.tau(self._record.stamp):.1f} s) found in {self._file}: waiting for that plan"
        )

    def _write_file(self, snap: Snapshot, force: bool = False) -> None:
        """Hand the record of ``snap`` to the writer thread: on every change (phase, clock, join,
        inspections, hold, layout, line; synced to the disk) and at least every FILE_PERIOD (not
        synced: it only moves the clock on), so a restart of the whole graph finds the clock at
        most FILE_PERIOD old (``restore`` takes it RESTORE_AHEAD on)."""
        if self._file is None:
            return
        wall = time.monotonic()
        signature = (snap.phase, snap.plan_id, snap.clock, snap.join is not None, snap.inspections, snap.hold is None)
        signature += (None if snap.transition is None else snap.transition.profile,)
        signature += (None if snap.fleet is None else tuple(snap.fleet.active),)
        changed = force or signature != self._written_signature
        if not changed and wall - self._file_wall < FILE_PERIOD:
            return
        if self._writer is None:
            self._writer = LatestWriter(self._file, atomic_write, self._write_failed)
        self._writer.submit(json.dumps(persistence.to_record(snap, time.time())), sync=changed)
        self._written_signature, self._file_wall = signature, wall

    def _write_failed(self, exc: OSError) -> None:
        self.get_logger().error(f"cannot write the state file {self._file}: {exc}")

    # --- the restore decision -------------------------------------------------------------

    @property
    def _restoring(self) -> bool:
        """Whether the state after a restart is still being decided (a record to take back, or
        none usable and the live stream to hear): meanwhile this node says nothing, so the
        distance computer keeps streaming what it last had."""
        return self._record is not None or self._no_record is not None

    def _try_restore(self) -> None:
        if self._no_record is not None:
            self._try_adopt()
            return
        record = self._record
        if record is None or self._restoring_since is None:
            return
        wall = time.monotonic()
        live = restore_decision(
            record.plan_id,
            self._stream_live_plan,
            wall - self._stream_wall,
            wall - self._restoring_since,
            self._stream_timeout,
            self._restore_wait,
        )
        if live is None:
            return
        line = self._sup.restore(record, self._pending_plan, self._now(), live, RESTORE_AHEAD)
        self._record = None
        self._restoring_since = None
        self.get_logger().warning(line)
        self._publish(force_file=True)

    def _try_adopt(self) -> None:
        """No usable state file: once the plan is in, a live setpoint stream of anything but that
        plan READY is adopted (held where it is, PAUSED at its tau when its mission was under way:
        ``restore.adopt``); with no stream within mission.restore_wait the plan is loaded READY."""
        plan = self._pending_plan
        if plan is None or self._restoring_since is None:
            return
        wall = time.monotonic()
        waited = wall - self._restoring_since >= self._restore_wait
        live = self._live_setpoints() if wall - self._stream_wall < self._stream_timeout else None
        n = plan.geometry.fleet_size
        action = adopt_decision(live, plan.plan_id, n, waited, live is not None and self._state_heard())
        if action == "wait":
            return
        why, self._no_record, self._record = self._no_record, None, None
        self._pending_plan = self._restoring_since = None
        if action != "adopt":
            if action == "unusable":
                self.get_logger().error(f"the live setpoint stream is not {n} finite positions: not adopted")
            self._load(plan)
            return
        line = self._sup.adopt(plan, self._now(), live, why)
        self.get_logger().warning(line)
        self._publish(force_file=True)

    def _state_heard(self) -> bool:
        """Whether mission/state reaches every reader the graph knows of (distance_computer among
        them): a restarted node's new publisher is matched only once discovery has run."""
        readers = self.count_subscribers(self._state_pub.topic_name)
        return readers > 0 and self._state_pub.get_subscription_count() >= readers

    def _live_setpoints(self) -> LiveSetpoints | None:
        """The last formation/offsets received, as where the fleet is told to be."""
        if not self._recent_offsets:
            return None
        try:
            msg = deserialize_message(self._recent_offsets[-1][1], FormationOffsets)
            phase = Phase(msg.phase)
        except (ValueError, TypeError) as exc:
            self.get_logger().error(f"unreadable formation/offsets: {exc}")
            return None
        return LiveSetpoints(
            np.array([[p.x, p.y, p.z] for p in msg.positions], dtype=float).reshape(-1, 3),
            msg.plan_id,
            phase,
            float(msg.mission_time),
            np.asarray(msg.active, dtype=bool) if len(msg.active) else None,
            from_time(msg.header.stamp),
            float(msg.time_rate),
        )
