"""The main job end to end: a short scenario flown over DDS by the simulator, started by an
ExecuteMission goal, paused and resumed, with an inspection; proven by the independent monitor."""

import json
import subprocess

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


def test_demo_exit_status_is_not_zero_when_coverage_falls_short(tmp_path):
    """The exit status tells: a bar the run cannot meet (100.1 % imaged) gives status 1."""
    config = tmp_path / "strict.yaml"
    config.write_text(
        (TEST_DIR / "config" / "demo_short.yaml")
        .read_text()
        .replace("      timeout: 240.0", "      timeout: 240.0\n      min_imaged: 1.0")
        .replace("      time: 40.0", "      time: 0.0")
        .replace("        time: 20.0", "        time: 0.0")
    )
    done = subprocess.run(
        [str(executable("mission-demo")), str(config), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    imaged = json.loads((tmp_path / "out" / "run.json").read_text())["monitor"]["imaged_fraction"]
    assert (done.returncode == 1) == (imaged < 1.0), done.stdout[-2000:]
    if imaged < 1.0:
        assert "FAILED: imaged" in done.stdout
