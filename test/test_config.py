"""Configuration: one schema, strict about names, lenient about integer floats, no default area,
one error type per rule, and the README's table generated from it."""

import math
import re
from pathlib import Path

import pytest

from mission_manager.core.planning.config import load_parameters, markdown_table, mission_config, mission_geometry
from mission_manager.errors import (
    AboveMaxAltitude,
    AboveMaxGsd,
    BelowMinAltitude,
    InvalidCamera,
    InvalidLimits,
    InvalidParameter,
    InvalidPolygon,
    InvalidQuality,
)
from mission_manager.parameters import PARAMETERS, SPECS, check_value, specs_for

ROOT = Path(__file__).resolve().parents[1]
BOX = [0.0, 0.0, 1500.0, 0.0, 1500.0, 600.0, 0.0, 600.0]


def write(tmp_path, body: str) -> Path:
    path = tmp_path / "p.yaml"
    path.write_text(body)
    return path


def test_a_typo_is_reported_with_the_nearest_name(tmp_path):
    path = write(tmp_path, "/**:\n  ros__parameters:\n    quality:\n      coverage_lenght: 300.0\n")
    with pytest.raises(
        InvalidParameter,
        match=r"unknown parameter 'quality.coverage_lenght' \(did you mean 'quality.coverage_length'\?\)",
    ):
        load_parameters(path)


def test_ros_parameters_without_two_underscores_is_reported(tmp_path):
    path = write(tmp_path, "/**:\n  ros_parameters:\n    fleet: {size: 5}\n")
    with pytest.raises(InvalidParameter, match="found 'ros_parameters'"):
        load_parameters(path)


def test_an_empty_file_is_reported(tmp_path):
    with pytest.raises(InvalidParameter, match="no parameters"):
        load_parameters(write(tmp_path, "\n"))


def test_no_polygon_no_plan():
    with pytest.raises(InvalidPolygon, match="no default surveillance area"):
        mission_geometry({})


def test_an_integer_where_a_float_is_expected_is_that_number(tmp_path):
    path = write(
        tmp_path,
        f"/**:\n  ros__parameters:\n    area: {{polygon: {[int(v) for v in BOX]}}}\n    quality: {{coverage_length: 200}}\n"
        "    fleet: {size: 5}\n",
    )
    cfg = mission_config(load_parameters(path))
    assert cfg.swath == 200.0 and isinstance(cfg.swath, float)


@pytest.mark.parametrize(
    ("values", "error"),
    [
        ({"fleet.size": 0}, InvalidParameter),
        ({"fleet.size": 2.5}, InvalidParameter),
        ({"camera.horizontal_fov": 3.5}, InvalidParameter),
        ({"formation.frame": "sideways"}, InvalidParameter),
        ({"trajectory.degree": 6}, InvalidLimits),
        ({"quality.gsd": 0.02}, InvalidQuality),  # both L and GSD set
        ({"quality.coverage_length": 0.0}, InvalidQuality),  # neither
        ({"area.polygon": [0.0, 0.0, 500.0, 500.0, 500.0, 0.0, 0.0, 500.0]}, InvalidPolygon),
        ({"limits.max_altitude": 40.0}, AboveMaxAltitude),  # surveillance at 52.1 m
        ({"limits.min_altitude": 60.0}, BelowMinAltitude),
        ({"quality.max_gsd": 0.02}, AboveMaxGsd),  # 20.83 mm/px
        ({"limits.cruise_speed": 13.0}, InvalidLimits),  # above max_speed
    ],
)
def test_each_rule_has_its_error_type(values, error):
    base = {"area.polygon": BOX, "fleet.size": 5, "quality.coverage_length": 200.0}
    with pytest.raises(error) as info:
        mission_config({**base, **values})
    assert str(info.value)
    assert info.value.code == error.code


def test_camera_errors_have_their_type():
    from mission_manager.core.mission.camera import Camera

    with pytest.raises(InvalidCamera):
        Camera(horizontal_fov=math.nan)


def test_every_product_parameter_has_a_description_and_a_checked_default():
    for spec in PARAMETERS:
        assert spec.description and spec.nodes
        assert check_value(spec, spec.default) is None, spec.name
    names = [p.name for p in PARAMETERS]
    assert len(names) == len(set(names))


def test_each_node_reads_its_own_parameters():
    """The mission geometry is the coverage planner's alone; the others take it from the plan."""
    geometry = {"area.polygon", "fleet.size", "quality.coverage_length", "camera.horizontal_fov"}
    for node in ("trajectory_optimiser", "distance_computer", "mode_supervisor"):
        assert not geometry & {p.name for p in specs_for(node)}, node
    assert geometry <= {p.name for p in specs_for("coverage_planner")}


def test_readme_parameter_table_is_the_generated_one():
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- parameters: generated -->\n(.*?)\n<!-- /parameters -->", text, re.S)
    assert match, "README has no generated parameter table"
    assert match.group(1).strip() == markdown_table().strip()


def test_the_schema_knows_the_yaml_files_of_the_project():
    for path in sorted((ROOT / "config").glob("*.yaml")) + sorted((ROOT / "test" / "config").glob("*.yaml")):
        values = load_parameters(path)  # raises on any unknown name
        assert set(values) <= set(SPECS), path


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("mavlink.system_ids", [1, 2.5], "whole numbers"),
        ("mavlink.system_ids", [0], "every entry must be in [1, 255]"),
        ("mavlink.urls", ["udpout:127.0.0.1:14541", 3], "list of strings"),
        ("mavlink.origin_offsets", [1.0, 2.0, 3.0, 4.0], "3-tuples"),
        ("area.origin", [47.0], "one of 0, 2, 3"),
        ("area.polygon", [0.0, 0.0, 1.0], "flat pairs"),
    ],
)
def test_list_rules_each_break_one(name, value, words):
    assert words in check_value(SPECS[name], value)
    good = {
        "mavlink.system_ids": [1, 2],
        "mavlink.urls": ["udpout:127.0.0.1:14541"],
        "mavlink.origin_offsets": [1, 2, 3],
    }
    good |= {"area.origin": [47.0, 8.5, 400.0], "area.polygon": [0, 0, 1, 0, 1, 1]}
    assert check_value(SPECS[name], good[name]) is None
