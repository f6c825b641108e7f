"""The parameter lock (SPEC section 8): what a plan-owning node knows of the execution phase."""

from __future__ import annotations

from rclpy.node import Node

from formation_msgs.msg import MissionState

from ..core.execution.snapshot import LOCKED, Phase
from .qos import LATCHED


class PlanLock:
    """Follows mission/state; ``why()`` says why the plan may not change now (None if it may)."""

    def __init__(self, node: Node, on_phase=None) -> None:
        self._on_phase = on_phase  # called with (phase, plan_id) on every state received
        self.phase = Phase.IDLE
        self.plan_id = ""
        self.seen = False
        self._logger = node.get_logger()
        node.create_subscription(MissionState, "mission/state", self._on_state, LATCHED)

    def _on_state(self, msg: MissionState) -> None:
        was_locked = self.phase in LOCKED
        self.seen = True
        self.phase = Phase(msg.phase)
        self.plan_id = msg.plan_id
        # Said once per change: the operator (and a test) can see when this node holds the lock,
        # which trails the supervisor's own phase by mission/state's latency.
        if (self.phase in LOCKED) != was_locked:
            if was_locked:
                self._logger.info(f"the plan is unlocked: mission {self.plan_id[:12]} is {self.phase.name.lower()}")
            else:
                self._logger.info(f"the plan is locked: {self.why()}")
        if self._on_phase is not None:
            self._on_phase(self.phase, self.plan_id)

    def why(self) -> str | None:
        if self.phase in LOCKED:
            return (
                f"mission {self.plan_id[:12]} is {self.phase.name.lower()}: the plan cannot change until it "
                "completes or is aborted (ExecuteMission cancel)"
            )
        return None
