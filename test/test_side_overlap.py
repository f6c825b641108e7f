"""Side overlap (SPEC section 13, ``quality.side_overlap`` = s): neighbouring footprints overlap
by s of their length in the line and between lanes; L stays the lane spacing, so every UAV
flies 1 / (1 - s) higher; s = 0 is the paper to the bit. Checked against closed forms and the
exact intervals of the published positions and footprints, through an inspection's two
transitions and a line re-formed around a lost UAV."""

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from mission_manager.core.execution.reference import formation_at
from mission_manager.core.formation import law as formation
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.core.mission.camera import LineCamera
from mission_manager.core.planning.config import mission_config
from mission_manager.errors import AboveMaxAltitude, ErrorCode, InspectionRejected, InvalidQuality, MissionError
from mission_manager.nodes.coverage_monitor import required_gsd

from conftest import PAPER_CAMERA
from factories import SMALL, mission, run, supervisor


def across_intervals(positions: np.ndarray, lengths: np.ndarray, yaw: float, origin: np.ndarray) -> np.ndarray:
    """[lo, hi] across track (N, 2) of every footprint, from the camera centres and lengths."""
    x = (positions[:, :2] - origin[:2]) @ formation.across_axis(yaw)
    return np.stack([x - 0.5 * lengths, x + 0.5 * lengths], axis=1)


def overlaps(iv: np.ndarray) -> np.ndarray:
    """How much each footprint overlaps the next one in the line (negative: a gap)."""
    return iv[:-1, 1] - iv[1:, 0]


def test_zero_overlap_is_the_paper_to_the_bit():
    plan, same = mission(), mission(**{"quality.side_overlap": 0.0})
    assert same.flight.plan_id == plan.flight.plan_id
    assert np.array_equal(same.flight.reference.polynomial.coefficients, plan.flight.reference.polynomial.coefficients)
    line, shares = LineCamera(PAPER_CAMERA), np.array([40.0, 37.3, 1e-3, 512.25])
    for name in ("altitude", "footprint_width", "gsd"):
        assert np.array_equal(getattr(line, name)(shares), getattr(PAPER_CAMERA, name)(shares)), name
    assert np.array_equal(line.footprint(shares), shares)


@pytest.mark.parametrize("s", [0.3, 0.6])
def test_surveillance_footprints_overlap_by_s_in_the_line_and_between_lanes(s):
    """Closed form: footprint l = L / (N (1 - s)) at altitude l / (2 tan(alpha/2)); neighbours
    overlap by s l; the line spans L + s l, so lanes L apart overlap by s l too."""
    plan = mission(**{"quality.side_overlap": s, "limits.max_altitude": 300.0})
    geo = plan.flight.geometry
    L, n = geo.swath, geo.fleet_size
    assert L == SMALL["quality.coverage_length"]  # the lane spacing is unchanged
    l_fp = L / (n * (1.0 - s))
    assert geo.surveillance_altitude == pytest.approx(
        l_fp / (2.0 * math.tan(PAPER_CAMERA.horizontal_fov / 2)), rel=1e-12
    )
    assert geo.surveillance_gsd == pytest.approx(l_fp / PAPER_CAMERA.image_width_px, rel=1e-12)
    assert [a.coverage_length for a in plan.agents] == pytest.approx([l_fp] * n, rel=1e-12)
    sup = supervisor(plan)
    sup.execute(11.0)
    t = run(sup, 11.0, 71.0)  # a minute along the first lane
    f = formation_at(plan.flight, sup.snapshot(t), t)
    sigma = plan.flight.reference.polynomial.evaluate(f.mission_time)[:3]
    iv = across_intervals(f.offsets.positions, f.offsets.lengths, f.offsets.formation_yaw, sigma)
    assert f.offsets.lengths == pytest.approx([l_fp] * n, rel=1e-12)
    assert f.offsets.length_unassigned == pytest.approx(L, rel=1e-12)  # the shares make up L (paper eq. 8)
    from mission_manager.ros import stream

    back, _, _ = stream.msg_to_formation(stream.formation_to_msg(f, t, "p"))
    assert back.offsets.length_unassigned == pytest.approx(L, rel=1e-12)
    assert np.array_equal(back.offsets.lengths, f.offsets.lengths)
    assert overlaps(iv) == pytest.approx([s * l_fp] * (n - 1), abs=1e-6)
    assert iv[0, 0] == pytest.approx(-0.5 * L - 0.5 * s * l_fp, abs=1e-6)  # centred on the lane
    assert iv[-1, 1] == pytest.approx(0.5 * L + 0.5 * s * l_fp, abs=1e-6)
    # the next lane's line, L further across: its first footprint overlaps this one's last by s l
    assert iv[-1, 1] - (iv[0, 0] + L) == pytest.approx(s * l_fp, abs=1e-6)


