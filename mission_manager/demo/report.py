"""report.md and figures of a demo run, in the layout of the paper's tables I-IV and Figs. 5-6.

Every coverage and envelope figure is measured from the monitor's record (simulated poses and
the camera model); the inspection area is checked on the monitor's raster against the request
the demo itself made. Plan figures (distances, planned agent lengths) come from the plan.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..core.planning.area import plan_area
from ..core.planning.plan import flight_kinematics
from ..monitor.grid import inside_polygon, rectangle
from ..ros.conversions import msg_to_plan
from . import terrain_report
from .figures import draw

# --- what the report is made of -----------------------------------------------------------------


def _track_figures(tracks: list[np.ndarray]) -> list[dict]:
    """Per agent: flown length, altitude range and the largest climb and descent rates, from
    the monitor's pose samples (finite differences)."""
    out = []
    for tr in tracks:
        if len(tr) < 2:
            out.append(
                {"length_m": 0.0, "alt_min_m": math.nan, "alt_max_m": math.nan, "climb_mps": 0.0, "descent_mps": 0.0}
            )
            continue
        dt = np.diff(tr[:, 0])
        ok = dt > 0
        rate = np.diff(tr[:, 3])[ok] / dt[ok]
        out.append(
            {
                "length_m": float(np.linalg.norm(np.diff(tr[:, 1:4], axis=0), axis=1).sum()),
                "alt_min_m": float(tr[:, 3].min()),
                "alt_max_m": float(tr[:, 3].max()),
                "climb_mps": float(max(rate.max(initial=0.0), 0.0)),
                "descent_mps": float(max(-rate.min(initial=0.0), 0.0)),
            }
        )
    return out


def _inspection_coverage(data, insp: dict, width_px: int) -> dict:
    """The requested square on the monitor's raster: the fraction imaged at or below the GSD
    the request asks for (l_insp / assigned count / image width)."""
    cell = float(data["cell"])
    origin = np.asarray(data["origin"], dtype=float)
    best = np.asarray(data["best_gsd"])
    square = rectangle(insp["center"][0], insp["center"][1], insp["lane_axis_yaw"], insp["length"], insp["length"])
    ys = origin[1] + (np.arange(best.shape[0]) + 0.5) * cell
    xs = origin[0] + (np.arange(best.shape[1]) + 0.5) * cell
    inside = inside_polygon(square, xs[None, :], ys[:, None])
    inside &= inside_polygon(np.asarray(data["polygon"]), xs[None, :], ys[:, None])
    gsd = insp["length"] / max(len(insp.get("assigned_ids", [])), 1) / width_px
    vals = best[inside]
    return {
        "area_m2": float(inside.sum()) * cell * cell,
        "gsd_m": gsd,
        "fraction_at_gsd": float((vals <= gsd * (1 + 1e-6)).sum()) / max(vals.size, 1),
    }


