"""The state file: a snapshot survives the round trip exactly; writes are atomic; anything that
is not a record of ours is refused with a clear error."""

import json
from pathlib import Path

import numpy as np
import pytest

from mission_manager import atomic
from mission_manager.core.execution import persistence
from mission_manager.core.execution.reference import formation_at
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of

from factories import mission, run, supervisor


def busy_snapshot():
    plan = mission()
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f = sup.positions(30.0).mean(axis=0)
    p = sup.progress(30.0)
    sup.request(InspectionRequest(ahead_of(f[0], f[1], p.formation_yaw, p.lane, 800.0, 80.0), 60.0, count=3), 30.0)
    run(sup, 30.0, 60.0)
    sup.pause(60.0)
    return plan, sup.snapshot(61.0)


def test_round_trip_gives_the_same_formation_at_any_time(tmp_path):
    plan, snap = busy_snapshot()
    path = tmp_path / "state.json"
    persistence.write(path, snap, 1234.5)
    back = persistence.read(path)
    assert back.phase is snap.phase and back.plan_id == snap.plan_id and back.revision == snap.revision
    assert back.inspection.assigned_ids == snap.inspection.assigned_ids
    for t in (61.0, 62.5, 64.0, 200.0):
        a = formation_at(plan.flight, snap, t).offsets.positions
        b = formation_at(plan.flight, back, t).offsets.positions
        assert np.array_equal(a, b)


def test_a_failed_write_leaves_the_previous_record(tmp_path, monkeypatch):
    _, snap = busy_snapshot()
    path = tmp_path / "state.json"
    persistence.write(path, snap, 1.0)
    before = path.read_text()

    def crash(*_args, **_kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(atomic.os, "replace", crash)
    with pytest.raises(OSError):
        persistence.write(path, snap, 2.0)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["state.json"]  # no temporary file left


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no state file"),
        ("{not json", "is not JSON"),
        ("[1, 2]", "does not hold a state record"),
        (json.dumps({"version": 99}), "version 99"),
        (json.dumps({"version": 1, "phase": "EXECUTING"}), f"version 1, expected {persistence.VERSION}"),
        (json.dumps({"version": 2, "state": {}, "inspection": None}), f"version 2, expected {persistence.VERSION}"),
        (
            json.dumps({"version": persistence.VERSION, "state": {"phase": 2}, "inspection": None}),
            "corrupt state record",
        ),
    ],
)
def test_bad_files_give_a_clear_error(tmp_path, content, message):
    path = tmp_path / "state.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(persistence.StateFileError, match=message):
        persistence.read(path)


def _record_file(tmp_path, edit=None):
    """A real record of a busy mission, written and edited as a damaged file would be."""
    plan, snap = busy_snapshot()
    path = tmp_path / "state.json"
    persistence.write(path, snap, 1.0)
    if edit is not None:
        rec = json.loads(path.read_text())
        edit(rec)
        path.write_text(json.dumps(rec))
    return plan, path


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe" * 10), "is not text"),
        (lambda p: p.write_text("[" * 200_000 + "]" * 200_000), "nested too deeply"),
        (lambda p: p.write_text(p.read_text()[: len(p.read_text()) // 2]), "is not JSON"),
        (lambda p: p.write_text(""), "is not JSON"),
        (lambda p: p.write_text("garbage"), "is not JSON"),
        (lambda p: (p.unlink(), p.mkdir()), "cannot read"),
        (lambda p: p.write_text(" " * (persistence.MAX_BYTES + 1)), "more than a state record"),
    ],
)
def test_files_that_crashed_the_supervisor_are_refused_with_one_clear_error(tmp_path, damage, message):
    _, path = _record_file(tmp_path)
    damage(path)
    with pytest.raises(persistence.StateFileError, match=message):
        persistence.read(path)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda r: r.update(version=99), "version 99"),
        (lambda r: r["state"].update(phase=9), "corrupt state record"),
        (lambda r: r["state"].update(clock_rate_from=7.0), "corrupt state record"),  # a rate of 7
        (lambda r: r["state"].update(active=[True], lost_positions=[[0.0] * 3] * 5), "active, lost_positions"),
        (lambda r: r["state"].update(layout_to=[1.0, 2.0]), "layout_from and layout_to differ"),
        (lambda r: r["inspection"].pop("layout"), "corrupt state record"),
        (lambda r: r.pop("state"), "corrupt state record"),
    ],
)
def test_records_that_cannot_be_read_back_are_refused(tmp_path, edit, message):
    _, path = _record_file(tmp_path, edit)
    with pytest.raises(persistence.StateFileError, match=message):
        persistence.read(path)


@pytest.mark.parametrize(
    ("edit", "problem"),
    [
        (lambda r: r["state"].update(clock_mission_time=float("nan")), "not finite"),
        (lambda r: r["state"].update(clock_mission_time=1e12), "outside"),
        (lambda r: r["state"].update(clock_mission_time=-500.0), "outside"),
        (lambda r: r["state"].update(hold_positions=[[0.0, 0.0, 0.0]] * 2), "the hold has shape (2, 3)"),
        (lambda r: r["state"].update(lost_positions=[[float("nan")] * 3] * 5), "the lost UAVs' holds is not finite"),
        (lambda r: r["state"].update(layout_to=[float("nan")] * 5), "the layout's lengths"),
    ],
)
def test_records_with_values_out_of_their_domain_are_not_taken_back(tmp_path, edit, problem):
    from mission_manager.core.execution.restore import record_problem

    plan, path = _record_file(
        tmp_path, lambda r: (r["state"].update(active=[True] * 5, lost_positions=[[0.0] * 3] * 5), edit(r))
    )
    record = persistence.read(path)
    assert problem in (record_problem(record, plan.flight) or "")