def test_a_gsd_sets_the_footprint_and_the_lane_spacing_shrinks_by_one_minus_s():
    values = {**SMALL, "quality.coverage_length": 0.0, "quality.gsd": 0.03, "quality.side_overlap": 0.25}
    geo = mission_config(values).geometry
    assert geo.swath == pytest.approx(5 * 0.75 * 0.03 * PAPER_CAMERA.image_width_px, rel=1e-12)
    assert geo.surveillance_gsd == pytest.approx(0.03, rel=1e-12)
    # the coverage monitor's own reading of the same parameters asks for the same GSD
    assert required_gsd(0.0, 0.03, 5, 1920, 0.25) == 0.03
    assert required_gsd(200.0, 0.0, 5, 1920, 0.25) == pytest.approx(200.0 / 5 / 0.75 / 1920, rel=1e-12)


def test_an_overlap_that_lifts_the_line_above_the_envelope_is_refused_with_its_code():
    values = {**SMALL, "quality.side_overlap": 0.5, "limits.max_altitude": 100.0}  # 40 m share: l = 80 m, h = 104 m
    with pytest.raises(AboveMaxAltitude) as info:
        mission_config(values)
    assert info.value.code == ErrorCode.ABOVE_MAX_ALTITUDE
    mission_config({**values, "quality.side_overlap": 0.4})  # l = 66.7 m, h = 86.9 m: within


@pytest.mark.parametrize(("s", "code"), [(0.95, ErrorCode.INVALID_QUALITY), (-0.1, ErrorCode.INVALID_PARAMETER)])
def test_an_overlap_that_is_not_a_fraction_below_095_is_refused_with_its_code(s, code):
    with pytest.raises(MissionError) as info:
        mission_config({**SMALL, "quality.side_overlap": s})
    assert info.value.code == code
    if code == ErrorCode.INVALID_QUALITY:
        assert isinstance(info.value, InvalidQuality)


def sample_inspection(plan, offset: float, count: int, length: float):
    """Every 0.2 s from an inspection's request to after its return: (positions, footprints,
    yaw, sigma, mission time)."""
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f = sup.positions(30.0).mean(axis=0)
    p = sup.progress(30.0)
    centre = ahead_of(f[0], f[1], p.formation_yaw, p.lane, 800.0, offset)
    try:
        insp = sup.request(InspectionRequest(centre, length, count=count), 30.0).inspection
    except InspectionRejected:
        return None  # a request the layout rules refuse (tested in test_inspection)
    t, t_end, out = 30.0, sup.clock.time_of(insp.far_time) + 120.0, []
    while t < t_end:
        t += 0.2
        sup.update(t)
        fo = formation_at(plan.flight, sup.snapshot(t), t)
        sigma = plan.flight.reference.polynomial.evaluate(fo.mission_time)[:3]
        out.append((fo.offsets.positions, fo.offsets.lengths, fo.offsets.formation_yaw, sigma, fo.mission_time))
    return out


ACCEPTED = [(0.45, 80.0, 3, 60.0), (0.7, 20.0, 2, 30.0)]  # the area at the swath's edge; inside it


@settings(max_examples=8, deadline=None)
@given(st.sampled_from([0.2, 0.45, 0.7]), st.floats(10.0, 90.0), st.integers(1, 3), st.floats(20.0, 80.0))
@example(*ACCEPTED[0])
@example(*ACCEPTED[1])
def test_through_an_inspection_every_pair_of_neighbours_overlaps_by_s_of_the_smaller(s, offset, count, length):
    """Where groups of different footprints meet, and at every instant of both transitions,
    neighbours overlap by at least s of the smaller footprint, and the line still spans the
    whole lane band."""
    plan = mission(**{"quality.side_overlap": s, "limits.max_altitude": 400.0})
    L = plan.flight.geometry.swath
    samples = sample_inspection(plan, offset, count, length)
    assert samples is not None or (s, offset, count, length) not in ACCEPTED
    assume(samples is not None)
    for pos, lengths, yaw, sigma, _tau in samples:
        iv = across_intervals(pos, lengths, yaw, sigma)
        smaller = np.minimum(lengths[:-1], lengths[1:])
        assert (overlaps(iv) >= s * smaller - 1e-6).all()
        assert iv[0, 0] <= -0.5 * L + 1e-6 and iv[-1, 1] >= 0.5 * L - 1e-6