def collect(rec, cfg, settings: dict, config: Path, wall: float, speed: float, out: Path) -> dict:
    """The run's figures (run.json)."""
    traj = rec.trajectory
    plan = msg_to_plan(traj)
    wp = np.array([[p.pose.position.x, p.pose.position.y] for p in rec.waypoints.poses])
    path_length = float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum())
    data = np.load(out / "monitor.npz")
    tracks = [data[f"uav_{i}"] for i in range(1, cfg.fleet_size + 1)]
    _, planned = flight_kinematics(plan, cfg.trajectory)
    insp = dict(rec.inspection)
    if insp.get("accepted"):
        insp["coverage"] = _inspection_coverage(data, insp, cfg.camera.image_width_px)
    env = cfg.geometry.envelope
    return {
        "config": str(config),
        "wall_time_s": wall,
        "speed_up": speed,
        "fleet_size": cfg.fleet_size,
        "plan_id": plan.plan_id,
        "camera": {
            "horizontal_fov": cfg.camera.horizontal_fov,
            "vertical_fov": cfg.camera.vertical_fov,
            "image_width_px": cfg.camera.image_width_px,
        },
        "coverage_length_m": cfg.swath,
        "per_agent_length_m": float(cfg.geometry.line.footprint(cfg.surveillance_length)),
        "gsd_m": float(cfg.geometry.line.gsd(cfg.surveillance_length)),
        "side_overlap": cfg.geometry.side_overlap,
        "altitude_m": cfg.surveillance_altitude,
        "path_length_m": path_length,
        "trajectory_length_m": float(traj.trajectory_length),
        "paper_time_s": path_length / cfg.trajectory.cruise_speed,
        "trajectory_duration_s": plan.duration,
        "max_speed_mps": traj.max_speed,
        "max_acceleration_mps2": traj.max_acceleration,
        "lane_axis_yaw": plan.reference.lane_axis_yaw,
        "planned_agent_lengths_m": planned.tolist(),
        "agents": _track_figures(tracks),
        "envelope": asdict(env),
        "inspection": insp,
        "pause": rec.pause,
        "goal": rec.goal,
        "continuity": rec.continuity.summary(),
        "setpoints_no_fly": rec.no_fly.summary(),
        "setpoints_ground": rec.ground.summary(),
        "speed_log": rec.speed_log,
        "altitude_log": rec.altitude_log,
        "leader": plan.reference.polynomial.evaluate(np.linspace(0.0, plan.duration, 4000))[:, :2].tolist(),
        "monitor": rec.summary,
        "faults": list(settings.get("demo.faults", [])),
        "mission_start_t": rec.mission_start_t,
        "events": rec.events,
        "coverage_log": rec.coverage_log,
        "goals": rec.goals,
        "sorties": rec.sorties,
        "split": rec.split,
        "frames_taken": rec.camera(),
        "battery_j": settings["battery_j"],
        "usable_j": settings["usable_j"],
        "refly": _refly_figures(rec.refly, out),
        **_holes_figures(cfg, wp),
        "terrain": terrain_report.summary(cfg, tracks, wp, plan.formation_frame, out),
    }


def _holes_figures(cfg, published: np.ndarray) -> dict:
    """The holes and the planner's cells (SPEC section 11), for the report. The cells are the
    planner's own decomposition, recomputed from the same parameters; the waypoints it gives
    must be those the graph published (else the figure would not show this plan)."""
    geo = cfg.geometry
    if not geo.holes:
        return {}
    area = plan_area(cfg)
    same = area.coverage.waypoints.shape == published.shape and bool(
        np.allclose(area.coverage.waypoints, published, atol=1e-3)
    )
    cells = area.cells
    return {
        "holes": [{"kind": h.kind, "ring": h.ring.tolist()} for h in geo.holes],
        "hole_margin_m": geo.hole_margin,
        "cells": {
            "layout": cells.layout,
            "polygons": [np.asarray(c.exterior.coords)[:-1].tolist() for c in cells.cells],
            "fill_lanes": cells.fill_lanes,
            "unreachable_m2": cells.unreachable.area,
            "residual_m2": cells.residual.area,
            "matches_published_waypoints": same,
            "fitted_swaths_m": sorted({float(v) for v in area.coverage.lane_swaths if v != geo.swath}),
            "respace_points": len(area.coverage.respace),
            "lane_directions_deg": area.coverage.lane_directions,
            "turns": area.coverage.turns,
        },
    }


def _refly_figures(refly: dict, out: Path) -> dict:
    """What the report says of the re-fly: the gaps it was planned for, its plan, the result."""
    if not refly:
        return {}
    keep = {k: v for k, v in refly.items() if k not in ("trajectory", "waypoints")}
    traj = refly.get("trajectory")
    if traj is not None:
        plan = msg_to_plan(traj)
        keep.update(
            plan_id=plan.plan_id,
            duration_s=plan.duration,
            coverage_length_m=plan.geometry.swath,
            altitude_m=plan.geometry.surveillance_altitude,
            lanes=len(set(plan.reference.segment_lanes)),
        )
    first = out / "first_mission.gaps.json"
    if first.exists():
        keep["gaps"] = json.loads(first.read_text())
    return keep


