"""Re-fly (SPEC section 9): the plan's footprints cover every gap polygon (exact geometry with
shapely) for generated gap sets, the swath is sized to the gaps within the GSD bound, the
gap order is never longer in transit than file order (and the exact optimum for few gaps), the
CLI writes a §7 plan, and a bad gaps file is refused with its reason."""

import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from mission_manager.core.coverage.lanes import sweep_frame
from mission_manager.core.coverage.order import transit
from mission_manager.core.planning.refly import (
    GapsFileError,
    gap_lanes,
    gaps_from_document,
    order_gaps,
    plan_refly,
)
from mission_manager.monitor.grid import convex_hull, rectangle

from factories import SMALL

AREA = np.array(SMALL["area.polygon"]).reshape(-1, 2)


def footprints(plan) -> Polygon:
    """Union of every agent's swept footprints (consecutive samples joined)."""
    hulls = []
    for a in plan.agents:
        s = a.samples
        rects = [rectangle(x, y, yaw, a.coverage_length, a.footprint_width) for _, x, y, _, yaw in s]
        hulls += [Polygon(convex_hull(np.vstack([p, q]))) for p, q in itertools.pairwise(rects)]
    return unary_union(hulls)


boxes = st.lists(
    st.tuples(
        st.floats(20, 1300), st.floats(10, 500), st.floats(5, 180), st.floats(2, 90)
    ),  # x, y, along-x size, across size
    min_size=1,
    max_size=4,
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(boxes)
def test_the_refly_footprints_cover_every_gap(spec):
    gaps = unary_union([box(x, y, min(x + w, 1490), min(y + h, 590)) for x, y, w, h in spec])
    parts = list(gaps.geoms) if hasattr(gaps, "geoms") else [gaps]
    rings = [np.array(p.exterior.coords)[:-1] for p in parts]
    plan = plan_refly(SMALL, rings, sample_dt=0.25)
    assert plan.config.swath <= SMALL["quality.coverage_length"] + 1e-9  # the GSD bound holds
    covered = footprints(plan)
    for p in parts:
        assert p.difference(covered).area <= 1e-6 * max(p.area, 1.0), p.difference(covered).area


def test_the_swath_is_sized_to_the_widest_gap_and_lanes_are_no_more_than_l_needs():
    frame = sweep_frame(AREA)
    rings = [np.array([[100, 100], [900, 100], [900, 140], [100, 140]], float)]  # 40 m wide
    plan = plan_refly(SMALL, rings)
    assert plan.config.swath == pytest.approx(40.0) and len(plan.coverage.lanes) == 1
    assert (
        plan.agents[0].gsd
        < plan_refly(SMALL, [np.array([[0, 0], [800, 0], [800, 200], [0, 200]], float)]).agents[0].gsd
    )
    wide = [np.array([[100, 100], [900, 100], [900, 350], [100, 350]], float)]  # 250 m: 2 lanes of 125 m
    plan = plan_refly(SMALL, wide)
    assert plan.config.swath == pytest.approx(125.0) and len(plan.coverage.lanes) == 2
    assert gap_lanes(wide[0], frame, 125.0).offsets.size == 2


def _strips(n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x, y = rng.uniform(0, 1300), rng.uniform(0, 560)
        out.append(np.array([[x, y], [x + 150, y], [x + 150, y + 30], [x, y + 30]], float))
    return out


def _brute(blocks) -> float:
    """The shortest transit over every order and orientation of ``blocks``."""
    n = len(blocks)
    return min(
        transit(list(zip(perm, revs, strict=True)), blocks)
        for perm in itertools.permutations(range(n))
        for revs in itertools.product((False, True), repeat=n)
    )


@pytest.mark.parametrize("seed", range(6))
def test_the_order_is_the_exact_optimum_for_few_gaps_and_beats_file_order(seed):
    frame = sweep_frame(AREA)
    lanes = [gap_lanes(r, frame, 40.0) for r in _strips(5, seed)]
    found = transit(order_gaps(lanes), lanes)
    assert found == pytest.approx(_brute(lanes), rel=1e-12)
    assert found <= transit([(i, False) for i in range(5)], lanes) + 1e-9


def test_blocks_in_frames_of_their_own_are_ordered_by_their_ends_in_the_common_frame():
    """A block swept in a frame turned 90 deg (a cell along its own longest edge) is ordered by
    its lane ends mapped into the common frame: the exact order is the brute-force optimum over
    the mapped ends, and the ends are the block's own points turned (exact geometry)."""
    from mission_manager.core.coverage.order import LaneBlock, block_ends, order_blocks

    turn = np.array([[0.0, -1.0, 500.0], [1.0, 0.0, 0.0]])  # (a, c) -> (500 - c, a)
    blocks = [
        LaneBlock(np.array([0.0, 40.0]), np.array([[0.0, 300.0], [0.0, 300.0]])),
        LaneBlock(np.array([0.0, 40.0]), np.array([[100.0, 200.0], [100.0, 200.0]]), turn),
        LaneBlock(np.array([200.0]), np.array([[0.0, 300.0]])),
    ]
    first, last = block_ends(blocks[1], False, 0)
    assert first == pytest.approx([500.0, 100.0]) and last == pytest.approx(
        [460.0, 100.0]
    )  # (100, 0), (100, 40) turned
    assert transit(order_blocks(blocks), blocks) == pytest.approx(_brute(blocks), rel=1e-12)


def test_many_gaps_greedy_is_shorter_than_file_order():
    frame = sweep_frame(AREA)
    lanes = [gap_lanes(r, frame, 40.0) for r in _strips(14, 3)]
    assert transit(order_gaps(lanes), lanes) < 0.8 * transit([(i, False) for i in range(14)], lanes)


@pytest.mark.parametrize(
    "doc",
    [
        [],
        {"frame": "odom", "polygons": []},
        {"frame": "map", "polygons": [[[0, 0], [1, 1]]]},
        {"frame": "map", "polygons": [[[0, 0], [1, "a"], [2, 2]]]},
        {"frame": "map", "polygons": [[[0, 0], [1, math.nan], [2, 2]]]},
    ],
)
def test_bad_gaps_documents_are_refused(doc):
    with pytest.raises(GapsFileError):
        gaps_from_document(doc)


def test_gaps_of_zero_area_are_refused():
    from mission_manager.errors import InvalidPolygon

    with pytest.raises(InvalidPolygon, match="zero area"):
        plan_refly(SMALL, [np.zeros((4, 2)), np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])])


