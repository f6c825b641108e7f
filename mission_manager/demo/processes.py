"""Start the project's executables the way `ros2 run` does and stop them (SIGINT, then SIGKILL
of the process group): shared by mission-demo, the DDS tests and the benchmarks. Every process
gets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, the caller's ROS_DOMAIN_ID and, unless the caller
chose otherwise, Fast DDS's data on UDP over loopback, no shared-memory port (``PROFILE``)."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import time
from collections.abc import Iterable, MutableMapping
from pathlib import Path

#: The Fast DDS profile of every process started here (FASTRTPS_DEFAULT_PROFILES_FILE): user
#: data on UDP over loopback, no shared-memory port. ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST makes
#: rmw_fastrtps replace the builtin transports by a shared-memory and a UDP one (so
#: FASTDDS_BUILTIN_TRANSPORTS does not reach them), and a ``kill -9`` leaves the shared-memory
#: ports behind: a participant restarted onto its predecessor's port may never hear the others
#: (eProsima/Fast-DDS#5053, #4728). The fault tests and the demo's faults kill on purpose.
PROFILE = "fastdds_udp_localhost.xml"


def dds_profile() -> Path:
    """The installed profile (share/mission_manager/config)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("mission_manager")) / "config" / PROFILE


def keep_local(env: MutableMapping[str, str]) -> None:
    """Set in ``env`` what keeps DDS on this machine: localhost-only discovery and, unless the
    caller chose a profile, ``PROFILE`` (no shared-memory port). The demo's processes and the test
    process itself (conftest) take it from here."""
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(dds_profile()))


def environment(log_dir: Path | None = None, domain: int | None = None) -> dict[str, str]:
    """The environment of a run: localhost-only discovery, a domain of its own, logs here."""
    env = os.environ.copy()
    keep_local(env)
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(10, 99)))
    if log_dir is not None:
        env["ROS_HOME"] = str(log_dir / "ros")
    return env


def executable(name: str, package: str = "mission_manager") -> Path:
    """What `ros2 run <package> <name>` executes: <prefix>/lib/<package>/<name>."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / name


SHM = Path("/dev/shm")


def shm_files(pid: int) -> set[Path]:
    """The Fast DDS shared-memory files process ``pid`` maps (its transport's segment, 0.5 MB,
    which Fast DDS creates even with no shared-memory port open; a port if one is), each with
    the lock file beside it: a ``kill -9`` leaves them all behind."""
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return set()
    mapped = {Path(line.split()[-1]) for line in maps.splitlines() if f" {SHM}/fastrtps_" in line}
    return mapped | {f.with_name(f.name + "_el") for f in mapped}


def remove_shm(files: Iterable[Path]) -> None:
    """Remove the shared-memory files of a killed process (the names only: a mapping another
    process still holds stays valid)."""
    for f in files:
        if f.parent == SHM and f.name.startswith("fastrtps_"):
            f.unlink(missing_ok=True)


class ProcessGroup:
    """Processes started for one run, each in a session of its own (so ``kill`` reaches every
    child), logged to <log_dir>/<name>.log."""

    def __init__(self, log_dir: Path, env: dict[str, str] | None = None) -> None:
        self.log_dir = log_dir
        self.env = env if env is not None else os.environ.copy()
        self.procs: list[tuple[str, subprocess.Popen]] = []
        log_dir.mkdir(parents=True, exist_ok=True)

    def start(
        self,
        name: str,
        params: Path | None = None,
        ros_args: Iterable[str] = (),
        argv: Iterable[str] = (),
        exe: Path | None = None,
        log_name: str | None = None,
    ) -> subprocess.Popen:
        cmd = [str(exe or executable(name)), *argv, "--ros-args"]
        if params is not None:
            cmd += ["--params-file", str(params)]
        for a in ros_args:
            cmd += ["-p", a]
        log = open(self.log_dir / f"{log_name or name}.log", "a")  # closed with the process
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True)
        self.procs.append((name, proc))
        return proc

    def get(self, name: str) -> subprocess.Popen:
        return [p for n, p in self.procs if n == name][-1]

    def alive(self) -> dict[str, bool]:
        out: dict[str, bool] = {}
        for name, proc in self.procs:
            out[name] = proc.poll() is None  # the newest process of a name wins
        return out

    def dead(self) -> list[str]:
        return [name for name, ok in self.alive().items() if not ok]

    def log(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text()

    def kill(self, name: str) -> None:
        """kill -9 of the process group of ``name`` (a real fault), and reap it; then remove the
        Fast DDS shared-memory files it had open, which only a clean exit removes (``shm_files``)."""
        proc = self.get(name)
        left = shm_files(proc.pid)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        remove_shm(left)

    def stop(self, timeout: float = 5.0) -> None:
        for _, proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout
        for _, proc in self.procs:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
