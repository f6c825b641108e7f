"""The frame schedule of photo mode (SPEC section 13), checked with independent geometry
(shapely): the frames' footprints cover the area to each lane's ends (as much of it as the
continuous camera's sweep of the same plan does, near holes), consecutive frames of a UAV on a
lane overlap by at least the front overlap and neighbours in the line by at least the side
overlap, no two frames of a UAV come closer in time than the trigger interval, and the speed
sampled at each exposure keeps the blur within bound. Video mode has no frames."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon
from shapely.ops import unary_union

from mission_manager.cli import plan_to_json
from mission_manager.core.formation.law import surveillance_layout
from mission_manager.core.mission.camera import footprint_corners
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.frames import area_of, frame_centres, frame_schedule
from mission_manager.core.planning.plan import plan_mission, surveillance_tracks
from mission_manager.monitor.frames import FrameLedger
from mission_manager.monitor.grid import CameraModel

from factories import mission, paper_mission

TEST_DIR = __import__("pathlib").Path(__file__).parent
EDGE = 0.05  # [m]
PHOTO = {
    "camera.mode": "photo",
    "quality.front_overlap": 0.75,
    "quality.side_overlap": 0.3,
    "camera.trigger_interval": 2.0,
}


def footprints(frames) -> list[Polygon]:
    return [
        Polygon(footprint_corners(row[1:3], row[4], size[0], size[1]))
        for e in frames
        for row, size in zip(e.samples, e.footprints, strict=True)
    ]


def swept(plan, dt: float = 1.0) -> Polygon:
    """What the continuous camera of the same plan images: every UAV's footprint every ``dt``
    over the whole flight, turns included."""
    geo = plan.flight.geometry
    t = np.arange(0.0, plan.flight.duration, dt)
    tracks, yaw = surveillance_tracks(geo, plan.flight, t)
    scale = np.asarray(plan.flight.reference.swath_scale(t, geo.swath))
    shares = surveillance_layout(geo.fleet_size, geo.swath).targets
    out = []
    for i, share in enumerate(shares):
        length, width = float(geo.line.footprint(share)), float(geo.line.footprint_width(share))
        out += [
            Polygon(footprint_corners(tracks[i, k, :2], yaw[k], length * c, width * c)) for k, c in enumerate(scale)
        ]
    return unary_union(out)


def check_frames(plan) -> tuple:
    """Every rule of the schedule on ``plan``; returns the frames and the uncovered area."""
    geo = plan.flight.geometry
    photo = geo.photo
    frames = frame_schedule(geo, plan.flight)
    # the area less a 5 cm band along its edges: footprints that meet exactly at an edge (s = 0)
    # leave slivers of float noise there, frames and the continuous sweep alike
    area = area_of(geo).buffer(-EDGE)
    uncovered = area.difference(unary_union(footprints(frames))).area
    shares = surveillance_layout(geo.fleet_size, geo.swath).targets
    for i, e in enumerate(frames):
        tau = e.samples[:, 0]
        assert np.all(np.diff(tau) >= photo.trigger_interval * (1 - 1e-9)), e.agent  # the camera's interval
        # blur: the UAV's ground speed at each exposure (the reference's velocity: in surveillance
        # every camera centre moves with the leader), over the GSD of its footprint
        speed = np.linalg.norm(plan.flight.reference.polynomial.evaluate(tau, 1)[:, :2], axis=1)
        scale = np.asarray(plan.flight.reference.swath_scale(tau, geo.swath))
        gsd = float(geo.line.gsd(shares[i])) * scale
        assert np.all(speed * photo.exposure_time <= photo.max_blur_px * gsd * (1 + 1e-9))
        # front overlap (along track, as photogrammetry counts it): consecutive frames on one
        # lane, their centres' step along the lane's axis against the footprint's along side
        same = np.flatnonzero((e.lanes[:-1] >= 0) & (e.lanes[:-1] == e.lanes[1:]))
        yaw = e.samples[same, 4]
        step = np.abs(
            np.einsum("kd,kd->k", np.diff(e.samples[:, 1:3], axis=0)[same], np.column_stack([np.cos(yaw), np.sin(yaw)]))
        )
        front = 1.0 - step / e.footprints[same, 1]
        assert front.size == 0 or front.min() >= photo.front_overlap * (1 - 1e-9), (e.agent, front.min())
    # side overlap: neighbours in the line, each frame against the neighbour's nearest in time
    for a, b in itertools.pairwise(frames):
        pa, pb = footprints([a]), footprints([b])
        tb = b.samples[:, 0]
        for k in range(0, a.count, 7):
            j = int(np.argmin(np.abs(tb - a.samples[k, 0])))
            if abs(tb[j] - a.samples[k, 0]) > 0.5:
                continue  # not abreast (a lane's end, a turn)
            across = a.footprints[k, 0]
            overlap = pa[k].intersection(pb[j]).area / (across * a.footprints[k, 1])
            # abreast within half a second: the along-track offset costs at most v * 0.5 s of overlap
            assert overlap >= geo.side_overlap * (1 - 1e-6) - 0.5 * 12.0 / a.footprints[k, 1], (a.agent, k, overlap)
    return frames, uncovered, area


def test_frames_of_the_small_mission_cover_it_overlap_and_keep_the_camera_interval():
    plan = mission(**PHOTO)
    frames, uncovered, area = check_frames(plan)
    assert uncovered <= 1e-9 * area.area
    # frames d = (1 - f) w apart on the lanes' grid (x a multiple of d: lanes run along x) over
    # each lane's 1500 m, the grid's points the track reaches when they reach the ends:
    # ceil(1500 / d) + 1 of them less the end ones beyond the smoothed corners, 3 lanes
    geo = plan.flight.geometry
    w = float(geo.line.footprint_width(geo.swath / geo.fleet_size))
    d = geo.photo.trigger_distance(w)
    for e in frames:
        assert 3 * (math.ceil(1500.0 / d) - 1) <= e.count <= 3 * (math.ceil(1500.0 / d) + 1)
        k = e.samples[:, 1] / d
        assert np.abs(k - np.round(k)).max() <= 1e-6
    assert len({e.count for e in frames}) == 1
    assert all(r.spacing == pytest.approx(d) for e in frames for r in e.runs)


def test_neighbours_frames_on_a_slanted_field_are_abreast_and_keep_the_side_overlap():
    """Scenario 2's pentagon at 75 / 60 %: where a slanted edge starts or ends neighbours'
    strips at different places, their frames are still laid on the lane's one grid, so each is
    taken at the same instant as its neighbour's abreast (the whole line moves across as it
    settles out of a U-turn: frames taken apart in time lost up to 0.45 % of side overlap).
    The monitor's ledger measures the planned frames at the setting."""
    plan = paper_mission(**{**PHOTO, "quality.side_overlap": 0.6})
    frames = frame_schedule(plan.flight.geometry, plan.flight)
    cam = plan.config.geometry.camera
    ledger = FrameLedger(plan.config.polygon, CameraModel(cam.horizontal_fov, cam.vertical_fov, cam.image_width_px))
    for e in frames:
        for t, x, y, z, yaw in e.samples.tolist():
            ledger.add(e.agent - 1, t, x, y, z, yaw)
    side = np.concatenate([ledger.side_overlaps(a, a + 1) for a in range(len(frames) - 1)])
    front = np.concatenate([ledger.front_overlaps(a) for a in range(len(frames))])
    assert side.min() >= 0.6 * (1.0 - 1e-6) and front.min() >= 0.75
    assert ledger.summary()["imaged_fraction"] >= 1.0 - 1e-9


