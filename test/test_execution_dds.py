"""Execution over real DDS, four separate processes on the wall clock (SPEC section 8): the goal,
pause, resume, abort and their refusals, autostart, the parameter lock, and real faults
(`kill -9` of a process group, a restarted graph) with tau monotone and no setpoint jump."""

import json

import numpy as np
import pytest
from rclpy.parameter import Parameter

from formation_msgs.action import ExecuteMission
from formation_msgs.msg import MissionState
from mission_manager.core.execution.persistence import VERSION
from mission_manager.ros.stamps import from_time

from dds import set_param

pytestmark = pytest.mark.dds
EXECUTING, PAUSING, PAUSED, ABORTED, READY = (
    MissionState.PHASE_EXECUTING,
    MissionState.PHASE_PAUSING,
    MissionState.PHASE_PAUSED,
    MissionState.PHASE_ABORTED,
    MissionState.PHASE_READY,
)


# A restarted supervisor waits up to mission.restore_wait for the live stream: discovery on a
# loaded CI machine can take longer than the 3 s default, and these tests are about that path.
RESTART_WAIT = 10.0


def restart_args(m) -> list[str]:
    """The graph's parameter overrides with the restart's own mission.restore_wait."""
    return [a for a in m.args if not a.startswith("mission.restore_wait:=")] + [f"mission.restore_wait:={RESTART_WAIT}"]


def setpoints_still(m, seconds: float = 2.0) -> bool:
    """Whether every setpoint stamped after the state last received (the phase the test just
    saw) holds still over the next ``seconds``: under load a setpoint stamped before that state
    (the tail of a stop's ramp) may still be queued behind it."""
    since = from_time(m.state.header.stamp)
    start = {i: len(log) for i, log in m.setpoint_log.items()}
    m.spin_for(seconds)
    moved = 0.0
    for i, log in m.setpoint_log.items():
        new = [p for t, p in log[start[i] :] if t >= since]
        assert len(new) >= 5, "the setpoint stream must go on while the mission holds"
        moved = max(moved, float(np.abs(np.array(new) - new[0]).max()))
    return moved == 0.0


def test_nothing_moves_before_the_goal_then_the_goal_flies_and_cancel_aborts(start_mission):
    m = start_mission()
    assert m.state.phase == READY
    assert setpoints_still(m)
    handle, result = m.execute()
    m.spin_until(lambda: m.state.phase == EXECUTING and m.offsets[-1].mission_time > 3.0, 20, "tau running")
    assert not setpoints_still(m, 1.0)
    cancel = handle.cancel_goal_async()
    m.spin_until(cancel.done, 10, "the cancel answer")
    res = m.result(result)
    assert res.outcome == ExecuteMission.Result.OUTCOME_ABORTED and res.mission_time > 3.0
    # published before the result, but DDS orders nothing across two topics: allow the delivery
    m.spin_until(lambda: m.state.phase == ABORTED, 5, "mission/state ABORTED")
    assert setpoints_still(m)
    assert not m.recorder.violations, m.recorder.violations[:3]


def test_autostart_flies_without_a_goal(start_mission):
    m = start_mission(**{"mission.autostart": "true"})
    m.spin_until(lambda: m.state.phase == EXECUTING and m.offsets[-1].mission_time > 2.0, 20, "autostart")


def test_every_command_answered_and_refused_with_a_reason(start_mission):
    m = start_mission()
    r = m.trigger(m.pause_client)
    assert not r.success and "nothing is executing" in r.message
    r = m.trigger(m.resume_client)
    assert not r.success and "not paused" in r.message
    # A goal for another plan is rejected with its code.
    _, future = m.execute(plan_id="0" * 64)
    res = m.result(future)
    assert (res.outcome, res.code) == (ExecuteMission.Result.OUTCOME_REJECTED, ExecuteMission.Result.CODE_UNKNOWN_PLAN)
    handle, result = m.execute(plan_id=m.state.plan_id)
    m.wait_phase(EXECUTING)
    _, second = m.execute()
    res = m.result(second)
    assert (res.outcome, res.code) == (ExecuteMission.Result.OUTCOME_REJECTED, ExecuteMission.Result.CODE_BUSY)
    r = m.trigger(m.resume_client)
    assert not r.success and "not paused" in r.message  # resume while executing
    m.spin_for(2.0)
    r = m.trigger(m.pause_client)
    assert r.success and "decelerating" in r.message
    r = m.trigger(m.pause_client)
    assert not r.success and "already" in r.message
    m.wait_phase(PAUSED, 15)
    m.spin_until(lambda: m.offsets[-1].phase == PAUSED, 5, "offsets of the paused mission")
    tau = m.offsets[-1].mission_time
    r = m.trigger(m.pause_client)
    assert not r.success and "already paused" in r.message
    m.spin_for(1.0)
    assert m.offsets[-1].mission_time == tau  # held
    r = m.trigger(m.resume_client)
    assert r.success
    m.spin_until(lambda: m.offsets[-1].mission_time > tau + 1.0, 20, "tau running again")
    cancel = handle.cancel_goal_async()
    m.spin_until(cancel.done, 10, "the cancel answer")
    assert m.result(result).outcome == ExecuteMission.Result.OUTCOME_ABORTED
    r = m.trigger(m.resume_client)
    assert not r.success
    taus = m.mission_times()
    back = np.flatnonzero(np.diff(taus) < -1e-9)
    assert not len(back), [(int(i), taus[max(0, i - 3) : i + 4].tolist()) for i in back[:3]]
    assert not m.recorder.violations, m.recorder.violations[:3]


