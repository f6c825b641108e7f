"""Splitting the mission time axis into sorties (SPEC section 12), on a grid of mission times.

In: the grid ``taus`` (n,) of mission time and, per UAV i and grid point j, three energies [J]:
``along[i, j]`` of flying its slot of the line from ``taus[0]`` to ``taus[j]`` (non-decreasing
in j), ``enter[i, j]`` of taking off at home and joining the line at ``taus[j]``, and
``leave[i, j]`` of leaving the line there, flying home and landing; and the usable energy of a
flight.
Out: the seams ``0 = j_0 < j_1 < ... < j_K = n - 1`` such that every UAV's whole sortie k —
enter at j_{k-1}, fly the line to j_k, leave — fits the usable energy, with the fewest sorties
K and, among those, the seams where the returns and re-joins cost least in all. Sortie k + 1
starts where sortie k stopped: no gap.

Solved exactly on the grid by dynamic programming over the sortie ends (O(n^2 N), vectorised):
the greedy "fly as long as possible" split gives the fewest sorties only when a later join
never costs more than the line flown meanwhile, which a line moving away from home breaks.
Feasibility is decided with a relative margin (``MARGIN``), so the same inputs give the same
split on any machine.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

import numpy as np

from ...errors import SortieInfeasible
from ..coverage.route import Router
from ..execution.clock import plan_ramp
from ..execution.line import join_speed
from ..execution.reference import FlightPlan, join_router
from ..execution.schedule import LAST_METRE, last_metre
from ..formation.join import Join, plan_join
from ..mission.energy import AIRBORNE, EnergyModel
from ..trajectory.profile import MIN_JERK_SPEED_SQUARED, cruise_speed_squared, minimum_jerk_inverse
from .config import SortieSettings
from .plan import surveillance_tracks

#: a sortie fits when it needs at most usable * (1 - MARGIN): never decided on the last bit
MARGIN = 1e-6
#: [s] the grid of mission times the seams are chosen on (SortieCosts)
SEAM_GRID = 10.0
#: [s] of hover per sortie beyond the setpoints' own time: the supervisor's announced changes
#: (supervisor.clock_lead, 0.3 s each: the take-off's join, the clock's start after it, the
#: return's join), the wait for the UAVs in their slots after the take-off (a tracking lag of
#: a second or two) and a stop at the seam announced a tick late (measured in the simulator: the
#: UAVs landed from a sortie planned to the usable energy with 0.1-0.9 % of the battery above
#: the reserve at 3 s)
LEAD_ALLOWANCE = 10.0
#: splits tried at most while the clock's ramps push a sortie past the battery (ramp_allowance)
RAMP_ROUNDS = 4


@dataclass(frozen=True)
class SortieCosts:
    """The energies of the module docstring on one grid of mission times."""

    taus: np.ndarray  # (n,) [s], increasing
    along: np.ndarray  # (N, n) [J]
    enter: np.ndarray  # (N, n) [J]
    leave: np.ndarray  # (N, n) [J]

    def __post_init__(self) -> None:
        n = len(self.taus)
        if n < 2 or np.any(np.diff(self.taus) <= 0.0):
            raise ValueError("sorties: the grid needs at least two increasing mission times")
        shapes = {a.shape for a in (self.along, self.enter, self.leave)}
        if len(shapes) != 1 or next(iter(shapes))[1:] != (n,) or self.along.ndim != 2:
            raise ValueError(f"sorties: energies of shapes {sorted(shapes)} for {n} mission times")
        if np.any(np.diff(self.along, axis=1) < 0.0):
            raise ValueError("sorties: the energy along the line must not decrease")
        if any(np.any(~(a >= 0.0)) or not np.all(np.isfinite(a)) for a in (self.along, self.enter, self.leave)):
            raise ValueError("sorties: energies must be finite and >= 0")

    def need(self, a: int, b: np.ndarray | int) -> np.ndarray:
        """[J] per UAV (N, ...) of the sortie entering at grid point ``a`` and leaving at ``b``."""
        return (
            self.enter[:, [a]] + self.along[:, np.atleast_1d(b)] - self.along[:, [a]] + self.leave[:, np.atleast_1d(b)]
        )


@dataclass(frozen=True)
class SortieSplit:
    """The seams (grid indices, first 0, last n - 1) and each sortie's energy per UAV."""

    seams: tuple[int, ...]
    taus: tuple[float, ...]  # the seams' mission times
    energy: np.ndarray  # (K, N) [J] of every UAV's whole sortie

    @property
    def count(self) -> int:
        return len(self.seams) - 1


