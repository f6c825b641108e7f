"""``mission-plan``: the offline planner on a parameter YAML, no ROS graph needed.

    mission-plan config/mission.yaml --json out/plan.json [--sample-dt 1.0]
    mission-plan config/mission.yaml --export out/export [--firmware px4|ardupilot]
    mission-plan config/mission.yaml --refly out/mission/monitor.gaps.json --json out/refly.json

Exit status 0 with a plan, 2 when the configuration cannot give one (the reason on stderr:
a bad or unknown parameter, no polygon, a plan outside the envelope, ...).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from .core.coverage.cells import CellPlan
from .core.planning.config import area_notes, load_parameters, mission_config, sortie_settings
from .core.planning.frames import frame_schedule
from .core.planning.plan import MissionPlan, plan_mission
from .core.planning.refly import plan_refly, read_gaps
from .core.planning.sorties import SortiePlan, sorties_document, split_plan
from .errors import MissionError
from .export import export


def plan_sorties_of(plan: MissionPlan, values: dict) -> SortiePlan:
    """The mission's sorties on the configured battery, from the configured home (SPEC section
    12): as the trajectory optimiser splits it in the graph."""
    return split_plan(plan.flight, plan.coverage.waypoints[0], sortie_settings(values))


def camera_json(plan) -> dict:
    """The camera's mode and, in photo mode, its speed bound: the speed, the rule that sets it
    (trigger_interval or motion_blur) and the UAV it binds (SPEC section 13)."""
    bound = plan.config.geometry.camera_speed_bound
    speed = None if bound is None else {"speed": bound.speed, "rule": bound.rule, "agent": bound.agent}
    return {"camera_mode": "video" if bound is None else "photo", "camera_speed_bound_mps": speed}


def trigger_json(plan, width: float) -> dict:
    """In photo mode, a UAV's distance between frames in surveillance, (1 - f) w."""
    photo = plan.config.geometry.photo
    return {} if photo is None else {"trigger_distance_m": float(photo.trigger_distance(width))}


def exposures_json(plan: MissionPlan) -> tuple[list[dict], dict]:
    """In photo mode, each UAV's frames ``exposures`` [[t, x, y, z, yaw], ...] (t in mission
    time, as its samples) and ``image_count``, and the plan's total image count (SPEC section
    13); nothing in video mode."""
    geometry = plan.flight.geometry
    if geometry.photo is None:
        return [{} for _ in plan.agents], {}
    frames = frame_schedule(geometry, plan.flight)
    agents = [{"image_count": e.count, "exposures": e.samples.round(4).tolist()} for e in frames]
    return agents, {"image_count": int(sum(e.count for e in frames))}


def plan_to_json(plan: MissionPlan, sorties: SortiePlan | None = None, sample_dt: float = 1.0) -> dict:
    """The JSON document of SPEC section 7 (and section 12's sorties, when given; section 13's
    frames in photo mode)."""
    cov, traj = plan.coverage, plan.trajectory
    frames, images = exposures_json(plan)
    return {
        "plan_id": plan.flight.plan_id,
        "lanes": len(cov.lanes),
        "waypoints": cov.waypoints.round(6).tolist(),
        "path_length_m": cov.path_length,
        "trajectory_length_m": traj.length,
        "duration_s": traj.duration,
        "paper_time_s": cov.duration_at(plan.config.trajectory.cruise_speed),
        "solve_time_s": plan.solve_time,
        "max_speed_mps": traj.max_speed,
        "max_acceleration_mps2": traj.max_acceleration,
        "trajectory_segments": len(traj.polynomial.durations),
        "stretch_rounds": traj.stretch_rounds,
        "cut_rounds": traj.cut_rounds,
        "coverage_length_m": plan.config.swath,
        "side_overlap": plan.config.geometry.side_overlap,  # agents' coverage_length_m: their footprints
        **camera_json(plan),
        **images,
        "lane_axis_yaw_rad": traj.lane_axis_yaw,
        "polygon": plan.config.polygon.tolist(),
        "holes": [{"kind": h.kind, "ring": h.ring.tolist()} for h in plan.config.geometry.holes],
        "hole_margin_m": plan.config.geometry.hole_margin,
        "lane_coverage_lengths_m": list(plan.flight.geometry.lane_swaths),  # fitted cells; [] = all at L
        "respace_waypoints": list(plan.flight.geometry.respace),
        "lane_axis_yaws_rad": list(
            plan.flight.geometry.lane_axes
        ),  # cells in their own directions; [] = all along lane 0's
        "sweep": plan.config.sweep,
        **({"cells": cells_json(plan.area.cells)} if plan.area is not None and plan.area.cells is not None else {}),
        "agents": [
            {
                "id": a.id,
                "coverage_length_m": a.coverage_length,
                "footprint_width_m": a.footprint_width,
                "altitude_m": a.altitude,
                "gsd_m": a.gsd,
                **trigger_json(plan, a.footprint_width),
                "max_speed_mps": a.max_speed,
                "length_m": a.length,
                "samples": a.samples.round(4).tolist(),
                "agl_m": a.agl.round(4).tolist(),
                **frame,
            }
            for a, frame in zip(plan.agents, frames, strict=True)
        ],
        **(sorties_document(sorties, plan.flight, sample_dt) if sorties is not None else {}),
        **terrain_json(plan),
    }


