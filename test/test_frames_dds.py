"""coverage_monitor in photo mode over DDS (SPEC section 13): its ledger is the frames', one
per uav_<i>/camera_trigger at the UAV's pose at the trigger's stamp, so a trigger stream that
stops shows as a gap even though the poses swept the ground, and the front overlap it measures
shows the frames that were never taken."""

import json
import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from std_msgs.msg import String

from formation_msgs.msg import CameraTrigger, MissionState
from mission_manager.core.mission.photo import TRACKING_ROOM
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.core.planning.frames import frame_schedule
from mission_manager.core.planning.plan import plan_mission, surveillance_tracks
from mission_manager.ros.qos import LATCHED, POSES, TRIGGERS
from mission_manager.ros.stamps import header, yaw_quaternion

from dds import TEST_DIR, spin_for, spin_until

pytestmark = pytest.mark.dds
CONFIG = TEST_DIR / "config" / "small.yaml"
PHOTO = {
    "camera.mode": "photo",
    "quality.front_overlap": 0.75,
    "quality.side_overlap": 0.3,
    "camera.trigger_interval": 2.0,
}
T0 = 1000.0  # [s] pose time of the plan's tau = 0
DROPPED = range(40, 44)  # UAV 3's triggers that never come: as many as a point lies in (1 / (1 - f))
FLOWN = 110.0  # [s] of the plan flown: the first lane's first half (the monitor takes ~20 ms a pose)


def test_a_stopped_trigger_stream_is_a_gap_in_the_frames_ledger(probe, graph, tmp_path):
    plan = plan_mission(mission_config({**load_parameters(CONFIG), **PHOTO}))
    geo = plan.flight.geometry
    frames = frame_schedule(geo, plan.flight)
    output = tmp_path / "monitor"
    args = [f"{k}:={v}" for k, v in PHOTO.items()]
    args += [f"monitor.output:={output}", "monitor.gaps_period:=1000.0", "monitor.summary_period:=2.0"]
    graph.start("coverage_monitor", CONFIG, args)
    n = geo.fleet_size
    poses = [probe.create_publisher(PoseStamped, f"uav_{i}/pose", POSES) for i in range(1, n + 1)]
    triggers = [probe.create_publisher(CameraTrigger, f"uav_{i}/camera_trigger", TRIGGERS) for i in range(1, n + 1)]
    state = probe.create_publisher(MissionState, "mission/state", LATCHED)
    spin_until(probe, lambda: all(p.get_subscription_count() for p in poses + triggers), 30, "the monitor")
    tau = np.arange(0.0, FLOWN, 1.0)  # 1 Hz: the monitor interpolates between poses
    tracks, yaw = surveillance_tracks(geo, plan.flight, tau)
    due = [0] * n
    for k, t in enumerate(tau):
        for i in range(n):
            msg = PoseStamped(header=header(T0 + t))
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in tracks[i, k])
            msg.pose.orientation = yaw_quaternion(float(yaw[k]))
            poses[i].publish(msg)
            times = frames[i].samples[:, 0]
            while due[i] < len(times) and times[due[i]] <= t:
                if not (i == 2 and due[i] in DROPPED):
                    triggers[i].publish(CameraTrigger(header=header(T0 + times[due[i]]), plan_id="p", sequence=due[i]))
                due[i] += 1
        if k % 4 == 0:
            spin_for(probe, 0.01)  # paced: the monitor's reliable queues keep up
    # the end once the monitor has taken every pose (it writes at most 10 s after the end anyway)
    seen = {}
    probe.create_subscription(String, "monitor/summary", lambda m: seen.update(json.loads(m.data)), LATCHED)
    end = T0 + tau[-1]
    spin_until(probe, lambda: seen.get("sim_time", 0.0) >= end - 5.0, 120, "the monitor through the poses")
    state.publish(MissionState(header=header(end), phase=MissionState.PHASE_COMPLETE, plan_id="p"))
    path = output.with_suffix(".json")
    spin_until(probe, path.exists, 60, "the monitor's summary")
    summary = json.loads(path.read_text())
    got = summary["frames"]
    published = sum(int(np.sum(e.samples[:, 0] <= tau[-1])) for e in frames) - len(DROPPED)
    assert got["frames"] == published
    assert got["triggers_without_pose"] == 0
    # the frames missed ground that the poses' continuous sweep covered
    assert got["imaged_fraction"] < summary["ledger"]["imaged_fraction"] - 1e-4
    # the frames either side of the withheld ones: 5 steps of (1 - f)(1 - room) of a frame apart
    step = (1.0 - 0.75) * (1.0 - TRACKING_ROOM)
    assert got["front_overlap"]["min"] == pytest.approx(1.0 - (len(DROPPED) + 1) * step, abs=1e-3)
    gaps = json.loads(output.with_suffix(".gaps.json").read_text())["polygons"]
    missing = frames[2].samples[DROPPED.start : DROPPED.stop, 1:3]
    centre = ShapelyPoint(*missing.mean(axis=0))
    assert any(ShapelyPolygon(g).contains(centre) for g in gaps)
    assert math.isclose(got["side_overlap"]["min"], 0.3, abs_tol=0.05) or got["side_overlap"]["min"] >= 0.3
