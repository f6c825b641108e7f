"""Terrain following (SPEC section 14), checked against closed forms and independent geometry.

- Placement (``mission.placement``): on a plane tilted across the lanes the camera stands
  g a^2 h uphill of its footprint's centre, h (1 - g^2 a^2) above the ground under it; tilted
  along them it stands over the centre at h; over a bowl's centre at h + B (1 - cos(pi l / 2R)) / 2.
- The footprints on the ground: the coverage monitor's own ray cast (``monitor.ground``, no
  planner code) finds every footprint's edges where the flat law put them, so neighbours meet
  (overlap by s) and the ground GSD is the flat one.
- Vertical speeds: on a plane tilted along the lanes every UAV climbs at g v, and the leader is
  slowed to rate / g (less the cut margin) there, as the plan reports.
- Random DEMs (hypothesis, derandomised): no gap, no GSD above the requirement, no height
  above ground out of bounds and no vertical speed beyond the ground's share of the limits, on
  a dense check of the sampled setpoints against the DEM.
- Flat ground gives today's plan, to the bit.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from mission_manager.core.execution.reference import formation_at, formation_offsets, surveillance_slots
from mission_manager.core.formation.inspection import InspectionRequest
from mission_manager.core.formation.progress import ahead_of
from mission_manager.core.formation.terrain import on_terrain
from mission_manager.core.mission.geometry import TERRAIN_RATE_SHARE
from mission_manager.core.mission.placement import occlusions, place
from mission_manager.core.mission.terrain import FLAT, GridTerrain, Landform
from mission_manager.core.planning.config import mission_config
from mission_manager.core.planning.plan import (
    ground_following,
    plan_mission,
    surveillance_centres,
    surveillance_placement,
)
from mission_manager.core.trajectory.feasibility import dense_samples
from mission_manager.core.trajectory.ground import vertical_speeds
from mission_manager.core.trajectory.settings import TrajectorySettings
from mission_manager.errors import (
    BelowMinAltitude,
    ErrorCode,
    InspectionRejected,
    Rejection,
    TerrainError,
    TerrainProblem,
)
from mission_manager.monitor.ground import Ground

from factories import SMALL, mission, run, supervisor

A = math.tan(math.radians(21.0))  # tan(alpha / 2) of the default camera (42 deg)
STRIP = {
    "area.polygon": [0.0, 0.0, 800.0, 0.0, 800.0, 200.0, 0.0, 200.0],
    "fleet.size": 4,
    "quality.coverage_length": 100.0,
}


def over(values: dict, ground) -> object:
    """The plan of ``values`` over ``ground`` (as area.terrain_file would give it)."""
    cfg = mission_config(values)
    return plan_mission(replace(cfg, geometry=replace(cfg.geometry, terrain=ground)))


def monitor_ground(ground: GridTerrain) -> Ground:
    """The coverage monitor's own model of the same DEM."""
    return Ground(ground.x0, ground.y0, ground.step, ground.heights)


def edges(ground: Ground, positions: np.ndarray, yaw: np.ndarray, tan_half: float) -> tuple[np.ndarray, np.ndarray]:
    """Every camera's footprint edges across track (left, right), as distances along F's +x from
    the camera, cast by the monitor's ray model: positions (k, 3), yaw (k,)."""
    right = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
    k = len(positions)
    p = np.vstack([positions, positions])
    hit = ground.reach(p[:, 0], p[:, 1], p[:, 2], np.vstack([right, -right]), np.full(2 * k, tan_half))
    return hit[k:], hit[:k]


