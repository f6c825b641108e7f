"""The executables' entry points (setup.py console_scripts): each imports its node module only
once a SIGINT handler is in place, so Ctrl-C while the heavy imports run (rclpy, numpy, scipy,
shapely: about a second) ends the executable quietly with status 0, as it does later. rclpy
installs its own handler at ``rclpy.init``; ``_main.run_all`` makes the rest of the start-up and
the shutdown exit 0 the same way."""

from __future__ import annotations

import importlib
import signal
from collections.abc import Callable


def _quiet(_signum: int, _frame) -> None:
    raise SystemExit(0)


def _entry(module: str) -> Callable[[], None]:
    def main() -> None:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _quiet)
        importlib.import_module(f"mission_manager.nodes.{module}").main()

    main.__doc__ = f"``ros2 run mission_manager {module}``"
    return main


coverage_planner = _entry("coverage_planner")
trajectory_optimiser = _entry("trajectory_optimiser")
distance_computer = _entry("distance_computer")
mode_supervisor = _entry("mode_supervisor")
bringup = _entry("bringup")
fleet_simulator = _entry("fleet_simulator")
coverage_monitor = _entry("coverage_monitor")
mavlink_bridge = _entry("mavlink_bridge")

__all__ = [
    "bringup",
    "coverage_monitor",
    "coverage_planner",
    "distance_computer",
    "fleet_simulator",
    "mavlink_bridge",
    "mode_supervisor",
    "trajectory_optimiser",
]
