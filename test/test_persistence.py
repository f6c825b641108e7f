"""The state file: a snapshot survives the round trip exactly; writes are atomic; anything that
is not a record of ours is refused with a clear error."""

import json

import numpy as np
import pytest

from mission_manager.core.execution import persistence
from mission_manager.core.execution.reference import formation_at
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.demo.geometry import ahead_of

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

    monkeypatch.setattr(persistence.os, "replace", crash)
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
        (json.dumps({"version": 1, "phase": "EXECUTING"}), "corrupt state record"),
    ],
)
def test_bad_files_give_a_clear_error(tmp_path, content, message):
    path = tmp_path / "state.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(persistence.StateFileError, match=message):
        persistence.read(path)
