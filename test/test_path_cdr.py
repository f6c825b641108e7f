"""The vectorised nav_msgs/Path reader against rclpy's own deserialisation, for every alignment
of the frame ids, and its fallback for paths whose poses carry different frames."""

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.serialization import deserialize_message, serialize_message

from mission_manager.ros import conversions as cv
from mission_manager.ros.path_cdr import _read_uniform, from_message, read_path


def path(frame: str, pose_frames: list[str], seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp.sec = 7
    for k, f in enumerate(pose_frames):
        p = PoseStamped()
        p.header.frame_id = f
        p.header.stamp.sec, p.header.stamp.nanosec = k, 5 * k
        p.pose.position.x, p.pose.position.y, p.pose.position.z = (float(v) for v in rng.normal(size=3) * 1e3)
        q = rng.normal(size=4)
        p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w = (float(v) for v in q)
        msg.poses.append(p)
    return msg


@pytest.mark.parametrize("frame", ["", "m", "map", "abcd", "abcde", "abcdefgh", "odom_with_a_long_name"])
@pytest.mark.parametrize("pose_frame", ["", "map", "xxxxxxx"])
@pytest.mark.parametrize("count", [0, 1, 2, 3, 50])
def test_uniform_paths_read_exactly_as_rclpy_deserialises_them(frame, pose_frame, count):
    msg = path(frame, [pose_frame] * count, seed=count)
    fast = _read_uniform(serialize_message(msg))
    assert fast is not None  # the fast path was taken
    ref = from_message(msg)
    assert fast.frame_id == ref.frame_id
    assert np.array_equal(fast.positions, ref.positions) and np.array_equal(fast.orientations, ref.orientations)


@pytest.mark.parametrize("frames", [["map", "map", "odom", "map"], ["map", "odom"], ["a", "map", "map"]])
def test_mixed_frames_fall_back_to_deserialisation(frames):
    msg = path("map", frames)
    raw = serialize_message(msg)
    got, ref = read_path(raw), from_message(msg)
    if frames[1:] != [frames[1]] * (len(frames) - 1):
        assert _read_uniform(raw) is None  # a different frame after the first record: not uniform
    assert np.array_equal(got.positions, ref.positions) and np.array_equal(got.orientations, ref.orientations)


def test_the_optimiser_reads_the_planners_waypoints_as_the_message_says():
    from conftest import small_plan

    plan = small_plan()
    msg = cv.waypoints_to_msg(plan, 93.0)
    arrays = read_path(serialize_message(msg))
    assert cv.waypoints_digest(arrays) == cv.waypoints_digest(msg)
    a, alt_a = cv.waypoints_from_arrays(arrays)
    b, alt_b = cv.msg_to_waypoints(msg)
    assert alt_a == alt_b == 93.0 and np.array_equal(a.waypoints, b.waypoints)
    assert np.allclose(a.headings, b.headings, atol=1e-12)


@pytest.mark.parametrize("frame", ["map", "", "a", "ab", "abcd", "world_enu_frame"])
@pytest.mark.parametrize("stamp", [0.0, 12.25, 1797528117.883447069, 99.9999999996])
def test_setpoints_written_as_cdr_are_what_rclpy_serialises(frame, stamp):
    from mission_manager.ros.path_cdr import pose_stamped_cdr
    from mission_manager.ros.stamps import to_time, yaw_quaternion

    rng = np.random.default_rng(7)
    positions = rng.uniform(-5000.0, 5000.0, (9, 3))
    q = yaw_quaternion(0.7)
    raw = pose_stamped_cdr(positions, [q.x, q.y, q.z, q.w], stamp, frame)
    for p, got in zip(positions, raw, strict=True):
        msg = PoseStamped()
        msg.header.stamp, msg.header.frame_id = to_time(stamp), frame
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
        msg.pose.orientation = q
        ref = serialize_message(msg)
        # byte for byte but the alignment padding before the Point, which rclpy leaves
        # uninitialised (our zeros): 4 encapsulation + 12 + the string
        start = 4 + 12 + len(frame) + 1
        end = start + (-(start - 4) % 8)
        assert len(got) == len(ref) and got[:start] == ref[:start] and got[end:] == ref[end:]
        assert deserialize_message(got, PoseStamped) == msg