def test_the_parameter_lock_refuses_then_accepts(start_mission):
    m = start_mission()
    plan_id = m.state.plan_id
    handle, result = m.execute()
    m.wait_phase(EXECUTING)
    # mission/state reaches each node on a path of its own: a plan owner's lock is as current as
    # the last state it heard (CI asked the planner once within milliseconds of the goal, and once
    # half a second after it on a loaded machine). Each says when it takes the lock; the
    # supervisor refuses a new plan while locked whatever the owners have heard.
    for owner in ("coverage_planner", "trajectory_optimiser"):
        m.spin_until(lambda o=owner: "the plan is locked" in m.graph.log(o), 30, f"{owner}'s lock")
    r = set_param(m, "coverage_planner", Parameter("quality.coverage_length", Parameter.Type.DOUBLE, 150.0))
    assert not r.successful and "cannot change until it completes or is aborted" in r.reason
    r = set_param(m, "trajectory_optimiser", Parameter("limits.cruise_speed", Parameter.Type.DOUBLE, 8.0))
    assert not r.successful and "cannot change" in r.reason
    r = set_param(m, "trajectory_optimiser", Parameter("trajectory.path_dt", Parameter.Type.DOUBLE, 2.0))
    assert r.successful  # it only samples mission/leader_path
    # Nothing is accepted and ignored: a start-up parameter is refused while running, a
    # between-missions one while the mission flies ...
    r = set_param(m, "mode_supervisor", Parameter("mission.state_file", Parameter.Type.STRING, "/tmp/elsewhere.json"))
    assert not r.successful and "read-only while running" in r.reason
    r = set_param(m, "mode_supervisor", Parameter("formation.transition", Parameter.Type.STRING, "paper"))
    assert not r.successful and "a mission is executing" in r.reason
    # ... and one applied at once is: the stream's rate (from 20 Hz) ...
    assert 0.04 <= stream_period(m, 2.0) <= 0.06
    r = set_param(m, "distance_computer", Parameter("formation.rate", Parameter.Type.DOUBLE, 5.0))
    assert r.successful, r.reason
    m.spin_for(0.5)
    assert 0.18 <= stream_period(m, 3.0) <= 0.22
    assert set_param(m, "distance_computer", Parameter("formation.rate", Parameter.Type.DOUBLE, 20.0)).successful
    # ... and the stream watchdog's timeout (1 s in small.yaml): a 2.5 s stop of the stream with
    # 10 s is no fault, the same stop with 1 s pauses the mission.
    r = set_param(m, "mode_supervisor", Parameter("supervisor.stream_timeout", Parameter.Type.DOUBLE, 10.0))
    assert r.successful, r.reason
    seen = len(m.states)
    freeze(m, "distance_computer", 2.5)
    m.spin_for(1.0)
    assert [s.reason for s in m.states[seen:] if s.phase != EXECUTING] == [], "paused with a 10 s timeout"
    assert set_param(
        m, "mode_supervisor", Parameter("supervisor.stream_timeout", Parameter.Type.DOUBLE, 1.0)
    ).successful
    freeze(m, "distance_computer", 2.5)
    m.spin_until(lambda: any("setpoint stream silent" in s.reason for s in m.states[-200:]), 10, "the fault pause")
    cancel = handle.cancel_goal_async()
    m.spin_until(cancel.done, 10, "the cancel answer")
    m.result(result)
    m.wait_phase(ABORTED)
    r = set_param(m, "mode_supervisor", Parameter("formation.transition", Parameter.Type.STRING, "paper"))
    assert r.successful, r.reason  # between missions
    # An integer where a float is expected is taken as that number (once the planner has heard
    # the abort).
    m.spin_until(lambda: "the plan is unlocked" in m.graph.log("coverage_planner"), 30, "the planner's unlock")
    r = set_param(m, "coverage_planner", Parameter("quality.coverage_length", Parameter.Type.INTEGER, 150))
    assert r.successful, r.reason
    m.spin_until(lambda: m.state.plan_id != plan_id and m.state.phase == READY, 30, "the new plan in READY")
    held = [log[-1][1] for log in m.setpoint_log.values()]
    m.spin_for(1.0)
    assert all(np.allclose(log[-1][1], p) for log, p in zip(m.setpoint_log.values(), held, strict=True))


