"""Inspection rules (SPEC section 5): every rule refuses with its own code a request that breaks
only that rule; accepted layouts tile the swath and the area (the paper's Tables II / IV)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission_manager.core.coverage.lanes import SweepFrame
from mission_manager.core.execution.snapshot import Mode
from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
from mission_manager.core.formation.inspection import InspectionRequest, inspection_area
from mission_manager.core.formation.law import footprint_intervals, inspection_layout
from mission_manager.core.formation.progress import LeaderProgress, ahead_of
from mission_manager.core.mission.envelope import Envelope
from mission_manager.errors import InspectionRejected, Rejection

from conftest import PAPER_CAMERA, rectangle
from factories import load, mission, run, supervisor

L = 500.0
# Lane 0 flies +x along y = 250; F's +x (right of travel) is -y.
FRAME = SweepFrame(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, -1.0]))
POLY = rectangle(3000, 1500)


def progress(along: float = 500.0, lane: int = 0) -> LeaderProgress:
    return LeaderProgress(0.0, along, -250.0 - 500.0 * lane, 1 if lane % 2 == 0 else -1, lane, 0.0)


def layout_of(request: InspectionRequest, gap_rule: bool = True, prog: LeaderProgress | None = None):
    area = inspection_area(request, POLY, FRAME, prog or progress(), L)
    return area, inspection_layout(area.offset, area.length, 7, L, request.agent_ids, request.count, gap_rule)


def cover_check(layout, d: float, length: float) -> None:
    """The line covers the swath and the area with no gap; the assigned UAVs cover the area."""
    iv = footprint_intervals(layout.targets, L, layout.side)
    assert np.allclose(iv[1:, 0], iv[:-1, 1])
    lo, hi = iv[0, 0], iv[-1, 1]
    assert lo <= min(-L / 2, d - length / 2) + 1e-9 and hi >= max(L / 2, d + length / 2) - 1e-9
    a = iv[layout.assigned]
    assert a[0, 0] == pytest.approx(d - length / 2) and a[-1, 1] == pytest.approx(d + length / 2)


def test_paper_case_area_beyond_swath_edge():
    # Centre 220 m right of the lane centre: the 135 m area reaches past the swath edge (250 m).
    area, layout = layout_of(InspectionRequest((1500.0, 30.0), 135.0, count=5))
    assert area.side == 1 and area.offset == pytest.approx(220.0)
    assert np.flatnonzero(layout.assigned).tolist() == [2, 3, 4, 5, 6]
    assert layout.targets[2:] == pytest.approx(27.0)
    assert PAPER_CAMERA.gsd(layout.targets[2:]) * 1000 == pytest.approx(14.06, abs=0.01)  # Table IV
    # eq. (9): l_alpha = d + (L - l_insp)/2 = 220 + 182.5, split over the 2 unassigned.
    assert layout.targets[:2].sum() == pytest.approx(402.5)
    cover_check(layout, 220.0, 135.0)


def test_left_side_assigns_the_low_ids():
    area, layout = layout_of(InspectionRequest((1500.0, 470.0), 135.0, agent_ids=(1, 2, 3, 4, 5)))
    assert area.side == -1 and np.flatnonzero(layout.assigned).tolist() == [0, 1, 2, 3, 4]
    cover_check(layout, -220.0, 135.0)


def test_gap_rule_area_inside_swath_keeps_unassigned_on_both_sides():
    _, layout = layout_of(InspectionRequest((1500.0, 200.0), 135.0, count=5))
    assert layout.assigned.tolist() == [False, True, True, True, True, True, False]
    cover_check(layout, 50.0, 135.0)
    iv = footprint_intervals(layout.targets, L, layout.side)
    assert iv[0, 0] == pytest.approx(-250.0) and iv[-1, 1] == pytest.approx(250.0)


def test_paper_rule_leaves_the_gap_the_gap_rule_closes():
    _, layout = layout_of(InspectionRequest((1500.0, 200.0), 135.0, count=5), gap_rule=False)
    iv = footprint_intervals(layout.targets, L, layout.side)
    assert iv[-1, 1] == pytest.approx(50.0 + 67.5) and iv[-1, 1] < L / 2  # gap of 132.5 m


# One request per rule, each breaking only that rule (the others hold for it).
RULES = [
    (Rejection.ALL_ASSIGNED, InspectionRequest((1500, 30), 135, count=7), {}),
    (Rejection.ALL_ASSIGNED, InspectionRequest((1500, 30), 135, agent_ids=(1, 2, 3, 4, 5, 6, 7)), {}),
    (Rejection.UNKNOWN_IDS, InspectionRequest((1500, 30), 135, agent_ids=(6, 7, 8)), {}),  # 8 unknown, 6-7 fine
    (Rejection.NOT_CONTIGUOUS, InspectionRequest((1500, 30), 135, agent_ids=(4, 6, 7)), {}),
    (Rejection.DUPLICATE_IDS, InspectionRequest((1500, 30), 135, agent_ids=(7, 7)), {}),
    (Rejection.WRONG_SIDE, InspectionRequest((1500, 30), 135, agent_ids=(2, 3, 4, 5, 6)), {}),
    (Rejection.NO_FAR_SIDE, InspectionRequest((1500, 200), 135, agent_ids=(1, 2, 3)), {}),
    (Rejection.NEAR_SIDE_UNCOVERED, InspectionRequest((1500, 200), 135, agent_ids=(5, 6, 7)), {}),
    (Rejection.NEAR_SIDE_UNCOVERED, InspectionRequest((1500, 200), 135, count=6), {}),
    (Rejection.INVALID_VALUE, InspectionRequest((1500, 30), 0.0, count=5), {}),
    (Rejection.INVALID_VALUE, InspectionRequest((1500, 30), -5.0, count=5), {}),
    (Rejection.INVALID_VALUE, InspectionRequest((1500, 30), math.nan, count=5), {}),
    (Rejection.INVALID_VALUE, InspectionRequest((1500, 30), math.inf, count=5), {}),
    (Rejection.INVALID_VALUE, InspectionRequest((math.nan, 30), 135, count=5), {}),
    (Rejection.TOO_LONG, InspectionRequest((1500, 30), 600, count=5), {}),
    (Rejection.OUTSIDE_AREA, InspectionRequest((4000, 30), 135, count=5), {}),
    (Rejection.NOT_ON_LANE, InspectionRequest((1500, 1200), 135, count=5), {}),
    (Rejection.NOT_AHEAD, InspectionRequest((300, 30), 135, count=5), {"along": 500.0}),
    (Rejection.NONE_ASSIGNED, InspectionRequest((1500, 30), 135, count=0), {}),
]


@pytest.mark.parametrize(("rule", "request_", "prog"), RULES, ids=[f"{r[0].name}-{i}" for i, r in enumerate(RULES)])
def test_every_bad_request_refused_with_its_code(rule, request_, prog):
    with pytest.raises(InspectionRejected) as info:
        layout_of(request_, prog=progress(**prog))
    assert info.value.rule is rule, str(info.value)


def test_the_unknown_id_rule_is_tested_on_its_own():
    """An unknown id in an otherwise valid block: the id rule answers, not the swath rule."""
    with pytest.raises(InspectionRejected) as info:
        layout_of(InspectionRequest((1500, 30), 135, agent_ids=(42,)))
    assert info.value.rule is Rejection.UNKNOWN_IDS


@pytest.mark.parametrize(
    ("rule", "envelope"),
    [
        # The small mission flies at 52.1 m (20.83 mm/px) in surveillance.
        (Rejection.ABOVE_MAX_ALTITUDE, Envelope(max_altitude=90.0)),
        (Rejection.BELOW_MIN_ALTITUDE, Envelope(min_altitude=30.0, max_altitude=120.0)),
        (Rejection.ABOVE_MAX_GSD, Envelope(max_altitude=120.0, max_gsd=0.030)),
    ],
)
def test_envelope_rules_refuse_with_their_code_through_the_supervisor(rule, envelope):
    """The paper's request on a plan whose envelope breaks only one bound for its layout."""
    plan = mission(
        **{
            "limits.min_altitude": envelope.min_altitude,
            "limits.max_altitude": envelope.max_altitude,
            "quality.max_gsd": envelope.max_gsd,
        }
    )
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 20.0)
    f = sup.positions(20.0).mean(axis=0)
    prog = sup.progress(20.0)
    centre = ahead_of(f[0], f[1], prog.formation_yaw, prog.lane, 800.0, 80.0)
    # 3 assigned at 20 m each (26 m), 2 unassigned at 75 m (97.7 m, 39 mm/px) in the small mission.
    with pytest.raises(InspectionRejected) as info:
        sup.request(InspectionRequest(centre, 60.0, count=3), 20.0)
    assert info.value.rule is rule, str(info.value)
    assert sup.last_rejection_code == int(rule) and sup.inspection is None and sup.mode is Mode.SURVEILLANCE


