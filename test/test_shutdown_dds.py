"""A clean stop (issue 20, item 11): SIGINT at any moment of a node's life — during its imports,
rclpy.init, its construction, or spinning — ends it with status 0 and no traceback, as `ros2 run`
users expect of Ctrl-C."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dds import TEST_DIR, executable

pytestmark = pytest.mark.dds
DELAYS = (0.0, 0.3, 0.6, 0.9, 2.2)  # [s] after our code runs: imports, init, construction, spinning
# Our code runs once the process maps a compiled module the setuptools script wrapper never
# loads (numpy's or rclpy's): before that the interpreter and the wrapper start (CI's cold
# clone took over 0.3 s there), which the product does not own.
OURS = ("_multiarray_umath", "_rclpy_pybind11")


def wait_for_our_code(pid: int, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            maps = Path(f"/proc/{pid}/maps").read_text()
        except OSError:
            return  # ended already: the assertion says how
        if any(name in maps for name in OURS):
            return
        time.sleep(0.005)
    pytest.fail(f"process {pid} did not reach its imports in {timeout:.0f} s")


# the wait-set executor's nodes and one on the EventsExecutor (nodes/_main._executor)
@pytest.mark.parametrize("node", ["distance_computer", "mode_supervisor", "fleet_simulator"])
def test_sigint_at_any_moment_of_the_start_exits_0_without_a_traceback(node, tmp_path):
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    args = ["--ros-args", "--params-file", str(TEST_DIR / "config" / "small.yaml")]
    args += ["-p", f"mission.state_file:={tmp_path / 'state.json'}"]
    for delay in DELAYS:
        proc = subprocess.Popen(
            [str(executable(node)), *args],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as a shell's foreground job
        )
        wait_for_our_code(proc.pid)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            pytest.fail(f"{node} still running 20 s after SIGINT at {delay} s: {out[-500:]}")
        assert proc.returncode == 0 and "Traceback" not in out, (delay, proc.returncode, out[-800:])


# SIGINT sent by the process itself at one exact moment of run_all, the moments a delay finds
# only by chance (CI's run once hit the executor being made, on a context the signal had shut
# down: a half-made executor's __del__ printed a traceback)
AT_MOMENT = """
import os, signal, sys, time
import rclpy
from mission_manager.nodes import _main, entry
moment = sys.argv.pop(1)

def sigint():
    os.kill(os.getpid(), signal.SIGINT)
    deadline = time.monotonic() + 2.0  # until the signal's work is done (rclpy's: in a thread)
    while rclpy.ok() and time.monotonic() < deadline:
        time.sleep(0.01)

def signalled(call, before=False):
    def wrapper(*args, **kwargs):
        if before:
            sigint()
        result = call(*args, **kwargs)
        if not before:
            sigint()
        return result
    return wrapper

if moment == "after_init":
    rclpy.init = signalled(rclpy.init)
elif moment == "before_executor":
    _main._executor = signalled(_main._executor, before=True)
elif moment == "after_executor":
    _main._executor = signalled(_main._executor)
elif moment == "after_handlers":
    _main.install_signal_handlers = signalled(_main.install_signal_handlers)
entry.mode_supervisor()
"""


@pytest.mark.parametrize("moment", ["after_init", "before_executor", "after_executor", "after_handlers"])
def test_sigint_at_each_step_of_the_start_exits_0_without_a_traceback(moment, tmp_path):
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    args = ["--ros-args", "--params-file", str(TEST_DIR / "config" / "small.yaml")]
    args += ["-p", f"mission.state_file:={tmp_path / 'state.json'}"]
    proc = subprocess.run(
        [sys.executable, "-c", AT_MOMENT, moment, *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=30,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stdout, (proc.returncode, proc.stdout[-800:])