def stream_period(m, seconds: float) -> float:
    """The median period of uav_1/setpoint over the next ``seconds`` (the median: load may delay
    a message, it does not change the timer's period)."""
    start = len(m.setpoint_log[1])
    m.spin_for(seconds)
    stamps = np.array([t for t, _ in m.setpoint_log[1][start:]])
    assert len(stamps) >= 5, "the stream stopped"
    return float(np.median(np.diff(stamps)))


def freeze(m, name: str, seconds: float) -> None:
    """SIGSTOP a node's process group for ``seconds`` (its stream stops, the process lives)."""
    import os
    import signal

    pid = m.graph.get(name).pid
    os.killpg(pid, signal.SIGSTOP)
    try:
        m.spin_for(seconds)
    finally:
        os.killpg(pid, signal.SIGCONT)


def restart_bound(m, speed: float = 1.0) -> float:
    """SPEC: the first setpoint after the streaming node restarts is within this of the last old
    one: what the leader flies before the supervisor hears the silence (stream_timeout and one
    watchdog period), the stop's announcement (supervisor.clock_lead) and its braking distance, + 1 m.
    On a simulated clock ``speed`` times real time the silence is heard on the steady clock:
    ``speed`` times as many simulated seconds (clock_lead is set in simulated seconds already)."""
    from mission_manager.core.planning.config import load_parameters
    from mission_manager.nodes.mode_supervisor import WATCH_PERIOD
    from mission_manager.parameters import PARAMETERS

    t = m.trajectory
    v, a = t.speed_limit, t.acceleration_limit
    values = {p.name: p.default for p in PARAMETERS} | load_parameters(m.config)
    values |= dict(arg.split(":=", 1) for arg in m.args)  # the test's own parameters win, as in the graph
    timeout, lead = float(values["supervisor.stream_timeout"]), float(values["supervisor.clock_lead"])
    return v * (speed * (timeout + WATCH_PERIOD) + lead) + v * v / (2.0 * a) + 1.0


def test_kill_9_of_each_pipeline_node_in_turn_keeps_tau_and_the_mission(start_mission):
    """One mission, three real faults in turn: the planner and the optimiser (the mission flies
    on, untouched), then the streaming node (the mission pauses on the silence and resumes by
    itself once the stream is back). tau stays monotone, the plan the same, and the only step
    beyond the continuity bound is the one across the stream's restart, within its bound."""
    m = start_mission()
    plan_id = m.state.plan_id
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 2.5, 30, "the mission under way")
    for victim in ("coverage_planner", "trajectory_optimiser"):
        m.graph.kill(victim)
        m.spin_for(1.0)  # the mission flies on without it
        m.graph.start(victim, m.config, m.args, log_name=f"{victim}-2")
        m.spin_until(lambda v=victim: "[INFO]" in m.graph.log(f"{v}-2"), 40, f"the restarted {victim}")
        tau = m.offsets[-1].mission_time
        m.spin_until(lambda t=tau: m.offsets[-1].mission_time > t + 1.0, 20, f"tau running after {victim}")
        assert m.state.plan_id == plan_id and m.state.phase == EXECUTING, (victim, m.state.reason)
        assert not m.recorder.violations, (victim, m.recorder.violations[:3])
    victim = "distance_computer"
    m.spin_for(0.5)
    last_old = {i: log[-1] for i, log in m.setpoint_log.items()}
    m.graph.kill(victim)
    m.spin_for(2.0)
    m.graph.start(victim, m.config, m.args, log_name=f"{victim}-2")
    # The stream was silent: the mission paused, and resumes by itself once it is back.
    m.spin_until(lambda: any(s.phase in (PAUSING, PAUSED) for s in m.states[-50:]), 20, "a fault pause")
    assert "setpoint stream silent" in " ".join(s.reason for s in m.states)
    tau = max(o.mission_time for o in m.offsets)
    m.spin_until(
        lambda: m.state.phase == EXECUTING and m.offsets[-1].mission_time > tau + 3.0, 40, "the mission executing again"
    )
    m.spin_for(2.0)
    assert m.state.plan_id == plan_id and m.state.phase == EXECUTING
    taus = m.mission_times()
    assert np.all(np.diff(taus) >= -1e-9), "tau went backwards"
    # The step across the restart is held to the restart bound, every other one to the
    # continuity bound.
    bound = restart_bound(m)
    first_new = {}
    for i, (t_old, p_old) in last_old.items():
        new = [(t, p) for t, p in m.setpoint_log[i] if t > t_old]
        assert new and np.linalg.norm(new[0][1] - p_old) <= bound
        first_new[i] = new[0][0]
    others = [(i, s) for i, s in m.recorder.violations if abs(s.stamp - first_new[i]) > 1e-9]
    assert not others, others[:3]


