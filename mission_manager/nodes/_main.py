"""Entry-point boilerplate shared by every executable: init, spin, shut down cleanly.

A configuration error at start-up (a bad parameter value, an unknown parameter name) ends the
executable with one line on stderr naming the parameter and the rule, and exit status 2 (what
`ros2 launch` reports), instead of a traceback."""

from __future__ import annotations

import gc
import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions, install_signal_handlers

from ..errors import MissionError

EXIT_CONFIG = 2
rclpy_handles_sigint = False  # rclpy's SIGINT handler is in place (read by entry._quiet)
SPIN_TIMEOUT = 0.25  # [s] the longest a wait of the executor lasts before the context is checked


def _rcl_reason(exc: Exception) -> str:
    """rcl's message without its source locations ("at /project/src/...")."""
    text = str(exc).strip()
    return text.split(", at /")[0]


def _executor(factories: Sequence[Callable[[], Node]]) -> Executor:
    """A single-threaded executor for one node, a thread per node for several. A node whose
    class sets ``EVENTS_EXECUTOR`` (only subscriptions, services and steady-clock timers: the
    simulator, the monitor, which take every pose of every lock-step tick) spins on rclpy's
    EventsExecutor, whose queue is C++: the wait-set executor's Python bookkeeping was half of
    their CPU. The flight nodes keep the wait-set executor (their timers run on simulated time;
    the planners' and the distance computer's workers hand results back through a guard
    condition, which the EventsExecutor refuses)."""
    if len(factories) > 1:
        return MultiThreadedExecutor(num_threads=len(factories))
    if getattr(factories[0], "EVENTS_EXECUTOR", False):
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    return SingleThreadedExecutor()


def run(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Spin one node until Ctrl-C or shutdown (what `ros2 run` expects of an executable)."""
    run_all([factory], args)


def run_all(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> None:
    """Spin the nodes of ``factories`` in this process (long work, e.g. a trajectory solve, runs
    off the executor in the node's worker thread). One node spins on a single-threaded
    executor; several (``bringup``) on a multi-threaded one with a thread per node: each node's
    callbacks are still one at a time (its default, mutually exclusive callback group), but one
    node's long callback (the supervisor taking in an 18 000-segment plan, ~0.1 s) no longer
    holds back another's timer (the setpoint stream)."""
    global rclpy_handles_sigint
    argv = sys.argv if args is None else args
    try:
        # rclpy's own SIGINT handler only once the executor is made: it shuts the context down,
        # and an executor made on a context gone half-makes itself (its guard condition refuses
        # the context) and its __del__ prints a traceback at exit. Until then entry._quiet ends
        # the process at once with status 0 (blocking SIGINT in this thread could not hold it
        # back: the process-wide signal goes to any DDS thread, and Python runs it here)
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:  # rcl parses --params-file itself: a YAML it cannot read ends here
        name = getattr(factories[0], "NAME", "node") if factories else "node"
        print(f"{name}: cannot start: {_rcl_reason(exc)}", file=sys.stderr, flush=True)
        sys.exit(EXIT_CONFIG)
    nodes: list[Node] = []
    executor: Executor | None = None
    status = 0
    try:
        executor = _executor(factories)
        install_signal_handlers(SignalHandlerOptions.ALL)
        rclpy_handles_sigint = True  # from here a SIGINT ends the spin loop (entry._quiet no longer exits at once)
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        # The start-up's objects (modules, rclpy, numpy, scipy: ~60 000) out of the collector's
        # sight: a full collection over them paused the setpoint stream 25 ms (2.5 periods at 100 Hz)
        gc.collect()
        gc.freeze()
        # not executor.spin(): a SIGINT that shuts the context down just as its wait set is made
        # leaves that wait without a wake-up for ever; waiting at most SPIN_TIMEOUT at a time, the
        # loop sees the context gone and ends
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
    except MissionError as exc:
        name = getattr(factory, "NAME", getattr(factory, "__name__", "node"))
        print(f"{name}: configuration error: {exc}", file=sys.stderr, flush=True)
        status = EXIT_CONFIG
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # a SIGINT shut the context down while a node was being made or a callback ran (rcl then
        # raises from whatever touched it): the stop the operator asked for, status 0
    finally:
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            try:
                node.destroy_node()
            except RCLError:  # already gone with the context
                pass
        try:
            rclpy.try_shutdown()
        except RCLError:  # a SIGINT's handler shut the context down in the same instant
            pass
    if status:
        sys.exit(status)
