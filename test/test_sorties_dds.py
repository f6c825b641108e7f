"""Sorties over DDS with real faults (SPEC section 12): the small mission on a battery two
sorties long, on simulated time the test drives; ``kill -9`` of the coverage planner in the
first sortie, of the supervisor while the fleet flies home and again while it stands on the
ground between the sorties, of the streaming node and of both plan owners on the ground, of the
trajectory optimiser in the second sortie and of the streaming node again on the way home (in
the line: test_execution_dds); the operator's mission/resume after the swap. The setpoint stream
is recorded throughout: it never jumps, but for the streaming node's restart, within its bound."""

import numpy as np
import pytest

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import MissionState

from dds import start_on_sim_time

pytestmark = pytest.mark.dds

SPEED = 16.0  # simulated seconds per wall second: the mission's 14 min in about a minute
FAST = 64.0  # ... lock-step, in the sorties' middles, where nothing changes or is checked
RETURNING, LANDED, COMPLETE = MissionState.PHASE_RETURNING, MissionState.PHASE_LANDED, MissionState.PHASE_COMPLETE
EXECUTING = MissionState.PHASE_EXECUTING


def test_kill_9_in_the_sorties_and_on_the_ground_keeps_the_sorties_and_the_stream(probe, start_mission):
    from test_execution_dds import restart_args, restart_bound

    m = start_on_sim_time(
        probe,
        start_mission,
        SPEED,
        **{
            "energy.battery_wh": 55.0,  # two sorties (mission-plan: tau 0-275 s, 275-422 s)
            "energy.swap_time": 10.0,
            "fleet.home": "[-40.0, 300.0]",
            "mission.auto_swap": "false",
        },
    )
    assert m.state.phase == MissionState.PHASE_READY and m.state.sortie_count == 2
    _, result = m.execute()
    plan_id = m.state.plan_id
    # kill -9 of the area's planner in sortie 1: its successor plans the same area, the sortie
    # flies on (the supervisor refuses any other plan while the mission runs)
    m.spin_until(lambda: m.state.phase == EXECUTING, 30, "sortie 1 taking off")
    m.graph.kill("coverage_planner")
    m.graph.start("coverage_planner", m.config, m.args, log_name="coverage_planner-2")
    fly_fast(m, 20.0, 200.0)  # the sortie ends at tau = 275 s
    m.spin_until(lambda: m.state.phase == RETURNING, 90, "the end of sortie 1: the return")
    assert "sortie 1 ends" in m.state.reason
    m.spin_for(1.0)
    victim = "mode_supervisor"
    m.graph.kill(victim)
    m.state = None
    m.graph.start(victim, m.config, restart_args(m), log_name=f"{victim}-2")
    assert "the return goes on" in restored_line(m, f"{victim}-2")  # the stream was live: RETURNING
    m.spin_until(lambda: m.state is not None and m.state.phase == LANDED, 90, "sortie 1 landed")
    assert m.state.sortie == 1 and m.state.sortie_count == 2
    landed_tau = m.state.mission_time
    # the stream's messages stamped before the landing may still be on their way: then on the ground
    m.spin_until(lambda: max(abs(p.z) for p in m.offsets[-1].positions) < 1e-6, 10, "the setpoints on the ground")
    spots = np.array([[p.x, p.y, p.z] for p in m.offsets[-1].positions])
    # kill -9 on the ground: back LANDED, where it was, nothing takes off by itself
    m.graph.kill(victim)
    m.state = None
    m.graph.start(victim, m.config, restart_args(m), log_name=f"{victim}-3")
    restored = restored_line(m, f"{victim}-3")
    # the record says LANDED; one the disk had not caught up with yet (an fsync that took seconds
    # on a loaded machine, seen twice) says the return, which the live stream has flown: it goes
    # on and lands at once
    assert "restored after a restart: landed" in restored or "the return goes on" in restored
    m.spin_until(lambda: m.state is not None, 30, "the restarted supervisor's state")
    m.spin_for(2.0)
    assert m.state.phase == LANDED and m.state.mission_time == pytest.approx(landed_tau)
    held = np.array([[p.x, p.y, p.z] for p in m.offsets[-1].positions])
    assert np.abs(held - spots).max() < 1e-6
    # kill -9 of the streaming node on the ground: its successor streams the same hold
    m.graph.kill("distance_computer")
    m.spin_for(2.0)
    count = len(m.offsets)
    m.graph.start("distance_computer", m.config, m.args, log_name="distance_computer-2")
    m.spin_until(lambda: len(m.offsets) > count + 5, 40, "the restarted stream")
    held = np.array([[p.x, p.y, p.z] for p in m.offsets[-1].positions])
    assert m.state.phase == LANDED and np.abs(held - spots).max() < 1e-6
    # kill -9 of both plan owners on the ground: their successors publish the same plan (and
    # split); the mission stays LANDED where it was
    assert "[INFO]" in m.graph.log("coverage_planner-2")  # up since sortie 1
    m.trajectory = None
    for owner in ("coverage_planner", "trajectory_optimiser"):
        m.graph.kill(owner)
    m.graph.start("coverage_planner", m.config, m.args, log_name="coverage_planner-3")
    m.graph.start("trajectory_optimiser", m.config, m.args, log_name="trajectory_optimiser-2")
    m.spin_until(lambda: m.trajectory is not None, 60, "the restarted owners' plan")
    assert m.trajectory.plan_id == plan_id
    m.spin_for(1.0)
    held = np.array([[p.x, p.y, p.z] for p in m.offsets[-1].positions])
    assert m.state.phase == LANDED and m.state.plan_id == plan_id and m.state.sortie == 1
    assert np.abs(held - spots).max() < 1e-6
    # the goal was lost with the first restart: a new one takes the landed mission over
    _, result = m.execute(start_time=0.0)
    r = m.trigger(m.resume_client)  # the operator swapped the batteries
    assert r.success, r.message
    m.spin_until(lambda: m.state.phase == EXECUTING and m.state.sortie == 2, 30, "sortie 2 taking off")
    assert m.state.join_mission_time == pytest.approx(landed_tau)  # on from where sortie 1 stopped
    # kill -9 of the plan's owner in sortie 2: its successor sends the same plan and split; the
    # sortie flies on untouched
    m.spin_until(lambda: m.state.phase == EXECUTING and not m.state.joining, 60, "sortie 2 on the line")
    m.graph.kill("trajectory_optimiser")
    m.graph.start("trajectory_optimiser", m.config, m.args, log_name="trajectory_optimiser-3")
    m.spin_until(lambda: "[INFO]" in m.graph.log("trajectory_optimiser-3"), 40, "the restarted optimiser")
    fly_fast(m, m.offsets[-1].mission_time, 360.0)  # the mission ends at tau = 422 s
    # kill -9 of the streaming node on the way home: the watchdog's fault pause holds the return
    # (sorties.hold_return) through the silence, and once the stream is back the return flies on
    # from where the UAVs were last told to be
    m.spin_until(lambda: m.state.phase == RETURNING and m.state.sortie == 2, 120, "the end of sortie 2: the return")
    last_old = {i: log[-1] for i, log in m.setpoint_log.items()}
    since = len(m.states)
    m.graph.kill("distance_computer")
    m.spin_until(lambda: any("setpoint stream silent" in s.reason for s in m.states[since:]), 20, "the return held")
    assert m.state.phase == RETURNING and "the return home holds" in m.state.reason
    m.spin_for(2.0)  # 32 s of simulated silence: longer than what is left of the return
    m.graph.start("distance_computer", m.config, m.args, log_name="distance_computer-3")
    m.spin_until(
        lambda: any(s.phase == RETURNING and "the return goes on" in s.reason for s in m.states[since:]),
        40,
        "the return on again",
    )
    assert "setpoint stream back" in m.graph.log("mode_supervisor-3")
    m.spin_until(lambda: m.state.phase == COMPLETE, 120, "the mission complete, landed")
    assert m.state.plan_id == plan_id
    assert m.result(result).outcome == ExecuteMission.Result.OUTCOME_COMPLETED
    assert m.state.landing_phase == COMPLETE and m.state.sortie == 2
    # the one step beyond the continuity bound is the stream's restart, within its bound (SPEC
    # section 8, on this simulated clock: the silence is judged on the steady clock)
    first_new = {}
    for i, (t_old, p_old) in last_old.items():
        new = [(t, p) for t, p in m.setpoint_log[i] if t > t_old]
        assert new and np.linalg.norm(new[0][1] - p_old) <= restart_bound(m, SPEED), i
        first_new[i] = new[0][0]
    others = [(i, s) for i, s in m.recorder.violations if abs(s.stamp - first_new[i]) > 1e-9]
    assert not others, others[:3]


