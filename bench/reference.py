"""The benchmark's lower bound: the unconstrained minimum-jerk spline through every waypoint
(no merge, no limits), one banded Cholesky solve of the same knot problem."""

from __future__ import annotations

import numpy as np

from mission_manager.core.coverage.lanes import CoveragePlan
from mission_manager.core.trajectory.knots import KnotConstraints, KnotProblem
from mission_manager.core.trajectory.polynomial import PiecewisePolynomial
from mission_manager.core.trajectory.qp import BandedQP
from mission_manager.core.trajectory.settings import TrajectorySettings
from mission_manager.core.trajectory.timing import allocate_times


def unconstrained_reference(plan: CoveragePlan, settings: TrajectorySettings) -> tuple[PiecewisePolynomial, float]:
    """The spline and its jerk cost."""
    durations = allocate_times(plan.waypoints, settings)
    along, across = plan.frame.to_local(plan.waypoints)
    problem = KnotProblem(KnotConstraints.at_rest_ends(np.stack([along, across], axis=1), settings.order), durations)
    states = problem.states(BandedQP(problem).solve_unconstrained())
    return PiecewisePolynomial(durations, problem.coefficients(states)), problem.cost(states)