def test_frames_reach_each_lanes_ends():
    """Each lane's ends (x = 0 and 1500 m) lie inside at least half as many of every UAV's
    frames as a point inside the lane does (1 / (1 - f) = 4 at f = 0.75): the grid's pattern
    reaches past both ends, and where the track turns a little short of the end (the corner's
    smoothing: 0.3 m here) the grid's last point it reaches still does."""
    plan = mission(**PHOTO)
    frames = frame_schedule(plan.flight.geometry, plan.flight)
    inside = math.ceil(0.5 / (1.0 - PHOTO["quality.front_overlap"]))
    for e in frames:
        assert e.lanes.min() >= 0  # no turn frames: every lane's track reaches the ends
        for run in e.runs:
            on = e.lanes == run.lane
            x, w = e.samples[on, 1], e.footprints[on, 1]
            for end in (0.0, 1500.0):
                assert np.sum(np.abs(x - end) <= 0.5 * w) >= inside, (e.agent, run.lane, end)
            middle = np.sum(np.abs(x - 750.0) <= 0.5 * w)
            assert middle >= 1.0 / (1.0 - PHOTO["quality.front_overlap"]) - 1


def test_a_no_fly_hole_s_ground_is_imaged_through_the_turns_beside_it():
    """Beside a tilted no-fly hole the lanes turn short of the area (its margin): frames through
    those turns image that ground, as the continuous camera's sweep does, all of it here."""
    values = load_parameters(TEST_DIR / "config" / "nofly_short.yaml")
    plan = plan_mission(mission_config({**values, **PHOTO}))
    frames, uncovered, area = check_frames(plan)
    assert any(r.spacing == 0.0 for e in frames for r in e.runs)  # frames in turnarounds
    assert uncovered <= 1e-9 * area.area


