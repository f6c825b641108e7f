"""Mission parameters: one schema for the YAML files, the nodes' declarations and the CLI.

Every parameter is described once here (name, default, unit, range, meaning, and the nodes
that read it); each node declares only its own from this table, so ``ros2 param describe`` is
the manual, and the offline planner reads the same YAML (``/**: ros__parameters:`` or per-node
sections). Unknown names are reported with the nearest known one: a typo must not silently fly
a default.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ...dem import read_dem, terrain_reach
from ...errors import AreaFileError, AreaProblem, InvalidParameter, InvalidPolygon, TerrainError, TerrainProblem
from ...geo import GeoOrigin, area_in_map, check_lat_lon, read_area
from ...parameters import (  # noqa: F401  (the schema's names, re-exported for the core's users)
    COVERAGE,
    DEMO,
    DISTANCE,
    MONITOR,
    PARAMETERS,
    PRODUCT,
    SIMULATOR,
    SPECS,
    SUPERVISOR,
    TRAJECTORY,
    ParamSpec,
    check_value,
    coerce,
    markdown_table,
    specs_for,
    unknown_names,
)
from ...parameters.holes import file_hole_kinds
from ..execution.health import HealthSettings
from ..execution.state import SupervisorSettings
from ..mission.camera import Camera, formation_coverage_length
from ..mission.energy import EnergyModel
from ..mission.envelope import Envelope
from ..mission.geometry import MissionGeometry
from ..mission.holes import Hole, holes_from_flat, validate_holes
from ..mission.photo import PhotoSettings
from ..mission.polygon import polygon_from_flat, validate_polygon
from ..mission.terrain import FLAT, GridTerrain, Terrain
from ..trajectory.settings import TrajectorySettings


def validate(values: Mapping[str, Any], names: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Coerced copy of ``values``; raises InvalidParameter naming the first bad one (the
    polygon's geometry is checked where it is built, with its own error type)."""
    out = dict(values)
    for name in names if names is not None else tuple(values):
        spec = SPECS.get(name)
        if spec is None or name not in values:
            continue
        problem = check_value(spec, values[name])
        if problem:
            raise InvalidParameter(problem)
        out[name] = coerce(spec, values[name])
    return out


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def load_parameters(path: str | Path, node: str | None = None) -> dict[str, Any]:
    """Flattened ``ros__parameters`` of a ROS 2 parameter YAML: the ``/**`` section, then the
    section of ``node`` (if given) on top. Raises InvalidParameter for a file that holds no
    parameters at all (empty, or sections without ``ros__parameters``) and for unknown names."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except UnicodeDecodeError as exc:
        raise InvalidParameter(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise InvalidParameter(f"{path}: not valid YAML{where}: {exc.problem}") from None
    except yaml.YAMLError as exc:
        raise InvalidParameter(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(doc, Mapping) or not doc:
        raise InvalidParameter(f"{path}: no parameters (an empty file, or not a ROS 2 parameter YAML)")
    values: dict[str, Any] = {}
    found = False
    for key in ("/**", node, f"/{node}" if node else None):
        section = doc.get(key) if key else None
        if isinstance(section, Mapping):
            if "ros__parameters" not in section:
                near = difflib.get_close_matches("ros__parameters", [str(k) for k in section], n=1, cutoff=0.6)
                hint = f" (found '{near[0]}': the key is ros__parameters, two underscores)" if near else ""
                raise InvalidParameter(f"{path}: section '{key}' has no ros__parameters{hint}")
            values.update(_flatten(section["ros__parameters"] or {}))
            found = True
    if not found:
        raise InvalidParameter(f"{path}: no '/**' section" + (f" and no '{node}' section" if node else ""))
    problems = unknown_names(set(values))
    if problems:
        raise InvalidParameter(f"{path}: " + "; ".join(problems))
    return values


def with_defaults(values: Mapping[str, Any], names: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Every parameter of ``names`` (default: all), from ``values`` or its default."""
    names = names if names is not None else tuple(SPECS)
    return {name: values.get(name, SPECS[name].default) for name in names}