# --- the report ---------------------------------------------------------------------------------


def _tables(run: dict) -> str:
    agents = run["agents"]
    measured = sum(a["length_m"] for a in agents)
    rows = [
        "## Surveillance (the paper's Tables I / III)",
        "",
        "| UAVs | L (m) | l_i (m) | GSD (mm/px) | Alt (m) | ΣDist (km), waypoints | leader flown (km) "
        "| ΣTime (h), d / cruise | trajectory (h) |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| {run['fleet_size']} | {run['coverage_length_m']:.2f} | {run['per_agent_length_m']:.2f} | {run['gsd_m'] * 1000:.2f} | "
        f"{run['altitude_m']:.2f} | {run['path_length_m'] / 1000:.2f} | {run['trajectory_length_m'] / 1000:.2f} | "
        f"{run['paper_time_s'] / 3600:.2f} | {run['trajectory_duration_s'] / 3600:.2f} |",
        "",
        "ΣDist is the paper's distance, the waypoint polyline; the leader reference flies the U-turns as curves "
        "and is longer. Per agent, the surveillance path of the plan and the path the simulated UAV flew "
        f"(monitor tracks, joins and inspection moves included; fleet total {measured / 1000:.2f} km):",
        "",
        "| agent | " + " | ".join(str(i + 1) for i in range(len(agents))) + " |",
        "|---|" + "---|" * len(agents),
        "| planned (km) | " + " | ".join(f"{v / 1000:.2f}" for v in run["planned_agent_lengths_m"]) + " |",
        "| flown (km) | " + " | ".join(f"{a['length_m'] / 1000:.2f}" for a in agents) + " |",
        "",
    ]
    insp = run.get("inspection") or {}
    if insp.get("accepted"):
        alt = np.asarray(insp["altitudes"])
        gsd = np.asarray(insp["gsd"])
        ids = set(insp["assigned_ids"])
        assigned = np.array([i + 1 in ids for i in range(len(alt))])
        lengths = gsd * run["camera"]["image_width_px"]
        ua = ", ".join(f"{v:.2f}" for v in lengths[~assigned])
        ug = ", ".join(f"{v * 1000:.2f}" for v in gsd[~assigned])
        cov = insp["coverage"]
        rows += [
            "## Inspection (the paper's Tables II / IV)",
            "",
            "| ΣUAV assigned | assigned l_i (m) | assigned GSD (mm/px) | unassigned l_i (m) | unassigned GSD (mm/px) "
            "| area imaged at its GSD |",
            "|---|---|---|---|---|---|",
            f"| {int(assigned.sum())} | {lengths[assigned].mean():.2f} | {gsd[assigned].mean() * 1000:.2f} | {ua} | {ug} | "
            f"{cov['fraction_at_gsd'] * 100:.3f} % of {cov['area_m2']:.0f} m² |",
            "",
            f"Requested at mission time {insp['mission_time_s']:.0f} s on lane {insp['lane']}: centre "
            f"({insp['center'][0]:.1f}, {insp['center'][1]:.1f}) m, l_insp = {insp['length']:.1f} m, agents "
            f"{insp['assigned_ids']}. The transition was timed by the envelope: it ran over mission time "
            f"{insp['transition_start']:.1f}-{insp['transition_end']:.1f} s, the leader reached the area's near edge at "
            f"{insp['near_edge_time']:.1f} s and passed its far edge at {insp['far_edge_time']:.1f} s. "
            + (
                f"Photo mode: the mission clock ran at r = {insp['time_rate']:.3f} through the window, so the "
                "lower UAVs' frames kept the front overlap. "
                if insp.get("time_rate", 1.0) < 1.0
                else ""
            )
            + f'Service answer: "{insp["message"]}".',
            "",
        ]
    elif insp:
        rows += ["## Inspection", "", f'Request rejected (code {insp.get("code")}): "{insp.get("message", "")}"', ""]
    return "\n".join(rows)


