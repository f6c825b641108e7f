"""Every process the project starts talks over UDP on loopback, never Fast DDS's shared memory
(``demo/processes.py::PROFILE``): a ``kill -9`` leaves shared-memory ports behind, and a
participant restarted onto its predecessor's port may never hear the others (eProsima/Fast-DDS
#5053, #4728: a restarted supervisor that never heard the latched plan, seen in CI). The check
reads which files of /dev/shm every process maps; a process started without the profile shows
that the check sees a shared-memory port when there is one. Fast DDS still creates its
transport's segment, which a ``kill -9`` leaves behind: ``ProcessGroup.kill`` removes it."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.dds

PORT = "/dev/shm/fastrtps_port"  # a shared-memory port Fast DDS listens on


def shm_ports(pid: int) -> set[str]:
    return {line.split()[-1] for line in Path(f"/proc/{pid}/maps").read_text().splitlines() if PORT in line}


def test_no_process_of_the_graph_opens_a_shared_memory_port(start_mission, probe):
    m = start_mission()
    assert m.state is not None  # the graph talks: the plan and the stream came
    pids = {name: proc.pid for name, proc in m.graph.procs}
    assert len(pids) == 4
    for name, pid in pids.items():
        assert shm_ports(pid) == set(), name
    assert shm_ports(os.getpid()) == set(), "the test's own participant"


def test_a_kill_9_of_a_node_leaves_none_of_its_shared_memory_files_behind(start_mission):
    """Fast DDS still creates its transport's segment (no port): a clean exit removes it, a
    ``kill -9`` would leave 0.5 MB in /dev/shm per killed process; ``ProcessGroup.kill``
    removes what the killed process had mapped."""
    from mission_manager.demo.processes import shm_files

    m = start_mission()
    files = shm_files(m.graph.get("distance_computer").pid)
    assert files and all(f.exists() for f in files)
    m.graph.kill("distance_computer")
    assert not any(f.exists() for f in files)


def test_a_raw_kill_9_leaves_the_segment_behind():
    """What ``ProcessGroup.kill`` cleans up: without it the files of a killed participant stay."""
    from mission_manager.demo.processes import remove_shm, shm_files

    code = "import rclpy, time; rclpy.init(); n = rclpy.create_node('bare'); time.sleep(30)"
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.monotonic() + 20.0
        while not shm_files(proc.pid) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        files = shm_files(proc.pid)
        assert files, "the participant maps its transport's segment"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert all(f.exists() for f in files)
    remove_shm(files)
    assert not any(f.exists() for f in files)


def test_without_the_profile_a_participant_opens_one():
    env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    code = "import rclpy, time; rclpy.init(); n = rclpy.create_node('bare'); time.sleep(30)"
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 20.0
        while not shm_ports(proc.pid) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert shm_ports(proc.pid), "rmw_fastrtps on LOCALHOST opens a shared-memory port without the profile"
    finally:
        proc.send_signal(signal.SIGINT)  # a clean exit removes its port (a kill -9 would leave it)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
