"""The plan's size bound (core.coverage.size): the estimate against the plans the planner builds,
the refusal before anything is built, and the command line under a memory limit."""

import resource
import subprocess

import numpy as np
import pytest

from mission_manager.core.coverage.lanes import plan_coverage, sweep_frame
from mission_manager.core.coverage.size import MAX_LANES, MAX_WAYPOINTS, CoverageSize, check_size, coverage_size
from mission_manager.core.planning.area import plan_area
from mission_manager.core.planning.config import load_parameters, mission_config
from mission_manager.errors import PlanTooLarge

from conftest import l_shape, rectangle, rotated, u_shape
from dds import TEST_DIR, executable

CONFIG = TEST_DIR.parent / "config"


@pytest.mark.parametrize(
    "polygon",
    [rectangle(), rotated(rectangle(3000.0, 1400.0), 0.3), l_shape(), u_shape()],
    ids=["rectangle", "rotated", "l", "u"],
)
@pytest.mark.parametrize(("swath", "spacing"), [(200.0, 50.0), (120.0, 20.0)])
def test_the_estimate_is_the_built_plan_within_a_few_per_cent(polygon, swath, spacing):
    frame = sweep_frame(polygon)
    plan = plan_coverage(polygon, swath, spacing, frame)
    size = coverage_size(polygon, [], swath, spacing, frame)
    assert abs(size.lanes - len(plan.lanes)) <= 1
    built = len(plan.waypoints)
    assert abs(size.waypoints - built) <= 0.1 * built + 2 * size.lanes


@pytest.mark.parametrize("scenario", ["mission", "nofly", "scenario2_large", "field_wgs84"])
def test_the_scenarios_are_far_inside_the_bound(scenario):
    config = mission_config(load_parameters(CONFIG / f"{scenario}.yaml"))
    g = config.geometry
    size = coverage_size(g.polygon, [h.ring for h in g.holes], g.swath, config.spacing, sweep_frame(g.polygon))
    assert size.waypoints < MAX_WAYPOINTS / 20 and size.lanes < MAX_LANES / 20
    built = plan_area(config).coverage
    assert 0.5 * len(built.waypoints) <= size.waypoints <= 2.0 * len(built.waypoints)


@pytest.mark.parametrize(
    ("size", "refused"),
    [
        (CoverageSize(MAX_LANES, MAX_WAYPOINTS), False),
        (CoverageSize(MAX_LANES, MAX_WAYPOINTS + 1), True),  # only the waypoints
        (CoverageSize(MAX_LANES + 1, 10), True),  # only the lanes
    ],
)
def test_each_bound_refuses_on_its_own(size, refused):
    if refused:
        with pytest.raises(PlanTooLarge) as info:
            check_size(size, 200.0, 20.0)
        assert info.value.code == "PLAN_TOO_LARGE"
    else:
        check_size(size, 200.0, 20.0)


def test_a_1000_km_area_is_refused_before_it_is_built():
    square = np.array([[0.0, 0.0], [1e6, 0.0], [1e6, 1e6], [0.0, 1e6]])
    size = coverage_size(square, [], 200.0, 22.2, sweep_frame(square))
    assert size.lanes == 5001 and size.waypoints > 2e8  # 1e12 m^2 / (200 m x 22.2 m)


def test_mission_plan_refuses_it_in_one_line_under_a_memory_limit(tmp_path):
    """Before the bound mission-plan grew to 7.9 GB and died with MemoryError: under a 1.5 GB
    address-space limit it now answers with the code and exit status 2."""
    huge = tmp_path / "huge.yaml"
    huge.write_text(
        "/**:\n  ros__parameters:\n    area: {polygon: [0.0, 0.0, 1.0e+6, 0.0, 1.0e+6, 1.0e+6, 0.0, 1.0e+6]}\n"
        "    fleet: {size: 5}\n    quality: {coverage_length: 200.0}\n"
    )

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1500 * 2**20, 1500 * 2**20))

    done = subprocess.run(
        [str(executable("mission-plan")), str(huge)], capture_output=True, text=True, preexec_fn=limit, timeout=120
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stderr.strip().endswith("[PLAN_TOO_LARGE]") and len(done.stderr.strip().splitlines()) == 1