def fly_fast(m, start: float, end: float) -> None:
    """From mission time ``start`` (the line joined) to ``end`` at FAST, lock-step, then back on
    SPEED's own clock. The stretch must end a whole clock lead (LEAD_WALL at SPEED, 13 s) and
    FAST's overshoot before the next change announced ahead: the probe ticks the clock itself and
    lock-step holds it within two steps of the stream, so it runs a few 0.8 s steps past ``end``
    at most."""
    m.spin_until(
        lambda: m.state.phase == EXECUTING and not m.state.joining and m.offsets[-1].mission_time >= start,
        60,
        f"tau {start:.0f} s on the line",
    )
    m.clock.speed, m.clock.lockstep = FAST, True
    try:
        m.spin_until(lambda: m.offsets[-1].mission_time > end, 60, f"tau {end:.0f} s at {FAST:g}x")
    finally:
        m.clock.speed, m.clock.lockstep = SPEED, False


def restored_line(m, log_name: str) -> str:
    """The restarted supervisor's restore, as it logs it. Its mission/state saying so can be
    overtaken before this test's reader is matched to the new publisher (mission/state keeps
    one message for late joiners): a stale record's return that the live stream has already
    flown lands in the next tick (CI, stop 30: the state heard first was the landing)."""
    m.spin_until(lambda: "restored after a restart" in m.graph.log(log_name), 60, "the supervisor back")
    return next(line for line in m.graph.log(log_name).splitlines() if "restored after a restart" in line)