def test_a_sound_record_has_no_problem(tmp_path):
    from mission_manager.core.execution.restore import record_problem

    plan, path = _record_file(tmp_path)
    assert record_problem(persistence.read(path), plan.flight) is None


def test_the_record_is_the_mission_states_fields_exactly_and_strict_json(tmp_path):
    """One field list: the record's state holds every MissionState field and nothing else, the
    file is JSON a strict reader takes (no Infinity or NaN tokens), and the inspection's
    bookkeeping is every Inspection field the message does not carry."""
    import dataclasses

    from formation_msgs.msg import MissionState
    from mission_manager.core.execution.fields import INSPECTION_IN_MESSAGE
    from mission_manager.core.execution.snapshot import Inspection

    _, path = _record_file(tmp_path)

    def refuse(token):
        raise AssertionError(f"non-standard JSON token {token}")

    rec = json.loads(path.read_text(), parse_constant=refuse)
    assert set(rec) == {"version", "wall_time", "state", "inspection"}
    assert set(rec["state"]) == set(MissionState.get_fields_and_field_types())
    in_message = set(INSPECTION_IN_MESSAGE)
    assert in_message <= {f.name for f in dataclasses.fields(Inspection)}
    assert set(rec["inspection"]) == {f.name for f in dataclasses.fields(Inspection)} - in_message
    assert set(INSPECTION_IN_MESSAGE.values()) <= set(rec["state"])


def test_the_file_and_the_message_carry_the_same_fields_for_the_same_snapshot():
    """Both copies are one codec: the message's fields, read back, equal the record's state
    (times to the nanosecond the message keeps)."""
    from mission_manager.core.execution.fields import to_fields
    from mission_manager.ros import mission_state as ms

    _, snap = busy_snapshot()
    record = persistence.to_record(snap, 1.0)["state"]
    from_message = ms.msg_fields(ms.snapshot_to_msg(snap))
    assert set(record) == set(from_message)
    for name, value in to_fields(snap).items():
        got = from_message[name]
        if isinstance(value, float):
            assert got == pytest.approx(value, rel=0, abs=1e-6 if name in ("header", "clock_start") else 0.0), name
        else:
            assert np.array_equal(np.asarray(got, dtype=object), np.asarray(value, dtype=object)) or got == value, name


def test_only_the_writes_that_record_a_change_are_synced(tmp_path, monkeypatch):
    """A record written with ``sync`` is on the disk before it replaces the old one; the
    periodic ones (the clock moving on) are not synced, and are still written whole."""
    synced = []
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: synced.append(fd))
    path = tmp_path / "state.json"
    atomic.atomic_write(path, '{"a": 1}', sync=False)
    assert json.loads(path.read_text()) == {"a": 1} and synced == []
    atomic.atomic_write(path, '{"a": 2}')
    assert json.loads(path.read_text()) == {"a": 2} and len(synced) == 1


def test_bytes_are_written_whole_in_one_step(tmp_path, monkeypatch):
    """The monitor's .npz record (bytes), as its summaries: the file appears whole, in one
    rename (a reader polling for the monitor's summary once read it empty, mid-write:
    test_frames_dds); a failed write leaves the old file (test_a_failed_write_...)."""
    path = tmp_path / "monitor.npz"
    atomic.atomic_write(path, b"\x00old", sync=False)
    renames = []
    real_replace = atomic.os.replace
    monkeypatch.setattr(atomic.os, "replace", lambda a, b: (renames.append(Path(a).read_bytes()), real_replace(a, b)))
    atomic.atomic_write(path, b"\x00\xffnew" * 1000, sync=False)
    assert renames == [b"\x00\xffnew" * 1000] and path.read_bytes() == renames[0]
    assert sorted(tmp_path.iterdir()) == [path]


def test_the_writer_keeps_the_newest_text_and_syncs_it_if_any_it_replaced_asked_to(tmp_path):
    """Texts handed over while one is written are replaced by the newest; the one written in
    their place carries a change one of them recorded, so it is synced."""
    import threading

    from mission_manager.ros.files import LatestWriter

    writes: list[tuple[str, bool]] = []
    first, release = threading.Event(), threading.Event()

    def write(path, text, sync):
        writes.append((text, sync))
        first.set()
        release.wait(5.0)

    w = LatestWriter(tmp_path / "state.json", write, lambda exc: None)
    w.submit("1", sync=False)
    assert first.wait(5.0)  # "1" is being written: the next ones wait
    w.submit("2", sync=True)  # a change
    w.submit("3", sync=False)  # the clock moving on, replacing it
    release.set()
    assert w.flush(5.0)
    assert writes == [("1", False), ("3", True)]
    w.submit("4", sync=False)
    assert w.flush(5.0) and writes[-1] == ("4", False)
