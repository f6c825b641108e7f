"""One exception type per kind of bad input; every message names the value and the rule."""


class MissionError(ValueError):
    """Base of every input error of the planning core."""


class InvalidCamera(MissionError):
    """Camera angles or resolution out of range."""


class InvalidQuality(MissionError):
    """Requested image quality (coverage length or GSD) unusable."""


class InvalidPolygon(MissionError):
    """Surveillance polygon malformed: too few vertices, non-finite, self-intersecting, no area."""


class InvalidLimits(MissionError):
    """Speed, acceleration, altitude or trajectory settings out of range."""


class TrajectoryInfeasible(MissionError):
    """The trajectory optimiser could not meet the limits within its stretching rounds."""


class InspectionRejected(MissionError):
    """An inspection request that cannot be met; the message is the reason returned to the caller."""