def test_kill_9_of_the_supervisor_mid_inspection_keeps_tau_the_mission_and_the_inspection(start_mission):
    """The supervisor restarts from its state file on the live stream: the mission executes on,
    the inspection in progress survives, a new goal takes the orphaned mission over and
    mission/abort ends it."""
    from geometry_msgs.msg import Point

    from mission_manager.core.formation.progress import ahead_of

    victim = "mode_supervisor"
    m = start_mission()
    plan_id = m.state.plan_id
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 2.5, 30, "the mission under way")
    o = m.offsets[-1]
    x, y = ahead_of(o.leader_position.x, o.leader_position.y, o.formation_yaw, m.state.lane, 700.0, 80.0)
    answer = m.ask(center=Point(x=x, y=y), length=60.0, count=3)
    assert answer.accepted, answer.message
    m.spin_until(lambda: m.state.mode == MissionState.MODE_INSPECTION, 10, "inspection mode")
    inspection = m.state.inspection_id
    m.spin_for(1.5)  # state-file writes (10 Hz)
    m.graph.kill(victim)
    m.spin_for(2.0)
    m.graph.start(victim, m.config, restart_args(m), log_name=f"{victim}-2")
    # The last state before the kill is still the newest one received: wait for the new
    # supervisor's own (it restores once the latched plan reaches it).
    m.spin_until(lambda: "restored" in m.graph.log(f"{victim}-2"), 40, "the restarted supervisor's restore")
    m.spin_until(
        lambda: m.state.phase == EXECUTING and m.offsets[-1].mission_time > m.offsets[0].mission_time + 10.0,
        40,
        "the mission executing again",
    )
    m.spin_for(2.0)
    assert m.state.plan_id == plan_id and m.state.phase == EXECUTING
    assert m.state.inspection_id == inspection and m.state.mode == MissionState.MODE_INSPECTION
    # The goal died with the old supervisor: a new one takes the mission over where it is,
    # and mission/abort (no goal needed) ends it.
    tau = m.offsets[-1].mission_time
    _, result = m.execute()
    m.spin_for(1.0)
    assert m.state.phase == EXECUTING and "goal attached" in m.state.reason
    assert m.offsets[-1].mission_time >= tau
    answer = m.trigger(m.abort_client)
    assert answer.success, answer.message
    outcome = m.result(result)
    assert outcome.outcome == ExecuteMission.Result.OUTCOME_ABORTED and "mission/abort" in outcome.message
    m.wait_phase(ABORTED)
    assert not m.trigger(m.abort_client).success  # nothing left to abort
    assert np.all(np.diff(m.mission_times()) >= -1e-9), "tau went backwards"
    assert not m.recorder.violations, m.recorder.violations[:3]


def test_restarted_bringup_comes_back_paused_at_the_recorded_tau(probe, graph, tmp_path):
    from conftest import SMALL_CONFIG
    from dds import Mission

    state_file = tmp_path / "state.json"
    args = [f"mission.state_file:={state_file}"]
    m = Mission(probe, graph, SMALL_CONFIG, 5, state_file)
    graph.start("bringup", SMALL_CONFIG, args)
    m.spin_until(lambda: m.state is not None and m.state.phase == READY, 60, "bringup READY")
    m.execute()
    m.spin_until(lambda: m.offsets and m.offsets[-1].mission_time > 3.0, 30, "the mission under way")
    m.spin_for(1.2)
    tau_kill = m.offsets[-1].mission_time
    graph.kill("bringup")
    recorded = json.loads(state_file.read_text())
    assert recorded["state"]["phase"] == EXECUTING
    m.state = None
    graph.start("bringup", SMALL_CONFIG, args, log_name="bringup-2")
    m.spin_until(lambda: m.state is not None and m.state.phase == PAUSED, 60, "bringup back PAUSED")
    # never behind what the fleet flew (it went back 1.0-1.1 s with the 1 Hz record before): the
    # record is at most FILE_PERIOD old and restored RESTORE_AHEAD on; a delivery's lag above
    from mission_manager.nodes.supervisor_restart import RESTORE_AHEAD

    assert tau_kill <= m.state.mission_time <= tau_kill + RESTORE_AHEAD + 0.25
    assert "recorded" in m.state.reason
    r = m.trigger(m.resume_client)
    assert r.success, r.message
    tau = m.state.mission_time
    m.spin_until(lambda: m.offsets[-1].mission_time > tau + 2.0, 30, "tau running after resume")


