"""The one parameter schema of mission_manager: every parameter of every node (and of the
demo's own nodes) once, with its default, unit, range, meaning and the nodes that read it.

Pure data and generic checks (type, range, choices, unknown names): nothing here imports the
planning core or rclpy, so the independent coverage monitor can declare its parameters from the
same table. ``core.config`` adds the rules that need the core (a polygon's geometry, L from the
GSD, the envelope) and builds core types; ``ros.params`` declares them on the nodes.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any

FORMATION_FRAMES = ("lane_axis", "heading")
SWEEPS = ("longest_edge", "best")
COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR = (
    "coverage_planner",
    "trajectory_optimiser",
    "distance_computer",
    "mode_supervisor",
)
PRODUCT = (COVERAGE, TRAJECTORY, DISTANCE, SUPERVISOR)
SIMULATOR, MONITOR, DEMO = "fleet_simulator", "coverage_monitor", "mission_demo"
BRIDGE = "mavlink_bridge"
TRANSITIONS = ("smooth", "paper")


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter: its default, unit, admissible range and the nodes that read it."""

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    nodes: tuple[str, ...] = (COVERAGE,)
    item: str = "float"  # lists: the element type, "float", "int" or "str"
    group: tuple[int, ...] = ()  # lists of numbers: admissible lengths modulo / exactly (see check_value)


def _p(
    name, default, description, unit="", low=None, high=None, choices=(), nodes=(COVERAGE,), item="float", group=()
) -> ParamSpec:
    return ParamSpec(name, default, description, unit, low, high, tuple(choices), tuple(nodes), item, tuple(group))


