"""The monitor's frame ledger (SPEC section 13, photo mode): the ground the frames imaged and
the overlaps measured from the frames as taken. Closed forms on hand-placed frames; the planned
schedule of the small mission imaged whole at its overlaps; dropped triggers show, as a lower
front overlap at once and as a gap when more frames are missing than the overlap bridges."""

import math

import numpy as np
import pytest

from mission_manager.core.planning.frames import frame_schedule
from mission_manager.monitor.frames import FrameLedger
from mission_manager.monitor.grid import CameraModel

from factories import mission

PHOTO = {
    "camera.mode": "photo",
    "quality.front_overlap": 0.75,
    "quality.side_overlap": 0.3,
    "camera.trigger_interval": 2.0,
}


def camera_of(plan) -> CameraModel:
    c = plan.config.geometry.camera
    return CameraModel(c.horizontal_fov, c.vertical_fov, c.image_width_px)


def test_overlaps_of_hand_placed_frames_are_their_closed_forms():
    cam = CameraModel(math.radians(60.0), math.radians(40.0), 1000)
    z = 50.0
    length, width = cam.footprint(z)
    ledger = FrameLedger(np.array([[0, -100], [1000, -100], [1000, 100], [0, 100]], dtype=float), cam)
    step = 0.4 * width  # along track (yaw 0: +x)
    for k in range(5):
        ledger.add(0, 2.0 * k, k * step, 0.0, z, 0.0)
        ledger.add(1, 2.0 * k + 0.1, k * step, -0.7 * length, z, 0.0)  # 0.7 l to its right
    assert ledger.front_overlaps(0) == pytest.approx(np.full(4, 0.6))
    assert ledger.side_overlaps(0, 1) == pytest.approx(np.full(5, 0.3))
    s = ledger.summary()
    assert s["frames"] == 10 and s["front_overlap"]["min"] == pytest.approx(0.6)
    assert s["side_overlap"]["min"] == pytest.approx(0.3)


def test_frames_of_different_sizes_overlap_by_what_they_share_of_the_shorter():
    """A UAV descending between two frames (an inspection's layout change): the along-track
    extent the frames share over the shorter frame's side, w1 = 2 w2 here."""
    cam = CameraModel(math.radians(60.0), math.radians(40.0), 1000)
    ledger = FrameLedger(np.array([[0, -100], [1000, -100], [1000, 100], [0, 100]], dtype=float), cam)
    w1, w2 = cam.footprint(60.0)[1], cam.footprint(30.0)[1]
    assert w1 == pytest.approx(2.0 * w2)
    step = 0.6 * w1  # the small frame's centre: its far half beyond the big frame's edge by 0.35 w2
    ledger.add(0, 0.0, 0.0, 0.0, 60.0, 0.0)
    ledger.add(0, 2.0, step, 0.0, 30.0, 0.0)
    shared = 0.5 * w1 - (step - 0.5 * w2)
    assert ledger.front_overlaps(0) == pytest.approx([shared / w2])
    assert shared / w2 == pytest.approx(0.3)


@pytest.fixture(scope="module")
def planned():
    plan = mission(**PHOTO)
    return plan, frame_schedule(plan.flight.geometry, plan.flight)


def ledger_of(plan, frames, skip=lambda agent, k: False) -> FrameLedger:
    ledger = FrameLedger(plan.config.polygon, camera_of(plan), min_gap_area=0.01)
    for e in frames:
        for k, (t, x, y, z, yaw) in enumerate(e.samples):
            if not skip(e.agent, k):
                ledger.add(e.agent - 1, t, x, y, z, yaw)
    return ledger


def test_the_planned_frames_image_the_whole_area_at_the_settings_overlaps(planned):
    plan, frames = planned
    s = ledger_of(plan, frames).summary()
    assert s["frames"] == sum(e.count for e in frames)
    assert s["imaged_fraction"] >= 1.0 - 1e-9
    assert s["front_overlap"]["min"] >= PHOTO["quality.front_overlap"] - 1e-9
    # abreast within a quarter of a second of each other: the along offset costs nothing across
    assert s["side_overlap"]["min"] >= PHOTO["quality.side_overlap"] - 1e-6


def test_a_dropped_trigger_lowers_the_front_overlap_and_a_dropped_stream_leaves_a_gap(planned):
    plan, frames = planned
    one = ledger_of(plan, frames, lambda agent, k: agent == 3 and k == 100).summary()
    assert one["imaged_fraction"] >= 1.0 - 1e-9  # 75 % overlap bridges one frame ...
    step = frames[2].samples[101, 1] - frames[2].samples[99, 1]  # 2 d
    width = float(camera_of(plan).footprint(frames[2].samples[100, 3])[1])
    assert one["front_overlap"]["min"] == pytest.approx(1.0 - abs(step) / width, abs=1e-6)  # ... but it shows
    assert one["front_overlap"]["min"] < 0.75
    # the stream stops for as many frames as a point lies in (1 / (1 - f) = 4): ground unimaged
    stopped = ledger_of(plan, frames, lambda agent, k: agent == 3 and 100 <= k < 104)
    gaps = stopped.gaps()
    assert gaps and stopped.summary()["imaged_fraction"] < 1.0
    x, y = frames[2].samples[101:103, 1:3].mean(axis=0)  # where the missing frames would have been
    assert gaps[0].distance(__import__("shapely").geometry.Point(x, y)) < 1.0
