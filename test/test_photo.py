"""Photo mode's speed bound (SPEC section 13, ``camera.mode: photo``): frames (1 - f) w apart,
never closer than the trigger interval in time, a smear within max_blur_px of the GSD. Closed
forms for the bound and which rule and UAV set it; the planned trajectory's dense speed within
it; video mode unchanged to the bit; each rejection with its code."""

import numpy as np
import pytest

from mission_manager.core.mission.photo import TRACKING_ROOM, PhotoSettings
from mission_manager.core.planning.config import mission_config
from mission_manager.errors import ErrorCode, MissionError

from conftest import PAPER_CAMERA
from factories import SMALL, mission

PHOTO = {"camera.mode": "photo", "quality.front_overlap": 0.75, "camera.trigger_interval": 2.0}


def test_the_bound_is_the_lower_of_the_trigger_rule_and_the_blur_rule_and_names_its_uav():
    p = PhotoSettings(trigger_interval=2.0, exposure_time=0.004, front_overlap=0.75, max_blur_px=0.5)
    widths, gsd = np.array([40.0, 30.0, 50.0]), np.array([0.02, 0.03, 0.01])
    # trigger: (1 - f) (1 - room) w / T = 4.5, 3.375, 5.625 m/s (frames laid 10 % closer than
    # the overlap demands: the vehicle's tracking room); blur: 0.5 gsd / t_e = 2.5, 3.75, 1.25 m/s
    assert TRACKING_ROOM == 0.1
    bound = p.speed_bound(widths, gsd)
    assert (bound.speed, bound.rule, bound.agent) == (pytest.approx(1.25), "motion_blur", 3)
    slow_camera = PhotoSettings(trigger_interval=20.0, exposure_time=0.004, front_overlap=0.75, max_blur_px=0.5)
    bound = slow_camera.speed_bound(widths, gsd)  # 0.45, 0.3375, 0.5625 m/s
    assert (bound.speed, bound.rule, bound.agent) == (pytest.approx(0.3375), "trigger_interval", 2)
    assert p.trigger_distance(40.0) == pytest.approx(9.0)


def test_a_photo_plan_flies_no_faster_than_its_frames_allow():
    """The small mission: footprints l = 40 m across, w = l / rho along; at 75 % front overlap and
    one frame every 2 s the line may fly (1 - 0.75) (1 - 0.1) w / 2 s. The whole trajectory, densely
    sampled, stays below it, and the plan reports it (rule, UAV); frames on a lane then come at
    least the trigger interval apart."""
    plan = mission(**PHOTO)
    geo = plan.flight.geometry
    w = 40.0 / PAPER_CAMERA.aspect_ratio
    bound = geo.camera_speed_bound
    assert bound.speed == pytest.approx(0.25 * 0.9 * w / 2.0, rel=1e-12) and bound.rule == "trigger_interval"
    assert bound.agent == 1  # every UAV alike in surveillance: the first
    assert bound.speed < 10.0  # the camera binds: the cruise speed is 10 m/s
    t = np.linspace(0.0, plan.flight.duration, 200_001)
    speed = np.linalg.norm(plan.flight.reference.polynomial.evaluate(t, 1)[:, :2], axis=1)
    assert speed.max() <= bound.speed
    # frames d apart along track at this speed are at least the trigger interval apart in time
    assert geo.photo.trigger_distance(w) / speed.max() >= geo.photo.trigger_interval
    # nearly as fast on the lanes as the camera allows
    assert np.median(speed) >= 0.9 * bound.speed


def test_video_mode_is_the_plan_of_before_and_ignores_the_photo_settings():
    plan = mission()
    same = mission(**{"camera.mode": "video", "quality.front_overlap": 0.75, "camera.trigger_interval": 5.0})
    assert same.flight.plan_id == plan.flight.plan_id
    assert same.flight.geometry.camera_speed_bound is None
    assert mission(**PHOTO).flight.plan_id != plan.flight.plan_id


@pytest.mark.parametrize(
    ("key", "value", "code"),
    [
        ("camera.mode", "film", ErrorCode.INVALID_PARAMETER),
        ("camera.trigger_interval", 0.0, ErrorCode.INVALID_PARAMETER),
        ("camera.exposure_time", 2.0, ErrorCode.INVALID_PARAMETER),
        ("quality.front_overlap", 0.95, ErrorCode.INVALID_QUALITY),
        ("quality.max_blur_px", 0.0, ErrorCode.INVALID_PARAMETER),
    ],
)
def test_each_unusable_photo_setting_is_refused_with_its_code(key, value, code):
    """Each request breaks one rule only: the parameter's range (or choices), or the frames'
    own rule where the range is wider (an overlap must stay below 0.95)."""
    with pytest.raises(MissionError) as info:
        mission_config({**SMALL, **PHOTO, key: value})
    assert info.value.code == code


def test_the_photo_settings_travel_with_the_plan_and_a_message_with_bad_ones_is_refused():
    from formation_msgs.msg import MissionGeometry
    from mission_manager.ros import conversions as cv

    geo = mission(**PHOTO).flight.geometry
    msg = cv.geometry_to_msg(geo)
    assert msg.camera_mode == MissionGeometry.CAMERA_PHOTO and msg.front_overlap == 0.75
    assert msg.camera_speed_bound == geo.camera_speed_bound.speed
    back = cv.msg_to_geometry(msg)
    assert back.photo == geo.photo and back.camera_speed_bound == geo.camera_speed_bound
    assert cv.geometry_to_msg(mission().flight.geometry).camera_mode == MissionGeometry.CAMERA_VIDEO
    msg.trigger_interval = 0.0
    with pytest.raises(cv.MalformedMessage, match="photo"):
        cv.msg_to_geometry(msg)
    msg.camera_mode = 7
    with pytest.raises(cv.MalformedMessage, match="camera_mode"):
        cv.msg_to_geometry(msg)
