"""The error types of mission_manager: one exception type per kind of bad input; every message names the value and the rule, and
every type carries a stable ``code`` so callers (nodes, CLI, tests) can tell the rules apart."""

from __future__ import annotations

import enum
from enum import IntEnum


class ErrorCode(enum.StrEnum):
    """Every error type's stable code, in one place (each MissionError subclass has its own; a
    test checks they are one per type and that every one is used)."""

    MISSION_ERROR = "MISSION_ERROR"
    INVALID_PARAMETER = "INVALID_PARAMETER"
    INVALID_CAMERA = "INVALID_CAMERA"
    INVALID_QUALITY = "INVALID_QUALITY"
    INVALID_POLYGON = "INVALID_POLYGON"
    INVALID_LIMITS = "INVALID_LIMITS"
    ABOVE_MAX_ALTITUDE = "ABOVE_MAX_ALTITUDE"
    BELOW_MIN_ALTITUDE = "BELOW_MIN_ALTITUDE"
    ABOVE_MAX_GSD = "ABOVE_MAX_GSD"
    AREA_FILE = "AREA_FILE"
    PLAN_TOO_LARGE = "PLAN_TOO_LARGE"
    INVALID_HOLES = "INVALID_HOLES"
    TRAJECTORY_INFEASIBLE = "TRAJECTORY_INFEASIBLE"
    INSPECTION_REJECTED = "INSPECTION_REJECTED"
    COMMAND_REFUSED = "COMMAND_REFUSED"
    MALFORMED_MESSAGE = "MALFORMED_MESSAGE"
    SORTIE_INFEASIBLE = "SORTIE_INFEASIBLE"
    GAPS_FILE = "GAPS_FILE"
    TRANSITION_ERROR = "TRANSITION_ERROR"
    TERRAIN = "TERRAIN"


class MissionError(ValueError):
    """Base of every input error of the planning core."""

    code = ErrorCode.MISSION_ERROR


class InvalidParameter(MissionError):
    """A parameter value of the wrong type or outside its range, or an unknown parameter name."""

    code = ErrorCode.INVALID_PARAMETER


class InvalidCamera(MissionError):
    """Camera angles or resolution out of range."""

    code = ErrorCode.INVALID_CAMERA


class InvalidQuality(MissionError):
    """Requested image quality (coverage length or GSD) unusable."""

    code = ErrorCode.INVALID_QUALITY


class InvalidPolygon(MissionError):
    """Surveillance polygon malformed: too few vertices, non-finite, self-intersecting, no area."""

    code = ErrorCode.INVALID_POLYGON


class InvalidLimits(MissionError):
    """Speed, acceleration or trajectory settings out of range."""

    code = ErrorCode.INVALID_LIMITS


class AboveMaxAltitude(InvalidLimits):
    """A layout (the surveillance plan or an inspection) would put an agent above limits.max_altitude."""

    code = ErrorCode.ABOVE_MAX_ALTITUDE


class BelowMinAltitude(InvalidLimits):
    """A layout would put an agent below limits.min_altitude."""

    code = ErrorCode.BELOW_MIN_ALTITUDE


class AboveMaxGsd(InvalidLimits):
    """A layout would image coarser than quality.max_gsd."""

    code = ErrorCode.ABOVE_MAX_GSD


class AreaProblem(enum.Enum):
    """Why an area file cannot be used (AreaFileError.problem), one per rule of SPEC section 10."""

    NOT_FOUND = "not_found"  # no such file, or unreadable
    NOT_PARSED = "not_parsed"  # not JSON / XML, or not a GeoJSON object / QGroundControl plan
    NO_POLYGON = "no_polygon"  # parsed, but holds no polygon to survey
    BAD_RING = "bad_ring"  # a ring with too few vertices or coordinates that are not numbers
    OUT_OF_RANGE = "out_of_range"  # a latitude / longitude beyond its range (often: swapped)
    NOT_SIMPLE = "not_simple"  # the ring self-intersects or has no area
    MIXED_ORIGIN = "mixed_origin"  # area.origin far from the area, or map metres and WGS84 both given


class AreaFileError(MissionError):
    """A geographic area (GeoJSON, KML, QGroundControl .plan, area.origin) that cannot be used;
    the message names the file and the problem, ``problem`` says which rule it broke."""

    code = ErrorCode.AREA_FILE

    def __init__(self, message: str, problem: AreaProblem) -> None:
        super().__init__(message)
        self.problem = problem


class TerrainProblem(enum.Enum):
    """Which rule a DEM (area.terrain_file) breaks (TerrainError.problem)."""

    UNREADABLE = "unreadable"  # not a raster the library can open, or not georeferenced
    NO_ORIGIN = "no_origin"  # the map frame has no WGS84 origin to place the DEM through
    NOT_COVERED = "not_covered"  # the DEM does not reach over the area plus the line's reach
    NO_DATA = "no_data"  # the DEM has holes (no-data cells) over the area plus the line's reach
    CHANGED = "changed"  # the file differs from the one the plan was made over
    TOO_STEEP = "too_steep"  # the ground rises into a footprint's edge ray, or beyond what the limits can follow
    PHOTO = "photo"  # camera.mode photo over a DEM: its frames' overlaps on slopes are not yet guaranteed
    NO_FLY_MARGIN = "no_fly_margin"  # the ground shifts a camera (towards its footprint's higher edge) into a margin


