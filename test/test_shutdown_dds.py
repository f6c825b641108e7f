"""A clean stop (issue 20, item 11): SIGINT at any moment of a node's life — during its imports,
rclpy.init, its construction, or spinning — ends it with status 0 and no traceback, as `ros2 run`
users expect of Ctrl-C."""

import os
import signal
import subprocess
import time

import pytest

from dds import TEST_DIR, executable

pytestmark = pytest.mark.dds
DELAYS = (0.3, 0.6, 0.9, 1.2, 2.5)  # [s] after the start: imports, init, construction, spinning


@pytest.mark.parametrize("node", ["distance_computer", "mode_supervisor"])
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
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            pytest.fail(f"{node} still running 20 s after SIGINT at {delay} s: {out[-500:]}")
        assert proc.returncode == 0 and "Traceback" not in out, (delay, proc.returncode, out[-800:])
