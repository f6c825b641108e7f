"""The error types of mission_manager: one exception type per kind of bad input; every message names the value and the rule, and
every type carries a stable ``code`` so callers (nodes, CLI, tests) can tell the rules apart."""

from __future__ import annotations

import enum
from enum import IntEnum


class MissionError(ValueError):
    """Base of every input error of the planning core."""

    code = "MISSION_ERROR"


class InvalidParameter(MissionError):
    """A parameter value of the wrong type or outside its range, or an unknown parameter name."""

    code = "INVALID_PARAMETER"


class InvalidCamera(MissionError):
    """Camera angles or resolution out of range."""

    code = "INVALID_CAMERA"


class InvalidQuality(MissionError):
    """Requested image quality (coverage length or GSD) unusable."""

    code = "INVALID_QUALITY"


class InvalidPolygon(MissionError):
    """Surveillance polygon malformed: too few vertices, non-finite, self-intersecting, no area."""

    code = "INVALID_POLYGON"


class InvalidLimits(MissionError):
    """Speed, acceleration or trajectory settings out of range."""

    code = "INVALID_LIMITS"


class AboveMaxAltitude(InvalidLimits):
    """A layout (the surveillance plan or an inspection) would put an agent above limits.max_altitude."""

    code = "ABOVE_MAX_ALTITUDE"


class BelowMinAltitude(InvalidLimits):
    """A layout would put an agent below limits.min_altitude."""

    code = "BELOW_MIN_ALTITUDE"


class AboveMaxGsd(InvalidLimits):
    """A layout would image coarser than quality.max_gsd."""

    code = "ABOVE_MAX_GSD"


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

    code = "AREA_FILE"

    def __init__(self, message: str, problem: AreaProblem) -> None:
        super().__init__(message)
        self.problem = problem


class PlanTooLarge(MissionError):
    """The plan would exceed the planner's size bound (waypoints, lanes): refused before it is
    built, with the estimate and the bound (``core.coverage.size``)."""

    code = "PLAN_TOO_LARGE"


class TrajectoryInfeasible(MissionError):
    """The trajectory optimiser could not meet the limits within its stretching rounds."""

    code = "TRAJECTORY_INFEASIBLE"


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


class InspectionRejected(MissionError):
    """An inspection request that cannot be met; the message is the reason returned to the
    caller, ``rule`` the machine-readable code."""

    code = "INSPECTION_REJECTED"

    def __init__(self, message: str, rule: Rejection) -> None:
        super().__init__(message)
        self.rule = rule


class CommandRefused(MissionError):
    """An execution command (goal, pause, resume, abort) that is not applicable now."""

    code = "COMMAND_REFUSED"

    def __init__(self, message: str, reason_code: int = 0) -> None:
        super().__init__(message)
        self.reason_code = reason_code
