"""Exports a ground station can use (SPEC section 10): `mission-plan CONFIG.yaml --export DIR`.

- ``plan.geojson``: RFC 7946 FeatureCollection in WGS84 ([lon, lat, alt]): the area, every lane,
  the leader path, every agent's surveillance path, its camera footprints at intervals, and the
  configured inspection area; each feature says what it is in its properties.
- ``uav_<i>.plan``: a QGroundControl plan per UAV (``fileType: Plan``): a speed item
  (MAV_CMD_DO_CHANGE_SPEED), then its surveillance path as MAV_CMD_NAV_WAYPOINT items at its
  altitude relative to home (the lane ends: lanes are straight), and the area as an inclusion
  geofence together with the area grown to the formation's flight (the outer UAVs and the turns
  reach past the area, and a fence breach would end the flight). A stock ground station flies it
  as a fallback, each UAV on its own.
- ``leader.csv``: the leader reference sampled every ``--sample-dt`` seconds, in `map` and WGS84.
- ``uav_<i>_sortie_<k>.plan`` (SPEC section 12, when ``energy.battery_wh`` is set): one plan per
  UAV and sortie, home on its landing spot: take off to its transit layer, fly the take-off
  join's corners, the line's lane ends from the sortie's first to its last mission time, the
  return's corners, and land on the spot; each within ``export.max_items`` mission items.
- In photo mode (SPEC section 13) every ``.plan`` switches the camera's distance triggering on
  after each lane's first waypoint (MAV_CMD_DO_SET_CAM_TRIGG_DIST d_i = (1 - f) w_i, a frame at
  once) and off after its last (distance 0); a sortie that starts or ends inside a lane switches
  it there. The autopilot then triggers the camera by distance flown, as the planned frames do.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from .core.formation.law import surveillance_layout
from .core.formation.progress import ahead_of, lane_axis, leader_progress
from .core.mission.camera import footprint_corners
from .core.planning.config import node_parameter_names, with_defaults
from .core.planning.plan import MissionPlan, surveillance_tracks
from .core.planning.sorties import Sortie, SortiePlan
from .core.trajectory.profile import minimum_jerk
from .core.trajectory.respace import hold_segments
from .errors import InvalidParameter
from .export_heights import QGC_ALT_RELATIVE, Heights, heights_for
from .geo import GeoOrigin
from .parameters import DEMO

FIRMWARE = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT_PX4, MAV_AUTOPILOT_ARDUPILOTMEGA
MAV_TYPE_QUADROTOR = 2
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_CAM_TRIGG_DIST = 206
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3


def leg_times(plan: MissionPlan) -> np.ndarray:
    """Mission times of the exported waypoints: the straight legs' ends (``lane_end_times``),
    and over terrain every coverage waypoint too, so the legs between them follow the ground."""
    times = lane_end_times(plan)
    if plan.flight.geometry.terrain.flat:
        return times
    return np.unique(np.concatenate([times, plan.trajectory.waypoint_times]))


FENCE_MARGIN = 20.0  # [m] beyond the formation's flight for the grown inclusion fence
FOOTPRINT_EVERY = 30.0  # [s] between exported footprints of one agent
MAX_ITEMS = "export.max_items"


def _lonlat(origin: GeoOrigin, xy: np.ndarray, up: np.ndarray | float = 0.0) -> list[list[float]]:
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    enu = np.column_stack([xy[:, 0], xy[:, 1], np.broadcast_to(np.asarray(up, dtype=float), len(xy))])
    lla = origin.to_geodetic(enu)
    return [[round(float(lon), 9), round(float(lat), 9), round(float(alt), 3)] for lat, lon, alt in lla]


def _ring(origin: GeoOrigin, xy: np.ndarray) -> list[list[float]]:
    """A closed, counter-clockwise ring (RFC 7946 right-hand rule) of map points."""
    poly = shapely.geometry.polygon.orient(Polygon(xy), sign=1.0)
    pts = np.asarray(poly.exterior.coords)
    return [p[:2] for p in _lonlat(origin, pts)]


def _feature(kind: str, geometry: dict, **props) -> dict:
    return {"type": "Feature", "properties": {"kind": kind, **props}, "geometry": geometry}


def agent_positions(plan: MissionPlan, t: np.ndarray) -> np.ndarray:
    """(N, k, 3) camera centres of the surveillance layout at mission times t."""
    return surveillance_tracks(plan.config.geometry, plan.flight, t)[0]


def lane_end_times(plan: MissionPlan) -> np.ndarray:
    """Mission times the leader passes every lane's first and last waypoint and every corner of
    a transit round a hole (SPEC section 11), in order: the legs between them are straight."""
    cov = plan.coverage
    idx = {i for lane in cov.lanes for i in (lane.first, lane.first + lane.count - 1)}
    d = np.diff(cov.waypoints, axis=0)
    d = d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
    turn = np.abs(d[1:, 0] * d[:-1, 1] - d[1:, 1] * d[:-1, 0]) > 1e-9
    idx |= {int(i) + 1 for i in np.flatnonzero(turn)}
    times = plan.trajectory.waypoint_times[np.asarray(sorted(idx), dtype=int)]
    return np.unique(np.concatenate([times, hold_times(plan)]))


TURN_STEP = 0.1  # [rad] a turning hold's arc is exported as chords of at most this much turn


def hold_times(plan: MissionPlan) -> np.ndarray:
    """Start and end of every re-spacing hold (core/respace.py): the leader still, the line
    narrowing or widening, so each UAV flies a straight leg there, its altitude changing; where
    the line also turns, times along the hold so that each chord of a UAV's arc turns by at most
    ``TURN_STEP``."""
    ref = plan.flight.reference
    if ref.segment_swaths is None and ref.segment_axes is None:
        return np.zeros(0)
    poly = ref.polynomial
    swaths = ref.segment_swaths if ref.segment_swaths is not None else np.zeros(len(poly.durations))
    j = hold_segments(swaths, ref.segment_axes)
    out = [poly.starts[j], poly.starts[j] + poly.durations[j]]
    if ref.segment_axes is not None:
        for k in j:
            turn = abs(float(ref.segment_axes[k] - ref.segment_axes[k - 1]))
            if turn > TURN_STEP:
                # Equal steps of the minimum-jerk turn s(u): u where s(u) = i / n.
                n = math.ceil(turn / TURN_STEP)
                u = np.linspace(0.0, 1.0, 2001)
                levels = np.interp(np.arange(1, n) / n, minimum_jerk(u)[0], u)
                out.append(poly.starts[k] + levels * poly.durations[k])
    return np.concatenate(out)


def camera_switches(plan: MissionPlan, agent: int, times: np.ndarray) -> dict[int, float]:
    """In photo mode, where agent ``agent``'s (1-based) distance triggering switches, by index
    into the straight-leg points at mission times ``times``: on, d_i = (1 - f) w_i of the lane
    (narrower in a fitted cell), at a lane's first point or at a sortie's first point inside a
    lane; off (0) at a lane's last point or a sortie's last point inside a lane (SPEC section
    13: MAV_CMD_DO_SET_CAM_TRIGG_DIST after that point's waypoint item). Empty in video mode."""
    geo = plan.config.geometry
    if geo.photo is None:
        return {}
    wt = plan.trajectory.waypoint_times
    spans = [(float(wt[lane.first]), float(wt[lane.first + lane.count - 1])) for lane in plan.coverage.lanes]
    share = surveillance_layout(geo.fleet_size, geo.swath).targets[agent - 1]
    out: dict[int, float] = {}
    for start, end in spans:
        inside = np.flatnonzero((times >= start - 1e-9) & (times <= end + 1e-9))
        if inside.size < 2:
            continue
        scale = float(plan.flight.reference.swath_scale(0.5 * (start + end), geo.swath))
        out[int(inside[0])] = float(geo.photo.trigger_distance(geo.line.footprint_width(share) * scale))
        out[int(inside[-1])] = 0.0
    return out


def _trigger(jump: int, distance: float) -> dict:
    """MAV_CMD_DO_SET_CAM_TRIGG_DIST: a frame every ``distance`` m from here, the first at once (0: off)."""
    return _item(
        jump, MAV_CMD_DO_SET_CAM_TRIGG_DIST, MAV_FRAME_MISSION, [round(distance, 3), 0, int(distance > 0), 0, 0, 0, 0]
    )


def geojson(plan: MissionPlan, origin: GeoOrigin, inspection: dict | None, sample_dt: float) -> dict:
    cov, traj, geo = plan.coverage, plan.trajectory, plan.config.geometry
    feats = [
        _feature("area", {"type": "Polygon", "coordinates": [_ring(origin, geo.polygon)]}, plan_id=plan.flight.plan_id)
    ]
    for lane in cov.lanes:
        pts = cov.waypoints[lane.first : lane.first + lane.count]
        feats.append(
            _feature(
                "lane", {"type": "LineString", "coordinates": [p[:2] for p in _lonlat(origin, pts)]}, lane=lane.index
            )
        )
    t = np.append(np.arange(0.0, traj.duration, sample_dt), traj.duration)
    leader = traj.polynomial.evaluate(t)
    feats.append(
        _feature(
            "leader",
            {"type": "LineString", "coordinates": _lonlat(origin, leader[:, :2], leader[:, 2])},
            altitude_m=float(leader[0, 2]),
            duration_s=traj.duration,
        )
    )
    pos, yaw = surveillance_tracks(plan.config.geometry, plan.flight, t)
    every = max(1, round(FOOTPRINT_EVERY / sample_dt))
    for i, a in enumerate(plan.agents):
        feats.append(
            _feature(
                "agent",
                {"type": "LineString", "coordinates": _lonlat(origin, pos[i, :, :2], pos[i, :, 2])},
                id=a.id,
                altitude_m=a.altitude,
                gsd_m=a.gsd,
                coverage_length_m=a.coverage_length,
                footprint_width_m=a.footprint_width,
            )
        )
        for k in range(0, len(t), every):
            length = float(plan.config.camera.coverage_length(pos[i, k, 2]))  # from its altitude (fitted cells)
            rect = footprint_corners(pos[i, k, :2], yaw[k], length, float(plan.config.camera.footprint_width(length)))
            feats.append(
                _feature(
                    "footprint", {"type": "Polygon", "coordinates": [_ring(origin, rect)]}, id=a.id, time_s=float(t[k])
                )
            )
    if inspection is not None:
        feats.append(
            _feature(
                "inspection",
                {"type": "Polygon", "coordinates": [_ring(origin, inspection["square"])]},
                **inspection["props"],
            )
        )
    return {"type": "FeatureCollection", "features": feats}


def flight_envelope(plan: MissionPlan, margin: float = FENCE_MARGIN) -> Polygon:
    """The convex hull of the area and every agent's surveillance path, grown by ``margin``,
    with few vertices (autopilots store a few dozen fence points: PX4's dataman, ArduPilot's
    FENCE_TOTAL): the hull is simplified by a quarter of the margin, then grown with mitred
    corners, so it still holds every path with at least three quarters of the margin."""
    t = np.linspace(0.0, plan.trajectory.duration, 2000)
    paths = [LineString(p[:, :2]) for p in agent_positions(plan, t)]
    hull = shapely.unary_union([Polygon(plan.config.polygon), *paths]).convex_hull
    return hull.simplify(margin / 4.0).buffer(margin, join_style="mitre", mitre_limit=2.0)


def _item(
    jump: int, command: int, frame: int, params: list, altitude: float | None = None, mode: int = QGC_ALT_RELATIVE
) -> dict:
    """A QGroundControl SimpleItem (the keys its loader requires; the altitude keys QGC writes
    for items with a position)."""
    item = {
        "autoContinue": True,
        "command": command,
        "doJumpId": jump,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }
    if altitude is not None:
        item.update({"AMSLAltAboveTerrain": None, "Altitude": altitude, "AltitudeMode": mode})
    return item


def _lat_lon(lla: np.ndarray) -> list[list[float]]:
    return [[round(float(lat), 9), round(float(lon), 9)] for lat, lon, *_ in lla]


def qgc_plan(plan: MissionPlan, origin: GeoOrigin, agent: int, firmware: str, fence: Polygon) -> dict:
    """The QGroundControl plan of agent ``agent`` (1-based): take off over the map origin to its
    altitude, set the cruise speed, fly its lane ends at its altitude relative to home (lanes
    are straight; the turns between become straight legs), return to launch. Planned home is
    the map origin (area.origin), where the fleet is expected to launch."""
    cfg = plan.config
    times = leg_times(plan)
    pos = agent_positions(plan, times)[agent - 1]
    camera = camera_switches(plan, agent, times)
    lla = origin.to_geodetic(np.column_stack([pos[:, :2], np.zeros(len(pos))]))
    heights = heights_for(plan, origin, firmware)
    alt = round(float(pos[0, 2]), 3)  # take-off to the first item's (each waypoint has its own: fitted cells)
    cruise = float(cfg.trajectory.cruise_speed)
    items = [
        _item(
            1,
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            [0, 0, 0, None, origin.latitude, origin.longitude, alt],
            alt,
        ),
        _item(2, MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, [1, cruise, -1, 0, 0, 0, 0]),
    ]
    for k, ((lat, lon), z) in enumerate(zip(_lat_lon(lla), heights.value(pos[:, :2], pos[:, 2], 0.0), strict=True)):
        items.append(_waypoint(len(items) + 1, lat, lon, z, heights))
        if k in camera:
            items.append(_trigger(len(items) + 1, camera[k]))
    items.append(_item(len(items) + 1, MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0]))
    grown = np.asarray(fence.exterior.coords)[:-1]
    fences = [
        {"inclusion": True, "polygon": _lat_lon(origin.to_geodetic(cfg.polygon)), "version": 1},
        {"inclusion": True, "polygon": _lat_lon(origin.to_geodetic(grown)), "version": 1},
        *(
            {"inclusion": False, "polygon": _lat_lon(origin.to_geodetic(h.ring)), "version": 1}
            for h in cfg.geometry.holes
            if h.no_fly
        ),
    ]
    return _plan_file(firmware, cruise, [origin.latitude, origin.longitude, origin.altitude], items, fences)