_CAMERA_READERS = (COVERAGE, MONITOR)
# The optimiser's settings; coverage_planner reads them too, to time candidate sweeps (coverage.sweep: best).
_SWEEP_READERS = (TRAJECTORY, COVERAGE)
PARAMETERS: tuple[ParamSpec, ...] = (
    # --- the mission geometry: coverage_planner (the monitor reads its own copy, independently)
    _p(
        "area.polygon",
        [],
        "surveillance polygon, flat [x1, y1, x2, y2, ...], map frame, any winding, simple; no default: no polygon, no plan",
        "m",
        nodes=_CAMERA_READERS,
        group=(2,),
    ),
    _p(
        "area.file",
        "",
        "surveillance area as a WGS84 file: GeoJSON Polygon (or a FeatureCollection's first), KML Polygon, or "
        "QGroundControl .plan (its first survey polygon); converted to map about area.origin; instead of area.polygon",
        nodes=_CAMERA_READERS,
    ),
    _p(
        "area.origin",
        [],
        "WGS84 origin of the map frame [lat, lon, alt] (deg, deg, m); empty = the area file's first vertex. "
        "Needed to export a plan drawn as area.polygon",
        nodes=_CAMERA_READERS,
        group=(0, 2, 3),
    ),
    _p(
        "area.holes",
        [],
        "vertices of every hole in the area, flat [x1, y1, ...] in map metres, the holes one after another "
        "(area.hole_vertex_counts splits them)",
        "m",
        nodes=_CAMERA_READERS,
        group=(2,),
    ),
    _p(
        "area.hole_vertex_counts",
        [],
        "number of vertices of each hole of area.holes, in order (at least 3 each)",
        nodes=_CAMERA_READERS,
        item="int",
    ),
    _p(
        "area.hole_kinds",
        [],
        "kind of each hole: no_fly (no camera centre within area.hole_margin) or no_care (need not be imaged, "
        "may be overflown); empty = every hole no_fly",
        nodes=_CAMERA_READERS,
        item="str",
    ),
    _p(
        "area.hole_margin",
        10.0,
        "no camera centre comes closer than this to a no-fly hole, in lanes, turns, transits and inspections",
        "m",
        0.0,
        10000.0,
        nodes=_CAMERA_READERS,
    ),
    _p(
        "coverage.sweep",
        "longest_edge",
        "lane direction: longest_edge (the paper) or best (the direction of least flight time, lane changes and "
        "turns included, among the area's and the holes' edge directions and every 10 deg)",
        choices=SWEEPS,
    ),
    _p(
        "coverage.start",
        [],
        "[x, y] map metres: start the plan at the corner nearest this point (e.g. the launch site); empty = the "
        "paper's start",
        "m",
        group=(0, 2),
    ),
    _p(
        "camera.horizontal_fov",
        math.radians(42.0),
        "camera angle alpha across the long image side (laid across the direction of travel)",
        "rad",
        0.01,
        3.1,
        nodes=_CAMERA_READERS,
    ),
    _p(
        "camera.vertical_fov",
        0.42,
        "camera angle beta across the short image side",
        "rad",
        0.01,
        3.1,
        nodes=_CAMERA_READERS,
    ),
    _p("camera.image_width_px", 1920, "image width W_px (long side)", "px", 1, 100000, nodes=_CAMERA_READERS),
    _p("camera.image_height_px", 1080, "image height H_px (short side)", "px", 1, 100000),
    _p("fleet.size", 7, "number of UAVs N in the line formation", "", 1, 1000, nodes=(COVERAGE, SIMULATOR, MONITOR)),
    _p(
        "quality.coverage_length",
        500.0,
        "formation coverage length L = sum of l_i; 0 to use quality.gsd instead",
        "m",
        0.0,
        1.0e6,
        nodes=_CAMERA_READERS,
    ),
    _p(
        "quality.gsd",
        0.0,
        "surveillance ground sample distance; 0 to use quality.coverage_length instead",
        "m/px",
        0.0,
        100.0,
        nodes=_CAMERA_READERS,
    ),
    _p(
        "quality.max_gsd",
        0.0,
        "coarsest GSD any layout may give (re-forming, inspections); 0 = no bound",
        "m/px",
        0.0,
        100.0,
    ),
    _p(
        "grid.waypoint_spacing",
        0.0,
        "waypoint spacing Delta along lanes; 0 = the formation's along-track footprint w",
        "m",
        0.0,
        1.0e5,
    ),
    _p("limits.min_altitude", 10.0, "lowest altitude any UAV may be sent to; 0 = no bound", "m", 0.0, 10000.0),
    _p(
        "limits.max_altitude",
        120.0,
        "highest altitude any UAV may be sent to (many airspaces cap it at 120 m); 0 = no bound",
        "m",
        0.0,
        10000.0,
    ),
    _p("limits.max_climb_rate", 3.0, "fastest climb of any UAV in a transition", "m/s", 0.01, 100.0),
    _p("limits.max_descent_rate", 2.0, "fastest descent of any UAV in a transition", "m/s", 0.01, 100.0),
    _p(
        "limits.max_agent_speed",
        15.0,
        "horizontal speed bound of every UAV (leader motion plus formation changes)",
        "m/s",
        0.1,
        100.0,
    ),
    _p("limits.max_agent_acceleration", 4.0, "horizontal acceleration bound of every UAV", "m/s^2", 0.01, 50.0),
    # --- the leader trajectory: trajectory_optimiser
    _p("limits.cruise_speed", 10.0, "leader cruise speed on the lanes", "m/s", 0.1, 100.0, nodes=_SWEEP_READERS),
    _p("limits.max_speed", 12.0, "bound on the leader's speed norm", "m/s", 0.1, 100.0, nodes=_SWEEP_READERS),
    _p(
        "limits.max_acceleration",
        2.5,
        "bound on the leader's acceleration norm",
        "m/s^2",
        0.01,
        50.0,
        nodes=_SWEEP_READERS,
    ),
    _p(
        "trajectory.degree",
        7,
        "polynomial degree k_n, odd >= 5; continuity C^((k-1)/2) is imposed at every waypoint",
        "",
        5,
        15,
        nodes=_SWEEP_READERS,
    ),
    _p(
        "trajectory.samples_per_segment",
        50,
        "dense check: at least this many samples per segment (and at most 1 s apart)",
        "",
        2,
        10000,
        nodes=_SWEEP_READERS,
    ),
    _p(
        "trajectory.merge_collinear",
        True,
        "one segment for the straight middle of each lane (still through every waypoint); false = a segment per waypoint as in the paper",
        nodes=_SWEEP_READERS,
    ),
    _p(
        "trajectory.keep_segments",
        2,
        "waypoint segments kept at each lane end when merging, where the turns are shaped",
        "",
        1,
        1000,
        nodes=_SWEEP_READERS,
    ),
    _p(
        "trajectory.max_stretch_rounds",
        8,
        "time-stretching rounds allowed when the limits cannot be met",
        "",
        0,
        100,
        nodes=_SWEEP_READERS,
    ),
    _p("trajectory.path_dt", 1.0, "sample period of mission/leader_path", "s", 0.01, 600.0, nodes=(TRAJECTORY,)),
    _p(
        "formation.frame",
        "lane_axis",
        "frame the offsets rotate with: lane_axis (fixed across lane changes) or heading (the paper: the leader heading)",
        choices=FORMATION_FRAMES,
        nodes=_SWEEP_READERS,
    ),
    # --- the setpoint stream: distance_computer
    _p(
        "formation.rate",
        20.0,
        "offsets and setpoints publish rate, on the node's clock",
        "Hz",
        0.1,
        1000.0,
        nodes=(DISTANCE,),
    ),
    _p("formation.footprints", True, "publish formation/footprints (RViz markers) every tick", nodes=(DISTANCE,)),
    _p(
        "formation.k_p",
        2.0,
        "paper transition: gain k_p of the leader position dynamics",
        "1/s",
        0.001,
        1000.0,
        nodes=(DISTANCE,),
    ),
    _p(
        "formation.k_alpha",
        0.5,
        "paper transition: gain k_alpha of the unassigned coverage lengths",
        "1/s",
        0.001,
        1000.0,
        nodes=(DISTANCE,),
    ),
    _p(
        "formation.k_beta",
        0.5,
        "paper transition: gain k_beta of the assigned coverage lengths",
        "1/s",
        0.001,
        1000.0,
        nodes=(DISTANCE,),
    ),
    _p(
        "formation.leader_feedforward",
        True,
        "paper transition: feed d sigma/dt forward so the leader tracks without lag; false = the paper's pure feedback",
        nodes=(DISTANCE,),
    ),
    # --- execution, modes and the mission clock: mode_supervisor
    _p(
        "mission.autostart",
        False,
        "start executing as soon as a plan arrives (the paper); false = wait for an ExecuteMission goal",
        nodes=(SUPERVISOR,),
    ),
    _p(
        "mission.state_file",
        "",
        "execution state written atomically on every transition and at 1 Hz, read back at start-up; "
        "empty = $ROS_HOME/mission_manager/mission_state.json, 'none' = no persistence",
        nodes=(SUPERVISOR,),
    ),
    _p(
        "mission.join_layer_spacing",
        5.0,
        "vertical spacing of the altitude layers the UAVs transit on when they join their start slots",
        "m",
        1.0,
        100.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "mission.restore_wait",
        3.0,
        "after a restart with a recorded executing mission: how long to wait for the live setpoint stream before coming back paused",
        "s",
        0.0,
        60.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "formation.gap_rule",
        True,
        "keep unassigned UAVs on both sides of an inspection area inside the swath so no gap opens; false = the paper's eq. (9)",
        nodes=(SUPERVISOR,),
    ),
    _p(
        "formation.transition",
        "smooth",
        "smooth: transitions that tile at every instant, paced by the envelope and timed to reach the area; "
        "paper: the first-order dynamics",
        choices=TRANSITIONS,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "inspection.lead_distance",
        50.0,
        "smooth: reach the inspection layout this far before the area's near edge (the vehicles' settling margin); "
        "paper: start the transition this far before it (0 = on acceptance)",
        "m",
        0.0,
        1.0e5,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "supervisor.rate",
        10.0,
        "rate of the supervisor's checks (phase ends, inspection schedule, stream); mission/state goes out on every "
        "change and at least every 0.5 s",
        "Hz",
        0.1,
        1000.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "supervisor.stream_timeout",
        0.5,
        "pause the mission when the setpoint stream (formation/offsets) has been silent this long (steady clock)",
        "s",
        0.05,
        60.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "supervisor.clock_lead",
        0.3,
        "a change of the mission clock or of the layout (start, pause, resume, abort, join, inspection, "
        "re-spread) takes effect this long after it is decided, so the setpoint stream has it before "
        "(node clock: more than the worst delivery of mission/state to distance_computer)",
        "s",
        0.0,
        10.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "supervisor.resume_after_fault",
        True,
        "resume by itself once the setpoint stream is back after a pause it made for a silent stream",
        nodes=(SUPERVISOR,),
    ),
    # --- the fleet's health and the closed loop (SPEC section 9)
    _p(
        "coverage.refly_file",
        "",
        "where coverage_planner keeps the gaps of a mission/plan_refly, so a restart republishes that re-fly; "
        "empty = $ROS_HOME/mission_manager/refly.json, 'none' = not kept",
        nodes=(COVERAGE,),
    ),
    _p(
        "fleet.pose_timeout",
        2.0,
        "a UAV whose uav_<i>/pose is older than this is LOST (its share of the swath goes to the others)",
        "s",
        0.1,
        600.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "fleet.max_tracking_error",
        25.0,
        "a UAV farther than this from its setpoint is LAGGING, and LOST after fleet.error_timeout",
        "m",
        0.1,
        1.0e5,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "fleet.error_timeout",
        3.0,
        "how long a UAV may stay beyond fleet.max_tracking_error before it is LOST",
        "s",
        0.0,
        600.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "fleet.slot_tolerance",
        5.0,
        "closed loop: the mission clock starts after a join when every active UAV reports within this of its slot",
        "m",
        0.1,
        1000.0,
        nodes=(SUPERVISOR,),
    ),
    _p(
        "fleet.join_timeout",
        30.0,
        "closed loop: how long to wait after a join for the UAVs to reach their slots; the late ones are then lost",
        "s",
        0.0,
        3600.0,
        nodes=(SUPERVISOR,),
    ),
    # --- the demo's own nodes (simulation and the independent coverage monitor)
    _p("sim.speed_up", 100.0, "simulated seconds per wall second (at most)", "", 0.1, 10000.0, nodes=(SIMULATOR,)),
    _p("sim.period", 1.0, "simulated seconds per /clock tick", "s", 0.001, 10.0, nodes=(SIMULATOR,)),
    _p("sim.step", 0.05, "physics integration step", "s", 0.0001, 1.0, nodes=(SIMULATOR,)),
    _p("sim.start_time", 1.0, "simulated time of the first tick", "s", 0.0, 1.0e9, nodes=(SIMULATOR,)),
    _p("sim.omega", 1.5, "tracking natural frequency", "rad/s", 0.01, 100.0, nodes=(SIMULATOR,)),
    _p("sim.zeta", 1.0, "tracking damping ratio", "", 0.01, 10.0, nodes=(SIMULATOR,)),
    _p("sim.max_speed", 25.0, "simulated UAV speed bound", "m/s", 0.1, 200.0, nodes=(SIMULATOR,)),
    _p("sim.max_acceleration", 8.0, "simulated UAV acceleration bound", "m/s^2", 0.1, 100.0, nodes=(SIMULATOR,)),
    _p(
        "sim.pose_subscribers",
        0,
        "hold real time until every uav_<i>/pose has this many subscribers",
        "",
        0,
        100,
        nodes=(SIMULATOR,),
    ),
    _p(
        "sim.stall_timeout",
        2.0,
        "wall seconds to wait for setpoints before running on without them (logged)",
        "s",
        0.1,
        600.0,
        nodes=(SIMULATOR,),
    ),
    _p(
        "sim.lockstep",
        [],
        "node names of the pose consumers simulated time waits for (each with sim.ack): a step advances "
        "only once every one has processed every pose of the last (SPEC section 9's timeouts are in simulated time)",
        nodes=(SIMULATOR,),
        item="str",
    ),
    _p(
        "sim.ack_timeout",
        10.0,
        "wall seconds a lock-step consumer may stay silent before simulated time runs on without it (logged; "
        "a killed process), far above any stall of a busy machine",
        "s",
        0.1,
        3600.0,
        nodes=(SIMULATOR,),
    ),
    _p(
        "sim.ack",
        False,
        "in simulation only: acknowledge every processed uav_<i>/pose on sim/ack (formation_msgs/PoseAck), so the "
        "simulator's lock-step (sim.lockstep) never runs ahead of this node",
        nodes=(SUPERVISOR, MONITOR),
    ),
    _p(
        "sim.input",
        "setpoints",
        "what the simulated fleet flies: every uav_<i>/setpoint (as real vehicles), "
        "or formation/offsets (one message a tick: faster)",
        choices=("setpoints", "offsets"),
        nodes=(SIMULATOR,),
    ),
    _p(
        "monitor.output",
        "",
        "path prefix of what is written when the mission completes: summary (.json), tracks and raster (.npz), "
        "gaps (.gaps.json, for mission-plan --refly); empty = $ROS_HOME/mission_manager/monitor",
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.gaps_period",
        5.0,
        "pose-time seconds between coverage/summary and coverage/gaps (and at most one per wall second)",
        "s",
        0.1,
        1.0e5,
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.min_gap_width",
        0.2,
        "gaps narrower than this everywhere are slivers (below the vehicles' positioning accuracy): counted in the "
        "gap area, not listed as gap polygons",
        "m",
        0.0,
        1000.0,
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.min_gap_area",
        1.0,
        "gaps smaller than this are slivers: counted in the gap area, not listed as gap polygons",
        "m^2",
        0.0,
        1.0e9,
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.cell",
        0.0,
        "raster cell size; 0 = about 4 million cells over the area",
        "m",
        0.0,
        1000.0,
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.overlap_every",
        5,
        "measure simultaneous overlap every this many instants",
        "",
        1,
        100000,
        nodes=(MONITOR,),
    ),
    _p(
        "monitor.summary_period",
        30.0,
        "simulated seconds between published summaries",
        "s",
        0.1,
        1.0e5,
        nodes=(MONITOR,),
    ),
    _p("demo.speed_up", 100.0, "simulated seconds per wall second (at most)", "", 0.1, 10000.0, nodes=(DEMO,)),
    _p("demo.timeout", 900.0, "wall-clock limit of the demo run", "s", 1.0, 1.0e5, nodes=(DEMO,)),
    _p(
        "demo.min_imaged",
        0.999,
        "exit non-zero when the monitor's imaged fraction falls below this",
        "",
        0.0,
        1.0,
        nodes=(DEMO,),
    ),
    _p(
        "demo.inspection.time",
        0.0,
        "mission time of the inspection request; 0 = no inspection",
        "s",
        0.0,
        1.0e6,
        nodes=(DEMO,),
    ),
    _p(
        "demo.inspection.ahead",
        400.0,
        "area centre this far ahead of the leader on its lane",
        "m",
        0.0,
        1.0e5,
        nodes=(DEMO,),
    ),
    _p(
        "demo.inspection.offset",
        0.0,
        "area centre this far right of the lane centre line",
        "m",
        -1.0e5,
        1.0e5,
        nodes=(DEMO,),
    ),
    _p("demo.inspection.length", 135.0, "inspection length l_insp", "m", 0.0, 1.0e5, nodes=(DEMO,)),
    _p("demo.inspection.count", 5, "agents to assign", "", 0, 1000, nodes=(DEMO,)),
    _p(
        "demo.pause.time",
        0.0,
        "mission time of the demo's pause (mission/pause); 0 = no pause",
        "s",
        0.0,
        1.0e6,
        nodes=(DEMO,),
    ),
    _p(
        "demo.pause.duration",
        60.0,
        "simulated seconds the demo stays paused before mission/resume",
        "s",
        0.0,
        1.0e6,
        nodes=(DEMO,),
    ),
    _p(
        "demo.faults",
        [],
        "faults the simulator injects, 'KIND UAV TIME [FACTOR]': drop (pose and motion stop), freeze (the pose "
        "stream stops, the UAV flies on), slow (speed limit x FACTOR) for UAV 1..N from simulated TIME on",
        nodes=(SIMULATOR, DEMO),
        item="str",
    ),
    _p(
        "demo.refly",
        False,
        "after the mission completes, call mission/plan_refly over the monitor's gaps and fly the re-fly too",
        nodes=(DEMO,),
    ),
    # --- the MAVLink bridge to PX4 / ArduPilot (SPEC section 10)
    _p(
        "mavlink.urls",
        [],
        "one pymavlink connection per UAV, in agent order: uav_<i> uses the i-th "
        "(e.g. udpout:127.0.0.1:14541, udpin:0.0.0.0:14550, /dev/ttyUSB0,921600 for serial)",
        nodes=(BRIDGE,),
        item="str",
    ),
    _p(
        "mavlink.system_ids",
        [],
        "MAVLink system id of each UAV, in agent order; empty = 1..N",
        "",
        1,
        255,
        nodes=(BRIDGE,),
        item="int",
    ),
    _p(
        "mavlink.origin_offsets",
        [],
        "map-frame position of each UAV's local NED origin (where its EKF origin / home is), flat "
        "[x1, y1, z1, x2, ...]; empty = every vehicle's origin is the map origin",
        "m",
        nodes=(BRIDGE,),
        group=(3,),
    ),
    _p("mavlink.rate", 20.0, "SET_POSITION_TARGET_LOCAL_NED stream rate per UAV", "Hz", 10.0, 100.0, nodes=(BRIDGE,)),
    _p(
        "mavlink.velocity_feedforward",
        "leader",
        "velocity sent with each setpoint: the leader's (formation/offsets, SPEC section 10), the agent's own "
        "setpoint rate, or none (position only)",
        choices=("leader", "setpoint", "none"),
        nodes=(BRIDGE,),
    ),
    _p(
        "mavlink.auto_offboard",
        False,
        "switch each vehicle to OFFBOARD (PX4) / GUIDED (ArduPilot) and arm it once its setpoint stream runs; "
        "false: never arm or change modes (the operator does)",
        nodes=(BRIDGE,),
    ),
    _p(
        "mavlink.heartbeat_timeout",
        3.0,
        "a vehicle without a HEARTBEAT for this long is reported lost (log, /diagnostics)",
        "s",
        0.5,
        60.0,
        nodes=(BRIDGE,),
    ),
    _p(
        "mavlink.setpoint_timeout",
        0.5,
        "without a new uav_<i>/setpoint for this long the bridge holds the last position (velocity 0) and reports it",
        "s",
        0.05,
        10.0,
        nodes=(BRIDGE,),
    ),
    _p("mavlink.source_system", 245, "the bridge's own MAVLink system id", "", 1, 255, nodes=(BRIDGE,)),
    _p(
        "mavlink.source_component",
        191,
        "the bridge's MAVLink component id (191 = MAV_COMP_ID_ONBOARD_COMPUTER)",
        "",
        1,
        255,
        nodes=(BRIDGE,),
    ),
)