def seam_cost(costs: SortieCosts) -> np.ndarray:
    """[J] (n,) of a seam at each grid point: every UAV's return from it and re-join to it."""
    return (costs.leave + costs.enter).sum(axis=0)


def split(costs: SortieCosts, usable: float) -> SortieSplit:
    """The fewest sorties covering the grid, the cheapest seams among them; one sortie when the
    whole mission fits (or ``usable`` is infinite). Raises SortieInfeasible when some stretch of
    the grid cannot be flown in any sortie."""
    n = len(costs.taus)
    limit = usable * (1.0 - MARGIN) if np.isfinite(usable) else np.inf
    seam = seam_cost(costs)
    # best[b] = (sorties, seam energy) of covering [0, b] with a sortie ending at b
    count = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    energy = np.full(n, np.inf)
    start = np.full(n, -1, dtype=np.int64)
    count[0], energy[0] = 0, 0.0
    base = costs.enter - costs.along  # the sortie entering at a needs base[:, a] + (along + leave)[:, b]
    # every energy is >= 0: no sortie ending at b entering before firsts[b] flies less line than a battery
    firsts = np.zeros(n, dtype=np.int64)
    if np.isfinite(limit):
        firsts = np.max([np.searchsorted(row, row - limit, side="left") for row in costs.along], axis=0)
    for b in range(1, n):
        first = int(firsts[b])
        if first >= b:
            continue
        a = np.arange(first, b)
        reachable = count[first:b] < np.iinfo(np.int64).max
        needs = (base[:, first:b] + (costs.along[:, b] + costs.leave[:, b])[:, None]).max(axis=0)
        fits = reachable & (needs <= limit)
        if not fits.any():
            continue
        # a seam at a > 0 adds its return and re-join; the first sortie starts at home anyway
        k = np.where(fits, count[first:b] + 1, np.iinfo(np.int64).max)
        e = np.where(fits, energy[first:b] + np.where(a > 0, seam[first:b], 0.0), np.inf)
        fewest = k.min()
        candidates = np.flatnonzero(k == fewest)
        best = candidates[np.argmin(e[candidates])]
        count[b], energy[b], start[b] = fewest, e[best], first + best
    if start[n - 1] < 0:
        _refuse(costs, limit)
    seams = [n - 1]
    while seams[-1] > 0:
        seams.append(int(start[seams[-1]]))
    seams.reverse()
    per_sortie = np.stack([costs.need(a, b)[:, 0] for a, b in itertools.pairwise(seams)])
    return SortieSplit(tuple(seams), tuple(float(costs.taus[j]) for j in seams), per_sortie)


def _refuse(costs: SortieCosts, limit: float) -> None:
    """The grid step no sortie can fly by the widest margin (the farthest from home: what a
    battery must grow by), and the energy it lacks: there is one, since sorties of one step
    each would otherwise cover the grid."""
    steps = np.stack([costs.need(j, j + 1)[:, 0] for j in range(len(costs.taus) - 1)])  # (n - 1, N)
    j = int(np.argmax(steps.max(axis=1)))
    i = int(np.argmax(steps[j]))
    need = float(steps[j, i])
    raise SortieInfeasible(
        f"no sortie can fly the line at tau = {costs.taus[j]:.1f}-{costs.taus[j + 1]:.1f} s: UAV {i + 1} needs "
        f"{need:.0f} J there and back, {need - limit:.0f} J more than a battery's usable {limit:.0f} J",
        missing=need - limit,
        tau=float(costs.taus[j]),
    )


def join_energy(join: Join | None, model: EnergyModel, ground: float = 0.0) -> np.ndarray | float:
    """[J] (N,) of every agent over a join, in closed form (``joins_energy``); 0 for no join."""
    if join is None:
        return 0.0
    return joins_energy([join], model, ground)[0]