def _plan_file(firmware: str, cruise: float, home: list[float], items: list[dict], fences: list[dict]) -> dict:
    """A QGroundControl ``.plan`` document (``fileType: Plan``) of one vehicle: its mission items
    from planned ``home`` [lat, lon, alt], and its geofence polygons."""
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "mission_manager",
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE[firmware],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "cruiseSpeed": cruise,
            "hoverSpeed": cruise,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": home,
            "items": items,
        },
        "geoFence": {"version": 2, "circles": [], "polygons": fences},
        "rallyPoints": {"version": 2, "points": []},
    }


def _waypoint(jump: int, lat: float, lon: float, height: float, heights: Heights) -> dict:
    h = round(float(height), 3)
    return _item(jump, MAV_CMD_NAV_WAYPOINT, heights.frame, [0, 0, 0, None, lat, lon, h], h, heights.mode)


def sortie_line_times(plan: MissionPlan, sortie: Sortie) -> np.ndarray:
    """Mission times of a sortie's straight-leg points in the line: its start, the lane ends
    and corners between, its end."""
    times = leg_times(plan)
    inside = times[(times > sortie.tau_start) & (times < sortie.tau_end)]
    return np.concatenate([[sortie.tau_start], inside, [sortie.tau_end]])


def sortie_points(plan: MissionPlan, sortie: Sortie, agent: int) -> np.ndarray:
    """(k, 3) agent ``agent``'s (1-based) straight-leg corners over one sortie, in map: the
    take-off join's corners on its layer, above its slot, the slot at the sortie's start, the
    lane ends between, its slot at the end, the return's corners on its layer, over the spot
    (the take-off to above the spot and the landing are items of their own)."""
    i = agent - 1
    line = agent_positions(plan, sortie_line_times(plan, sortie))[i]
    # on the layer: (above the start,) the corners, above the goal; the take-off item itself
    # climbs to above the spot
    up = sortie.take_off.waypoints()[2:-1, i] if sortie.take_off is not None else np.zeros((0, 3))
    back = sortie.back.waypoints()[1:-1, i] if sortie.back is not None else np.zeros((0, 3))
    return np.concatenate([up, line, back])