SPECS: dict[str, ParamSpec] = {p.name: p for p in PARAMETERS}
# Names any ROS node may be given besides its own (rclpy's and rcl's).
ROS_RESERVED = ("use_sim_time", "start_type_description_service")
ROS_RESERVED_PREFIXES = ("qos_overrides.",)


def specs_for(node: str) -> tuple[ParamSpec, ...]:
    """The parameters node ``node`` declares (and reads)."""
    return tuple(p for p in PARAMETERS if node in p.nodes)


def coerce(spec: ParamSpec, value: Any) -> Any:
    """``value`` in the spec's type where that loses nothing: an integer where a float is
    expected (YAML ``500``) is the number it is; lists become lists of floats."""
    if isinstance(spec.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(spec.default, list) and isinstance(value, (list, tuple)):
        if spec.item == "int":
            return [int(v) if isinstance(v, float) and v.is_integer() else v for v in value]
        if spec.item == "float":
            return [float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value]
        return list(value)
    return value


def check_value(spec: ParamSpec, value: Any) -> str | None:
    """Why ``value`` is not admissible for ``spec`` (None if it is)."""
    value = coerce(spec, value)
    default = spec.default
    if isinstance(default, bool):
        return None if isinstance(value, bool) else f"{spec.name} = {value!r}: must be true or false"
    if isinstance(default, str):
        if not isinstance(value, str):
            return f"{spec.name} = {value!r}: must be a string"
        if spec.choices and value not in spec.choices:
            return f"{spec.name} = {value!r}: must be one of {', '.join(spec.choices)}"
        return None
    if isinstance(default, list):
        return _check_list(spec, value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{spec.name} = {value!r}: must be a number"
    if isinstance(default, int) and int(value) != value:
        return f"{spec.name} = {value!r}: must be a whole number"
    if not math.isfinite(float(value)):
        return f"{spec.name} = {value!r}: must be finite"
    if (spec.low is not None and value < spec.low) or (spec.high is not None and value > spec.high):
        return f"{spec.name} = {value!r}: must be in [{spec.low:g}, {spec.high:g}] {spec.unit}".rstrip()
    return None


def _check_list(spec: ParamSpec, value: Any) -> str | None:
    """A list's element type, and its length: ``group`` (k,) means flat k-tuples (a multiple
    of k), (a, b, ...) with more than one entry means exactly one of those lengths."""
    if not isinstance(value, (list, tuple)):
        return f"{spec.name} = {value!r}: must be a list"
    if spec.item == "str":
        return None if all(isinstance(v, str) for v in value) else f"{spec.name} must be a list of strings"
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return f"{spec.name} must be a list of numbers"
    if not all(math.isfinite(float(v)) for v in value):
        return f"{spec.name} must hold finite numbers"
    if spec.item == "int" and not all(float(v).is_integer() for v in value):
        return f"{spec.name} must be a list of whole numbers"
    if (spec.low is not None and any(v < spec.low for v in value)) or (
        spec.high is not None and any(v > spec.high for v in value)
    ):
        return f"{spec.name}: every entry must be in [{spec.low:g}, {spec.high:g}] {spec.unit}".rstrip()
    if len(spec.group) == 1 and len(value) % spec.group[0]:
        k = spec.group[0]
        shape = (
            "pairs [x1, y1, x2, y2, ...]"
            if k == 2
            else f"{k}-tuples [x1, y1, z1, x2, ...]"
            if k == 3
            else f"{k}-tuples"
        )
        return f"{spec.name} has {len(value)} numbers: it must be flat {shape}"
    if len(spec.group) > 1 and len(value) not in spec.group:
        sizes = ", ".join(str(k) for k in spec.group)
        return f"{spec.name} has {len(value)} numbers: it must have one of {sizes} ({spec.description.split(';')[0]})"
    return None


def nearest_name(name: str) -> str | None:
    """The known parameter name closest to ``name`` (for "did you mean")."""
    found = difflib.get_close_matches(name, list(SPECS), n=1, cutoff=0.6)
    return found[0] if found else None


def unknown_names(names: list[str] | tuple[str, ...] | set[str]) -> list[str]:
    """One message per name the schema does not know, with the nearest known name."""
    out = []
    for name in sorted(names):
        if name in SPECS or name in ROS_RESERVED or name.startswith(ROS_RESERVED_PREFIXES):
            continue
        near = nearest_name(name)
        out.append(f"unknown parameter '{name}'" + (f" (did you mean '{near}'?)" if near else ""))
    return out


def markdown_table(nodes: tuple[str, ...] = (*PRODUCT, MONITOR, BRIDGE)) -> str:
    """The README's parameter table, generated from this schema (a test keeps them equal): the
    product's nodes and the MAVLink bridge (the demo's own nodes are documented with the demo)."""
    rows = ["| name | node | default | unit | range | meaning |", "|---|---|---|---|---|---|"]
    for p in PARAMETERS:
        readers = [n for n in p.nodes if n in nodes]
        if not readers:
            continue
        default = _show(p.default)
        rng = f"{_show(p.low)} … {_show(p.high)}" if p.low is not None else (" / ".join(p.choices) if p.choices else "")
        rows.append(f"| `{p.name}` | {', '.join(readers)} | {default} | {p.unit} | {rng} | {p.description} |")
    return "\n".join(rows)


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, str):
        return f"`{value}`" if value else '""'
    if isinstance(value, list):
        return "[]" if not value else str(value)
    return str(value)
