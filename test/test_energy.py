"""The energy model and the sortie split (SPEC section 12) against hand-computed cases and a
brute force over every split of small grids."""

import itertools

import numpy as np
import pytest

from mission_manager.core.mission.energy import WH, EnergyModel
from mission_manager.core.planning.sorties import MARGIN, SortieCosts, ramp_allowance, seam_cost, split
from mission_manager.errors import ErrorCode, SortieInfeasible

MODEL = EnergyModel(battery_wh=100.0, reserve=0.2, hover_power=300.0, drag_power=0.6, climb_power=35.0)


def line(t, start, velocity):
    return np.asarray(start, float) + np.outer(t, velocity)


@pytest.mark.parametrize(
    ("start", "velocity", "power"),
    [
        ((0.0, 0.0, 10.0), (0.0, 0.0, 0.0), 300.0),  # hover
        ((0.0, 0.0, 10.0), (6.0, 8.0, 0.0), 300.0 + 0.6 * 100.0),  # level at 10 m/s
        ((0.0, 0.0, 1.0), (0.0, 0.0, 2.0), 300.0 + 35.0 * 2.0),  # climb at 2 m/s
        ((0.0, 0.0, 400.0), (0.0, 0.0, -2.0), 300.0),  # a descent costs the hover power only
        ((0.0, 0.0, 10.0), (3.0, 4.0, 1.0), 300.0 + 0.6 * 25.0 + 35.0),  # climbing while flying on
    ],
)
def test_the_integral_of_constant_flight_is_power_times_time_at_any_sampling(start, velocity, power):
    for dt in (0.05, 1.0, 10.0):
        t = np.arange(0.0, 100.0 + dt / 2, dt)
        assert MODEL.flight(t, line(t, start, velocity)) == pytest.approx(power * 100.0, rel=1e-12)


def test_the_ground_costs_nothing_and_a_take_off_counts_from_its_first_step():
    t = np.arange(0.0, 61.0)
    wait = np.zeros((61, 3))
    assert MODEL.flight(t, wait) == 0.0
    assert MODEL.flight(t, wait + np.array([0.0, 0.0, 0.2])) == 0.0  # 0.2 m is still on the ground
    assert MODEL.flight(t, wait, ground=-5.0) == pytest.approx(300.0 * 60.0)  # 5 m above a lower ground
    # 30 s on the ground, then a climb at 1 m/s for 30 s: only the climb's 30 s count
    z = np.concatenate([np.zeros(31), np.arange(1.0, 31.0)])
    track = np.column_stack([np.zeros(61), np.zeros(61), z])
    assert MODEL.flight(t, track) == pytest.approx((300.0 + 35.0) * 30.0)
    flown = MODEL.flown(t, track)
    assert flown[0] == 0.0 and np.all(np.diff(flown) >= 0.0) and flown[30] == 0.0


def test_usable_energy_and_the_unlimited_battery():
    assert MODEL.usable == pytest.approx(100.0 * WH * 0.8)
    assert EnergyModel().unlimited and EnergyModel().usable == np.inf


@pytest.mark.parametrize(
    "bad",
    [
        {"battery_wh": -1.0},
        {"reserve": 1.0},
        {"reserve": -0.1},
        {"hover_power": 0.0},
        {"drag_power": float("nan")},
        {"climb_power": -1.0},
        {"swap_time": float("inf")},
    ],
)
def test_each_coefficient_out_of_its_range_is_refused_by_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        EnergyModel(**bad)


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="increase"):
        MODEL.flight(np.array([0.0, 1.0, 1.0]), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="shape"):
        MODEL.flight(np.array([0.0, 1.0]), np.zeros((3, 3)))


# --- the split --------------------------------------------------------------------------------