def sortie_plan(
    plan: MissionPlan, sorties: SortiePlan, sortie: Sortie, agent: int, origin: GeoOrigin, firmware: str, limit: int
) -> dict:
    """The QGroundControl plan of agent ``agent`` for one sortie (the module docstring); raises
    InvalidParameter when it needs more than ``limit`` mission items."""
    spot = sorties.spots[agent - 1]
    home = origin.to_geodetic(spot[None, :])[0]
    pts = sortie_points(plan, sortie, agent)
    up = len(sortie.take_off.waypoints()[2:-1]) if sortie.take_off is not None else 0  # the join's corners first
    camera = {up + k: d for k, d in camera_switches(plan, agent, sortie_line_times(plan, sortie)).items()}
    lla = origin.to_geodetic(np.column_stack([pts[:, :2], np.zeros(len(pts))]))
    cruise = float(plan.config.trajectory.cruise_speed)
    heights = heights_for(plan, origin, firmware)
    first = round(float(pts[0, 2] - spot[2]), 3)  # the spot is on the ground (SPEC section 14)
    items = [
        _item(1, MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None, home[0], home[1], first], first),
        _item(2, MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, [1, cruise, -1, 0, 0, 0, 0]),
    ]
    for k, ((lat, lon), z) in enumerate(zip(_lat_lon(lla), heights.value(pts[:, :2], pts[:, 2], spot[2]), strict=True)):
        items.append(_waypoint(len(items) + 1, lat, lon, z, heights))
        if k in camera:
            items.append(_trigger(len(items) + 1, camera[k]))
    items.append(
        _item(
            len(items) + 1, MAV_CMD_NAV_LAND, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None, home[0], home[1], 0], 0.0
        )
    )
    if len(items) > limit:
        raise InvalidParameter(
            f"UAV {agent}'s sortie {sortie.index} needs {len(items)} mission items, more than export.max_items = "
            f"{limit}: raise it if the autopilot stores more, or split the area"
        )
    return _plan_file(firmware, cruise, [float(home[0]), float(home[1]), float(home[2])], items, [])