class TerrainError(MissionError):
    """A DEM (SPEC section 14) that cannot be used; ``problem`` says which rule it broke and the
    message names the file and where."""

    code = ErrorCode.TERRAIN

    def __init__(self, message: str, problem: TerrainProblem) -> None:
        super().__init__(message)
        self.problem = problem


class PlanTooLarge(MissionError):
    """The plan would exceed the planner's size bound (waypoints, lanes): refused before it is
    built, with the estimate and the bound (``core.coverage.size``)."""

    code = ErrorCode.PLAN_TOO_LARGE


class HoleProblem(enum.Enum):
    """Which rule a hole breaks (InvalidHoles.problem)."""

    COUNTS = "counts"  # area.hole_vertex_counts does not split area.holes
    KINDS = "kinds"  # area.hole_kinds of the wrong length or an unknown kind
    NOT_SIMPLE = "not_simple"  # a hole with too few vertices, self-intersecting or without area
    OUTSIDE = "outside"  # a hole not inside the area
    OVERLAP = "overlap"  # two holes overlap or touch
    NOTHING_LEFT = "nothing_left"  # the holes cover the whole area: nothing is left to image


class InvalidHoles(MissionError):
    """Holes that cannot be used; ``problem`` says which rule (and the message which hole)."""

    code = ErrorCode.INVALID_HOLES

    def __init__(self, message: str, problem: HoleProblem) -> None:
        super().__init__(message)
        self.problem = problem


class TrajectoryInfeasible(MissionError):
    """The trajectory optimiser could not meet the limits within its stretching rounds."""

    code = ErrorCode.TRAJECTORY_INFEASIBLE


class Rejection(IntEnum):
    """Why an inspection request is refused: one value per rule, equal to
    formation_msgs/srv/RequestInspection CODE_* (a test checks they agree)."""

    ACCEPTED = 0
    NO_MISSION = 1
    BUSY = 2
    INVALID_VALUE = 3
    TOO_LONG = 4
    OUTSIDE_AREA = 5
    NOT_ON_LANE = 6
    NOT_AHEAD = 7
    DUPLICATE_IDS = 8
    UNKNOWN_IDS = 9
    NOT_CONTIGUOUS = 10
    ALL_ASSIGNED = 11
    NONE_ASSIGNED = 12
    NO_FAR_SIDE = 13
    NEAR_SIDE_UNCOVERED = 14
    WRONG_SIDE = 15
    ABOVE_MAX_ALTITUDE = 16
    BELOW_MIN_ALTITUDE = 17
    ABOVE_MAX_GSD = 18
    TOO_CLOSE = 19
    AGENT_INACTIVE = 20
    NO_FLY = 21
    NARROWED = 22
    IN_HOLE = 23
    EMPTY_WINDOW = 24
    BEYOND_SORTIE = 25
    PHOTO_MODE = 26


class Refusal(IntEnum):
    """Why an execution command (goal, pause, resume, abort) is refused: one value per rule,
    equal to formation_msgs/action/ExecuteMission CODE_* (a test checks they agree)."""

    NONE = 0
    NO_PLAN = 1
    UNKNOWN_PLAN = 2
    BUSY = 3
    BAD_START_TIME = 4
    ENDED = 5
    NOT_APPLICABLE = 6  # pause / resume / abort in a phase where they mean nothing
    NO_FLEET = 7  # the active UAVs cannot cover the swath within the envelope, or none is active
    NO_FLY = 8  # no join path keeps a UAV out of the margin of the no-fly holes (SPEC section 11)
    BATTERY_LOW = 9  # a battery does not cover the sortie, the way home and the reserve (SPEC section 12)


class InspectionRejected(MissionError):
    """An inspection request that cannot be met; the message is the reason returned to the
    caller, ``rule`` the machine-readable code."""

    code = ErrorCode.INSPECTION_REJECTED

    def __init__(self, message: str, rule: Rejection) -> None:
        super().__init__(message)
        self.rule = rule


class CommandRefused(MissionError):
    """An execution command (goal, pause, resume, abort) that is not applicable now."""

    code = ErrorCode.COMMAND_REFUSED

    def __init__(self, message: str, reason_code: int = 0) -> None:
        super().__init__(message)
        self.reason_code = reason_code


class MalformedMessage(MissionError):
    """A received message (or a state record) whose fields do not fit together (sizes, frame,
    values)."""

    code = ErrorCode.MALFORMED_MESSAGE


class SortieInfeasible(MissionError):
    """A mission no split into sorties can fly: some stretch of the line is beyond a battery's
    reach from home (SPEC section 12). ``missing`` [J] is what the battery lacks there, ``tau``
    [s] where."""

    code = ErrorCode.SORTIE_INFEASIBLE

    def __init__(self, message: str, missing: float, tau: float, missing_m: float | None = None) -> None:
        super().__init__(message)
        self.missing = missing
        self.tau = tau
        self.missing_m = missing_m  # [m] the same at cruise speed, when known
