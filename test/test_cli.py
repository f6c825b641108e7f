"""mission-plan: the offline planner's JSON contract (SPEC section 7) and its errors."""

import json

import numpy as np
import pytest

from mission_manager.cli import main

from conftest import PAPER_CAMERA

YAML = """/**:
  ros__parameters:
    area: {{polygon: {polygon}}}
    fleet: {{size: 4}}
    quality: {{coverage_length: 240.0, gsd: 0.0}}
"""


def write(tmp_path, polygon) -> str:
    path = tmp_path / "mission.yaml"
    path.write_text(YAML.format(polygon=polygon))
    return str(path)


def test_json_has_the_documented_fields(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert (
        main(
            [write(tmp_path, [0.0, 0.0, 900.0, 0.0, 900.0, 500.0, 0.0, 500.0]), "--json", str(out), "--sample-dt", "2"]
        )
        == 0
    )
    plan = json.loads(out.read_text())
    for key in (
        "lanes",
        "waypoints",
        "path_length_m",
        "duration_s",
        "solve_time_s",
        "max_speed_mps",
        "max_acceleration_mps2",
        "agents",
    ):
        assert key in plan, key
    assert plan["lanes"] == 3 and len(plan["agents"]) == 4
    agent = plan["agents"][0]
    assert agent["coverage_length_m"] == pytest.approx(60.0)
    assert agent["altitude_m"] == pytest.approx(PAPER_CAMERA.altitude(60.0))
    assert agent["footprint_width_m"] == pytest.approx(PAPER_CAMERA.footprint_width(60.0))
    samples = np.array(agent["samples"])
    assert samples.shape[1] == 5 and np.allclose(np.diff(samples[:-1, 0]), 2.0)
    wp = np.array(plan["waypoints"])
    assert plan["path_length_m"] == pytest.approx(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum())
    assert "solve time" in capsys.readouterr().out


def test_bad_configuration_exits_with_the_reason(tmp_path, capsys):
    assert main([write(tmp_path, [0.0, 0.0, 500.0, 500.0, 500.0, 0.0, 0.0, 500.0])]) == 2
    assert "self-intersecting" in capsys.readouterr().err
    assert main([str(tmp_path / "missing.yaml")]) == 2
    assert "No such file" in capsys.readouterr().err
