"""bringup: the mission_manager nodes in one process, each on its own thread of one executor:
the four pipeline nodes of the plan and the coverage ledger (coverage_monitor).

For machines without `ros2 launch` (and as the embedded default). Parameters come from the
usual `--ros-args --params-file config/mission.yaml`; `/**` sections reach every node. No node
blocks another: the trajectory solve and the waypoints' serialisation run in worker threads,
and each node's callbacks run on its own thread of the executor (``_main.run_all``).
"""

from __future__ import annotations

from ._main import run_all
from .coverage_monitor import CoverageMonitor
from .coverage_planner import CoveragePlanner
from .distance_computer import DistanceComputer
from .mode_supervisor import ModeSupervisor
from .trajectory_optimiser import TrajectoryOptimiser


def main(args: list[str] | None = None) -> None:
    run_all((CoveragePlanner, TrajectoryOptimiser, DistanceComputer, ModeSupervisor, CoverageMonitor), args)
