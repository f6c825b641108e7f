"""The physical envelope over DDS (SPEC section 8): for the README's request on the paper's
mission and for requests across a lane (the random ones are the core's: test_transition), every
agent's setpoints keep their climb and
descent rates and the altitude bounds, and the footprints tile the line at every sampled instant
of the transitions. The nodes run on simulated time driven by this test (20x real time)."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import Point

from formation_msgs.msg import MissionState
from formation_msgs.srv import RequestInspection
from mission_manager.core.formation.progress import ahead_of
from mission_manager.ros.stamps import from_time

from dds import LEAD_WALL, ROOT, TEST_DIR, start_on_sim_time

pytestmark = pytest.mark.dds
SPEED = 20.0  # simulated seconds per wall second (the probe drives /clock)
FAST = 100.0  # ... on a stretch the test checks nothing in (lock-step: the stream keeps up)


def check_window(m, first: int, env) -> int:
    """Rates, bounds and tiling over the offsets received since index ``first``."""
    offs = m.offsets[first:]
    t = np.array([from_time(o.header.stamp) for o in offs])
    z = np.array([[p.z for p in o.positions] for o in offs])
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, z = t[keep], z[keep]
    rates = np.diff(z, axis=0) / np.diff(t)[:, None]
    k = int(np.argmin(rates.min(axis=1)))
    kept = [o for o, ok in zip(offs, keep, strict=True) if ok]
    # what the stream said around the steepest descent, should it break the bound
    where = [
        (from_time(o.header.stamp), o.mission_time, o.state_revision, o.mode, [round(p.z, 4) for p in o.positions])
        for o in kept[max(k - 2, 0) : k + 3]
    ]
    assert rates.max() <= env.max_climb_rate * (1 + 1e-6), rates.max()
    assert -rates.min() <= env.max_descent_rate * (1 + 1e-6), (rates.min(), where)
    assert z.min() >= env.min_altitude - 1e-9
    assert env.max_altitude == 0 or z.max() <= env.max_altitude + 1e-9
    moving = 0
    for o in offs:
        across = np.array([math.sin(o.formation_yaw), -math.cos(o.formation_yaw)])
        x = np.array([[p.x, p.y] for p in o.positions]) @ across
        half = np.asarray(o.coverage_lengths) / 2
        lo, hi = x - half, x + half
        assert np.allclose(lo[1:], hi[:-1], atol=1e-6)  # edge to edge at every instant
        assert hi[-1] - lo[0] >= o.length_surveillance - 1e-6
        moving += not np.allclose(o.coverage_lengths, o.length_surveillance / len(o.positions))
    return moving


def fly_inspection(m, distance, offset, length, count):
    o = m.offsets[-1]
    x, y = ahead_of(o.leader_position.x, o.leader_position.y, o.formation_yaw, m.state.lane, distance, offset)
    first = len(m.offsets)
    answer = m.ask(center=Point(x=x, y=y), length=length, count=count)
    if answer.accepted:
        m.spin_until(lambda: m.offsets[-1].mission_time > answer.far_edge_time + 60.0, 120, "the return")
    return answer, first


def test_readme_request_on_the_paper_mission_keeps_the_envelope(probe, start_mission):
    from mission_manager.core.planning.config import load_parameters, mission_config

    config = ROOT / "config" / "scenario2.yaml"  # the paper's Scenario 2 in one flight (mission.yaml: sorties)
    env = mission_config(load_parameters(config)).geometry.envelope
    m = start_on_sim_time(probe, start_mission, SPEED, lockstep=True, config=config, fleet_size=7)
    m.execute()
    # to the README's request at tau = 300 s (the demo's demo.inspection.time) at FAST: nothing
    # is checked on the way, and the clock runs steadily (no change announced ahead) from the
    # end of the start's ramp to the request, which is made at SPEED
    m.spin_until(
        lambda: m.state.phase == MissionState.PHASE_EXECUTING and m.offsets[-1].mission_time > 10.0, 60, "under way"
    )
    m.clock.speed = FAST
    m.spin_until(lambda: m.offsets[-1].mission_time > 290.0, 120, "mission time 290 s")
    m.clock.speed = SPEED
    m.spin_until(lambda: m.offsets[-1].mission_time > 300.0, 60, "mission time 300 s")
    answer, first = fly_inspection(m, 1500.0, 202.5, 135.0, 5)
    assert answer.accepted and answer.code == RequestInspection.Response.CODE_ACCEPTED, answer.message
    assert answer.altitudes[2] == pytest.approx(35.2, abs=0.05)  # 27 m footprints: 14.06 mm/px
    assert check_window(m, first, env) > 50
    # The assigned UAVs were at the inspection altitude (1 m) all over the area.
    over = [o for o in m.offsets[first:] if answer.near_edge_time <= o.mission_time <= answer.far_edge_time]
    assert over and all(abs(o.altitudes[2] - answer.altitudes[2]) < 1.0 for o in over)


# Requests across the hypothesis ranges of the core's test (test_transition): the far side, the
# middle with three UAVs, the near side; each one is valid where it is asked (300 m ahead on a
# 5 km lane), so each must be accepted.
REQUESTS = [(-95.0, 20.0, 1), (10.0, 90.0, 3), (60.0, 60.0, 2)]


def test_requests_across_the_lane_keep_the_envelope(probe, start_mission, tmp_path):
    """One graph, one long lane (5 km): requests one after the other, each accepted, each flown
    within the climb and descent rates and the altitude bounds, the line tiling throughout."""
    from mission_manager.core.planning.config import load_parameters, mission_config

    config = tmp_path / "long.yaml"
    config.write_text(
        (TEST_DIR / "config" / "small.yaml")
        .read_text()
        .replace("1200.0, 0.0, 1200.0, 600.0", "5000.0, 0.0, 5000.0, 600.0")
    )
    env = mission_config(load_parameters(config)).geometry.envelope
    m = start_on_sim_time(probe, start_mission, SPEED, lockstep=True, config=config)
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 10.0, 60, "the mission under way")
    for offset, length, count in REQUESTS:
        m.spin_until(lambda: m.state.mode == MissionState.MODE_SURVEILLANCE, 60, "surveillance")
        # as far ahead as the leader flies while the request is announced (supervisor.clock_lead)
        answer, first = fly_inspection(m, 300.0 + m.trajectory.speed_limit * LEAD_WALL * SPEED, offset, length, count)
        assert answer.accepted and answer.code == RequestInspection.Response.CODE_ACCEPTED, answer.message
        assert check_window(m, first, env) > 10, (offset, length, count, answer.message)
