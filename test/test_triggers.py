"""Camera triggers (SPEC section 13, photo mode): which planned frames fall due as the mission
clock runs (core.execution.triggers), and over DDS the uav_<i>/camera_trigger stream of
distance_computer: every frame once, in order, in the tick that passes its time and stamped
when it fell due, where that tick's setpoint sends the UAV (within the distance flown in one
tick)."""

import math

import numpy as np
import pytest

from formation_msgs.msg import CameraTrigger
from mission_manager.core.execution.triggers import FrameCursor
from mission_manager.ros.conversions import msg_to_plan
from mission_manager.ros.qos import TRIGGERS
from mission_manager.ros.stamps import from_time

from dds import start_on_sim_time

PHOTO = {
    "camera.mode": "photo",
    "quality.front_overlap": 0.75,
    "quality.side_overlap": 0.3,
    "camera.trigger_interval": 2.0,
}


def test_every_frame_falls_due_once_in_the_tick_that_passes_it():
    rng = np.random.default_rng(7)
    times = [np.sort(rng.uniform(0.0, 100.0, 40)), np.array([0.0, 5.0, 50.0])]
    cursor = FrameCursor(times)
    assert [d.size for d in cursor.advance(0.0, running=False)] == [0, 0]  # READY: nothing
    tau, got = 0.0, [[], []]
    while tau < 120.0:
        for i, due in enumerate(cursor.advance(tau, running=True)):
            assert np.all(times[i][due] <= tau) and np.all(np.isin(due, got[i], invert=True))
            got[i] += due.tolist()
        tau += float(rng.uniform(0.0, 0.7))  # ticks unevenly spaced, tau at times standing still
    assert got[0] == list(range(40)) and got[1] == [0, 1, 2]  # the one at the start too


def test_a_stream_met_mid_mission_or_paused_triggers_nothing_already_passed():
    cursor = FrameCursor([np.arange(0.0, 100.0, 2.0)])
    assert cursor.advance(51.0, running=True)[0].size == 0  # a restarted node: no burst
    assert cursor.advance(53.5, running=True)[0].tolist() == [26]
    assert cursor.advance(53.5, running=True)[0].size == 0  # tau stood still (paused)
    assert cursor.advance(53.5, running=False)[0].size == 0  # a join: tau is not the mission's
    assert cursor.advance(62.0, running=True)[0].tolist() == [27, 28, 29, 30, 31]  # none lost, none twice
    assert cursor.advance(61.0, running=True)[0].size == 0  # never again what was taken


def test_the_frame_at_the_end_of_the_plan_is_due_in_the_tick_that_finds_the_mission_complete():
    """The tick whose tau reaches the plan's end may already carry COMPLETE (or RETURNING at a
    sortie's seam): the line flew there, so its frames are due; the join after the seam, whose
    tau is the seam's, takes none of them again."""
    cursor = FrameCursor([np.array([96.0, 98.0, 100.0])])
    assert cursor.advance(97.0, running=True)[0].size == 0  # met mid-mission
    assert cursor.advance(100.0, running=True)[0].tolist() == [1, 2]  # complete, tau = the end
    assert cursor.advance(100.0, running=False)[0].size == 0
    assert cursor.advance(100.0, running=True)[0].size == 0


@pytest.mark.dds
def test_triggers_come_once_each_where_the_setpoints_of_their_tick_send_the_uavs(probe, start_mission):
    from mission_manager.core.planning.frames import frame_schedule

    speed = 16.0  # lock-step: the stream keeps up with the clock at any speed
    triggers: dict[int, list] = {i: [] for i in range(1, 6)}
    for i in triggers:
        probe.create_subscription(CameraTrigger, f"uav_{i}/camera_trigger", triggers[i].append, TRIGGERS)
    m = start_on_sim_time(probe, start_mission, speed, lockstep=True, **PHOTO)
    plan = msg_to_plan(m.trajectory)
    assert plan.geometry.photo is not None
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 150.0, 120, "150 s of the mission")
    frames = frame_schedule(plan.geometry, plan)
    offsets = {from_time(o.header.stamp): o for o in m.offsets if o.plan_id == plan.plan_id}
    stamps = np.array(sorted(offsets))
    bound = plan.geometry.camera_speed_bound.speed
    for i, got in triggers.items():
        assert got, f"no trigger for UAV {i}"
        seq = [t.sequence for t in got]
        assert seq == list(range(seq[0], seq[0] + len(seq))) and seq[0] == 0  # each once, in order, from the first
        tau = frames[i - 1].samples[:, 0]
        last = m.offsets[-1].mission_time  # every frame up to it was due (the newest maybe on their way)
        assert np.sum(tau <= last - 5.0) <= len(seq) <= np.sum(tau <= last)
        for t in got:
            stamp = from_time(t.header.stamp)
            k = int(np.searchsorted(stamps, stamp - 1e-9))  # the tick that triggered it: the first at or after
            o = offsets[stamps[k]]
            before = offsets[stamps[k - 1]] if k > 0 else None
            # stamped when it fell due: within that tick's period, where tau reached the frame's
            assert before is None or t.sequence == 0 or from_time(before.header.stamp) < stamp
            assert stamp <= stamps[k] + 1e-9
            assert t.mission_time <= o.mission_time + 1e-9
            if before is not None and o.mission_time > before.mission_time:
                u = (stamp - stamps[k - 1]) / (stamps[k] - stamps[k - 1])  # tau runs at rate 1 here
                tau_at = before.mission_time + u * (o.mission_time - before.mission_time)
                assert tau_at == pytest.approx(t.mission_time, abs=1e-3) or t.sequence == 0
            assert t.mission_time == pytest.approx(tau[t.sequence], abs=1e-9) and t.plan_id == plan.plan_id
            p = o.positions[i - 1]
            step = (o.mission_time - before.mission_time) * bound if before is not None else 0.0
            gap = math.dist((p.x, p.y, p.z), (t.position.x, t.position.y, t.position.z))
            assert gap <= step + 1e-6, (i, t.sequence, gap, step)
        dt = np.diff([t.mission_time for t in got])
        assert dt.min() >= plan.geometry.photo.trigger_interval * (1 - 1e-9)


def test_frames_laid_after_the_mission_started_still_fall_due_from_its_start():
    """The worker may lay a plan's frames after the goal has started the clock (a loaded
    machine: 50 ms once, and the frame at tau = 0 was never taken): the cursor made when the
    plan came waits, and the first tick after the frames are laid takes all passed since."""
    cursor = FrameCursor()
    assert cursor.advance(0.0, running=False) == []  # READY, nothing laid
    assert cursor.advance(0.4, running=True) == []  # the mission runs, the frames not laid yet
    cursor.lay([np.array([0.0, 2.0, 4.0])])
    assert cursor.advance(2.1, running=True)[0].tolist() == [0, 1]
    assert cursor.advance(4.0, running=True)[0].tolist() == [2]
