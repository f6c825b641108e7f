"""Mode rules: every bad request gets a reason; accepted ones tile the swath and the area."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission_manager.core.coverage import SweepFrame
from mission_manager.core.errors import InspectionRejected
from mission_manager.core.formation import footprint_intervals
from mission_manager.core.modes import (
    InspectionRequest,
    LeaderProgress,
    MissionContext,
    Mode,
    Supervisor,
    plan_inspection,
)

from conftest import PAPER_CAMERA, rectangle

L = 500.0
# Lane 0 flies +x along y = 250; F's +x (right of travel) is -y.
FRAME = SweepFrame(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]))


def context(**kw) -> MissionContext:
    base = dict(polygon=rectangle(3000, 1500), frame=FRAME, camera=PAPER_CAMERA, fleet_size=7, swath=L)
    base.update(kw)
    return MissionContext(**base)


def progress(along: float = 500.0, lane: int = 0, finished: bool = False) -> LeaderProgress:
    return LeaderProgress(0.0, along, -250.0 - 500.0 * lane, 1 if lane % 2 == 0 else -1, lane, 0.0, finished)


def cover_check(insp, d: float, length: float) -> None:
    """The line covers the swath and the area with no gap; the assigned UAVs cover the area."""
    iv = footprint_intervals(insp.layout.targets, L, insp.side)
    assert np.allclose(iv[1:, 0], iv[:-1, 1])
    lo, hi = iv[0, 0], iv[-1, 1]
    assert lo <= min(-L / 2, d - length / 2) + 1e-9 and hi >= max(L / 2, d + length / 2) - 1e-9
    a = iv[insp.layout.assigned]
    assert a[0, 0] == pytest.approx(d - length / 2) and a[-1, 1] == pytest.approx(d + length / 2)


def test_paper_case_area_beyond_swath_edge():
    # Centre 220 m right of the lane centre: the 135 m area reaches past the swath edge (250 m).
    insp = plan_inspection(InspectionRequest((1500.0, 30.0), 135.0, count=5), context(), progress(), 1)
    assert insp.side == 1 and insp.offset == pytest.approx(220.0)
    assert insp.assigned_ids == (3, 4, 5, 6, 7)
    assert insp.layout.targets[2:] == pytest.approx(27.0)
    assert insp.gsd(PAPER_CAMERA)[2:] * 1000 == pytest.approx(14.06, abs=0.01)
    # eq. (9): l_alpha = d + (L - l_insp)/2 = 220 + 182.5, split over the 2 unassigned.
    assert insp.layout.targets[:2].sum() == pytest.approx(402.5)
    cover_check(insp, 220.0, 135.0)


def test_left_side_assigns_the_low_ids():
    insp = plan_inspection(
        InspectionRequest((1500.0, 470.0), 135.0, agent_ids=(1, 2, 3, 4, 5)), context(), progress(), 1
    )
    assert insp.side == -1 and insp.assigned_ids == (1, 2, 3, 4, 5)
    cover_check(insp, -220.0, 135.0)


def test_gap_rule_area_inside_swath_keeps_unassigned_on_both_sides():
    insp = plan_inspection(InspectionRequest((1500.0, 200.0), 135.0, count=5), context(), progress(), 1)
    assert insp.layout.assigned.tolist() == [False, True, True, True, True, True, False]
    cover_check(insp, 50.0, 135.0)
    iv = footprint_intervals(insp.layout.targets, L, insp.side)
    assert iv[0, 0] == pytest.approx(-250.0) and iv[-1, 1] == pytest.approx(250.0)


def test_paper_rule_leaves_the_gap_the_gap_rule_closes():
    insp = plan_inspection(InspectionRequest((1500.0, 200.0), 135.0, count=5), context(gap_rule=False), progress(), 1)
    iv = footprint_intervals(insp.layout.targets, L, insp.side)
    assert iv[-1, 1] == pytest.approx(50.0 + 67.5) and iv[-1, 1] < L / 2  # gap of 132.5 m


@pytest.mark.parametrize(
    ("request_", "ctx", "prog", "reason"),
    [
        (InspectionRequest((1500, 30), 135, count=7), {}, {}, "all 7 UAVs"),
        (InspectionRequest((1500, 30), 135, agent_ids=(1, 2, 3, 4, 5, 6, 7)), {}, {}, "all 7 UAVs"),
        (InspectionRequest((1500, 30), 135, agent_ids=(6, 8)), {}, {}, "unknown"),
        (InspectionRequest((1500, 30), 135, agent_ids=(4, 6, 7)), {}, {}, "not contiguous"),
        (InspectionRequest((1500, 30), 135, agent_ids=(7, 7)), {}, {}, "twice"),
        (InspectionRequest((1500, 30), 135, agent_ids=(2, 3, 4, 5, 6)), {}, {}, "inspection side"),
        (InspectionRequest((1500, 30), 0.0, count=5), {}, {}, "length"),
        (InspectionRequest((1500, 30), -5.0, count=5), {}, {}, "length"),
        (InspectionRequest((1500, 30), math.nan, count=5), {}, {}, "length"),
        (InspectionRequest((1500, 30), math.inf, count=5), {}, {}, "length"),
        (InspectionRequest((math.nan, 30), 135, count=5), {}, {}, "not finite"),
        (InspectionRequest((1500, 30), 600, count=5), {}, {}, "swath"),
        (InspectionRequest((4000, 30), 135, count=5), {}, {}, "outside the surveillance area"),
        (InspectionRequest((1500, 1200), 135, count=5), {}, {}, "current lane"),
        (InspectionRequest((300, 30), 135, count=5), {}, {"along": 500.0}, "no longer ahead"),
        (InspectionRequest((1500, 30), 135, count=0), {}, {}, "nobody to assign"),
        (InspectionRequest((1500, 30), 135, count=5), {"max_altitude": 120.0}, {}, "above limits.max_altitude"),
        (InspectionRequest((1500, 30), 135, count=5), {"min_altitude": 40.0}, {}, "below limits.min_altitude"),
        (InspectionRequest((1500, 200), 135, count=6), {}, {}, "needs 2"),
    ],
)
def test_every_bad_request_rejected_with_reason(request_, ctx, prog, reason):
    with pytest.raises(InspectionRejected, match=reason):
        plan_inspection(request_, context(**ctx), progress(**prog), 1)


def test_supervisor_lifecycle():
    sup = Supervisor(context())
    req = InspectionRequest((1500.0, 30.0), 135.0, count=5)
    with pytest.raises(InspectionRejected, match="no mission"):
        sup.request(req, progress())
    assert sup.last_rejection.startswith("no mission")
    sup.start()
    assert sup.mode is Mode.SURVEILLANCE
    sup.request(req, progress(500.0))
    assert sup.mode is Mode.INSPECTION and sup.layout.assigned.sum() == 5 and sup.last_rejection == ""
    with pytest.raises(InspectionRejected, match="still running"):
        sup.request(req, progress(600.0))
    assert sup.mode is Mode.INSPECTION  # a rejection changes nothing
    sup.update(progress(1560.0))  # over the area: still inspecting
    assert sup.mode is Mode.INSPECTION
    sup.update(progress(1568.0))  # past the far edge (1567.5)
    assert sup.mode is Mode.SURVEILLANCE and not sup.layout.assigned.any()
    assert sup.layout.targets == pytest.approx(L / 7)
    sup.request(InspectionRequest((2500.0, 30.0), 135.0, count=5), progress(1600.0))
    assert "cancelled" in sup.cancel() and sup.mode is Mode.SURVEILLANCE
    assert sup.cancel() == "no inspection is running"
    sup.update(progress(2990.0, finished=True))
    assert sup.mode is Mode.COMPLETE
    with pytest.raises(InspectionRejected, match="complete"):
        sup.request(req, progress(100.0))


def test_lead_distance_delays_the_transition():
    sup = Supervisor(context(lead_distance=200.0))
    sup.start()
    sup.request(InspectionRequest((1500.0, 30.0), 135.0, count=5), progress(500.0))
    assert sup.mode is Mode.INSPECTION and not sup.layout.assigned.any()  # still surveillance layout
    sup.update(progress(1250.0))  # 182.5 m before the near edge
    assert sup.layout.assigned.sum() == 5


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-200, 3200),
    st.floats(-200, 1700),
    st.floats(-10, 520),
    st.one_of(st.tuples(st.integers(0, 9)), st.lists(st.integers(0, 9), max_size=8).map(tuple)),
    st.booleans(),
)
def test_random_requests_either_rejected_or_gap_free(x, y, length, ids, by_count):
    req = InspectionRequest((x, y), length, agent_ids=() if by_count else ids, count=ids[0] if by_count and ids else 0)
    try:
        insp = plan_inspection(req, context(), progress(), 1)
    except InspectionRejected as exc:
        assert str(exc)
        return
    cover_check(insp, insp.offset, length)
    assert 1 <= len(insp.assigned_ids) < 7
