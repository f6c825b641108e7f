"""Mission parameters: one schema for the YAML files, the nodes' declarations and the CLI.

Every parameter is described once here (name, default, unit, range, meaning); the nodes
declare theirs from this table, so ``ros2 param describe`` is the manual, and the offline
planner reads the same YAML (``/**: ros__parameters:`` or per-node sections).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .camera import Camera, formation_coverage_length
from .errors import InvalidLimits, MissionError
from .formation import FORMATION_FRAMES, Gains
from .polygon import polygon_from_flat
from .trajectory import TrajectorySettings

COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR = (
    "coverage_planner",
    "trajectory_optimiser",
    "distance_computer",
    "mode_supervisor",
)
ALL = (COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR)
MISSION = (COVERAGE, DISTANCE, SUPERVISOR)  # nodes that need the mission geometry


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: its default, unit, admissible range and the nodes that declare it."""

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    nodes: tuple[str, ...] = ALL


DEFAULT_POLYGON = [0.0, 0.0, 2000.0, 0.0, 2200.0, 1500.0, 300.0, 1800.0]

PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "area.polygon",
        DEFAULT_POLYGON,
        "surveillance polygon, flat [x1, y1, x2, y2, ...], map frame, any winding, simple",
        "m",
        nodes=MISSION,
    ),
    ParamSpec(
        "camera.horizontal_fov",
        math.radians(42.0),
        "camera angle alpha across the long image side (laid across the direction of travel)",
        "rad",
        0.01,
        3.1,
        nodes=ALL,
    ),
    ParamSpec(
        "camera.vertical_fov", 0.42, "camera angle beta across the short image side", "rad", 0.01, 3.1, nodes=ALL
    ),
    ParamSpec("camera.image_width_px", 1920, "image width W_px (long side)", "px", 1, 100000),
    ParamSpec("camera.image_height_px", 1080, "image height H_px (short side)", "px", 1, 100000),
    ParamSpec("fleet.size", 7, "number of UAVs N in the line formation", "", 1, 1000),
    ParamSpec(
        "quality.coverage_length",
        500.0,
        "formation coverage length L = sum of l_i; 0 to use quality.gsd instead",
        "m",
        0.0,
        1.0e6,
    ),
    ParamSpec(
        "quality.gsd",
        0.0,
        "surveillance ground sample distance; 0 to use quality.coverage_length instead",
        "m/px",
        0.0,
        100.0,
    ),
    ParamSpec(
        "grid.waypoint_spacing",
        0.0,
        "waypoint spacing Delta along lanes; 0 = the formation's along-track footprint w",
        "m",
        0.0,
        1.0e5,
        nodes=(COVERAGE,),
    ),
    ParamSpec("limits.cruise_speed", 10.0, "leader cruise speed on the lanes", "m/s", 0.1, 100.0),
    ParamSpec("limits.max_speed", 12.0, "bound on the leader's speed norm", "m/s", 0.1, 100.0),
    ParamSpec("limits.max_acceleration", 2.5, "bound on the leader's acceleration norm", "m/s^2", 0.01, 50.0),
    ParamSpec("limits.min_altitude", 0.0, "lowest altitude any UAV may be sent to; 0 = no bound", "m", 0.0, 10000.0),
    ParamSpec(
        "limits.max_altitude",
        0.0,
        "highest altitude any UAV may be sent to; 0 = no bound (many airspaces cap it at 120 m)",
        "m",
        0.0,
        10000.0,
    ),
    ParamSpec(
        "trajectory.degree",
        7,
        "polynomial degree k_n, odd >= 5; continuity C^((k-1)/2) is imposed at every waypoint",
        "",
        5,
        15,
        nodes=(TRAJECTORY,),
    ),
    ParamSpec(
        "trajectory.samples_per_segment",
        50,
        "dense check: at least this many samples per segment (and at most 1 s apart)",
        "",
        2,
        10000,
        nodes=(TRAJECTORY,),
    ),
    ParamSpec(
        "trajectory.merge_collinear",
        True,
        "one segment for the straight middle of each "
        "lane (still through every waypoint); false = a segment per waypoint as in the paper",
        nodes=(TRAJECTORY,),
    ),
    ParamSpec(
        "trajectory.keep_segments",
        2,
        "waypoint segments kept at each lane end when merging, where the turns are shaped",
        "",
        1,
        1000,
        nodes=(TRAJECTORY,),
    ),
    ParamSpec(
        "trajectory.max_stretch_rounds",
        8,
        "time-stretching rounds allowed when the limits cannot be met",
        "",
        0,
        100,
        nodes=(TRAJECTORY,),
    ),
    ParamSpec(
        "trajectory.start_delay",
        0.0,
        "mission start = reception of the waypoints plus this delay (the trajectory's start stamp)",
        "s",
        0.0,
        3600.0,
        nodes=(TRAJECTORY,),
    ),
    ParamSpec("trajectory.path_dt", 1.0, "sample period of mission/leader_path", "s", 0.01, 600.0, nodes=(TRAJECTORY,)),
    ParamSpec(
        "formation.frame",
        "lane_axis",
        "frame the offsets rotate with: lane_axis (fixed "
        "across lane changes) or heading (the paper: the leader heading)",
        choices=FORMATION_FRAMES,
        nodes=(DISTANCE, SUPERVISOR),
    ),
    ParamSpec(
        "formation.gap_rule",
        True,
        "keep unassigned UAVs on both sides of an inspection "
        "area inside the swath so no gap opens; false = the paper's eq. (9)",
        nodes=(SUPERVISOR,),
    ),
    ParamSpec(
        "formation.k_p", 2.0, "gain k_p of the leader position dynamics", "1/s", 0.001, 1000.0, nodes=(DISTANCE,)
    ),
    ParamSpec(
        "formation.k_alpha",
        0.5,
        "gain k_alpha of the unassigned coverage lengths",
        "1/s",
        0.001,
        1000.0,
        nodes=(DISTANCE,),
    ),
    ParamSpec(
        "formation.k_beta", 0.5, "gain k_beta of the assigned coverage lengths", "1/s", 0.001, 1000.0, nodes=(DISTANCE,)
    ),
    ParamSpec(
        "formation.leader_feedforward",
        True,
        "feed d sigma/dt forward so the leader tracks without lag; false = the paper's pure feedback",
        nodes=(DISTANCE,),
    ),
    ParamSpec(
        "formation.rate",
        20.0,
        "offsets and setpoints publish rate, on the node's clock",
        "Hz",
        0.1,
        1000.0,
        nodes=(DISTANCE,),
    ),
    ParamSpec(
        "inspection.lead_distance",
        0.0,
        "start the transition when the leader is this far "
        "from the area's near edge; 0 = as soon as the request is accepted",
        "m",
        0.0,
        1.0e5,
        nodes=(SUPERVISOR,),
    ),
    ParamSpec(
        "supervisor.rate",
        10.0,
        "rate of the progress check and mission/state updates",
        "Hz",
        0.1,
        1000.0,
        nodes=(SUPERVISOR,),
    ),
)