def leader_csv(plan: MissionPlan, origin: GeoOrigin, path: Path, sample_dt: float) -> None:
    traj = plan.trajectory
    t = np.append(np.arange(0.0, traj.duration, sample_dt), traj.duration)
    s = traj.sample(t)
    lla = origin.to_geodetic(s["position"])
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "t_s",
                "x_east_m",
                "y_north_m",
                "z_up_m",
                "yaw_enu_rad",
                "lat_deg",
                "lon_deg",
                "alt_m",
                "vx_mps",
                "vy_mps",
                "vz_mps",
            ]
        )
        for k in range(len(t)):
            p, v, yaw = s["position"][k], s["velocity"][k], s["yaw"][k]
            geo = (f"{lla[k, 0]:.9f}", f"{lla[k, 1]:.9f}", f"{lla[k, 2]:.3f}")
            w.writerow([f"{t[k]:.3f}", *(f"{c:.3f}" for c in p), f"{yaw:.6f}", *geo, *(f"{c:.4f}" for c in v)])


def configured_inspection(plan: MissionPlan, values: dict) -> dict | None:
    """The square of the scenario's inspection (demo.inspection.*), placed as the demo places it:
    ``ahead`` of the leader on its lane at mission time ``time``, ``offset`` right of the lane axis."""
    v = with_defaults(values, node_parameter_names(DEMO))
    at = float(v["demo.inspection.time"])
    if at <= 0.0:
        return None
    ref = plan.flight.reference
    prog = leader_progress(ref, at, plan.flight.formation_frame)
    leader = ref.polynomial.evaluate(at)
    length = float(v["demo.inspection.length"])
    ahead, offset = float(v["demo.inspection.ahead"]), float(v["demo.inspection.offset"])
    cx, cy = ahead_of(leader[0], leader[1], prog.formation_yaw, prog.lane, ahead, offset)
    square = footprint_corners(np.array([cx, cy]), lane_axis(ref, prog.lane), length, length)
    props = {"length_m": length, "count": int(v["demo.inspection.count"]), "mission_time_s": at, "center_map": [cx, cy]}
    return {"square": square, "props": props}


