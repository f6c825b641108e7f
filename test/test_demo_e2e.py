"""The main job end to end: a short scenario flown over DDS by the simulator, started by an
ExecuteMission goal, paused and resumed, with an inspection; proven by the independent monitor."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from mission_manager.monitor.grid import inside_polygon, rectangle

from dds import TEST_DIR, executable, run_demo

pytestmark = pytest.mark.dds


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    done = run_demo(TEST_DIR / "config" / "demo_short.yaml", out, 300)
    return out, done.stdout, json.loads((out / "run.json").read_text())


def test_short_mission_covers_the_polygon(demo):
    _, stdout, run = demo
    mon = run["monitor"]
    assert mon["imaged_fraction"] >= 0.999 and mon["gap_fraction"] <= 0.001
    assert mon["missed_samples"] == 0
    assert "covered" in stdout and "executing" in stdout  # the progress line
    assert run["goal"]["outcome"] == 1  # COMPLETED, through a real ExecuteMission goal


def test_lock_step_never_waits_for_setpoints_that_cannot_come(demo):
    """The simulator never ran on without setpoints (sim.stall_timeout): before its first
    aligning step counted the held setpoints, most demos stood 2 s at the start waiting for a
    tick of the distance computer's timer that lay beyond that step, then ran on without it."""
    out, _, _ = demo
    log = (out / "logs" / "fleet_simulator.log").read_text()
    assert "simulating 5 UAVs" in log and "no setpoints for" not in log, log[-2000:]


def test_inspection_area_imaged_at_its_gsd_measured_on_the_raster(demo):
    """Recomputed here from the monitor's raster and the request the demo made (centre, side,
    count): nothing of the planner's state."""
    out, _, run = demo
    insp = run["inspection"]
    assert insp["accepted"], insp["message"]
    data = np.load(out / "monitor.npz")
    best, cell, origin = data["best_gsd"], float(data["cell"]), data["origin"]
    ys = origin[1] + (np.arange(best.shape[0]) + 0.5) * cell
    xs = origin[0] + (np.arange(best.shape[1]) + 0.5) * cell
    gx, gy = np.meshgrid(xs, ys)
    square = rectangle(insp["center"][0], insp["center"][1], insp["lane_axis_yaw"], insp["length"], insp["length"])
    inside = inside_polygon(square, gx, gy) & inside_polygon(data["polygon"], gx, gy)
    gsd = insp["length"] / insp["count"] / 1920
    assert inside.sum() > 1000
    assert float((best[inside] <= gsd * (1 + 1e-6)).mean()) == pytest.approx(1.0)


def test_pause_and_resume_flown_and_no_setpoint_jumped(demo):
    _, _, run = demo
    p = run["pause"]
    assert p["pause_ok"] and p["resume_ok"] and p["paused_tau"] >= p["requested_tau"]
    log = np.array(run["speed_log"])
    paused = (log[:, 0] > p["paused_t"] + 1.0) & (log[:, 0] < p["resume_sent"])
    assert paused.any() and np.all(log[paused, 2] == 0.0)  # the leader held still
    c = run["continuity"]
    assert c["violations"] == 0 and c["setpoints"] > 1000
    env = run["envelope"]
    for agent in c["agents"].values():
        assert agent["climb_mps"] <= env["max_climb_rate"] + 1e-9
        assert agent["descent_mps"] <= env["max_descent_rate"] + 1e-9


def test_report_and_plots_written(demo):
    out, _, _ = demo
    report = (out / "report.md").read_text()
    for column in (
        "L (m)",
        "l_i (m)",
        "GSD (mm/px)",
        "Alt (m)",
        "ΣDist (km)",
        "leader flown (km)",
        "ΣTime (h)",
        "assigned l_i (m)",
        "unassigned GSD (mm/px)",
        "imaged",
        "gap area",
        "largest step",
        "setpoint climb",
    ):
        assert column in report, column
    for png in ("paths.png", "speed.png", "altitude.png", "altitude_inspection.png"):
        assert (out / png).stat().st_size > 10_000


def _short_config(tmp_path, name: str, extra_demo: str) -> "Path":
    """demo_short.yaml with lines added to its demo section (no pause, no inspection)."""
    config = tmp_path / f"{name}.yaml"
    config.write_text(
        (TEST_DIR / "config" / "demo_short.yaml")
        .read_text()
        .replace("      timeout: 240.0", "      timeout: 240.0\n" + extra_demo)
        .replace("      time: 40.0", "      time: 0.0")
        .replace("        time: 20.0", "        time: 0.0")
    )
    return config