def terrain_json(plan: MissionPlan) -> dict:
    """The ground the plan follows (SPEC section 14): the DEM, and where steep ground slows the
    leader and to what speed; nothing on flat ground."""
    ground = plan.flight.geometry.terrain
    if ground.flat:
        return {}
    agl = np.concatenate([a.agl for a in plan.agents])
    return {
        "terrain": {
            "file": getattr(ground, "source", ""),
            "sha256": getattr(ground, "file_digest", ""),
            "agl_min_m": float(agl.min()),
            "agl_max_m": float(agl.max()),
            "slowdowns": [w.as_json() for w in plan.trajectory.ground_slowdowns],
        }
    }


def cells_json(cells: CellPlan) -> dict:
    """The decomposition of an area with holes (SPEC section 11), in map metres."""
    return {
        "layout": cells.layout,
        "count": len(cells.cells),
        "cells": [[list(xy) for xy in c.exterior.coords[:-1]] for c in cells.cells],
        "fill_lanes": cells.fill_lanes,
        "unreachable_m2": cells.unreachable.area,
        "residual_m2": cells.residual.area,
    }


def summary(plan: MissionPlan) -> str:
    """Human-readable summary of a plan."""
    cfg, cov, traj = plan.config, plan.coverage, plan.trajectory
    a = plan.agents[0]
    lines = [
        f"lanes              {len(cov.lanes)}",
        f"waypoints          {len(cov.waypoints)} (spacing {cov.spacing:.2f} m)",
        f"coverage length L  {cfg.swath:.2f} m, l_i {a.coverage_length:.2f} m over {cfg.fleet_size} UAVs",
        f"altitude           {a.altitude:.2f} m, GSD {a.gsd * 1000:.2f} mm/px",
        f"distance           {cov.path_length / 1000:.2f} km waypoint polyline (the paper's), "
        f"{traj.length / 1000:.2f} km flown by the leader reference",
        f"time               {cov.duration_at(cfg.trajectory.cruise_speed) / 3600:.2f} h at cruise "
        f"{cfg.trajectory.cruise_speed:g} m/s; trajectory {traj.duration / 3600:.2f} h",
        f"dense check        max speed {traj.max_speed:.3f} m/s (limit {cfg.trajectory.max_speed:g}), "
        f"max acceleration {traj.max_acceleration:.3f} m/s^2 (limit {cfg.trajectory.max_acceleration:g})",
        f"solver             {len(traj.polynomial.durations)} segments, {traj.cut_rounds} cut rounds, "
        f"{traj.cuts} cuts, {traj.stretch_rounds} stretching rounds",
        f"solve time         {plan.solve_time:.3f} s",
        f"plan id            {plan.flight.plan_id}",
    ]
    ground = plan.flight.geometry.terrain
    if not ground.flat:
        agl = np.concatenate([ag.agl for ag in plan.agents])
        slow = plan.trajectory.ground_slowdowns
        lines.append(
            f"terrain            {getattr(ground, 'source', '')}: {agl.min():.1f}-{agl.max():.1f} m above the ground; "
            f"{len(slow)} stretch(es) slowed for the climb and descent rates"
            + (f", down to {min(w.speed for w in slow):.2f} m/s" if slow else "")
        )
    if plan.area is not None:
        from .core.planning.area import area_report

        lines += [f"area               {line}" for line in area_report(plan.area)]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mission-plan", description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path, help="ROS 2 parameter YAML (config/*.yaml)")
    parser.add_argument("--json", type=Path, help="write the plan as JSON here")
    parser.add_argument("--sample-dt", type=float, default=1.0, help="agent sample period [s]")
    parser.add_argument(
        "--export", type=Path, help="write plan.geojson, uav_<i>.plan (QGroundControl) and leader.csv here"
    )
    parser.add_argument(
        "--firmware", default="px4", choices=("px4", "ardupilot"), help="firmware type of the .plan files"
    )
    parser.add_argument(
        "--refly",
        type=Path,
        help="plan a follow-up mission over the gap polygons of this GAPS.json (coverage_monitor writes it)",
    )
    args = parser.parse_args(argv)
    if not (math.isfinite(args.sample_dt) and args.sample_dt > 0):
        parser.error(f"--sample-dt {args.sample_dt}: must be > 0")
    try:
        values = load_parameters(args.config)
        if args.refly:
            plan = plan_refly(values, read_gaps(args.refly), args.sample_dt)
        else:
            plan = plan_mission(mission_config(values), args.sample_dt)
        for note in area_notes(values):
            print(f"note: {note}")
        sorties = plan_sorties_of(plan, values)
        written = export(plan, values, args.export, args.sample_dt, args.firmware, sorties) if args.export else []
    except (MissionError, OSError) as exc:
        print(f"mission-plan: {exc} [{getattr(exc, 'code', 'OS_ERROR')}]", file=sys.stderr)
        return 2
    print(summary(plan))
    print(sorties_summary(sorties))
    for path in written:
        print(f"wrote {path}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(plan_to_json(plan, sorties, args.sample_dt), allow_nan=False))
        print(f"wrote {args.json}")
    return 0


def sorties_summary(sorties: SortiePlan) -> str:
    """Human-readable lines of the split: the battery, each sortie and the total time."""
    usable = sorties.usable
    battery = "unlimited battery" if not math.isfinite(usable) else f"{usable / 1000:.0f} kJ usable per flight"
    lines = [f"sorties            {len(sorties.sorties)} ({battery}), total {sorties.total_time / 60:.1f} min"]
    for s in sorties.sorties:
        lines.append(
            f"  sortie {s.index:<3}       tau {s.tau_start:.0f}-{s.tau_end:.0f} s, {s.duration / 60:.1f} min, "
            f"up to {s.energy.max() / 1000:.0f} kJ"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
