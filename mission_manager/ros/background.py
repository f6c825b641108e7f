"""A node's worker thread for its long jobs (a solve, a large Path's serialisation).

A finished job wakes the node's executor through a guard condition, so the result is taken on
the executor's thread at once and an idle node costs nothing: no polling timer."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from rclpy.node import Node


class Background:
    """One worker thread; ``on_done`` runs on the node's executor after every job."""

    def __init__(self, node: Node, name: str, on_done: Callable[[], None]) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=name)
        self._guard = node.create_guard_condition(on_done)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        future = self._pool.submit(fn, *args)
        future.add_done_callback(self._wake)
        return future

    def _wake(self, _future: Future) -> None:
        try:
            self._guard.trigger()
        except Exception:  # the node is being destroyed: nobody is left to wake
            pass

    def shutdown(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