@st.composite
def fields(draw):
    """A convex quadrilateral field of a few hundred metres, a line of 2-6 UAVs, overlaps."""
    w, h = draw(st.floats(300.0, 800.0)), draw(st.floats(200.0, 500.0))
    skew = draw(st.floats(-0.3, 0.3))
    polygon = [0.0, 0.0, w, 0.0, w + skew * h, h, skew * h, h]
    n = draw(st.integers(2, 6))
    return {
        "area.polygon": polygon,
        "fleet.size": n,
        "quality.coverage_length": draw(st.sampled_from([30.0, 40.0])) * n,
        "camera.mode": "photo",
        "quality.front_overlap": draw(st.floats(0.6, 0.8)),
        "quality.side_overlap": draw(st.floats(0.0, 0.5)),
        "camera.trigger_interval": draw(st.floats(1.0, 3.0)),
    }


@settings(max_examples=5, deadline=None, derandomize=True)
@given(fields())
@example(  # once found: a small field, two UAVs meeting edge to edge (s = 0)
    {
        "area.polygon": [0.0, 0.0, 300.0, 0.0, 300.0, 200.0, 0.0, 200.0],
        "fleet.size": 2,
        "quality.coverage_length": 60.0,
        "camera.mode": "photo",
        "quality.front_overlap": 0.625,
        "quality.side_overlap": 0.0,
        "camera.trigger_interval": 1.0,
    }
)
@example(
    {
        "area.polygon": [0.0, 0.0, 700.0, 0.0, 820.0, 400.0, 120.0, 400.0],
        "fleet.size": 3,
        "quality.coverage_length": 90.0,
        "camera.mode": "photo",
        "quality.front_overlap": 0.8,
        "quality.side_overlap": 0.6,
        "camera.trigger_interval": 2.0,
    }
)
def test_random_fields_are_covered_by_frames_that_keep_every_rule(values):
    plan = plan_mission(mission_config(values))
    _, uncovered, area = check_frames(plan)
    # where the lanes' smoothed corners meet, neither the frames nor the continuous camera
    # image a sliver (< 0.5 m wide); beyond those, nothing is missed
    assert uncovered <= area.difference(swept(plan)).area + 1e-4 * area.area


def test_frame_centres_are_spacing_apart_and_centred_or_moved_in_where_the_track_turns_short():
    u = np.linspace(-5.0, 105.0, 1101)
    tau = u / 5.0  # 5 m/s
    c = frame_centres(0.0, 95.0, 10.0, 40.0, (u, tau), 2.0)  # ceil(9.5) + 1 = 11 frames over 100 m
    assert np.allclose(np.diff(c), 10.0) and c[0] == pytest.approx(-2.5) and c[-1] == pytest.approx(97.5)
    # the track ends 1 m short of 100 m: 11 frames 10 m apart would need it to 100 m, so the
    # last moves in to 99 m and its neighbours as far as keeps them 2 s apart, back to the first,
    # out of the track; one frame fewer, centred, still reaches both ends (a frame is 40 m long)
    u = np.linspace(0.0, 99.0, 991)
    c = frame_centres(0.0, 100.0, 10.0, 40.0, (u, u / 5.0), 2.0)
    assert len(c) == 10 and np.allclose(np.diff(c), 10.0) and c[0] == pytest.approx(5.0)
    assert c[0] - 20.0 <= 0.0 and c[-1] + 20.0 >= 100.0 and 0.0 <= c[0] and c[-1] <= 99.0
    # 1 m short with a long interval: the last frames move in and keep the camera's interval
    u = np.linspace(0.0, 1009.0, 10091)
    c = frame_centres(0.0, 1010.0, 10.0, 40.0, (u, u / 5.0), 2.0)
    assert c[-1] <= 1009.0 and np.all(np.diff(c) <= 10.0 + 1e-9) and np.all(np.diff(c) / 5.0 >= 2.0 - 1e-9)
    assert c[0] - 20.0 <= 0.0 and c[-1] + 20.0 >= 1010.0


def test_video_mode_has_no_frames_and_its_plan_document_is_unchanged():
    plan = mission()
    with pytest.raises(ValueError, match="photo"):
        frame_schedule(plan.flight.geometry, plan.flight)
    doc = plan_to_json(plan)
    assert "image_count" not in doc and all("exposures" not in a for a in doc["agents"])
    photo = plan_to_json(mission(**PHOTO))
    assert photo["image_count"] == sum(a["image_count"] for a in photo["agents"]) > 0
    assert all(len(a["exposures"]) == a["image_count"] and len(a["exposures"][0]) == 5 for a in photo["agents"])