def node_parameter_names(node: str) -> tuple[str, ...]:
    """The names of the parameters node ``node`` declares."""
    return tuple(p.name for p in specs_for(node))


def camera_from(v: Mapping[str, Any]) -> Camera:
    return Camera(
        float(v["camera.horizontal_fov"]),
        float(v["camera.vertical_fov"]),
        int(v["camera.image_width_px"]),
        int(v.get("camera.image_height_px", SPECS["camera.image_height_px"].default)),
    )


def photo_from(v: Mapping[str, Any]) -> PhotoSettings | None:
    """The frames' settings in camera.mode photo (None in video: the paper's continuous camera)."""
    if str(v["camera.mode"]) != "photo":
        return None
    return PhotoSettings(
        float(v["camera.trigger_interval"]),
        float(v["camera.exposure_time"]),
        float(v["quality.front_overlap"]),
        float(v["quality.max_blur_px"]),
    )


def area_from(v: Mapping[str, Any]) -> tuple[np.ndarray, GeoOrigin | None, tuple[str, ...], tuple[Hole, ...]]:
    """The surveillance polygon in `map` metres, the frame's WGS84 origin (if known) and notes
    for the log, and its holes: from area.file (WGS84, about area.origin; its interior rings) or
    area.polygon and area.holes (map metres).
    Raises InvalidPolygon when neither is set (there is no default area), AreaFileError for a
    bad file or mixed origins, InvalidPolygon for a polygon that is not simple."""
    flat, path, given = list(v["area.polygon"]), str(v["area.file"]), list(v["area.origin"])
    origin = GeoOrigin(*(float(x) for x in given)) if given else None
    if path and flat:
        raise AreaFileError(
            f"area.file = {path!r} and area.polygon are both set (mixed origins: WGS84 and map metres): keep one",
            AreaProblem.MIXED_ORIGIN,
        )
    if path:
        area = read_area(path)
        ring, origin, rings = area_in_map(area, origin)
        try:
            outer = validate_polygon(ring)
        except InvalidPolygon as exc:
            raise AreaFileError(f"{path}: {exc}", AreaProblem.NOT_SIMPLE) from exc
        if list(v.get("area.holes", [])) or list(v.get("area.hole_vertex_counts", [])):
            raise AreaFileError(
                f"area.file = {path!r} and area.holes are both set: give the holes as the file's interior rings",
                AreaProblem.MIXED_ORIGIN,
            )
        kinds = file_hole_kinds(v.get("area.hole_kinds", []), area.hole_kinds, len(rings), path)
        holes = tuple(Hole(r, k) for r, k in zip(rings, kinds, strict=True))
        return outer, origin, area.notes, validate_holes(outer, holes)
    if not flat:
        raise InvalidPolygon(
            "area.polygon is not set (nor area.file): there is no default surveillance area (no polygon, no plan)"
        )
    outer = polygon_from_flat(flat)
    holes = holes_from_flat(v.get("area.holes", []), v.get("area.hole_vertex_counts", []), v["area.hole_kinds"])
    return outer, origin, (), validate_holes(outer, holes)


def terrain_from(v: Mapping[str, Any], origin: GeoOrigin | None, polygon: np.ndarray, swath: float) -> Terrain:
    """The ground of ``area.terrain_file`` in map over the area and the line's reach (the swath
    L beyond every edge), or FLAT without one (SPEC section 14)."""
    path = str(v.get("area.terrain_file", ""))
    if not path:
        return FLAT
    if str(v.get("camera.mode", "video")) == "photo":
        raise TerrainError(
            f"area.terrain_file = {path!r} with camera.mode photo: over terrain a frame's ground footprint along "
            "track changes with the slope, and the front overlap is not yet guaranteed there; fly video, or flat",
            TerrainProblem.PHOTO,
        )
    return GridTerrain.of(read_dem(path, origin, polygon, terrain_reach(swath)))


def area_notes(values: Mapping[str, Any]) -> tuple[str, ...]:
    """What the log should say about the area as given (holes read and covered, for now)."""
    return area_from(validate(with_defaults(values, node_parameter_names(COVERAGE))))[2]