def export(
    plan: MissionPlan,
    values: dict,
    out: Path,
    sample_dt: float = 1.0,
    firmware: str = "px4",
    sorties: SortiePlan | None = None,
) -> list[Path]:
    """Write plan.geojson, uav_<i>.plan, leader.csv and, with a battery (``sorties`` of a
    limited one), uav_<i>_sortie_<k>.plan into ``out``; the written paths. Every file is
    checked before any is written."""
    origin = plan.config.geometry.origin
    if origin is None:
        raise InvalidParameter(
            "--export needs the map frame's WGS84 origin: give area.origin [lat, lon, alt], or the area as area.file"
        )
    if firmware not in FIRMWARE:
        raise InvalidParameter(f"--firmware {firmware!r}: one of {', '.join(FIRMWARE)}")
    limit = int(with_defaults(values, (MAX_ITEMS,))[MAX_ITEMS])
    per_sortie = {}
    if sorties is not None and math.isfinite(sorties.usable):
        for s in sorties.sorties:
            for a in plan.agents:
                per_sortie[f"uav_{a.id}_sortie_{s.index}.plan"] = sortie_plan(
                    plan, sorties, s, a.id, origin, firmware, limit
                )
    out.mkdir(parents=True, exist_ok=True)
    written = []
    doc = geojson(plan, origin, configured_inspection(plan, values), sample_dt)
    (out / "plan.geojson").write_text(json.dumps(doc))
    written.append(out / "plan.geojson")
    fence = flight_envelope(plan)
    for a in plan.agents:
        path = out / f"uav_{a.id}.plan"
        path.write_text(json.dumps(qgc_plan(plan, origin, a.id, firmware, fence), indent=1))
        written.append(path)
    leader_csv(plan, origin, out / "leader.csv", sample_dt)
    written.append(out / "leader.csv")
    for name, doc in per_sortie.items():
        (out / name).write_text(json.dumps(doc, indent=1))
        written.append(out / name)
    return written