def brute_force(costs: SortieCosts, usable: float):
    """(fewest sorties, least seam energy among them) over every subset of interior seams."""
    n = len(costs.taus)
    limit = usable * (1.0 - MARGIN)
    seam = seam_cost(costs)
    best = None
    for k in range(n - 1):
        for inner in itertools.combinations(range(1, n - 1), k):
            seams = (0, *inner, n - 1)
            if all(costs.need(a, b)[:, 0].max() <= limit for a, b in itertools.pairwise(seams)):
                cost = float(sum(seam[j] for j in inner))
                if best is None or (k + 1, cost) < best:
                    best = (k + 1, cost)
        if best is not None:
            return best
    return None


def random_costs(rng, n, agents):
    taus = np.cumsum(rng.uniform(5.0, 20.0, n)) - 5.0
    along = np.concatenate([np.zeros((agents, 1)), np.cumsum(rng.uniform(0.0, 4.0, (agents, n - 1)), axis=1)], axis=1)
    enter = rng.uniform(0.0, 3.0, (agents, n))
    leave = rng.uniform(0.0, 3.0, (agents, n))
    return SortieCosts(taus, along, enter, leave)


@pytest.mark.parametrize("seed", range(80))
def test_the_split_has_the_fewest_sorties_and_the_cheapest_seams_of_a_brute_force(seed):
    rng = np.random.default_rng(seed)
    costs = random_costs(rng, int(rng.integers(2, 10)), int(rng.integers(1, 4)))
    usable = float(rng.uniform(4.0, 14.0))
    expected = brute_force(costs, usable)
    if expected is None:
        with pytest.raises(SortieInfeasible) as info:
            split(costs, usable)
        assert info.value.code == ErrorCode.SORTIE_INFEASIBLE and info.value.missing > 0.0
        return
    got = split(costs, usable)
    assert got.count == expected[0]
    assert float(sum(seam_cost(costs)[j] for j in got.seams[1:-1])) == pytest.approx(expected[1], abs=1e-9)
    assert got.seams[0] == 0 and got.seams[-1] == len(costs.taus) - 1 and list(got.seams) == sorted(set(got.seams))
    assert got.energy.shape == (got.count, costs.along.shape[0]) and got.energy.max() <= usable


def test_a_late_expensive_join_defeats_the_greedy_split_not_this_one():
    """Flying as long as possible ends the first sortie where re-joining costs more than a battery:
    the greedy split cannot go on; stopping one step earlier needs three sorties in all."""
    costs = SortieCosts(
        taus=np.arange(5.0),
        along=np.array([[0.0, 3.0, 6.0, 9.0, 12.0]]),
        enter=np.array([[0.0, 0.0, 9.0, 0.0, 0.0]]),
        leave=np.zeros((1, 5)),
    )
    assert split(costs, 7.5).seams == (0, 1, 3, 4)


def test_a_mission_that_fits_is_one_sortie_and_an_unreachable_stretch_is_refused_with_what_it_lacks():
    costs = SortieCosts(np.arange(3.0), np.array([[0.0, 1.0, 2.0]]), np.ones((1, 3)), np.ones((1, 3)))
    assert split(costs, 4.0 / (1.0 - MARGIN) + 1e-6).seams == (0, 2)
    assert split(costs, np.inf).count == 1
    far = SortieCosts(np.arange(3.0), np.array([[0.0, 1.0, 2.0]]), np.array([[1.0, 5.0, 1.0]]), np.ones((1, 3)))
    with pytest.raises(SortieInfeasible) as info:
        split(far, 4.0)
    # entering at tau = 1 needs 5 + 1 + 1 = 7 J; the first step 1 + 1 + 1 = 3 J fits
    assert info.value.tau == 1.0 and info.value.missing == pytest.approx(7.0 - 4.0 * (1.0 - MARGIN))
    assert info.value.code == ErrorCode.SORTIE_INFEASIBLE