def test_supervisor_rules_no_mission_busy_and_too_close():
    sup = MissionSupervisor(SupervisorSettings(), 0.0)
    with pytest.raises(InspectionRejected) as info:
        sup.request(InspectionRequest((100, 30), 60, count=3), 1.0)
    assert info.value.rule is Rejection.NO_MISSION
    load(sup, mission().flight, 1.0)
    sup.execute(2.0)
    run(sup, 2.0, 20.0)
    f = sup.positions(20.0).mean(axis=0)
    prog = sup.progress(20.0)
    far = ahead_of(f[0], f[1], prog.formation_yaw, prog.lane, 800.0, 80.0)
    near = ahead_of(f[0], f[1], prog.formation_yaw, prog.lane, 60.0, 80.0)
    with pytest.raises(InspectionRejected) as info:
        sup.request(InspectionRequest(near, 60.0, count=3), 20.0)
    assert info.value.rule is Rejection.TOO_CLOSE and "earlier" in str(info.value)
    acc = sup.request(InspectionRequest(far, 60.0, count=3), 20.0)
    assert acc.inspection.transition_start >= sup.tau(20.0)
    with pytest.raises(InspectionRejected) as info:
        sup.request(InspectionRequest(far, 60.0, count=3), 20.5)
    assert info.value.rule is Rejection.BUSY


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-200, 3200),
    st.floats(-200, 1700),
    st.floats(-10, 520),
    st.one_of(st.tuples(st.integers(0, 9)), st.lists(st.integers(0, 9), max_size=8).map(tuple)),
    st.booleans(),
)
def test_random_requests_either_refused_with_a_code_or_gap_free(x, y, length, ids, by_count):
    req = InspectionRequest((x, y), length, agent_ids=() if by_count else ids, count=ids[0] if by_count and ids else 0)
    try:
        area, layout = layout_of(req)
    except InspectionRejected as exc:
        assert str(exc) and exc.rule is not Rejection.ACCEPTED
        return
    cover_check(layout, area.offset, length)
    assert 1 <= layout.assigned.sum() < 7