def ground_edges(
    ground: GridTerrain, positions: np.ndarray, yaw: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every camera's footprint edges on the ground (N, k each: lower and upper, along F's +x
    in map coordinates) by the monitor's own ray cast on ``ground``, and F's +x (k, 2)."""
    mon = monitor_ground(ground)
    n, k = positions.shape[:2]
    right_axis = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
    lo_edge, hi_edge = np.empty((n, k)), np.empty((n, k))
    for i in range(n):
        left, right = edges(mon, positions[i], yaw, A)
        across = np.einsum("kj,kj->k", positions[i, :, :2], right_axis)
        lo_edge[i], hi_edge[i] = across - left, across + right
    return lo_edge, hi_edge, right_axis


# --- placement: closed forms -------------------------------------------------------------


@pytest.mark.parametrize("g", [-0.35, -0.1, 0.05, 0.3])
def test_on_a_plane_tilted_across_the_lanes_the_camera_stands_uphill_and_lower(g):
    h = 40.0
    ground = Landform(slope=(g, 0.0), z0=7.0)
    centre = np.array([[25.0, -4.0]])
    positions, agl = place(ground, centre, math.pi / 2, np.array([2 * A * h]), np.array([h]), A)  # across = +x
    assert agl[0] == pytest.approx(h * (1.0 - g * g * A * A), rel=1e-12)
    assert positions[0, 0] == pytest.approx(25.0 + g * A * A * h, rel=1e-12)
    assert positions[0, 1] == pytest.approx(-4.0, abs=1e-12)
    assert positions[0, 2] == pytest.approx(7.0 + g * 25.0 + h, rel=1e-12)  # the edges' mean: the centre's ground


def test_on_a_plane_tilted_along_the_lanes_the_camera_stands_over_the_centre_at_h():
    h = 30.0
    ground = Landform(slope=(0.0, 0.25))
    positions, agl = place(ground, np.array([[3.0, 50.0]]), math.pi / 2, np.array([2 * A * h]), np.array([h]), A)
    assert positions[0, :2] == pytest.approx([3.0, 50.0], abs=1e-12)
    assert agl[0] == pytest.approx(h, rel=1e-12)
    assert positions[0, 2] == pytest.approx(0.25 * 50.0 + h, rel=1e-12)


def test_over_a_bowls_centre_the_camera_is_higher_by_the_rise_to_the_footprints_edges():
    h, depth, radius = 35.0, 12.0, 200.0
    ground = Landform(bowl=depth, bowl_at=(0.0, 0.0), bowl_radius=radius)
    half = A * h
    positions, agl = place(ground, np.array([[0.0, 0.0]]), 0.3, np.array([2 * half]), np.array([h]), A)
    assert positions[0, :2] == pytest.approx([0.0, 0.0], abs=1e-12)
    # the cosine bowl: T(r) = -B (1 + cos(pi r / R)) / 2, the edges at r = a h
    assert agl[0] == pytest.approx(h + 0.5 * depth * (1.0 - math.cos(math.pi * half / radius)), rel=1e-12)


def test_flat_ground_places_every_camera_at_h_over_its_centre_to_the_bit():
    centres = np.array([[1.5, 2.5], [10.0, -3.0]])
    h = np.array([20.0, 31.0])
    positions, agl = place(FLAT, centres, 0.7, 2 * A * h, h, A)
    assert np.array_equal(positions[:, :2], centres) and np.array_equal(positions[:, 2], h) and np.array_equal(agl, h)
    off = mission().flight
    slots = surveillance_slots(off, 100.0)
    assert np.array_equal(slots[:, 2], np.full(len(slots), off.geometry.surveillance_altitude))


def test_a_plan_on_flat_ground_is_todays_plan_and_its_heights_above_ground_are_its_altitudes():
    plan = mission()
    again = over(SMALL, FLAT)
    assert again.flight.plan_id == plan.flight.plan_id
    for a in plan.agents:
        assert np.array_equal(a.agl, a.samples[:, 3])


# --- the footprints on the ground, by the monitor's own ray cast ------------------------------


def test_over_a_ridge_across_the_line_every_footprint_reaches_its_flat_edges_and_neighbours_meet():
    """Five footprints 40 m wide side by side over a 15 m ridge running along the lanes: the
    monitor's ray cast finds each footprint's edges at the flat law's, to a micrometre."""
    ridge = Landform(ridge=15.0, ridge_axis=0.0, ridge_at=0.0, ridge_width=160.0, slope=(0.0, 0.03))
    grid = ridge.sampled(np.array([-200.0, -100.0]), np.array([200.0, 100.0]), 1.0)
    h = 40.0 / (2 * A)
    centres = np.stack([np.linspace(-80.0, 80.0, 5), np.full(5, 10.0)], axis=1)
    lengths = np.full(5, 40.0)
    positions, agl = place(grid, centres, math.pi / 2, lengths, np.full(5, h), A)  # across = +x
    assert np.all(occlusions(grid, positions, centres, math.pi / 2, lengths) == 0.0)
    left, right = edges(monitor_ground(grid), positions, np.full(5, math.pi / 2), A)
    np.testing.assert_allclose(positions[:, 0] - left, centres[:, 0] - 20.0, atol=1e-6)
    np.testing.assert_allclose(positions[:, 0] + right, centres[:, 0] + 20.0, atol=1e-6)
    assert np.all(np.abs(agl - h) < 0.1 * h) and not np.allclose(agl, h)  # the ground is really not flat


def test_the_offsets_over_a_slope_keep_the_leader_and_the_chain_consistent_with_the_positions():
    plan = mission()
    geo = plan.flight.geometry
    layout_lengths = np.full(geo.fleet_size, geo.surveillance_length)
    off = formation_offsets(plan.flight, 200.0, layout_lengths, np.zeros(geo.fleet_size, bool), 0)
    ground = Landform(slope=(0.1, -0.2), z0=3.0)
    placed = on_terrain(off, ground, geo.line)
    assert on_terrain(off, FLAT, geo.line) is off
    yaw = off.formation_yaw
    rot = np.array([[math.sin(yaw), math.cos(yaw)], [-math.cos(yaw), math.sin(yaw)]])  # F (x, y) -> map
    rebuilt = placed.leader + np.cumsum(np.column_stack([placed.chain[:, :2] @ rot.T, placed.chain[:, 2]]), axis=0)
    np.testing.assert_allclose(rebuilt, placed.positions, atol=1e-9)
    np.testing.assert_allclose(placed.altitudes, placed.positions[:, 2] - ground.height(placed.positions[:, :2]))


