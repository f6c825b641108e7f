"""Faults the fleet simulator injects (``demo.faults``, SPEC section 9): per UAV, from a
simulated time on, counted from the mission's start (``fault_epoch``), ``drop`` (pose and motion stop: a vehicle down or switched off),
``freeze`` (the pose stream stops while the vehicle flies on: a dead telemetry link),
``slow`` (its speed limit times a factor: a weak motor, head wind) or ``battery`` (its battery
drains a factor faster than the energy model says: an aged pack, cold; the pack's fault, so the
battery swapped in at its next landing drains normally)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("drop", "freeze", "slow", "battery")
FACTORED = ("slow", "battery")  # the kinds that take a factor
PHASE_EXECUTING = 2  # formation_msgs/MissionState.PHASE_EXECUTING


class FaultSpecError(ValueError):
    """A ``demo.faults`` entry that cannot be read."""


@dataclass(frozen=True)
class Fault:
    kind: str
    uav: int  # 1-based
    time: float  # simulated time it starts, after the mission's start [s]
    factor: float = 1.0  # slow: speed limit multiplier; battery: drain multiplier


def parse_faults(entries: list[str], fleet_size: int) -> tuple[Fault, ...]:
    """'KIND UAV TIME [FACTOR]' per entry; FaultSpecError says which entry is wrong and why."""
    out = []
    for entry in entries:
        words = str(entry).split()
        if len(words) not in (3, 4) or words[0] not in KINDS:
            raise FaultSpecError(f"demo.faults entry {entry!r}: expected 'KIND UAV TIME [FACTOR]', KIND one of {KINDS}")
        try:
            uav, when = int(words[1]), float(words[2])
            factor = float(words[3]) if len(words) == 4 else 1.0
        except ValueError as exc:
            raise FaultSpecError(f"demo.faults entry {entry!r}: {exc}") from exc
        if not 1 <= uav <= fleet_size:
            raise FaultSpecError(f"demo.faults entry {entry!r}: UAV {uav} outside 1..{fleet_size}")
        if words[0] == "slow" and not 0.0 < factor <= 1.0:
            raise FaultSpecError(f"demo.faults entry {entry!r}: a slow factor must be in (0, 1]")
        if words[0] == "battery" and not (len(words) == 4 and 1.0 <= factor <= 100.0):
            raise FaultSpecError(f"demo.faults entry {entry!r}: a battery fault needs a drain factor in [1, 100]")
        if words[0] not in FACTORED and len(words) == 4:
            raise FaultSpecError(f"demo.faults entry {entry!r}: only slow and battery take a factor")
        out.append(Fault(words[0], uav, when, factor))
    return tuple(out)


def fault_epoch(phase: int, clock_start: float) -> float | None:
    """The simulated time fault times count from, read from a mission/state: the start of the
    first mission's clock (its ``clock_start`` once the phase is EXECUTING or later; None
    before). The supervisor decides it, so every run of the same mission injects its faults at
    the same mission time, however long the graph took to start."""
    return clock_start if phase >= PHASE_EXECUTING else None


@dataclass(frozen=True)
class FaultState:
    """What the faults mean at one simulated time, per UAV (0-based arrays)."""

    silent: np.ndarray  # no pose published
    stopped: np.ndarray  # no motion
    speed_factor: np.ndarray
    drain_factor: np.ndarray


def fault_state(faults: tuple[Fault, ...], size: int, time: float) -> FaultState:
    silent = np.zeros(size, dtype=bool)
    stopped = np.zeros(size, dtype=bool)
    factor = np.ones(size)
    drain = np.ones(size)
    for f in faults:
        if time < f.time:
            continue
        i = f.uav - 1
        if f.kind in ("drop", "freeze"):
            silent[i] = True
        if f.kind == "drop":
            stopped[i] = True
        if f.kind == "slow":
            factor[i] = min(factor[i], f.factor)
        if f.kind == "battery":
            drain[i] = max(drain[i], f.factor)
    return FaultState(silent, stopped, factor, drain)
