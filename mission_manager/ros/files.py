"""Where the nodes keep files: $ROS_HOME/mission_manager (~/.ros when ROS_HOME is unset), the
place ROS 2 tools already use for a node's own data."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path


def mission_home() -> Path:
    return Path(os.environ.get("ROS_HOME") or Path.home() / ".ros") / "mission_manager"


def mission_file(value: str, name: str) -> Path | None:
    """A file parameter: '' = $ROS_HOME/mission_manager/<name>, 'none' = no file, else the path."""
    if value.lower() == "none":
        return None
    return Path(value).expanduser() if value else mission_home() / name


class LatestWriter:
    """Writes the newest text handed to it with ``submit`` (atomically) in a thread of its own,
    so a slow disk never holds the executor that streams and watches; texts handed over while
    one is being written are replaced by the newest (only the latest state matters), which is
    synced when any text it replaced asked to be. ``on_error`` is called (from that thread)
    with each OSError; ``flush`` waits until the newest text is written."""

    def __init__(
        self, path: Path, write: Callable[[Path, str, bool], None], on_error: Callable[[OSError], None]
    ) -> None:
        self._path, self._write, self._on_error = path, write, on_error
        for stale in path.parent.glob(f"{path.name}.*.tmp"):  # left by a process killed mid-write
            stale.unlink(missing_ok=True)
        self._pending: str | None = None
        self._sync = False
        self._busy = False
        self._cv = threading.Condition()
        threading.Thread(target=self._run, name="state-file", daemon=True).start()

    def submit(self, text: str, sync: bool = True) -> None:
        with self._cv:
            self._pending = text
            self._sync = self._sync or sync
            self._cv.notify_all()

    def flush(self, timeout: float = 5.0) -> bool:
        with self._cv:
            return self._cv.wait_for(lambda: self._pending is None and not self._busy, timeout)

    def _run(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: self._pending is not None)
                text, sync, self._pending, self._sync, self._busy = self._pending, self._sync, None, False, True
            try:
                self._write(self._path, text, sync)
            except OSError as exc:
                self._on_error(exc)
            with self._cv:
                self._busy = False
                self._cv.notify_all()