def test_the_refusal_names_the_stretch_a_battery_misses_by_most():
    # two stretches out of reach: entering at tau = 1 needs 7 J, at tau = 3 needs 10 J
    enter = np.array([[1.0, 5.0, 1.0, 8.0, 1.0]])
    far = SortieCosts(np.arange(5.0), np.array([[0.0, 1.0, 2.0, 3.0, 4.0]]), enter, np.ones((1, 5)))
    with pytest.raises(SortieInfeasible) as info:
        split(far, 4.0)
    assert info.value.tau == 3.0 and info.value.missing == pytest.approx(10.0 - 4.0 * (1.0 - MARGIN))


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("along", [[0.0, 2.0, 1.0]], "must not decrease"),
        ("enter", [[0.0, -1.0, 0.0]], "finite and >= 0"),
        ("leave", [[0.0, float("nan"), 0.0]], "finite and >= 0"),
        ("enter", [[0.0, 0.0]], "shapes"),
    ],
)
def test_costs_that_break_one_rule_are_refused(field, value, message):
    costs = {"along": [[0.0, 1.0, 2.0]], "enter": [[0.0, 0.0, 0.0]], "leave": [[0.0, 0.0, 0.0]]}
    costs[field] = value
    with pytest.raises(ValueError, match=message):
        SortieCosts(np.arange(3.0), *(np.array(costs[k]) for k in ("along", "enter", "leave")))


# --- the costs of a real plan -------------------------------------------------------------------


def small_plan_costs(grid_dt: float = 20.0, fine: int = 4):
    from mission_manager.core.planning.plan import surveillance_tracks
    from mission_manager.core.planning.sorties import home_spots, plan_costs

    from factories import mission

    plan = mission().flight
    taus = np.append(np.arange(0.0, plan.duration, grid_dt), plan.duration)
    n = len(taus)
    t_fine = np.interp(np.arange(fine * (n - 1) + 1) / fine, np.arange(n), taus)
    tracks, yaw = surveillance_tracks(plan.geometry, plan, t_fine)
    home = home_spots(tracks[:, 0, :2].mean(axis=0) + np.array([-50.0, -50.0]), len(tracks), 5.0, float(yaw[0]))
    return plan, home, plan_costs(plan, tracks, taus, home, MODEL, 5.0, fine)


def dense_join(join, model):
    """The join's energy by the model's own integral over 20 001 samples of its positions."""
    u = np.linspace(0.0, join.duration, 20_001)
    pos = join.state(u)[0]
    return np.array([model.flight(u, pos[:, i]) for i in range(pos.shape[1])])


def test_the_closed_form_join_energy_is_the_dense_integral_of_its_setpoints():
    from mission_manager.core.execution.reference import join_router
    from mission_manager.core.formation.join import plan_join
    from mission_manager.core.planning.plan import surveillance_tracks
    from mission_manager.core.planning.sorties import home_spots, join_energy

    from factories import mission

    plan = mission().flight
    slots, yaw = surveillance_tracks(plan.geometry, plan, np.array([0.0, 300.0]))
    home = home_spots(slots[:, 0, :2].mean(axis=0) + np.array([-80.0, 30.0]), len(slots), 5.0, float(yaw[0]))
    assert np.allclose(np.linalg.norm(np.diff(home[:, :2], axis=0), axis=1), 5.0) and np.all(home[:, 2] == 0.0)
    joins = []
    for start, goal, cruise in ((home, slots[:, 0], False), (slots[:, 1], home, False), (home, slots[:, 1], True)):
        join = plan_join(
            start, goal, plan.geometry.envelope, plan.cruise_speed, 5.0, join_router(plan.geometry), cruise
        )
        closed = join_energy(join, MODEL)
        dense = dense_join(join, MODEL)
        assert np.allclose(closed, dense, rtol=1e-4)
        joins.append(join)
    assert joins[2].ramps is not None  # the cruising shape is checked too
    # the grid's batch (joins of as many legs together) is each join's own energy
    from mission_manager.core.planning.sorties import joins_energy, last_metre

    joins += [last_metre(home)]
    batch = joins_energy(joins, MODEL)
    for k, join in enumerate(joins):
        np.testing.assert_allclose(batch[k], join_energy(join, MODEL), rtol=1e-13)


