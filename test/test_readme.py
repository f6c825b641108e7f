"""The README's tables must be true: the paper-scenario table's computed columns against the
core, for each scenario's YAML (the measured columns come from `make demo`, by
scripts/results_table.py)."""

import re
from pathlib import Path

import pytest

from mission_manager.core.formation.law import inspection_layout
from mission_manager.core.planning.config import load_parameters, mission_config

ROOT = Path(__file__).resolve().parents[1]
FILES = {
    "scenario1_low": "scenario1_low",
    "scenario1_high": "scenario1_high",
    "scenario2": "scenario2",
    "scenario2_large": "scenario2_large",
}


def readme_rows() -> dict[str, list[str]]:
    text = (ROOT / "README.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] in FILES:
            rows[cells[0]] = cells
    return rows


@pytest.mark.parametrize("label", list(FILES))
def test_scenario_row_matches_the_core(label):
    rows = readme_rows()
    assert label in rows, f"README has no row for {label}"
    cells = rows[label]
    values = load_parameters(ROOT / "config" / f"{FILES[label]}.yaml")
    cfg = mission_config(values)
    cam = cfg.camera
    assert float(cells[1]) == pytest.approx(cfg.swath)
    assert float(cells[2]) == pytest.approx(cfg.surveillance_length, abs=0.005)
    assert float(cells[3]) == pytest.approx(cam.gsd(cfg.surveillance_length) * 1000, abs=0.005)
    assert float(cells[4]) == pytest.approx(cfg.surveillance_altitude, abs=0.005)
    layout = inspection_layout(
        float(values["demo.inspection.offset"]),
        float(values["demo.inspection.length"]),
        cfg.fleet_size,
        cfg.swath,
        (),
        int(values["demo.inspection.count"]),
        True,
    )
    assigned = layout.targets[layout.assigned][0]
    unassigned = layout.targets[~layout.assigned][0]
    got_a = [float(v) for v in re.findall(r"[\d.]+", cells[8])]
    got_u = [float(v) for v in re.findall(r"[\d.]+", cells[9])]
    assert got_a == pytest.approx([assigned, cam.gsd(assigned) * 1000], abs=0.005)
    assert got_u == pytest.approx([unassigned, cam.gsd(unassigned) * 1000], abs=0.005)