def joins_energy(joins: list[Join], model: EnergyModel, ground: float = 0.0) -> np.ndarray:
    """[J] (len(joins), N) of every agent over each join, in closed form: each leg is a
    rest-to-rest move along a straight line, minimum-jerk or with a cruise (the hover power over
    its time, the drag power over the integral of v^2, the climb power over the height climbed),
    counted while the agent is airborne (above ``ground`` + 0.2 m: a take-off's first and a
    landing's last fraction of a leg are not; those vertical legs are minimum-jerk). Joins of as
    many legs are computed together (one numpy pass for the grid's joins, not one per join)."""
    out = np.zeros((len(joins), len(joins[0].start) if joins else 0))
    groups: dict[int, list[int]] = {}
    for k, join in enumerate(joins):
        groups.setdefault(len(join.durations), []).append(k)
    floor = ground + AIRBORNE
    for legs, members in groups.items():
        batch = [joins[k] for k in members]
        pts = np.stack([j.waypoints() for j in batch])  # (G, legs + 1, N, 3)
        durations = np.stack([np.asarray(j.durations, dtype=float) for j in batch])  # (G, legs)
        ramps = np.stack([np.zeros(legs) if j.ramps is None else np.asarray(j.ramps, dtype=float) for j in batch])
        total = np.zeros(pts.shape[0:1] + pts.shape[2:3])  # (G, N)
        for leg in range(legs):
            d = durations[:, leg][:, None]  # (G, 1)
            moving = d > 0.0
            z0, z1 = pts[:, leg, :, 2], pts[:, leg + 1, :, 2]
            delta = pts[:, leg + 1] - pts[:, leg]
            # the share of the leg's time spent airborne, and the height climbed while airborne
            crossing = (np.minimum(z0, z1) < floor) & (np.maximum(z0, z1) > floor) & moving
            u = np.zeros_like(z0)
            if crossing.any():  # the take-off's and the landing's vertical legs only
                u[crossing] = minimum_jerk_inverse((floor - z0[crossing]) / (z1[crossing] - z0[crossing]))
            up = np.maximum(z0, z1) > floor
            share = np.where(crossing, np.where(z1 > z0, 1.0 - u, u), np.where(up, 1.0, 0.0)) * moving
            climbed = np.where(crossing & (z1 > z0), z1 - floor, np.maximum(delta[..., 2], 0.0) * (share > 0.0))
            horizontal = delta[..., 0] ** 2 + delta[..., 1] ** 2
            rho = ramps[:, leg][:, None]
            squared = np.where(rho > 0.0, cruise_speed_squared(rho), MIN_JERK_SPEED_SQUARED)  # rho in [0, 1/2]
            total += model.hover_power * d * share
            total += model.drag_power * squared * horizontal / np.where(moving, d, 1.0) * (share > 0.0)
            total += model.climb_power * climbed * moving
        out[members] = total
    return out


def home_spots(home: np.ndarray, count: int, spacing: float, yaw: float) -> np.ndarray:
    """(N, 3) the UAVs' landing spots on the ground: a row ``spacing`` apart centred on ``home``
    [x, y], across the direction ``yaw`` (the line's first heading), UAV 1 on the left as in
    the line."""
    across = np.array([-np.sin(yaw), np.cos(yaw)])
    k = np.arange(count) - 0.5 * (count - 1)
    out = np.zeros((count, 3))
    out[:, :2] = np.asarray(home, dtype=float)[None, :2] + (-k)[:, None] * spacing * across[None, :]
    return out


