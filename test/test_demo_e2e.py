"""The main job end to end: a short scenario flown over DDS by the simulator, proven by the monitor."""

import json
import subprocess

import pytest

from dds import TEST_DIR, executable

pytestmark = pytest.mark.dds


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    done = subprocess.run(
        [str(executable("mission-demo")), str(TEST_DIR / "config" / "demo_short.yaml"), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out, done.stdout


def test_short_mission_covers_the_polygon(demo):
    out, stdout = demo
    run = json.loads((out / "run.json").read_text())
    mon = run["monitor"]
    assert mon["imaged_fraction"] >= 0.999
    assert mon["gap_fraction"] <= 0.001
    assert "covered" in stdout and "mode" in stdout  # the progress line


def test_inspection_imaged_at_the_requested_gsd_and_mode_returns(demo):
    out, _ = demo
    run = json.loads((out / "run.json").read_text())
    assert run["inspection"]["accepted"], run["inspection"]["message"]
    (insp,) = run["monitor"]["inspections"]
    assert insp["inspection_fraction_at_gsd"] == pytest.approx(1.0)
    assert insp["inspection_gsd_m"] == pytest.approx(60.0 / 3 / 1920)
    modes = [mode for _, mode, _ in run["altitude_log"]]
    assert 2 in modes and modes[modes.index(2) :].count(1) > 0  # back to surveillance after it


def test_report_and_plots_written(demo):
    out, _ = demo
    report = (out / "report.md").read_text()
    for column in (
        "L (m)",
        "l_i (m)",
        "GSD (mm/px)",
        "Alt (m)",
        "ΣDist (km)",
        "ΣTime (h)",
        "assigned l_i (m)",
        "unassigned GSD (mm/px)",
        "imaged",
        "gap area",
    ):
        assert column in report, column
    for png in ("paths.png", "altitude.png", "altitude_inspection.png"):
        assert (out / png).stat().st_size > 10_000