def test_cli_refly_writes_a_section_7_plan_and_refuses_a_bad_file(tmp_path):
    import yaml

    cfg = tmp_path / "m.yaml"
    cfg.write_text(yaml.safe_dump({"/**": {"ros__parameters": dict(SMALL)}}))
    gaps = tmp_path / "gaps.json"
    gaps.write_text(json.dumps({"frame": "map", "polygons": [[[100, 100], [900, 100], [900, 140], [100, 140]]]}))
    out = tmp_path / "refly.json"
    run = subprocess.run(
        [sys.executable, "-m", "mission_manager.cli", str(cfg), "--refly", str(gaps), "--json", str(out)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    doc = json.loads(out.read_text())
    assert doc["lanes"] == 1 and doc["coverage_length_m"] == pytest.approx(40.0) and len(doc["agents"]) == 5
    gaps.write_text("{not json")
    run = subprocess.run(
        [sys.executable, "-m", "mission_manager.cli", str(cfg), "--refly", str(gaps)], capture_output=True, text=True
    )
    assert run.returncode == 2 and "not JSON" in run.stderr


def test_the_refly_record_restores_only_for_the_same_parameters(tmp_path):
    from mission_manager.core.planning.refly import read_refly_record, write_refly_record

    rings = [np.array([[100.0, 100.0], [900.0, 100.0], [900.0, 140.0], [100.0, 140.0]])]
    path = tmp_path / "refly.json"
    assert read_refly_record(path, SMALL)[0] is None  # nothing recorded
    write_refly_record(path, SMALL, rings)
    back, why = read_refly_record(path, dict(SMALL))
    assert "restored" in why and np.array_equal(back[0], rings[0])
    assert plan_refly(SMALL, back).flight.plan_id == plan_refly(SMALL, rings).flight.plan_id
    other, why = read_refly_record(path, {**SMALL, "quality.coverage_length": 150.0})
    assert other is None and "other parameters" in why
    path.write_text("{broken")
    with pytest.raises(GapsFileError):
        read_refly_record(path, SMALL)