# --- vertical speeds: closed form on a plane along the lanes ---------------------------------


def test_on_a_plane_tilted_along_the_lanes_every_uav_climbs_at_g_v_and_the_leader_slows_to_rate_over_g():
    g = 0.2
    plan = over(STRIP, Landform(slope=(g, 0.0)))
    geo, traj = plan.flight.geometry, plan.trajectory
    settings: TrajectorySettings = plan.config.trajectory
    climb, descent = geo.ground_rates
    assert (climb, descent) == (3.0 * TERRAIN_RATE_SHARE, 2.0 * TERRAIN_RATE_SHARE)
    follow = ground_following(geo, plan.flight.formation_frame)
    seg, vz = vertical_speeds(traj.polynomial, traj.lane_axis_yaw, follow, settings)
    _, s = dense_samples(traj.polynomial.durations, settings)
    times = traj.polynomial.starts[seg] + s * traj.polynomial.durations[seg]
    vx = traj.polynomial.evaluate(times, 1)[:, 0]
    np.testing.assert_allclose(vz, np.broadcast_to(g * vx, vz.shape), atol=1e-6)  # vz = g v_x, every UAV
    assert vz.max() <= climb * (1 + 1e-6) and -vz.min() <= descent * (1 + 1e-6)
    cap = min(climb, descent) * (1.0 - settings.cut_margin) / g
    assert traj.ground_slowdowns and min(w.speed for w in traj.ground_slowdowns) == pytest.approx(cap, rel=1e-9)
    assert max(w.slope for w in traj.ground_slowdowns) == pytest.approx(g, rel=1e-9)
    assert np.abs(vx).max() <= cap * 1.05  # the leader runs at the cap (the lanes are along x)


def test_a_stretch_the_ground_slows_is_flown_at_its_one_speed_as_one_segment():
    """A 15 m ridge 200 m wide across the strip's lanes (steepest 15 pi / 200), as a 4 m DEM: each stretch the
    plan reports slowed is flown at the speed it reports, the lowest cap on it (every dense
    sample inside it), as one merged segment of the trajectory, and no UAV climbs or descends
    faster than the ground's share of the limits."""
    ridge = Landform(ridge=15.0, ridge_axis=0.0, ridge_at=400.0, ridge_width=200.0)
    plan = over(STRIP, ridge.sampled(np.array([-150.0, -150.0]), np.array([950.0, 350.0]), 4.0))  # a DEM: local slopes
    geo, traj, settings = plan.flight.geometry, plan.trajectory, plan.config.trajectory
    climb, descent = geo.ground_rates
    assert traj.ground_slowdowns
    poly, times = traj.polynomial, traj.waypoint_times
    for w in traj.ground_slowdowns:
        assert w.speed < settings.cruise_speed
        assert w.speed <= min(climb, descent) / (15.0 * math.pi / 200.0) * (1.0 + 1e-9)  # rate / g at most
        inside = np.linspace(times[w.first + 1], times[w.last - 1], 400)
        speed = np.linalg.norm(poly.evaluate(inside, 1)[:, :2], axis=1)
        np.testing.assert_allclose(speed, w.speed, rtol=1e-6)
        seg, _ = poly.locate(inside[1:-1])
        assert len(np.unique(seg)) == 1
    seg, vz = vertical_speeds(poly, traj.lane_axis_yaw, ground_following(geo, plan.flight.formation_frame), settings)
    assert vz.max() <= climb * (1 + 1e-6) and -vz.min() <= descent * (1 + 1e-6)


def test_the_segments_slopes_bound_the_ground_under_every_footprint_edge_track():
    """``segment_slopes`` against brute force: every footprint edge's track beside every
    waypoint segment, from the footprints' reach before it to their reach after it, sampled
    every 0.25 m with the DEM's exact (bilinear) gradient along the segment; the bound is at
    or above it everywhere and no looser than the DEM's steepest slope."""
    from mission_manager.core.trajectory.ground import segment_slopes

    ground = random_dem(3, 15.0, 60.0)
    plan = over(STRIP, ground)
    follow = ground_following(plan.flight.geometry, plan.flight.formation_frame)
    w = plan.coverage.waypoints
    bound = segment_slopes(w, follow)
    edges_x = np.concatenate([follow.offsets_x - follow.lengths / 2, follow.offsets_x + follow.lengths / 2])
    s = follow.along_reach
    for j in range(len(w) - 1):
        d = w[j + 1] - w[j]
        u = d / np.linalg.norm(d)
        n = np.array([u[1], -u[0]])
        f = np.arange(-s, np.linalg.norm(d) + s + 0.25, 0.25)
        pts = (w[j] + f[:, None] * u)[:, None, :] + edges_x[None, :, None] * n
        brute = np.abs(ground.gradient(pts.reshape(-1, 2)) @ u).max()
        assert bound[j] >= brute - 1e-12
    assert bound.max() <= ground.max_slope(np.array([-1e4, -1e4]), np.array([1e4, 1e4])) * math.sqrt(2) + 1e-12