def test_missing_or_corrupt_state_file_gives_a_clear_line_and_ready(start_mission):
    """A supervisor started over no state file, over one that is not JSON and over one with no
    state in it: each time a clear line (an ERROR for a damaged file), no execution state
    restored, and READY on the plan. Three fresh starts of the supervisor beside one planner and
    optimiser: with no setpoint stream there is no live mission to adopt, so each start is the
    fresh start of a new graph (the restart beside a live stream is the test below)."""
    m = start_mission(wait_ready=False, nodes=("coverage_planner", "trajectory_optimiser"))
    for k, content in enumerate((None, "{corrupt", json.dumps({"version": VERSION}))):
        name = f"mode_supervisor-{k}"
        if k:
            m.graph.kill("mode_supervisor")
        if content is None:
            m.state_file.unlink(missing_ok=True)
        else:
            m.state_file.write_text(content)
        m.state = None  # the state of this start's supervisor, not of the one before
        m.graph.start("mode_supervisor", m.config, m.args, log_name=name)
        m.spin_until(
            lambda n=name: m.state is not None and m.state.phase == READY and "ready: waiting for" in m.graph.log(n),
            60,
            f"READY over {content!r}",
        )
        log = m.graph.log(name)
        assert "no execution state restored" in log, content
        if content is not None:
            assert "ERROR" in log and ("not JSON" in log or "corrupt" in log), (content, log)
        assert all(m.graph.alive().values()), content


def _damage(path, how: str) -> None:
    """The state file as the issue found it after a crash: deleted, garbage, a NaN clock."""
    if how == "deleted":
        path.unlink()
    elif how == "garbage":
        path.write_bytes(b"\x00\xff garbage \xfe" * 50)
    else:
        rec = json.loads(path.read_text())
        rec["state"]["clock_mission_time"] = float("nan")
        path.write_text(json.dumps(rec))


def test_a_supervisor_restart_without_a_usable_state_file_holds_the_live_stream_paused(start_mission):
    """Three restarts of the supervisor in one mission, each over a state file damaged as the
    issue found one after a crash (garbage, a NaN clock, deleted): each time the new
    supervisor holds the live stream PAUSED at its tau, and the resume joins and flies on."""
    m = start_mission()
    m.execute()
    m.spin_until(lambda: m.offsets[-1].mission_time > 2.5, 30, "the mission under way")
    for k, how in enumerate(("garbage", "nan clock", "deleted"), start=2):
        name = f"mode_supervisor-{k}"
        m.spin_for(1.0)  # state-file writes (10 Hz)
        assert m.state_file.exists(), how
        m.graph.kill("mode_supervisor")
        _damage(m.state_file, how)
        m.spin_for(1.0)
        m.graph.start("mode_supervisor", m.config, restart_args(m), log_name=name)
        m.spin_until(
            lambda n=name: "without a usable state file" in m.graph.log(n) and m.state.phase == PAUSED,
            40,
            f"the restarted supervisor PAUSED at the live stream ({how})",
        )
        assert "without a usable state file" in m.state.reason, how
        tau = m.state.mission_time
        assert tau > 2.5, how  # the stream's tau, not 0
        # held where the stream was: every setpoint still, and no step of the stream across the
        # restart beyond the continuity bound (the recorder sees every setpoint)
        assert setpoints_still(m, 1.0), how
        assert not m.recorder.violations, (how, m.recorder.violations[:3])
        r = m.trigger(m.resume_client)
        assert r.success, (how, r.message)
        m.spin_until(
            lambda t=tau: m.state.phase == EXECUTING and m.offsets[-1].mission_time > t + 1.0, 40, f"resumed ({how})"
        )
        assert not m.recorder.violations, (how, m.recorder.violations[:3])
    assert all(m.graph.alive().values())