def mission_geometry(values: Mapping[str, Any]) -> tuple[MissionGeometry, float]:
    """The coverage planner's inputs: the validated geometry and the waypoint spacing Delta.

    Raises InvalidPolygon when no polygon is set (there is no default area), AreaFileError for a
    geographic area that cannot be used, InvalidParameter for a value outside its rule, and the
    envelope's error types when the surveillance layout breaks a bound (with the numbers)."""
    v = validate(with_defaults(values, node_parameter_names(COVERAGE)))
    polygon, origin, _notes, holes = area_from(v)
    camera = camera_from(v)
    n = int(v["fleet.size"])
    overlap = float(v["quality.side_overlap"])
    swath = formation_coverage_length(camera, n, float(v["quality.coverage_length"]), float(v["quality.gsd"]), overlap)
    envelope = Envelope(
        float(v["limits.min_altitude"]),
        float(v["limits.max_altitude"]),
        float(v["limits.max_climb_rate"]),
        float(v["limits.max_descent_rate"]),
        float(v["limits.max_agent_speed"]),
        float(v["limits.max_agent_acceleration"]),
        float(v["quality.max_gsd"]),
    )
    geometry = MissionGeometry(
        polygon,
        camera,
        n,
        swath,
        envelope,
        origin,
        holes,
        float(v["area.hole_margin"]),
        side_overlap=overlap,
        photo=photo_from(v),
        terrain=terrain_from(v, origin, polygon, swath),
    )
    envelope.check_layout(
        np.array([geometry.surveillance_length]),
        geometry.line,
        f"the surveillance plan (L = {swath:.1f} m over {n} UAVs)",
    )
    spacing = float(v["grid.waypoint_spacing"]) or float(geometry.line.footprint_width(geometry.surveillance_length))
    return geometry, spacing


def trajectory_settings(values: Mapping[str, Any], altitude: float = 0.0) -> tuple[TrajectorySettings, str]:
    """The optimiser's settings and the formation frame."""
    v = validate(with_defaults(values, node_parameter_names(TRAJECTORY)))
    settings = TrajectorySettings(
        degree=int(v["trajectory.degree"]),
        cruise_speed=float(v["limits.cruise_speed"]),
        max_speed=float(v["limits.max_speed"]),
        max_acceleration=float(v["limits.max_acceleration"]),
        altitude=altitude,
        samples_per_segment=int(v["trajectory.samples_per_segment"]),
        merge_collinear=bool(v["trajectory.merge_collinear"]),
        keep_segments=int(v["trajectory.keep_segments"]),
        max_stretch_rounds=int(v["trajectory.max_stretch_rounds"]),
    )
    return settings, str(v["formation.frame"])


def supervisor_settings(values: Mapping[str, Any]) -> tuple[SupervisorSettings, HealthSettings]:
    """The supervisor's decision settings and the fleet health thresholds (defaults filled)."""
    v = with_defaults(values, node_parameter_names(SUPERVISOR))
    settings = SupervisorSettings(
        gap_rule=bool(v["formation.gap_rule"]),
        transition=str(v["formation.transition"]),
        lead_distance=float(v["inspection.lead_distance"]),
        join_layer_spacing=float(v["mission.join_layer_spacing"]),
        slot_tolerance=float(v["fleet.slot_tolerance"]),
        join_timeout=float(v["fleet.join_timeout"]),
        clock_lead=float(v["supervisor.clock_lead"]),
        auto_swap=bool(v["mission.auto_swap"]),
    )
    health = HealthSettings(
        float(v["fleet.pose_timeout"]), float(v["fleet.max_tracking_error"]), float(v["fleet.error_timeout"])
    )
    return settings, health