def _execution(run: dict) -> str:
    p = run.get("pause") or {}
    c = run["continuity"]
    env = run["envelope"]
    rows = ["## Execution", ""]
    if "paused_tau" in p:
        rows += [
            f"Started by an ExecuteMission goal; paused by mission/pause at mission time {p['requested_tau']:.1f} s "
            f"(stopped at {p['paused_tau']:.1f} s, within the acceleration limit), resumed by mission/resume "
            f"{p['resume_sent'] - p['paused_t']:.0f} s later. Goal result: {run['goal'].get('message', '')}.",
            "",
        ]
    rows += [
        f"Setpoint continuity (SPEC §8, every uav_<i>/setpoint message, {c['setpoints']} in all): "
        f"{c['violations']} step(s) beyond ||p2 - p1|| <= v_i (t2 - t1) + 0.5 m.",
        "",
        "| agent | v_i (m/s) | largest step (m) | its bound (m) | setpoint climb / descent max (m/s) | setpoint altitudes (m) "
        "| vehicle climb / descent max (m/s) | vehicle altitudes (m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, a in enumerate(run["agents"], start=1):
        s = c["agents"].get(str(i), {})
        lo, hi = s.get("altitude_m", [math.nan, math.nan])
        rows.append(
            f"| {i} | {s.get('v_i_mps', 0):.2f} | {s.get('largest_step_m', 0):.3f} | {s.get('its_bound_m', 0):.3f} | "
            f"{s.get('climb_mps', 0):.2f} / {s.get('descent_mps', 0):.2f} | {lo:.1f}-{hi:.1f} | "
            f"{a['climb_mps']:.2f} / {a['descent_mps']:.2f} | {a['alt_min_m']:.1f}-{a['alt_max_m']:.1f} |"
        )
    rows += [
        "",
        f"Limits: climb {env['max_climb_rate']:g} m/s, descent {env['max_descent_rate']:g} m/s, altitude "
        f"{env['min_altitude']:g}-{env['max_altitude']:g} m (0 = no bound). Setpoint figures are the product's output "
        "(every tick); vehicle figures are measured by the monitor on the simulated poses (1 s finite differences): "
        "the simulated vehicles' second-order tracking without acceleration feed-forward overshoots the setpoint's "
        "climb rate by up to about a fifth when a transition accelerates.",
        "",
    ]
    return "\n".join(rows)


def _coverage(run: dict) -> str:
    m = run["monitor"]
    rows = [
        "## Coverage, measured by the independent monitor (simulated poses + camera model only)",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| polygon area | {m['polygon_area_m2'] / 1e6:.3f} km² (raster cell {m['cell_m']:.2f} m) |",
        f"| imaged | {m['imaged_fraction'] * 100:.3f} % |",
        f"| gap area | {m['gap_area_m2']:.1f} m² ({m['gap_fraction'] * 100:.4f} %) |",
        f"| imaged at ≤ surveillance GSD {m['required_gsd_m'] * 1000:.2f} mm/px | {m['area_at_required_gsd_fraction'] * 100:.3f} % |",
        f"| simultaneous overlap (max / mean over instants) | {m['overlap_max_m2']:.1f} m² / {m['overlap_mean_m2']:.1f} m² |",
        f"| pose samples missed | {m['missed_samples']} |",
        *_no_fly_rows(run),
        *_frame_rows(m.get("frames"), run.get("frames_taken")),
        "",
        f"Leader dense check: max speed {run['max_speed_mps']:.3f} m/s, max acceleration {run['max_acceleration_mps2']:.3f} m/s². "
        f"Wall time {run['wall_time_s']:.0f} s at up to {run['speed_up']:g}x real time. Plan {run['plan_id'][:12]}.",
        "",
    ]
    return "\n".join(rows)


def _frame_rows(frames: dict | None, camera: dict | None) -> list[str]:
    """Photo mode (SPEC section 13): what the frames imaged and the overlaps measured from them,
    and the simulated cameras' frames against the triggers."""
    if not frames:
        return []
    camera = camera or {}

    def pct(v: float | None) -> str:
        return "—" if v is None else f"{v * 100:.1f} %"

    fo, so = frames["front_overlap"], frames["side_overlap"]
    return [
        f"| frames (photo mode) | {frames['frames']} ({', '.join(f'UAV {k}: {v}' for k, v in frames['frames_per_uav'].items())}) |",
        f"| imaged in frames (the demo's measure) | {frames['imaged_fraction'] * 100:.3f} % |",
        f"| front overlap measured, min / median | {pct(fo['min'])} / {pct(fo['median'])} |",
        f"| side overlap measured, min / median | {pct(so['min'])} / {pct(so['median'])} |",
        f"| triggers sent / frames the simulator's cameras took | {camera.get('triggers', 0)} / "
        f"{camera.get('captured', 0)} |",
        f"| taken from the planned position, median / max | {camera.get('median_offset_m', 0.0):.2f} m / "
        f"{camera.get('max_offset_m', 0.0):.2f} m (the vehicles' tracking error) |",
    ]


def _no_fly_rows(run: dict) -> list[str]:
    """The monitor's no-fly check and the planner's prediction (SPEC section 11)."""
    nf = run["monitor"].get("no_fly") or {}
    if not nf.get("no_fly_holes"):
        return []
    cells = run.get("cells") or {}
    closest = nf.get("min_distance_m")
    return [
        f"| poses inside a no-fly hole | {nf['entries']} |",
        f"| poses within area.hole_margin = {nf['margin_m']:g} m of one (the plan's setpoints keep it; tracking "
        f"error) | {nf.get('within_margin', 0)} |",
        f"| closest camera to a no-fly hole | {closest:.2f} m |" if closest is not None else "| closest camera | - |",
        *(
            [
                f"| camera setpoints within the margin (of {sp['setpoints']}; the plan's guarantee) | "
                f"{sp['within_margin']} (closest {sp['min_distance_m']:.2f} m) |"
            ]
            if (sp := run.get("setpoints_no_fly") or {}).get("min_distance_m") is not None
            else []
        ),
        f"| planner: {cells.get('layout', '?')}, {len(cells.get('polygons', []))} cells, "
        f"{cells.get('fill_lanes', 0)} fill lanes | predicted unimaged {cells.get('unreachable_m2', 0.0):.1f} m² "
        f"within the margin band (out of reach), {cells.get('residual_m2', 0.0):.1f} m² elsewhere |",
        *(
            [
                f"| cells flown by a narrower line (L = {', '.join(f'{v:.1f}' for v in cells['fitted_swaths_m'])} m), "
                f"re-spacing at rest | {cells.get('respace_points', 0)} times |"
            ]
            if cells.get("fitted_swaths_m")
            else []
        ),
        *(
            [
                f"| cells swept in their own directions (lanes along "
                f"{', '.join(f'{v:g}' for v in cells['lane_directions_deg'])} deg), the line turning at rest | "
                f"{cells['turns']} times |"
            ]
            if cells.get("turns")
            else []
        ),
    ]


# --- figures ------------------------------------------------------------------------------------


def _sorties(run: dict) -> str:
    """Every sortie: where it left the line, the energy every UAV used against the battery, the
    swap on the ground, and the mission's total time (SPEC section 12)."""
    sorties = run.get("sorties") or []
    if not sorties:
        return ""
    cap, usable = run["battery_j"], run["usable_j"]
    rows = [
        "## Sorties",
        "",
        f"Battery {cap / 3600:.0f} Wh ({cap / 1000:.0f} kJ, {usable / 1000:.0f} kJ usable above the reserve); the energy "
        "is `mission/state`'s: the model over every UAV's setpoints since its take-off, and what its battery report "
        "says is left.",
        "",
        "| sortie | left the line at τ (s) | why | landed (s) | energy used per UAV, most (kJ) | of the usable "
        "| left, least (kJ) | from | on the ground (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in sorties:
        used, left = max(s["energy_used_j"]), min(s["energy_remaining_j"])
        ground = s["took_off_again_t"] - s["landed_t"] if "took_off_again_t" in s else math.nan
        source = "battery reports" if all(s["measured"]) else "the model"
        rows.append(
            f"| {s['sortie']} | {s['tau']:.1f} | {s['reason'].split(':')[0]} "
            f"| {s['landed_t']:.0f} | {used / 1000:.1f} | {100 * used / usable:.1f} % "
            f"| {left / 1000:.1f} | {source} | {'' if math.isnan(ground) else f'{ground:.0f}'} |"
        )
    start = run.get("mission_start_t") or 0.0
    rows += [
        "",
        f"{len(sorties)} sorties, {(sorties[-1]['landed_t'] - start) / 3600:.2f} h from the first take-off to the last "
        "landing, swaps included.",
        "",
    ]
    return "\n".join(rows)


def _dropout(run: dict) -> str:
    """Faults, what the supervisor did about them, the gaps and the re-fly."""
    if not run.get("faults") and not run.get("refly"):
        return ""
    rows = ["## Faults, re-forming and re-fly", ""]
    if run.get("faults"):
        rows += [f"Injected by the simulator (`demo.faults`): {', '.join(f'`{f}`' for f in run['faults'])}.", ""]
    fleet = [e for e in run.get("events", []) if any(w in e[2] for w in ("lost", "re-forming", "re-admitted"))]
    if fleet:
        rows += ["| node time (s) | τ (s) | mission/state reason | active |", "|---|---|---|---|"]
        for t, tau, reason, active in fleet:
            rows.append(f"| {t:.1f} | {tau:.1f} | {reason} | {''.join('1' if a else '0' for a in active)} |")
        rows.append("")
    r = run.get("refly") or {}
    if r:
        before = r.get("before_ledger") or {}
        gaps = (r.get("gaps") or {}).get("polygons", [])
        rows += [
            f"After the mission the product's ledger (coverage_monitor, exact polygons) had "
            f"{before.get('imaged_fraction', math.nan) * 100:.3f} % imaged and {len(gaps)} gap polygon(s) of "
            f"{sum((r.get('gaps') or {}).get('areas_m2', [])):.0f} m² in all. mission/plan_refly: {r.get('message', '')}",
            "",
        ]
        if "plan_id" in r:
            rows += [
                f"Re-fly plan {r['plan_id'][:12]}: {r['lanes']} lane(s) at L = {r['coverage_length_m']:.1f} m "
                f"({r['altitude_m']:.1f} m), {r['duration_s']:.0f} s. After it the independent raster monitor measures "
                f"{run['monitor']['imaged_fraction'] * 100:.3f} % of the area imaged (the table above).",
                "",
            ]
    return "\n".join(rows)


def write(out: Path, run: dict) -> Path:
    figures = draw(out, run) + terrain_report.draw(out, run)
    text = [
        f"# Mission report: {Path(run['config']).name}",
        "",
        _tables(run),
        _execution(run),
        _coverage(run),
        terrain_report.section(run),
        _sorties(run),
        _dropout(run),
        "## Figures",
        "",
    ]
    text += [f"![{f}]({f})" for f in figures]
    path = out / "report.md"
    path.write_text("\n".join(text) + "\n")
    return path