def test_the_range_maxima_equal_brute_force():
    from mission_manager.core.trajectory.ground import _range_max

    rng = np.random.default_rng(7)
    value = rng.normal(size=301)
    lo = rng.integers(0, 300, size=500)
    hi = np.minimum(lo + rng.integers(0, 80, size=500), 300)
    hi[:3] = lo[:3]  # one-sample ranges
    np.testing.assert_array_equal(
        _range_max(value, lo, hi), [value[a : b + 1].max() for a, b in zip(lo, hi, strict=True)]
    )


def test_the_cli_checks_the_ground_at_the_graphs_instants_on_the_line_it_publishes():
    """``plan_mission`` checks the line it places for the agents' samples; the graph's optimiser
    (``build_flight_plan``) checks its own: the same instants, so the same verdict, and the
    published heights above the ground are the ones checked."""
    from mission_manager.core.planning.plan import (
        GROUND_CHECK_DT,
        build_flight_plan,
        check_ground,
        fitted_geometry,
        sample_times,
        solve_leader,
    )

    h = 100.0 / 4 / (2 * A)
    values = {**STRIP, "limits.min_altitude": h * 0.995}
    cfg = mission_config(values)
    cfg = replace(cfg, geometry=replace(cfg.geometry, terrain=Landform(slope=(0.0, 0.3))))
    coverage = plan_mission(replace(cfg, geometry=replace(cfg.geometry, terrain=FLAT))).coverage  # the lanes
    geo = fitted_geometry(cfg.geometry, coverage)
    with pytest.raises(BelowMinAltitude):
        build_flight_plan(solve_leader(coverage, cfg), geo, cfg.trajectory, cfg.formation_frame)  # the graph
    with pytest.raises(BelowMinAltitude):
        plan_mission(cfg)  # the CLI
    plan = over(STRIP, Landform(slope=(0.05, 0.1)))
    t = plan.agents[0].samples[:, 0]
    np.testing.assert_array_equal(t, sample_times(plan.flight.duration, GROUND_CHECK_DT))
    assert t[-1] == plan.flight.duration
    check_ground(plan.flight.geometry, plan.flight.reference, plan.flight.formation_frame)


def test_the_plans_agents_report_map_heights_and_heights_above_the_ground():
    ground = Landform(slope=(0.05, 0.02), z0=-4.0)
    plan = over(STRIP, ground)
    for a in plan.agents:
        z = a.samples[:, 3]
        np.testing.assert_allclose(a.agl, z - ground.height(a.samples[:, 1:3]), atol=1e-9)
        assert not np.allclose(z, a.agl)


# --- refusals: each with a request that breaks only its rule ---------------------------------


def test_a_cross_slope_that_brings_a_uav_below_the_minimum_height_above_ground_is_refused():
    h = 100.0 / 4 / (2 * A)  # 25 m footprints
    values = {**STRIP, "limits.min_altitude": h * 0.995}
    over(values, FLAT)  # flat: within the bound
    with pytest.raises(BelowMinAltitude) as err:
        over(values, Landform(slope=(0.0, 0.3)))  # the lanes run along x: a slope across them
    assert err.value.code is ErrorCode.BELOW_MIN_ALTITUDE


def test_a_sharp_rise_hiding_a_footprints_edge_is_refused_as_too_steep():
    """A 15 m wall-like ridge 6 m wide along the second lane, between a camera (y = 112.5 m,
    16.3 m up) and its footprint's edge (y = 125 m): its edge ray passes 8.5 m over the ridge's
    line, so the ridge hides the edge and the footprints could not meet. Only that rule breaks:
    the ground at both edges and under every camera is flat, and it runs along the lanes."""
    ridge = Landform(ridge=15.0, ridge_axis=math.pi / 2, ridge_at=118.75, ridge_width=6.0)
    grid = ridge.sampled(np.array([-150.0, -150.0]), np.array([950.0, 350.0]), 0.5)
    with pytest.raises(TerrainError) as err:
        over(STRIP, grid)
    assert err.value.problem is TerrainProblem.TOO_STEEP and err.value.code is ErrorCode.TERRAIN


