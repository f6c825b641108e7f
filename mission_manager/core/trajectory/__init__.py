"""Trajectory refinement of the virtual leader (SPEC section 3, paper IV.C).

In: ``CoveragePlan`` waypoints, ``TrajectorySettings`` (``settings``), and the line's re-spacing
schedule (``respace``) where fitted cells change the swath.
Out: ``LeaderTrajectory`` (``optimiser``) — a piecewise polynomial (``polynomial``) in Hermite
form (``hermite``, ``knots``) through every waypoint, minimum jerk under the speed and
acceleration limits: time allocation (``timing``; one stretching round's in ``allocation``), the banded QP with cutting planes (``qp``),
the dense check (``feasibility``). ``profile`` is the 1-D minimum-jerk move the later stages
share.
"""