def plan_costs(
    plan: FlightPlan,
    tracks: np.ndarray,
    taus: np.ndarray,
    home: np.ndarray,
    model: EnergyModel,
    spacing: float,
    fine: int = 4,
) -> SortieCosts:
    """The sortie energies of a flight plan on the grid ``taus``: ``tracks`` (N, fine * (n - 1)
    + 1, 3) are the line's camera centres at the grid refined ``fine`` times (the energy along
    the line is integrated there, so the chords' speeds stay close to the true ones); each
    grid point's join from ``home`` (N, 3, on the ground) and back as the supervisor plans
    joins (altitude layers, round the no-fly holes)."""
    n = len(taus)
    if tracks.shape[1] != fine * (n - 1) + 1:
        raise ValueError(f"sorties: {tracks.shape[1]} track samples for {n} grid points refined {fine} times")
    t_fine = np.interp(np.arange(tracks.shape[1]) / fine, np.arange(n), taus)
    along = np.stack([model.flown(t_fine, track)[::fine] for track in tracks])
    slots = tracks[:, ::fine]
    enter = np.zeros((len(tracks), n))  # 0 where a UAV is already at its slot (no join)
    leave = np.zeros((len(tracks), n))
    landing = join_energy(last_metre(home), model)
    router = join_router(plan.geometry)
    joins = [sortie_joins(plan, home, slots[:, j], slots[:, j], spacing, router) for j in range(n)]
    for column, legs in ((enter, [t for t, _ in joins]), (leave, [b for _, b in joins])):
        flown = [j for j, join in enumerate(legs) if join is not None]
        if flown:
            column[:, flown] = joins_energy([legs[j] for j in flown], model).T
    leave += landing[:, None]
    return SortieCosts(np.asarray(taus, dtype=float), along, enter, leave)


def sortie_joins(
    plan: FlightPlan, spots: np.ndarray, first: np.ndarray, last: np.ndarray, spacing: float, router: Router | None
) -> tuple[Join | None, Join | None]:
    """A sortie's take-off (from the spots on the ground to the slots ``first`` (N, 3)) and its
    return (from the slots ``last`` to LAST_METRE above the spots): the section 9 join
    (altitude layers ``spacing`` apart, round the no-fly holes of ``router``,
    ``join_router(plan.geometry)``) at the supervisor's join speed, its long level legs cruising."""
    env, speed = plan.geometry.motion_envelope, join_speed(plan)
    above = np.asarray(spots, dtype=float) + np.array([0.0, 0.0, LAST_METRE])
    return (
        plan_join(spots, first, env, speed, spacing, router, cruise=True, ground=plan.geometry.terrain),
        plan_join(last, above, env, speed, spacing, router, cruise=True, ground=plan.geometry.terrain),
    )


@dataclass(frozen=True)
class Sortie:
    """One flight of the fleet: take off from the spots, join the line at ``tau_start``, fly it
    to ``tau_end``, return on altitude layers, land (the last metre slowly)."""

    index: int  # 1..K
    tau_start: float  # [s] of mission time
    tau_end: float
    take_off: Join | None  # None: every UAV already at its slot (a plan starting on the spots)
    back: Join | None
    landing: Join
    energy: np.ndarray  # (N,) [J] the model's energy of every UAV's whole sortie

    @property
    def legs(self) -> tuple[float, float, float, float]:
        """[s] take-off, line, return, last metre."""
        return (
            self.take_off.duration if self.take_off is not None else 0.0,
            self.tau_end - self.tau_start,
            self.back.duration if self.back is not None else 0.0,
            self.landing.duration,
        )

    @property
    def duration(self) -> float:
        """[s] from take-off to touch-down."""
        return float(sum(self.legs))

    def samples(self, plan: FlightPlan, dt: float) -> np.ndarray:
        """(N, k, 5) every UAV's setpoint [t, x, y, z, yaw] every ``dt`` from take-off (t = 0) to
        touch-down (the last sample), the line in surveillance between; the yaw during the
        take-off and the return is the line's at the seam."""
        t = np.arange(0.0, self.duration + 0.5 * dt, dt)
        t[-1] = self.duration
        n = plan.geometry.fleet_size
        out = np.empty((n, len(t), 5))
        out[:, :, 0] = t
        ends = np.cumsum(self.legs)
        slots, yaw = surveillance_tracks(plan.geometry, plan, np.array([self.tau_start, self.tau_end]))
        phase = np.searchsorted(ends, t, side="left").clip(0, 3)
        for k, join, seam in ((0, self.take_off, 0), (2, self.back, 1), (3, self.landing, 1)):
            sel = phase == k
            if join is None:  # no move: at the seam's slots
                out[:, sel, 1:4] = slots[:, [seam]]
            elif sel.any():
                out[:, sel, 1:4] = join.state(t[sel] - (ends[k - 1] if k > 0 else 0.0))[0].transpose(1, 0, 2)
            out[:, sel, 4] = yaw[seam]
        sel = phase == 1
        if sel.any():
            line, line_yaw = surveillance_tracks(plan.geometry, plan, self.tau_start + (t[sel] - ends[0]))
            out[:, sel, 1:4] = line
            out[:, sel, 4] = line_yaw
        return out


