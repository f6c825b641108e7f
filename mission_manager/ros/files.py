"""Where the nodes keep files: $ROS_HOME/mission_manager (~/.ros when ROS_HOME is unset), the
place ROS 2 tools already use for a node's own data."""

from __future__ import annotations

import os
from pathlib import Path


def mission_home() -> Path:
    return Path(os.environ.get("ROS_HOME") or Path.home() / ".ros") / "mission_manager"


def mission_file(value: str, name: str) -> Path | None:
    """A file parameter: '' = $ROS_HOME/mission_manager/<name>, 'none' = no file, else the path."""
    if value.lower() == "none":
        return None
    return Path(value).expanduser() if value else mission_home() / name
