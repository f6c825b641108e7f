"""Helpers for the DDS tests: start executables the way `ros2 run` does, talk to them with
rclpy, wait on facts instead of sleeping. Every process gets this run's ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (set in conftest before rclpy starts)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from rclpy.node import Node

TEST_DIR = Path(__file__).resolve().parent
ROOT = TEST_DIR.parent


def executable(name: str, package: str = "mission_manager") -> Path:
    """What `ros2 run <package> <name>` executes: <prefix>/lib/<package>/<name>."""
    return Path(get_package_prefix(package)) / "lib" / package / name


class Graph:
    """Processes started for one test, stopped (SIGINT, then SIGKILL) at the end."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def start(
        self,
        name: str,
        params: Path | None = None,
        ros_args: Iterable[str] = (),
        argv: Iterable[str] = (),
        exe: Path | None = None,
    ) -> subprocess.Popen:
        cmd = [str(exe or executable(name)), *argv, "--ros-args"]
        if params is not None:
            cmd += ["--params-file", str(params)]
        for a in ros_args:
            cmd += ["-p", a]
        log = open(self.log_dir / f"{name}.log", "w")  # closed with the process
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy(), start_new_session=True
        )
        self.procs.append((name, proc))
        return proc

    def alive(self) -> dict[str, bool]:
        return {name: proc.poll() is None for name, proc in self.procs}

    def log(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text()

    def stop(self) -> None:
        for _, proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 5.0
        for _, proc in self.procs:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def spin_until(node: Node, predicate: Callable[[], bool], timeout: float, what: str) -> None:
    """Spin ``node`` until ``predicate()`` holds; fail with ``what`` after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")
        rclpy.spin_once(node, timeout_sec=0.05)


def call(node: Node, client, request, timeout: float = 10.0):
    """Call a service and wait for the answer."""
    assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
    future = client.call_async(request)
    spin_until(node, future.done, timeout, f"the answer of {client.srv_name}")
    return future.result()