def test_a_small_mission_on_a_small_battery_splits_into_sorties_that_each_fit_re_checked_densely():
    from mission_manager.core.execution.reference import join_router
    from mission_manager.core.planning.plan import surveillance_tracks
    from mission_manager.core.planning.sorties import last_metre, sortie_joins

    plan, home, costs = small_plan_costs()
    whole = costs.need(0, len(costs.taus) - 1)[:, 0].max()
    # a battery a little above the dearest grid step (there and back): the joins to the far end
    # of the field cost most of it, so the whole flight needs several
    step = max(costs.need(j, j + 1)[:, 0].max() for j in range(len(costs.taus) - 1))
    battery = EnergyModel(battery_wh=1.2 * step / WH / 0.8)
    assert whole > battery.usable
    result = split(costs, battery.usable)
    assert result.count >= 2 and result.taus[0] == 0.0 and result.taus[-1] == plan.duration
    router = join_router(plan.geometry)
    for k, (a, b) in enumerate(itertools.pairwise(result.taus)):
        t = np.linspace(a, b, int((b - a) / 0.05) + 1)
        tracks, _ = surveillance_tracks(plan.geometry, plan, t)
        take_off, back = sortie_joins(plan, home, tracks[:, 0], tracks[:, -1], 5.0, router)
        line = np.array([battery.flight(t, track) for track in tracks])
        landing = dense_join(last_metre(home), battery)
        dense = dense_join(take_off, battery) + line + dense_join(back, battery) + landing
        assert np.allclose(result.energy[k], dense, rtol=5e-3), (k, result.energy[k], dense)
        assert dense.max() <= battery.usable * 1.005, k


def small_sorties(times_the_dearest_step: float):
    """The small mission's sorties on a battery of that many times the dearest grid step's
    need (there and back; 0: unlimited), home off its first corner."""
    from mission_manager.core.planning.sorties import plan_sorties

    plan, spots, costs = small_plan_costs()
    step = max(costs.need(j, j + 1)[:, 0].max() for j in range(len(costs.taus) - 1))
    model = EnergyModel(battery_wh=times_the_dearest_step * step / WH / 0.8)
    return plan, model, plan_sorties(plan, model, spots[:, :2].mean(axis=0), 5.0, 5.0, step=20.0)


def sortie_energy_dense(plan, model, sortie):
    """[J] (N,) the model's integral over the sortie's setpoints sampled every 0.02 s."""
    samples = sortie.samples(plan, 0.02)
    return np.array([model.flight(s[:, 0], s[:, 1:4]) for s in samples])


@pytest.mark.parametrize("battery", [0.0, 3.0, 1.5, 1.2])
def test_the_sorties_fly_the_whole_mission_seam_to_seam_each_within_its_usable_energy(battery):
    plan, model, result = small_sorties(battery)
    sorties = result.sorties
    assert sorties[0].tau_start == 0.0 and sorties[-1].tau_end == plan.duration
    assert all(a.tau_end == b.tau_start for a, b in itertools.pairwise(sorties))  # no gap at a seam
    whole = sortie_energy_dense(plan, model, sorties[0]) if len(sorties) == 1 else None
    if battery == 0.0:
        assert len(sorties) == 1 and result.usable == np.inf
    elif whole is not None:  # one sortie only when the whole mission fits one
        assert whole.max() <= result.usable * 1.005
    for s in sorties:
        # the setpoints' integral, and the hover time the mission clock's ramps add at its ends
        dense = sortie_energy_dense(plan, model, s) + ramp_allowance(plan, model, (s.tau_start, s.tau_end))[0]
        assert np.allclose(s.energy, dense, rtol=5e-3), (s.index, s.energy, dense)
        assert dense.max() <= result.usable * 1.005, s.index
    assert result.total_time == pytest.approx(sum(s.duration for s in sorties) + model.swap_time * (len(sorties) - 1))


