"""Files written whole or not at all: the state file, the re-fly record, the monitor's results
(a reader that polls for one never sees half of it). Plain Python, so the planning core and the
independent monitor both take it from here."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: Path, data: str | bytes, sync: bool = True) -> None:
    """Write ``data`` (text as UTF-8, or bytes) atomically: a reader sees the old file or the new
    one, never half of one; with ``sync`` the new one is on the disk before it replaces the old
    one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data if isinstance(data, bytes) else data.encode("utf-8"))
            fh.flush()
            if sync:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