@dataclass(frozen=True)
class SortiePlan:
    """A mission flown as sorties (SPEC section 12), the split owned by whoever planned it."""

    sorties: tuple[Sortie, ...]
    spots: np.ndarray  # (N, 3) every UAV's landing spot on the ground
    usable: float  # [J] per flight (inf: unlimited)
    swap_time: float  # [s] on the ground between sorties
    model: EnergyModel | None = None  # the model the split was planned with
    costs: SortieCosts | None = None  # its energies on the grid of mission times

    @property
    def total_time(self) -> float:
        """[s] from the first take-off to the last touch-down: flights and swaps."""
        return sum(s.duration for s in self.sorties) + self.swap_time * (len(self.sorties) - 1)


def mission_grid(duration: float, step: float = SEAM_GRID) -> np.ndarray:
    """The mission times seams may fall on: ``[0, duration]`` in equal steps of at most ``step``."""
    return np.linspace(0.0, duration, max(1, math.ceil(duration / step - 1e-9)) + 1)


def plan_sorties(
    plan: FlightPlan,
    model: EnergyModel,
    home: np.ndarray,
    home_spacing: float,
    layer_spacing: float,
    step: float = SEAM_GRID,
    fine: int = 4,
) -> SortiePlan:
    """The fewest sorties that fly ``plan`` from ``home`` [x, y] (the spots ``home_spacing``
    apart across the line's first heading), the seams on a grid of ``step`` seconds of mission
    time where the returns and re-joins cost least; one sortie when the battery is unlimited or
    the mission fits one. Raises SortieInfeasible (with the distance a battery lacks at cruise
    speed) when some stretch of the line is beyond a battery's reach from home."""
    taus = mission_grid(plan.duration, step)
    t_fine = np.interp(np.arange(fine * (len(taus) - 1) + 1) / fine, np.arange(len(taus)), taus)
    tracks, yaw = surveillance_tracks(plan.geometry, plan, t_fine)
    spots = home_spots(np.asarray(home, dtype=float), plan.geometry.fleet_size, home_spacing, float(yaw[0]))
    spots[:, 2] = plan.geometry.terrain.height(spots[:, :2])  # on the ground (SPEC section 14; 0 when flat)
    costs = plan_costs(plan, tracks, taus, spots, model, layer_spacing, fine)
    try:
        result = split_with_ramps(plan, model, costs)
    except SortieInfeasible as exc:
        per_metre = float(model.power(np.array([plan.cruise_speed, 0.0, 0.0]))) / plan.cruise_speed
        raise SortieInfeasible(
            f"{exc} (about {exc.missing / per_metre:.0f} m of flight at {plan.cruise_speed:g} m/s beyond its reach "
            "from home)",
            exc.missing,
            exc.tau,
            missing_m=exc.missing / per_metre,
        ) from None
    router = join_router(plan.geometry)
    landing = last_metre(spots)
    sorties = []
    for k, (a, b) in enumerate(itertools.pairwise(result.seams)):
        take_off, back = sortie_joins(plan, spots, tracks[:, fine * a], tracks[:, fine * b], layer_spacing, router)
        sorties.append(Sortie(k + 1, float(taus[a]), float(taus[b]), take_off, back, landing, result.energy[k].copy()))
    return SortiePlan(tuple(sorties), spots, model.usable, model.swap_time, model, costs)


def ramp_allowance(plan: FlightPlan, model: EnergyModel, seams: tuple[float, ...]) -> np.ndarray:
    """[J] (K,) per sortie between the ``seams``' mission times: the hover energy of the time the
    supervisor's mission clock adds to the line — its ramp from rest after the take-off and its
    ramp to rest at the seam (a linear ramp of D seconds covers D / 2 of mission time: D / 2 more
    seconds aloft; the plan's own end needs none) — and ``LEAD_ALLOWANCE`` for its announcements."""
    derivatives = plan.leader_derivatives()
    a_max, end = plan.acceleration_limit, plan.duration
    out = []
    for a, b in itertools.pairwise(seams):
        up = plan_ramp(derivatives, a, 0.0, 1.0, a_max, end, steady=False)[1]
        down, begin = 0.0, b
        if b < end - 1e-9:
            for _ in range(2):  # the stop ending at b starts D / 2 before it
                down = plan_ramp(derivatives, begin, 1.0, 0.0, a_max, end, steady=False)[1]
                begin = max(b - down / 2.0, a)
        out.append(model.hover_power * ((up + down) / 2.0 + LEAD_ALLOWANCE))
    return np.asarray(out)