def test_a_sorties_setpoints_leave_the_spots_and_come_back_to_them_without_a_jump():
    plan, _, result = small_sorties(1.2)
    assert len(result.sorties) >= 2
    spots = result.spots
    assert np.all(spots[:, 2] == 0.0)
    v = plan.geometry.envelope.max_agent_speed
    for s in result.sorties:
        samples = s.samples(plan, 0.1)
        assert np.allclose(samples[:, 0, 1:4], spots) and np.allclose(samples[:, -1, 1:4], spots)
        assert samples[0, -1, 0] == pytest.approx(s.duration)
        step = np.linalg.norm(np.diff(samples[:, :, 1:4], axis=1), axis=2)
        assert step.max() <= v * 0.1 * 1.001, (s.index, step.max())
        # the landing's last metre at no more than 0.5 m/s
        low = (samples[:, 1:, 3] < 1.0 - 1e-9) & (samples[:, 1:, 0] > 0.5 * s.duration)
        assert low.any()
        assert np.all(step[low] <= 0.5 * 0.1 + 1e-9)


def test_a_mission_beyond_a_batterys_reach_is_refused_with_its_code_and_the_distance_missing():
    plan, home, costs = small_plan_costs()
    step = max(costs.need(j, j + 1)[:, 0].max() for j in range(len(costs.taus) - 1))
    from mission_manager.core.planning.sorties import plan_sorties

    enough = step / WH / 0.8 * 1.2
    plan_sorties(plan, EnergyModel(battery_wh=enough), home[:, :2].mean(axis=0), 5.0, 5.0, step=20.0)
    with pytest.raises(SortieInfeasible) as err:
        plan_sorties(plan, EnergyModel(battery_wh=0.3 * enough), home[:, :2].mean(axis=0), 5.0, 5.0, step=20.0)
    assert err.value.code is ErrorCode.SORTIE_INFEASIBLE and err.value.missing > 0.0 and err.value.missing_m > 0.0
    per_metre = float(MODEL.power(np.array([plan.cruise_speed, 0.0, 0.0]))) / plan.cruise_speed
    assert err.value.missing_m == pytest.approx(err.value.missing / per_metre)


def field_values(**extra):
    from mission_manager.core.planning.config import load_parameters

    from dds import ROOT

    values = load_parameters(ROOT / "config" / "field_wgs84.yaml")
    return {**values, "area.file": str(ROOT / "config" / "field.geojson"), **extra}


def test_home_given_in_wgs84_is_placed_by_the_plans_map_origin():
    import pymap3d

    from mission_manager.core.planning.config import mission_config, sortie_settings

    lat, lon = 47.3985, 8.5462
    values = field_values(**{"fleet.home_lla": [lat, lon]})
    origin = mission_config(values).geometry.origin
    home = sortie_settings(values).home_for(np.zeros(2), origin)
    e, n, _ = pymap3d.geodetic2enu(lat, lon, origin.altitude, origin.latitude, origin.longitude, origin.altitude)
    assert home == pytest.approx([e, n], abs=1e-6)
    assert sortie_settings(field_values(**{"fleet.home": [3.0, 4.0]})).home_for(np.zeros(2), origin).tolist() == [3, 4]
    assert sortie_settings(field_values()).home_for(np.array([7.0, 8.0, 9.0]), origin).tolist() == [7, 8]


@pytest.mark.parametrize(
    ("extra", "origin", "message"),
    [
        ({"fleet.home": [1.0, 2.0], "fleet.home_lla": [47.4, 8.5]}, True, "not both"),
        ({"fleet.home_lla": [147.4, 8.5]}, True, "latitude 147.4 is outside"),
        ({"fleet.home_lla": [47.4, 8.5]}, False, "needs the map frame's WGS84 origin"),
    ],
)
def test_a_home_that_cannot_be_placed_is_refused_with_its_code(extra, origin, message):
    from mission_manager.core.planning.config import mission_config, sortie_settings
    from mission_manager.errors import InvalidParameter

    values = field_values(**extra)
    geo_origin = mission_config(values).geometry.origin if origin else None
    with pytest.raises(InvalidParameter) as err:
        sortie_settings(values).home_for(np.zeros(2), geo_origin)
    assert err.value.code is ErrorCode.INVALID_PARAMETER and message in str(err.value)