@pytest.mark.parametrize("lost", [0, 2, 4])
def test_a_line_re_formed_around_a_lost_uav_keeps_the_overlap_across_its_place(lost):
    """SPEC section 9's re-forming with s: the active UAVs share L (higher), the lost one adds
    nothing, and its neighbours overlap by s of their footprint across its place."""
    s, n, L = 0.4, 5, 200.0
    active = np.ones(n, dtype=bool)
    active[lost] = False
    layout = formation.surveillance_layout(n, L, 0, active)
    state = formation.initial_state(0.0, np.array([0.0, 0.0, 0.0]), layout, L, 0.0)
    off = formation.offsets(state, layout, LineCamera(PAPER_CAMERA, s), 0.0, L)
    keep = np.flatnonzero(active)
    iv = across_intervals(off.positions[keep], off.lengths[keep], 0.0, np.zeros(3))
    l_fp = L / (n - 1) / (1.0 - s)
    assert overlaps(iv) == pytest.approx([s * l_fp] * (n - 2), abs=1e-9)
    assert iv[0, 0] == pytest.approx(-0.5 * L - 0.5 * s * l_fp) and iv[-1, 1] == pytest.approx(0.5 * L + 0.5 * s * l_fp)


def test_the_overlap_travels_with_the_plan_and_a_message_with_a_bad_one_is_refused():
    """One owner: the coverage planner's geometry carries s to every node (the trajectory's
    geometry), and a message whose s is not a fraction in [0, 0.95) is malformed."""
    from mission_manager.ros import conversions as cv

    geo = mission(**{"quality.side_overlap": 0.3}).flight.geometry
    msg = cv.geometry_to_msg(geo)
    assert msg.side_overlap == 0.3
    back = cv.msg_to_geometry(msg)
    assert back.side_overlap == 0.3 and back.surveillance_altitude == geo.surveillance_altitude
    msg.side_overlap = 0.95
    with pytest.raises(cv.MalformedMessage, match="side_overlap"):
        cv.msg_to_geometry(msg)


def test_the_plan_id_names_the_overlap():
    assert mission(**{"quality.side_overlap": 0.3}).flight.plan_id != mission().flight.plan_id


def test_a_cell_flown_by_a_narrower_line_keeps_the_overlap_and_the_area_imaged():
    """Fitted cells (SPEC section 11) with s: the corridor's narrower line flies lower by the
    same rule, every pair of neighbours overlaps by s of its footprint there too, and the
    footprints (each from its sample's altitude) still image the whole area but the holes."""
    from shapely.geometry import Polygon
    from test_holes import CORRIDOR, assert_covered, values

    from mission_manager.core.planning.plan import plan_mission

    s = 0.3
    plan = plan_mission(mission_config(values(CORRIDOR, **{"coverage.start": [0.0, 0.0], "quality.side_overlap": s})))
    geo = plan.flight.geometry
    n, narrow = geo.fleet_size, min(geo.lane_swaths)
    assert narrow < geo.swath
    heights = np.concatenate([a.samples[:, 3] for a in plan.agents])
    assert heights.min() == pytest.approx(float(geo.line.altitude(narrow / n)), rel=1e-6)
    assert heights.max() == pytest.approx(geo.surveillance_altitude, rel=1e-9)
    assert_covered(plan, Polygon(np.reshape(SMALL["area.polygon"], (-1, 2))), [Polygon(r) for r in CORRIDOR], [])
    sup = supervisor(plan)
    sup.execute(11.0)
    ref = plan.flight.reference
    taus = np.linspace(0.0, plan.flight.duration, 400)
    in_cell = taus[np.asarray(ref.swath_scale(taus, geo.swath)) < 1.0 - 1e-9]
    assert in_cell.size
    for tau in in_cell:
        snap = sup.snapshot(11.0)
        f = formation_at(plan.flight, replace_clock(snap, tau), 11.0)
        sigma = ref.polynomial.evaluate(f.mission_time)[:3]
        iv = across_intervals(f.offsets.positions, f.offsets.lengths, f.offsets.formation_yaw, sigma)
        assert overlaps(iv) == pytest.approx(s * f.offsets.lengths[:-1], abs=1e-6)


def replace_clock(snap, tau: float):
    """``snap`` with its clock held at mission time ``tau`` (the formation law at that tau)."""
    import dataclasses

    from mission_manager.core.execution.clock import MissionClock

    return dataclasses.replace(snap, clock=MissionClock.hold(11.0, tau, 1e9), join=None, hold=None)