def test_demo_exits_at_once_and_not_zero_when_the_whole_fleet_is_lost(tmp_path):
    """Every UAV dropped (a forced failure, so the exit path is always taken): the run ends at
    once with the reason and status 1, long before demo.timeout."""
    faults = '      faults: ["drop 1 20", "drop 2 20", "drop 3 20", "drop 4 20", "drop 5 20"]'
    config = _short_config(tmp_path, "lost", faults)
    t0 = time.monotonic()
    done = subprocess.run(
        [str(executable("mission-demo")), str(config), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 1, done.stdout[-2000:]
    assert "FAILED: the whole fleet is lost (UAV 1: last pose" in done.stdout, done.stdout[-2000:]
    assert time.monotonic() - t0 < 120.0  # not the 240 s timeout


def _pid(pattern: str, parent: int) -> int:
    """The process of ``parent``'s children (the demo's nodes) whose command line matches."""
    out = subprocess.run(["pgrep", "-P", str(parent), "-f", pattern], capture_output=True, text=True).stdout.split()
    assert out, f"no child of {parent} matches {pattern!r}"
    return int(out[0])


def test_a_stalled_pose_consumer_slows_the_simulation_and_loses_nothing(tmp_path):
    """SIGSTOP of the supervisor, of the monitor, then of the distance computer, for 3 s of wall
    time each while the mission flies (at 250x, 750 s of simulated time each, 150 times the pose
    timeout): simulated time waits for them (lock-step), so no UAV is lost, no pose sample is
    missed, the stream is never judged silent, and the run passes (the distance computer's 3 s
    are within sim.stall_timeout, after which the simulator would run on without setpoints)."""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [str(executable("mission-demo")), str(TEST_DIR / "config" / "demo_short.yaml"), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if "ExecuteMission goal sent" in line:
                break
        time.sleep(2.0)
        for name in ("mode_supervisor", "coverage_monitor", "distance_computer"):
            pid = _pid(name, proc.pid)
            os.kill(pid, signal.SIGSTOP)
            time.sleep(3.0)
            os.kill(pid, signal.SIGCONT)
        lines += proc.stdout.readlines()
        assert proc.wait(timeout=300) == 0, "".join(lines)[-3000:]
    finally:
        if proc.poll() is None:
            proc.kill()
    run = json.loads((out / "run.json").read_text())
    assert run["monitor"]["missed_samples"] == 0
    assert run["monitor"]["imaged_fraction"] >= 0.999
    assert all(all(active) for _, _, _, active in run["events"]), [e for e in run["events"] if not all(e[3])]
    assert not any("lost" in reason for _, _, reason, _ in run["events"])
    assert not any("setpoint stream silent" in reason for _, _, reason, _ in run["events"]), run["events"]


def test_the_photo_scenario_is_imaged_whole_in_frames_at_its_overlaps(tmp_path):
    """`make demo SCENARIO=photo` (SPEC section 13): every frame triggered and taken (the
    monitor's count is `mission-plan`'s image_count with the stretch the inspection's slow-down
    laid anew), the whole area in frames, and the front and side overlaps the monitor measured
    from the frames as taken at least 75 / 60 %, through the inspection's lower frames too."""
    from mission_manager.cli import plan_to_json
    from mission_manager.core.execution.slowdown import as_flown
    from mission_manager.core.execution.snapshot import SlowDown
    from mission_manager.core.planning.config import load_parameters, mission_config
    from mission_manager.core.planning.frames import frame_schedule
    from mission_manager.core.planning.plan import plan_mission

    from dds import ROOT

    config = ROOT / "config" / "photo.yaml"
    run_demo(config, tmp_path, 600)
    run = json.loads((tmp_path / "run.json").read_text())
    frames = run["monitor"]["frames"]
    plan = plan_mission(mission_config(load_parameters(config)))
    planned = plan_to_json(plan)
    # the scenario's inspection slowed the clock: its stretch of frames laid anew, and triggered
    state = json.loads((tmp_path / "mission_state.json").read_text())["state"]
    slow = tuple(
        SlowDown(*row)
        for row in zip(
            state["slowdown_rate"], state["slowdown_from"], state["slowdown_start"], state["slowdown_end"], strict=True
        )
    )
    assert len(slow) == 1 and slow[0].rate < 1.0 and run["inspection"]["time_rate"] == slow[0].rate
    geo = plan.flight.geometry
    flown = [as_flown(e.samples[:, 0], slow, geo.photo.trigger_interval)[0] for e in frame_schedule(geo, plan.flight)]
    assert frames["frames"] == sum(len(t) for t in flown) > planned["image_count"]
    # the simulator's cameras took every frame triggered, near where it was planned (the
    # vehicles' lag at cruise, 2.25 m here: a third of the 7.2 m between frames)
    taken = run["frames_taken"]
    assert taken["triggers"] == taken["captured"] == frames["frames"]
    assert taken["max_offset_m"] <= 3.0
    assert frames["imaged_fraction"] >= 1.0 - 1e-9
    assert frames["front_overlap"]["min"] >= 0.75 and frames["side_overlap"]["min"] >= 0.6 - 1e-6
    assert "| frames (photo mode) |" in (tmp_path / "report.md").read_text()