def split_with_ramps(plan: FlightPlan, model: EnergyModel, costs: SortieCosts) -> SortieSplit:
    """The split whose sorties fit their usable energy with the clock's ramps counted
    (``ramp_allowance``, added to every sortie's energy): split, count the ramps at its seams,
    and split again for a battery smaller by the largest allowance until every sortie fits."""
    usable = model.usable
    for _ in range(RAMP_ROUNDS):
        result = split(costs, usable)
        allowance = ramp_allowance(plan, model, result.taus)
        energy = result.energy + allowance[:, None]
        if not np.isfinite(model.usable) or energy.max() <= model.usable * (1.0 - MARGIN):
            return SortieSplit(result.seams, result.taus, energy)
        usable = min(usable, model.usable - float(allowance.max()))
    raise SortieInfeasible(
        f"no split keeps every sortie within {model.usable:.0f} J with the mission clock's ramps counted "
        f"after {RAMP_ROUNDS} rounds",
        float(energy.max() - model.usable),
        float(result.taus[int(np.argmax(energy.max(axis=1)))]),
    )


def sorties_document(sorties: SortiePlan, plan: FlightPlan, sample_dt: float | None = None) -> dict:
    """The sorties as SPEC section 12's JSON names them (``sorties``, ``total_time_s``,
    ``usable_energy_j``, null when unlimited) and the landing spots (``home_spots``), every
    agent's setpoints from take-off to touch-down every ``sample_dt`` (none without one).

    For the supervisor, which flies them (``core.execution.sorties``): the model's coefficients
    (``energy_model``) and, per sortie, the grid of mission times in it (``grid_tau``) with every
    agent's energy to take off and join the line there (``enter_j``) and to fly on from there to
    the sortie's end, return and land (``need_j``) — what its early-return rule compares a
    battery with."""
    out = []
    costs = sorties.costs
    for s in sorties.sorties:
        samples = s.samples(plan, sample_dt) if sample_dt else None
        grid = None
        if costs is not None:
            grid = np.flatnonzero((costs.taus >= s.tau_start - 1e-9) & (costs.taus <= s.tau_end + 1e-9))
            end = grid[-1]
            need = costs.along[:, [end]] - costs.along[:, grid] + costs.leave[:, [end]]
        agents = []
        for i, energy in enumerate(s.energy):
            agent = {"id": i + 1, "energy_j": float(energy)}
            if grid is not None:
                agent["enter_j"] = costs.enter[i, grid].round(3).tolist()
                agent["need_j"] = need[i].round(3).tolist()
            if samples is not None:
                agent["samples"] = samples[i].round(4).tolist()
            agents.append(agent)
        entry = {
            "index": s.index,
            "tau_start": s.tau_start,
            "tau_end": s.tau_end,
            "duration_s": s.duration,
            "agents": agents,
        }
        if grid is not None:
            entry["grid_tau"] = costs.taus[grid].tolist()
        out.append(entry)
    usable = sorties.usable
    model = sorties.model
    return {
        "sorties": out,
        "total_time_s": sorties.total_time,
        "usable_energy_j": float(usable) if math.isfinite(usable) else None,
        "home_spots": sorties.spots.round(4).tolist(),
        "energy_model": None if model is None else {f.name: getattr(model, f.name) for f in fields(model)},
    }


def split_plan(plan: FlightPlan, first_waypoint: np.ndarray, settings: SortieSettings) -> SortiePlan:
    """The sorties of ``plan`` as its owner (the trajectory optimiser; ``mission-plan`` the
    same) splits it: home from the settings (fleet.home, fleet.home_lla about the plan's map
    origin, or the plan's ``first_waypoint``), the spots, the model and the join layers."""
    home = settings.home_for(first_waypoint, plan.geometry.origin)
    return plan_sorties(plan, settings.model, home, settings.home_spacing, settings.layer_spacing)
