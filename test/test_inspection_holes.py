"""Inspections that would image nothing are refused with their codes (issue 20, item 6), on
config/nofly.yaml with the inputs that were accepted before: a square inside the no-fly hole
(IN_HOLE) and a square past the end of a lane the hole's margin cuts (EMPTY_WINDOW); a square
beside the hole that breaks neither rule is accepted."""

import numpy as np
import pytest

from mission_manager.core.execution.supervisor import MissionSupervisor, SupervisorSettings
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.plan import plan_mission
from mission_manager.errors import InspectionRejected, Rejection

from dds import ROOT
from factories import load

AT = 307.0  # [s] node time: the leader on lane 1, heading for the hole's side of the field


@pytest.fixture(scope="module")
def sup():
    plan = plan_mission(mission_config(load_parameters(ROOT / "config" / "nofly.yaml")))
    s = MissionSupervisor(SupervisorSettings(), 0.0)
    load(s, plan.flight, 1.0)
    s.execute(1.0)
    for t in np.arange(1.05, AT + 1e-9, 2.0):
        s.update(float(t))
    return s


def rule_of(sup, request: InspectionRequest) -> Rejection:
    before = sup.state
    try:
        sup.request(request, AT)
    except InspectionRejected as exc:
        assert sup.state.inspection is None and sup.state.inspections == before.inspections
        return exc.rule
    sup.cancel(AT + 0.1)
    return Rejection.ACCEPTED


@pytest.mark.parametrize(
    "request_",
    [
        InspectionRequest((1305.9, 486.9), 79.6, agent_ids=(2, 3)),  # the inputs, accepted before
        InspectionRequest((1150.0, 600.0), 100.0, count=2),
    ],
)
def test_a_square_inside_the_no_fly_hole_is_refused_in_hole(sup, request_):
    assert rule_of(sup, request_) is Rejection.IN_HOLE


def test_a_square_past_the_end_of_the_lane_the_margin_cuts_is_refused_empty_window(sup):
    # beside the hole's west edge (outside it), where the lane has already stopped for the margin
    assert rule_of(sup, InspectionRequest((960.0, 500.0), 30.0, count=1)) is Rejection.EMPTY_WINDOW


def test_a_square_beside_the_hole_on_the_flown_lane_is_accepted(sup):
    assert rule_of(sup, InspectionRequest((1420.0, 500.0), 30.0, count=1)) is Rejection.ACCEPTED


def test_the_codes_are_the_services():
    from formation_msgs.srv import RequestInspection

    assert RequestInspection.Response.CODE_IN_HOLE == Rejection.IN_HOLE
    assert RequestInspection.Response.CODE_EMPTY_WINDOW == Rejection.EMPTY_WINDOW


def test_the_vectorised_camera_centres_are_the_formation_laws_at_every_instant():
    """camera_centres_xy (the no-fly check's, all instants at once) against formation_offsets
    evaluated one instant at a time: a plan with fitted cells and turns (a narrower line, other
    axes) and one without."""
    from mission_manager.core.execution.reference import camera_centres_xy, formation_offsets

    from dds import TEST_DIR

    for name in (TEST_DIR / "config" / "corridor_short.yaml", TEST_DIR / "config" / "turning_short.yaml"):
        f = plan_mission(mission_config(load_parameters(name))).flight
        n = f.geometry.fleet_size
        taus = np.linspace(0.0, f.duration, 301)
        rng = np.random.default_rng(3)
        for side in (-1, 0, 1):
            lengths = f.geometry.swath / n * rng.uniform(0.5, 1.5, n)
            got = camera_centres_xy(f, taus, lengths, side)
            want = np.array(
                [formation_offsets(f, float(t), lengths, np.zeros(n, bool), side).positions[:, :2] for t in taus]
            )
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
