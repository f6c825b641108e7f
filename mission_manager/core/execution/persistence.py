"""The execution state file (``mission.state_file``): a Snapshot as JSON, written atomically
(temporary file, rename) so a crash mid-write leaves the previous record intact, and read
back with a clear error for anything that is not a record of ours. A write that records a
change is synced to the disk before the rename (it survives a power loss too); the periodic
ones that only move the clock on are not (a killed process's writes are in the page cache
already, and an fsync that takes seconds on a loaded machine would hold every later record)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ...atomic import atomic_write
from ...errors import MalformedMessage
from .fields import from_fields, inspection_extra, to_fields
from .snapshot import FleetStatus, Snapshot

#: 2: the MissionState fields (``core.execution.fields``) plus the inspection's bookkeeping;
#: 3: with join_ramps; 4: with the sorties (SPEC section 12). A record of another version (1:
#: hand-written fields; 2: no join_ramps; 3: no sorties) is refused like any other unusable record.
VERSION = 4
MAX_BYTES = 1 << 22  # [B] a record of a fleet of hundreds is far smaller: anything larger is not one


class StateFileError(ValueError):
    """A state file that cannot be used (missing, unreadable, corrupt, another version)."""


def _json_safe(value: Any) -> Any:
    """JSON has no infinity or NaN: write them as strings, which ``float`` reads back."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def to_record(snap: Snapshot, wall_time: float) -> dict[str, Any]:
    """The state file's record: the mission state's fields, the inspection's bookkeeping, and
    the wall time of the write (the restore's age check)."""
    return _json_safe(
        {
            "version": VERSION,
            "wall_time": wall_time,
            "state": to_fields(snap),
            "inspection": inspection_extra(snap.inspection),
        }
    )


def _measured_afresh(fleet: FleetStatus | None) -> FleetStatus | None:
    """Who was in the line and where the others held; health is measured afresh."""
    if fleet is None:
        return None
    n = len(fleet.active)
    return FleetStatus(fleet.active, fleet.lost_hold, np.zeros(n, np.uint8), ("",) * n, False)


def from_record(rec: dict[str, Any]) -> Snapshot:
    """The Snapshot of a record; raises StateFileError saying what is wrong."""
    if rec.get("version") != VERSION:
        raise StateFileError(f"state file version {rec.get('version')!r}, expected {VERSION}")
    try:
        snap = from_fields(rec["state"], rec["inspection"])
    except (MalformedMessage, KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as exc:
        raise StateFileError(f"corrupt state record: {type(exc).__name__}: {exc}") from exc
    return dataclasses.replace(snap, fleet=_measured_afresh(snap.fleet))


def write(path: Path, snap: Snapshot, wall_time: float) -> None:
    """Write the record of ``snap`` atomically."""
    atomic_write(path, json.dumps(to_record(snap, wall_time)))


def read(path: Path) -> Snapshot:
    """The recorded Snapshot; StateFileError when missing or unusable."""
    try:
        if path.stat().st_size > MAX_BYTES:
            raise StateFileError(f"{path} is {path.stat().st_size} bytes, more than a state record ({MAX_BYTES})")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise StateFileError(f"no state file at {path}") from exc
    except OSError as exc:
        raise StateFileError(f"cannot read {path}: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise StateFileError(f"{path} is not text (byte {exc.start} is not UTF-8)") from exc
    try:
        rec = json.loads(text)
    except json.JSONDecodeError as exc:
        raise StateFileError(f"{path} is not JSON ({exc.msg} at line {exc.lineno})") from exc
    except RecursionError as exc:
        raise StateFileError(f"{path} is nested too deeply to be a state record") from exc
    if not isinstance(rec, dict):
        raise StateFileError(f"{path} does not hold a state record")
    try:
        return from_record(rec)
    except RecursionError as exc:
        raise StateFileError(f"{path} is nested too deeply to be a state record") from exc
