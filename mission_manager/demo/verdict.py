"""The demo's exit rule (no rclpy): which facts of a run make ``mission-demo`` exit non-zero, each
with the line it prints. Kept apart from the run so that every rule is unit-tested by itself
(``test/test_demo_verdict.py``) and the run only gathers the facts.

Exit 1 when a process died, the run timed out, the whole fleet was lost, a goal did not complete,
the re-fly was refused, the monitor measured less than ``demo.min_imaged`` imaged, a pose entered
a no-fly hole, or a setpoint step broke its continuity bound; 0 otherwise (2, a configuration
error, is decided before the run).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

HEALTH_LOST = 2  # MissionState.HEALTH_LOST
OUTCOME_COMPLETED = 1  # ExecuteMission.Result.OUTCOME_COMPLETED


def fleet_lost(closed_loop: bool, health: Sequence[int], reasons: Sequence[str]) -> str | None:
    """The failure line when every UAV of a closed-loop fleet is LOST (the mission cannot go on:
    end the run at once instead of waiting for its timeout); None otherwise."""
    if not closed_loop or not len(health) or any(int(h) != HEALTH_LOST for h in health):
        return None
    why = "; ".join(f"UAV {i}: {r}" for i, r in enumerate(reasons, start=1) if r) or "no reason given"
    return f"the whole fleet is lost ({why})"


OVERLAP_TOLERANCE = 1e-6  # the frames' measured overlap may miss its setting by float noise only


@dataclass(frozen=True)
class RunFacts:
    """What a finished (or stopped) run knows, as plain values."""

    dead: tuple[str, ...] = ()  # processes that exited early
    timed_out_after: float | None = None  # [s] of wall time, when the run hit demo.timeout
    lost: str | None = None  # ``fleet_lost``'s line
    outcomes: tuple[tuple[int, str], ...] = ()  # every goal's (outcome, message)
    refly: dict = field(default_factory=dict)  # the re-fly's answer (accepted, message) when asked
    refly_asked: bool = False  # demo.refly
    imaged: float | None = None  # the monitor's imaged fraction (None: no report: the run failed before)
    min_imaged: float = 0.0
    no_fly_entries: int = 0
    first_no_fly_entry: object = None
    continuity_violations: tuple[tuple[int, float, float, float], ...] = ()  # (agent, step, bound, stamp)
    # photo mode: (name, measured min, setting) of the front and side overlaps the monitor measured
    overlaps: tuple[tuple[str, float | None, float], ...] = ()


def failures(f: RunFacts) -> list[str]:
    """Every line the run fails with (empty: exit 0)."""
    out = []
    if f.timed_out_after is not None:
        out.append(f"timed out after {f.timed_out_after:.0f} s of wall time")
    if f.dead:
        out.append(f"process(es) {list(f.dead)} exited early")
    if f.lost:
        out.append(f.lost)
    for outcome, message in f.outcomes:
        if outcome != OUTCOME_COMPLETED:
            out.append(f"the ExecuteMission goal ended with outcome {outcome}: {message}")
    if f.refly_asked and f.refly.get("accepted") is False and "no gap" not in f.refly.get("message", ""):
        out.append(f"mission/plan_refly refused: {f.refly.get('message')}")
    if f.imaged is not None and f.imaged < f.min_imaged:
        out.append(f"imaged {f.imaged * 100:.3f} % < demo.min_imaged = {f.min_imaged * 100:g} %")
    for name, measured, setting in f.overlaps:
        if measured is None or measured < setting - OVERLAP_TOLERANCE:
            shown = "none measured" if measured is None else f"{measured * 100:.2f} %"
            out.append(f"{name} overlap {shown} < the setting {setting * 100:g} % (the frames as taken)")
    if f.no_fly_entries:
        out.append(f"{f.no_fly_entries} pose(s) inside a no-fly hole, first [uav, t, x, y] = {f.first_no_fly_entry}")
    if f.continuity_violations:
        agent, step, bound, stamp = f.continuity_violations[0]
        out.append(
            f"{len(f.continuity_violations)} setpoint step(s) beyond the continuity bound, first: UAV {agent} "
            f"{step:.2f} m > {bound:.2f} m at t = {stamp:.2f} s"
        )
    return out
