"""The executables' entry points (setup.py console_scripts): each imports its node module only
once a SIGINT handler is in place, so Ctrl-C while the heavy imports run (rclpy, numpy, scipy,
shapely: about a second) ends the executable quietly with status 0, as it does later.
``_main.run_all`` installs rclpy's own handler once its executor is made, and makes the rest of
the start-up and the shutdown exit 0 the same way."""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Callable


def _quiet(_signum: int, _frame) -> None:
    """Ctrl-C: before rclpy's handler is in place (``_main.rclpy_handles_sigint``: the imports,
    ``rclpy.init``, the executor), end the process at once with status 0 (nothing to clean up
    yet; an exception raised here could land inside the import machinery's own callbacks,
    which swallow it: seen 1 in 3 at 0.6 s, the executable then ran on). From then on rclpy's
    own handler (which calls this one after it) has shut the context down: the spin loop of
    ``_main.run_all`` ends and cleans up in order. Nothing is raised then: an exception in
    the middle of rclpy's calls left its handles half-released, and the process ended with
    SIGSEGV (1 run of the shutdown test in 17)."""
    main = sys.modules.get("mission_manager.nodes._main")
    if not getattr(main, "rclpy_handles_sigint", False):
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # interrupted inside a write of its own: what is buffered is lost
                pass
        os._exit(0)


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