@dataclass(frozen=True)
class MissionConfig:
    """Validated inputs of the whole offline pipeline (mission-plan, the demo)."""

    geometry: MissionGeometry
    spacing: float  # Delta (resolved)
    trajectory: TrajectorySettings
    formation_frame: str
    sweep: str = "longest_edge"  # coverage.sweep
    start: np.ndarray | None = None  # coverage.start [x, y], or None

    @property
    def polygon(self) -> np.ndarray:
        return self.geometry.polygon

    @property
    def camera(self) -> Camera:
        return self.geometry.camera

    @property
    def fleet_size(self) -> int:
        return self.geometry.fleet_size

    @property
    def swath(self) -> float:
        return self.geometry.swath

    @property
    def surveillance_length(self) -> float:
        return self.geometry.surveillance_length

    @property
    def surveillance_altitude(self) -> float:
        return self.geometry.surveillance_altitude


def mission_config(values: Mapping[str, Any]) -> MissionConfig:
    """Geometry and trajectory settings from flattened parameter values (defaults filled)."""
    geometry, spacing = mission_geometry(values)
    settings, frame = trajectory_settings(values, geometry.surveillance_altitude)
    sweep, start = sweep_choice(values)
    return MissionConfig(geometry, spacing, settings, frame, sweep, start)


def sweep_choice(values: Mapping[str, Any]) -> tuple[str, np.ndarray | None]:
    """coverage.sweep and coverage.start (None when empty)."""
    v = validate(with_defaults(values, node_parameter_names(COVERAGE)))
    start = list(v["coverage.start"])
    return str(v["coverage.sweep"]), (np.array(start, dtype=float) if start else None)


@dataclass(frozen=True)
class SortieSettings:
    """What the split into sorties needs besides the plan (SPEC section 12)."""

    model: EnergyModel
    home: np.ndarray | None  # [x, y] in map; None: home_lla, else the plan's first waypoint
    home_spacing: float  # [m] between landing spots
    layer_spacing: float  # [m] of the joins' altitude layers (the supervisor's mission.join_layer_spacing)
    home_lla: np.ndarray | None = None  # [lat, lon] [deg], placed by the plan's map origin

    def home_for(self, first_waypoint: np.ndarray, origin: GeoOrigin | None) -> np.ndarray:
        """[x, y] in map of home: fleet.home, fleet.home_lla about the map frame's WGS84
        ``origin`` (the plan's; InvalidParameter without one), or the plan's first waypoint."""
        if self.home is not None:
            return self.home
        if self.home_lla is not None:
            if origin is None:
                raise InvalidParameter(
                    "fleet.home_lla needs the map frame's WGS84 origin: give area.origin [lat, lon, alt], or the "
                    "area as area.file (or give fleet.home in map metres)"
                )
            return origin.to_enu(self.home_lla[0], self.home_lla[1], origin.altitude)[0, :2]
        return np.asarray(first_waypoint, dtype=float)[:2]


def energy_model(values: Mapping[str, Any]) -> EnergyModel:
    """The energy model of energy.* (defaults filled): the optimiser's and the simulator's."""
    names = tuple(f.name for f in dataclasses.fields(EnergyModel))
    v = validate(with_defaults(values, tuple(f"energy.{n}" for n in names)))
    return EnergyModel(**{n: float(v[f"energy.{n}"]) for n in names})


def sortie_settings(values: Mapping[str, Any]) -> SortieSettings:
    """energy.*, fleet.home, fleet.home_spacing and mission.join_layer_spacing (defaults filled)."""
    v = validate(with_defaults(values, node_parameter_names(TRAJECTORY)))
    model = energy_model(v)
    home, lla = list(v["fleet.home"]), list(v["fleet.home_lla"])
    if home and lla:
        raise InvalidParameter(f"fleet.home = {home} and fleet.home_lla = {lla}: give home one way, not both")
    if lla:
        try:
            check_lat_lon(float(lla[0]), float(lla[1]), "fleet.home_lla")
        except AreaFileError as exc:
            raise InvalidParameter(str(exc)) from None
    return SortieSettings(
        model,
        np.array(home, dtype=float) if home else None,
        float(v["fleet.home_spacing"]),
        float(v["mission.join_layer_spacing"]),
        np.array(lla, dtype=float) if lla else None,
    )
