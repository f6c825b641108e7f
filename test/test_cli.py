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
        "plan_id",
        "lanes",
        "waypoints",
        "path_length_m",
        "trajectory_length_m",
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
    # The leader flies the U-turns as curves: longer than the polyline, by the turns' share.
    assert plan["path_length_m"] < plan["trajectory_length_m"] < 1.1 * plan["path_length_m"]
    # Each agent's flown length against its own samples (the polyline of 2 s samples).
    flown = np.linalg.norm(np.diff(samples[:, 1:3], axis=0), axis=1).sum()
    assert agent["length_m"] == pytest.approx(flown, rel=5e-3)
    assert agent["max_speed_mps"] == pytest.approx(plan["max_speed_mps"], rel=1e-6)  # lane-axis frame
    assert "solve time" in capsys.readouterr().out


def test_the_same_yaml_gives_the_same_plan_id(tmp_path):
    out = [tmp_path / "a.json", tmp_path / "b.json"]
    path = write(tmp_path, [0.0, 0.0, 900.0, 0.0, 900.0, 500.0, 0.0, 500.0])
    for o in out:
        assert main([path, "--json", str(o)]) == 0
    a, b = (json.loads(o.read_text()) for o in out)
    assert a["plan_id"] == b["plan_id"] and a["agents"] == b["agents"]


def test_bad_configuration_exits_with_the_reason(tmp_path, capsys):
    assert main([write(tmp_path, [0.0, 0.0, 500.0, 500.0, 500.0, 0.0, 0.0, 500.0])]) == 2
    assert "self-intersecting" in capsys.readouterr().err
    assert main([str(tmp_path / "missing.yaml")]) == 2
    assert "No such file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("/**:\n  ros__parameters:\n    fleet: {size: 4}\n", "no default surveillance area"),
        ("/**:\n  ros__parameters:\n    fleet: {sise: 4}\n", "did you mean 'fleet.size'"),
        ("", "no parameters"),
        ("/**:\n  ros__parameters:\n    area: [1, 2\n", "not valid YAML at line 4, column 1"),  # a syntax error
        ("- 1\n- 2\n", "no parameters"),  # not a mapping
        ("foo:\n  bar: 1\n", "no '/**' section"),
        (  # a hole equal to the area (a GEOSException before)
            "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 1000.0, 0.0, 1000.0, 500.0, 0.0, 500.0], "
            "holes: [0.0, 0.0, 1000.0, 0.0, 1000.0, 500.0, 0.0, 500.0], hole_vertex_counts: [4], "
            "hole_kinds: [no_fly]}\n",
            "the holes cover the whole area",
        ),
        (  # a polygon at 1e300 (reported as collinear before: its area overflowed)
            "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 1.0e+300, 0.0, 1.0e+300, 1.0e+300, 0.0, 1.0e+300]}\n",
            "from the map origin",
        ),
        ("/**:\n  ros__parameters:\n    area: {polygon: [0.0, 'a', 1]}\n", "area.polygon must be a list of numbers"),
        (
            "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 900.0, 0.0, 900.0, 500.0]}\n"
            "    limits: {max_altitude: 50.0}\n",
            "above limits.max_altitude",
        ),
    ],
)
def test_no_plan_without_a_clear_reason_and_exit_2(tmp_path, capsys, body, message):
    path = tmp_path / "bad.yaml"
    path.write_text(body)
    assert main([str(path)]) == 2
    assert message in capsys.readouterr().err


def test_a_binary_file_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_bytes(b"\x89PNG\xff\xfe\x00\x01")
    assert main([str(path)]) == 2
    err = capsys.readouterr().err
    assert "not a text file" in err and len(err.strip().splitlines()) == 1


def test_a_node_given_a_yaml_it_cannot_parse_exits_2_with_the_reason(tmp_path):
    import os
    import subprocess

    from dds import executable

    path = tmp_path / "bad.yaml"
    path.write_text("/**:\n  ros__parameters:\n    area: [1, 2\n")
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    done = subprocess.run(
        [str(executable("coverage_planner")), "--ros-args", "--params-file", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert done.returncode == 2, done.stderr
    assert (
        "Traceback" not in done.stderr and "coverage_planner: cannot start" in done.stderr and str(path) in done.stderr
    )