# --- random DEMs -------------------------------------------------------------------------------


def random_dem(seed: int, relief: float, width: float) -> GridTerrain:
    """Smooth hills: four Gaussian bumps (heights up to +-relief, widths >= width) over the
    strip and its reach, on a 4 m grid."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-150.0, -150.0]), np.array([950.0, 350.0])
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 1, 4.0), np.arange(lo[1], hi[1] + 1, 4.0))
    z = np.zeros_like(gx)
    for _ in range(4):
        c = rng.uniform(lo, hi)
        s = rng.uniform(width, 2 * width)
        z += rng.uniform(-relief, relief) * np.exp(-((gx - c[0]) ** 2 + (gy - c[1]) ** 2) / (2 * s * s))
    return GridTerrain(float(lo[0]), float(lo[1]), 4.0, z)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**16), relief=st.floats(2.0, 20.0), width=st.floats(60.0, 150.0))
@example(seed=0, relief=20.0, width=60.0)
def test_random_dems_give_no_gap_no_coarse_gsd_no_bad_height_and_no_fast_climb(seed, relief, width):
    ground = random_dem(seed, relief, width)
    plan = over(STRIP, ground)
    geo, flight, traj = plan.flight.geometry, plan.flight, plan.trajectory
    t = np.arange(0.0, flight.duration, 0.25)
    positions, yaw, agl = surveillance_placement(geo, flight, t)
    centres, lengths = surveillance_centres(geo, flight, t)
    # heights above the ground, from the DEM itself
    np.testing.assert_allclose(agl, positions[..., 2] - ground.height(positions[..., :2]), atol=1e-9)
    assert agl.min() >= geo.envelope.min_altitude and agl.max() <= geo.envelope.max_altitude
    # the footprints on the ground, by the monitor's ray cast: neighbours meet, GSD as required
    lo_edge, hi_edge, right_axis = ground_edges(ground, positions, yaw)
    required = geo.surveillance_gsd * (1.0 + 1e-6)
    assert ((hi_edge - lo_edge) / geo.camera.image_width_px).max() <= required
    assert np.all(hi_edge[:-1] >= lo_edge[1:] - 1e-6)  # no gap between neighbours
    centre_across = np.einsum("nkj,kj->nk", centres, right_axis)
    np.testing.assert_allclose(lo_edge, centre_across - lengths / 2, atol=1e-5)
    # vertical speeds of the setpoints within the ground's share of the limits
    climb, descent = geo.ground_rates
    _, vz = vertical_speeds(
        traj.polynomial, traj.lane_axis_yaw, ground_following(geo, "lane_axis"), plan.config.trajectory
    )
    assert vz.max() <= climb * (1 + 1e-6) and -vz.min() <= descent * (1 + 1e-6)
    dz = np.diff(positions[..., 2], axis=1) / np.diff(t)
    assert dz.max() <= climb * 1.01 and -dz.min() <= descent * 1.01  # the sampled setpoints themselves


BLOCK = [(350.0, 70.0), (450.0, 70.0), (450.0, 130.0), (350.0, 130.0)]  # a no-fly block in the strip's middle
WITH_BLOCK = {
    **STRIP,
    "area.holes": [v for xy in BLOCK for v in xy],
    "area.hole_vertex_counts": [4],
    "area.hole_kinds": ["no_fly"],
    "area.hole_margin": 10.0,
}


def test_a_no_fly_hole_and_a_side_overlap_over_a_dem_keep_the_overlap_the_gsd_the_heights_and_the_climbs():
    """The strip with a no-fly block in its middle (the lanes split round it, the line re-spaces)
    and quality.side_overlap = 0.3 over a random DEM (20 m of relief): at every 0.25 s of
    surveillance the monitor's own ray cast finds every pair of neighbours overlapping by s of
    the smaller footprint on the ground, no ground GSD above the requirement, every height above
    the ground within the bounds, the sampled setpoints' climbs within the ground's share, and
    the footprint centres clear of the block by area.hole_margin."""
    import shapely

    ground = random_dem(0, 20.0, 60.0)
    values = {**WITH_BLOCK, "quality.side_overlap": 0.3}
    plan = over(values, ground)
    geo, flight = plan.flight.geometry, plan.flight
    t = np.arange(0.0, flight.duration, 0.25)
    positions, yaw, agl = surveillance_placement(geo, flight, t)
    centres, lengths = surveillance_centres(geo, flight, t)
    assert agl.min() >= geo.envelope.min_altitude and agl.max() <= geo.envelope.max_altitude
    lo_edge, hi_edge, _ = ground_edges(ground, positions, yaw)
    overlap = hi_edge[:-1] - lo_edge[1:]
    assert np.all(overlap >= 0.3 * np.minimum(lengths[:-1], lengths[1:]) - 1e-6)
    assert ((hi_edge - lo_edge) / geo.camera.image_width_px).max() <= geo.surveillance_gsd * (1.0 + 1e-6)
    climb, descent = geo.ground_rates
    dz = np.diff(positions[..., 2], axis=1) / np.diff(t)
    assert dz.max() <= climb * 1.01 and -dz.min() <= descent * 1.01
    clear = shapely.distance(shapely.Polygon(BLOCK), shapely.points(centres.reshape(-1, 2)))
    assert clear.min() >= 10.0 * (1.0 - 1e-9)


def test_a_slope_that_shifts_a_camera_into_a_no_fly_margin_is_refused_with_its_code():
    """On a cross slope g a camera stands g a^2 h towards its footprint's higher edge: the
    strip's line passes the block with 0.08 m to spare on flat ground, so a 30 % slope takes a
    camera into the margin (refused, TERRAIN / no_fly_margin, the UAV and where named); flat,
    and with the margin raised by the shift, the same area plans, every placed camera clear."""
    import shapely

    over(WITH_BLOCK, FLAT)
    with pytest.raises(TerrainError) as err:
        over(WITH_BLOCK, Landform(slope=(0.0, 0.3)))
    assert err.value.problem is TerrainProblem.NO_FLY_MARGIN and err.value.code is ErrorCode.TERRAIN
    shift = 0.3 * A * A * 100.0 / 4 / (2 * A)  # g a^2 h for the 25 m footprints
    wider = {**WITH_BLOCK, "area.hole_margin": 10.0 + shift}
    plan = over(wider, Landform(slope=(0.0, 0.3)))
    cams = np.concatenate([a.samples[:, 1:3] for a in plan.agents])
    assert shapely.distance(shapely.Polygon(BLOCK), shapely.points(cams)).min() >= 10.0


def test_a_slope_along_the_lanes_round_a_no_fly_block_plans_within_the_rounds():
    """Pinned: a 20 % slope along the lanes round the block once spent every stretching round on
    a lane's start after the transit (a run capped by the ground merged up to the turn's knots,
    leaving them no room): the capped runs keep keep_segments + 1 straight knots from a kink."""
    plan = over(WITH_BLOCK, Landform(slope=(0.2, 0.0)))
    assert plan.trajectory.stretch_rounds <= 3 and plan.trajectory.ground_slowdowns


def test_an_inspections_no_fly_check_places_the_cameras_over_the_ground():
    """``no_fly_breach`` of the surveillance layout where it passes the block: clear on flat
    ground (the flat law's centres keep the margin), a breach over a 30 % cross slope, which
    shifts the cameras towards the block."""
    from mission_manager.core.execution.reference import no_fly_breach

    flight = over(WITH_BLOCK, FLAT).flight
    n = flight.geometry.fleet_size
    lengths = np.full(n, flight.geometry.swath / n)
    args = (lengths, lengths, np.zeros(n, dtype=bool), 1, 0.0, flight.duration)
    assert no_fly_breach(flight, *args) is None
    sloped = replace(flight, geometry=replace(flight.geometry, terrain=Landform(slope=(0.0, 0.3))))
    breach = no_fly_breach(sloped, *args)
    assert breach is not None and breach[2] < 10.0


def test_an_inspection_over_sloped_ground_keeps_every_setpoints_climb_and_height_in_bounds():
    """The small mission over a cross slope of 12 % and a 15 m ridge across its lanes: an
    inspection accepted there lowers three UAVs; through its transitions every setpoint (the
    distance computer's law, every 0.1 s) climbs and descends within the limits and keeps its
    height above the ground within them."""
    ground = Landform(slope=(0.03, 0.12), ridge=15.0, ridge_axis=0.0, ridge_at=700.0, ridge_width=300.0)
    plan = over(SMALL, ground)
    geo = plan.flight.geometry
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f, p = sup.positions(30.0).mean(axis=0), sup.progress(30.0)
    area = ahead_of(f[0], f[1], p.formation_yaw, p.lane, 400.0, 80.0)
    accepted = sup.request(InspectionRequest(area, 60.0, count=3), 30.0)
    assert accepted.inspection is not None
    dt = 0.1
    z, agl = [], []
    for t in np.arange(30.0, accepted.inspection.far_time + 60.0, dt):
        sup.update(float(t))
        off = formation_at(plan.flight, sup.snapshot(float(t)), float(t)).offsets
        z.append(off.positions[:, 2])
        agl.append(off.altitudes)
        np.testing.assert_allclose(off.altitudes, off.positions[:, 2] - ground.height(off.positions[:, :2]), atol=1e-9)
    vz = np.diff(np.array(z), axis=0) / dt
    env = geo.envelope
    assert vz.max() <= env.max_climb_rate and -vz.min() <= env.max_descent_rate
    assert np.min(agl) >= env.min_altitude and np.max(agl) <= env.max_altitude
    assert np.min(agl) < 0.6 * geo.surveillance_altitude  # the inspection really lowered them


def test_a_join_over_a_hill_flies_its_level_legs_clear_of_the_ground():
    """Three UAVs join slots beyond a 40 m ridge: their layers rise until every level leg keeps
    limits.min_altitude above the highest ground it crosses, sampled or between the samples
    (the ridge's steepest slope over half the sampling step above its crest); on flat ground
    the same join keeps its layers."""
    from mission_manager.core.formation.join import GROUND_STEP, plan_join
    from mission_manager.core.mission.envelope import Envelope

    env = Envelope(min_altitude=10.0, max_altitude=120.0)
    start = np.array([[0.0, 0.0, 20.0], [0.0, 10.0, 20.0], [0.0, 20.0, 20.0]])
    goal = np.array([[400.0, 0.0, 30.0], [400.0, 10.0, 30.0], [400.0, 20.0, 30.0]])
    hill = Landform(ridge=40.0, ridge_axis=0.0, ridge_at=200.0, ridge_width=100.0)
    flat = plan_join(start, goal, env, 10.0, 5.0)
    raised = plan_join(start, goal, env, 10.0, 5.0, ground=hill)
    assert flat.layers.min() < 40.0 + 10.0  # the flat join would fly into the ridge
    between = 40.0 * math.pi / 100.0 * 0.5 * GROUND_STEP  # the ridge's steepest slope, B pi / w
    assert hill.max_slope(np.zeros(2), np.zeros(2)) == pytest.approx(40.0 * math.pi / 100.0)
    assert raised.layers.min() == pytest.approx(40.0 + 10.0 + between, abs=1e-6)  # the crest cleared by 10 m
    np.testing.assert_allclose(np.diff(np.sort(raised.layers)), np.diff(np.sort(flat.layers)))  # the spacing kept


def request_at_30(plan, count: int = 3, ahead: float = 700.0):
    """The small mission's supervisor run to t = 30 s and an inspection of a 60 m square
    ``ahead`` on the lane in progress (far enough for the slowest transition the slopes here
    pace): (supervisor, request)."""
    sup = supervisor(plan)
    sup.execute(11.0)
    run(sup, 11.0, 30.0)
    f, p = sup.positions(30.0).mean(axis=0), sup.progress(30.0)
    return sup, InspectionRequest(ahead_of(f[0], f[1], p.formation_yaw, p.lane, ahead, 80.0), 60.0, count=count)


@pytest.mark.parametrize("overlap", [0.0, 0.3])
def test_an_inspection_over_a_cross_slope_paces_its_moves_within_the_formations_share_of_the_rates(overlap):
    """On a plane of cross slope g = 0.3 (none along the lanes, so the ground under the leader's
    own motion climbs nothing) every setpoint's climb and descent in an inspection's two
    transitions is the formation's own: the layout change with its footprint edges moving
    across the slope, which the pace keeps within the formation's share of the rates
    (``MissionGeometry.motion_envelope``); it binds (the descent reaches its share). With
    quality.side_overlap the edges are the footprints', wider than the shares."""
    plan = over({**SMALL, "quality.side_overlap": overlap, "limits.max_altitude": 300.0}, Landform(slope=(0.0, 0.3)))
    geo = plan.flight.geometry
    sup, req = request_at_30(plan, ahead=800.0)
    accepted = sup.request(req, 30.0)
    dt = 0.1
    z = []
    for t in np.arange(30.0, accepted.inspection.far_time + 60.0, dt):
        sup.update(float(t))
        z.append(formation_at(plan.flight, sup.snapshot(float(t)), float(t)).offsets.positions[:, 2])
    vz = np.diff(np.array(z), axis=0) / dt
    share = geo.motion_envelope
    assert vz.max() <= share.max_climb_rate * (1 + 1e-6) and -vz.min() <= share.max_descent_rate * (1 + 1e-6)
    assert -vz.min() >= 0.9 * share.max_descent_rate


def refused_over(values: dict, ground) -> InspectionRejected:
    """The rejection of the inspection at 30 s over ``ground``; nothing else changed."""
    sup, req = request_at_30(over(values, ground))
    before = sup.snapshot(30.0)
    with pytest.raises(InspectionRejected) as err:
        sup.request(req, 30.0)
    after = sup.snapshot(30.0)
    assert after.inspection is None and after.transition == before.transition
    return err.value


def test_an_inspection_the_ground_brings_below_the_minimum_height_is_refused_with_its_code():
    """On a plane of cross slope g a camera stands h (1 - g^2 a^2) above the ground under it
    (closed form): with limits.min_altitude between that and the flat law's h of the lowered
    UAVs, the same request is accepted on flat ground and refused over the slope."""
    g = 0.3
    flat_sup, req = request_at_30(mission())
    accepted = flat_sup.request(req, 30.0)
    lowest = accepted.altitudes[accepted.inspection.layout.assigned].min()
    values = {**SMALL, "limits.min_altitude": lowest * (1.0 - 0.5 * g * g * A * A)}
    sup, req = request_at_30(over(values, FLAT))
    assert sup.request(req, 30.0).inspection is not None  # flat: within the bound
    err = refused_over(values, Landform(slope=(0.0, g)))
    assert err.rule is Rejection.BELOW_MIN_ALTITUDE and "over the ground" in str(err)


def test_an_inspection_a_bowl_lifts_above_the_maximum_height_is_refused_with_its_code():
    """Over a bowl's hollow (concave ground) the mean of a footprint's edges' ground lies above
    the ground under its camera, so it stands higher above it than the flat law's h (at the
    bowl's centre by B (1 - cos(pi l / 2R)) / 2): with limits.max_altitude a hair above the
    highest UAV of the inspection layout, the request is accepted on flat ground and refused
    over a 10 m bowl 1.2 km across centred on the square."""
    flat_sup, req = request_at_30(mission())
    accepted = flat_sup.request(req, 30.0)
    values = {**SMALL, "limits.max_altitude": float(accepted.altitudes.max()) * (1.0 + 1e-4)}
    sup, again = request_at_30(over(values, FLAT))
    assert sup.request(again, 30.0).inspection is not None  # flat: within the bound
    bowl = Landform(bowl=10.0, bowl_at=tuple(req.center), bowl_radius=600.0)
    err = refused_over(values, bowl)
    assert err.rule is Rejection.ABOVE_MAX_ALTITUDE and "over the ground" in str(err)


def test_exports_over_terrain_give_px4_amsl_and_ardupilot_heights_above_the_ground(tmp_path):
    """Every exported waypoint over a tilted plane: PX4's altitude is area.origin's plus the
    map z, ArduPilot's the height above the ground there (terrain frame); flat ground keeps
    the relative frame."""
    import json

    from mission_manager.export import agent_positions, export, leg_times
    from mission_manager.geo import GeoOrigin

    origin = GeoOrigin(47.397742, 8.545594, 488.0)
    values = {**STRIP, "area.origin": [origin.latitude, origin.longitude, origin.altitude]}
    ground = Landform(slope=(0.05, 0.02))
    plan = over(values, ground)
    for firmware, frame, mode in (("px4", 0, 2), ("ardupilot", 10, 4)):
        out = tmp_path / firmware
        export(plan, values, out, 1.0, firmware, None)
        items = json.loads((out / "uav_1.plan").read_text())["mission"]["items"]
        waypoints = [i for i in items if i["command"] == 16]
        assert len(waypoints) > 2 * len(plan.coverage.lanes)  # every coverage waypoint, not only the lane ends
        assert all(w["frame"] == frame and w["AltitudeMode"] == mode for w in waypoints)
        cameras = agent_positions(plan, leg_times(plan))[0]  # UAV 1 where each waypoint puts it
        altitude = np.array([w["Altitude"] for w in waypoints])
        if firmware == "px4":
            np.testing.assert_allclose(altitude, origin.altitude + cameras[:, 2], atol=6e-4)
        else:
            np.testing.assert_allclose(altitude, cameras[:, 2] - ground.height(cameras[:, :2]), atol=6e-4)


def test_sorties_over_the_ground_land_on_it_and_their_joins_clear_it():
    """The strip on a 90 Wh battery (three sorties), over a 5 % tilt and a 20 m ridge: every
    landing spot is on the ground, and every take-off and return flies its level legs at least
    limits.min_altitude above the ground under them."""
    from mission_manager.core.mission.energy import EnergyModel
    from mission_manager.core.planning.sorties import plan_sorties

    ground = Landform(slope=(0.05, 0.0), ridge=20.0, ridge_axis=0.0, ridge_at=400.0, ridge_width=200.0)
    flight = over(STRIP, ground).flight
    sorties = plan_sorties(flight, EnergyModel(battery_wh=90.0), np.array([-60.0, 100.0]), 5.0, 5.0, step=20.0)
    assert len(sorties.sorties) >= 2
    np.testing.assert_allclose(sorties.spots[:, 2], ground.height(sorties.spots[:, :2]))
    lowest = flight.geometry.envelope.min_altitude
    for s in sorties.sorties:
        for join in (s.take_off, s.back):
            if join is None:
                continue
            for i, path in enumerate(join.level_paths()):
                pts = np.concatenate([np.linspace(a, b, 200) for a, b in itertools.pairwise(path)])
                assert join.layers[i] >= ground.height(pts).max() + lowest - 1e-6