SPECS: dict[str, ParamSpec] = {p.name: p for p in PARAMETERS}


def specs_for(node: str) -> tuple[ParamSpec, ...]:
    """The parameters node ``node`` declares."""
    return tuple(p for p in PARAMETERS if node in p.nodes)


def check_value(spec: ParamSpec, value: Any) -> str | None:
    """Why ``value`` is not admissible for ``spec`` (None if it is)."""
    default = spec.default
    if isinstance(default, bool):
        return None if isinstance(value, bool) else f"{spec.name} must be true or false"
    if isinstance(default, str):
        if not isinstance(value, str):
            return f"{spec.name} must be a string"
        if spec.choices and value not in spec.choices:
            return f"{spec.name} = {value!r}: must be one of {', '.join(spec.choices)}"
        return None
    if isinstance(default, list):
        try:
            polygon_from_flat(value)
        except MissionError as exc:
            return str(exc)
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{spec.name} must be a number"
    if isinstance(default, int) and int(value) != value:
        return f"{spec.name} = {value!r}: must be a whole number"
    if not math.isfinite(float(value)):
        return f"{spec.name} = {value!r}: must be finite"
    if (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high):
        return f"{spec.name} = {value!r}: must be in [{spec.low}, {spec.high}] {spec.unit}".rstrip()
    return None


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
    section of ``node`` (if given) on top. Unknown keys are kept for the caller to ignore."""
    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh) or {}
    values: dict[str, Any] = {}
    for key in ("/**", node, f"/{node}" if node else None):
        if key and isinstance(doc.get(key), Mapping):
            values.update(_flatten(doc[key].get("ros__parameters", {})))
    return values


def with_defaults(values: Mapping[str, Any]) -> dict[str, Any]:
    """Every known parameter, from ``values`` or its default; unknown names are dropped."""
    return {name: values.get(name, spec.default) for name, spec in SPECS.items()}


@dataclass(frozen=True)
class MissionConfig:
    """Validated mission inputs in core types."""

    polygon: np.ndarray
    camera: Camera
    fleet_size: int
    swath: float  # L
    spacing: float  # Delta (resolved)
    trajectory: TrajectorySettings
    gains: Gains
    formation_frame: str
    gap_rule: bool
    min_altitude: float
    max_altitude: float
    lead_distance: float
    rate: float

    @property
    def surveillance_length(self) -> float:
        """l_i = L / N in surveillance."""
        return self.swath / self.fleet_size

    @property
    def surveillance_altitude(self) -> float:
        return float(self.camera.altitude(self.surveillance_length))


def mission_config(values: Mapping[str, Any]) -> MissionConfig:
    """Build and validate a MissionConfig from flattened parameter values (defaults filled)."""
    v = with_defaults(values)
    for name, spec in SPECS.items():
        problem = check_value(spec, v[name])
        if problem:
            raise MissionError(problem)
    polygon = polygon_from_flat(v["area.polygon"])
    camera = Camera(
        float(v["camera.horizontal_fov"]),
        float(v["camera.vertical_fov"]),
        int(v["camera.image_width_px"]),
        int(v["camera.image_height_px"]),
    )
    n = int(v["fleet.size"])
    swath = formation_coverage_length(camera, n, float(v["quality.coverage_length"]), float(v["quality.gsd"]))
    altitude = float(camera.altitude(swath / n))
    lo, hi = float(v["limits.min_altitude"]), float(v["limits.max_altitude"])
    if hi > 0.0 and altitude > hi:
        raise InvalidLimits(
            f"surveillance altitude {altitude:.2f} m (L = {swath:.1f} m over {n} UAVs) is above "
            f"limits.max_altitude = {hi} m: lower L or the GSD, or add UAVs"
        )
    if lo > 0.0 and altitude < lo:
        raise InvalidLimits(f"surveillance altitude {altitude:.2f} m is below limits.min_altitude = {lo} m")
    if hi > 0.0 and lo > hi:
        raise InvalidLimits(f"limits.min_altitude = {lo} m is above limits.max_altitude = {hi} m")
    spacing = float(v["grid.waypoint_spacing"]) or float(camera.footprint_width(swath / n))
    trajectory = TrajectorySettings(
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
    gains = Gains(
        float(v["formation.k_p"]),
        float(v["formation.k_alpha"]),
        float(v["formation.k_beta"]),
        bool(v["formation.leader_feedforward"]),
    )
    return MissionConfig(
        polygon,
        camera,
        n,
        swath,
        spacing,
        trajectory,
        gains,
        str(v["formation.frame"]),
        bool(v["formation.gap_rule"]),
        lo,
        hi,
        float(v["inspection.lead_distance"]),
        float(v["formation.rate"]),
    )
