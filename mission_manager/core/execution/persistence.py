"""The execution state file (``mission.state_file``): a Snapshot as JSON, written atomically
(temporary file, fsync, rename) so a crash mid-write leaves the previous record intact, and read
back with a clear error for anything that is not a record of ours."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..formation.join import Join
from ..formation.law import Layout
from ..formation.transition import LayoutTransition, Profile
from .clock import MissionClock
from .snapshot import FleetStatus, Inspection, Mode, Phase, Snapshot, TransitionMode

VERSION = 1
MAX_BYTES = 1 << 22  # [B] a record of a fleet of hundreds is far smaller: anything larger is not one


class StateFileError(ValueError):
    """A state file that cannot be used (missing, unreadable, corrupt, another version)."""


def _arr(a: np.ndarray | None) -> list | None:
    return None if a is None else np.asarray(a, dtype=float).tolist()


def _num(x: float) -> float | str:
    """JSON has no infinity: write it as a string."""
    return x if np.isfinite(x) else ("inf" if x > 0 else "-inf")


def _fl(x: Any) -> float:
    return float(x)


def to_record(snap: Snapshot, wall_time: float) -> dict[str, Any]:
    c = snap.clock
    out: dict[str, Any] = {
        "version": VERSION,
        "wall_time": wall_time,
        "stamp": snap.stamp,
        "phase": snap.phase.name,
        "mode": snap.mode.name,
        "reason": snap.reason,
        "plan_id": snap.plan_id,
        "duration": snap.duration,
        "lane": snap.lane,
        "clock": [c.start, c.mission_time, c.rate_from, c.rate_to, c.ramp, _num(c.limit)],
        "hold": _arr(snap.hold),
        "join": None,
        "join_mission_time": snap.join_mission_time,
        "transition": None,
        "transition_mode": snap.transition_mode.name,
        "inspection": None,
        "inspections": snap.inspections,
        "revision": snap.revision,
        "fleet": None,
    }
    if snap.fleet is not None:
        out["fleet"] = {"active": [bool(a) for a in snap.fleet.active], "lost_hold": _arr(snap.fleet.lost_hold)}
    if snap.join is not None:
        j = snap.join
        out["join"] = {
            "start": _arr(j.start),
            "goal": _arr(j.goal),
            "layers": _arr(j.layers),
            "durations": _arr(j.durations),
            "via": _arr(j.corners),
        }
    if snap.transition is not None:
        tr, p = snap.transition, snap.transition.profile
        out["transition"] = {
            "from": _arr(tr.lengths_from),
            "to": _arr(tr.lengths_to),
            "assigned": [bool(a) for a in tr.assigned],
            "side": int(tr.side),
            "profile": [p.start, p.value, p.rate, p.target, _num(p.max_rate), _num(p.max_accel)],
        }
    if snap.inspection is not None:
        i = snap.inspection
        out["inspection"] = {
            "id": i.id,
            "center": _arr(i.center),
            "length": i.length,
            "side": i.side,
            "offset": i.offset,
            "assigned_ids": list(i.assigned_ids),
            "lane": i.lane,
            "targets": _arr(i.layout.targets),
            "assigned": [bool(a) for a in i.layout.assigned],
            "near_time": _num(i.near_time),
            "far_time": _num(i.far_time),
            "transition_start": _num(i.transition_start),
            "transition_end": _num(i.transition_end),
            "back": [_num(i.back_rate), _num(i.back_accel)],
        }
    return out


def _fleet(rec: dict[str, Any] | None) -> FleetStatus | None:
    """Who was in the line and where the others held (health is measured afresh)."""
    if rec is None:
        return None
    active = np.array(rec["active"], dtype=bool)
    hold = np.array(rec["lost_hold"], dtype=float).reshape(len(active), 3)
    return FleetStatus(active, hold, np.zeros(len(active), np.uint8), ("",) * len(active), False)


def from_record(rec: dict[str, Any]) -> Snapshot:
    """The Snapshot of a record; raises StateFileError saying what is wrong."""
    try:
        if rec.get("version") != VERSION:
            raise StateFileError(f"state file version {rec.get('version')!r}, expected {VERSION}")
        join = None
        if rec["join"] is not None:
            j = rec["join"]
            via = np.array(j.get("via", []), dtype=float)  # absent in records from before routed joins
            join = Join(
                np.array(j["start"]),
                np.array(j["goal"]),
                np.array(j["layers"]),
                np.array(j["durations"]),
                via.reshape(-1, len(j["start"]), 2) if via.size else None,
            )
        transition = None
        if rec["transition"] is not None:
            tr = rec["transition"]
            transition = LayoutTransition(
                np.array(tr["from"]),
                np.array(tr["to"]),
                np.array(tr["assigned"], dtype=bool),
                int(tr["side"]),
                Profile(*(_fl(v) for v in tr["profile"])),
            )
        inspection = None
        if rec["inspection"] is not None:
            i = rec["inspection"]
            inspection = Inspection(
                id=int(i["id"]),
                center=np.array(i["center"]),
                length=float(i["length"]),
                side=int(i["side"]),
                offset=float(i["offset"]),
                assigned_ids=tuple(int(a) for a in i["assigned_ids"]),
                lane=int(i["lane"]),
                layout=Layout(np.array(i["targets"]), np.array(i["assigned"], dtype=bool), int(i["side"])),
                near_time=_fl(i["near_time"]),
                far_time=_fl(i["far_time"]),
                transition_start=_fl(i["transition_start"]),
                transition_end=_fl(i["transition_end"]),
                back_rate=_fl(i["back"][0]),
                back_accel=_fl(i["back"][1]),
            )
        return Snapshot(
            stamp=float(rec["stamp"]),
            phase=Phase[rec["phase"]],
            mode=Mode[rec["mode"]],
            reason=str(rec["reason"]),
            plan_id=str(rec["plan_id"]),
            duration=float(rec["duration"]),
            lane=int(rec["lane"]),
            clock=MissionClock(*(_fl(v) for v in rec["clock"])),
            hold=None if rec["hold"] is None else np.array(rec["hold"]),
            join=join,
            join_mission_time=float(rec["join_mission_time"]),
            transition=transition,
            transition_mode=TransitionMode[rec["transition_mode"]],
            inspection=inspection,
            inspections=int(rec["inspections"]),
            revision=int(rec.get("revision", 0)),
            fleet=_fleet(rec.get("fleet")),
        )
    except StateFileError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as exc:
        raise StateFileError(f"corrupt state record: {type(exc).__name__}: {exc}") from exc


def write(path: Path, snap: Snapshot, wall_time: float) -> None:
    """Write the record of ``snap`` atomically."""
    atomic_write(path, json.dumps(to_record(snap, wall_time)))


def atomic_write(path: Path, data: str) -> None:
    """Write atomically: a reader sees the old file or the new one, never half of one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
