"""Demo profile: where the wall time of `mission-demo` goes, per process (CPU % of one core over
the flight), and the simulated speed-up reached.

    python bench/bench_demo.py [CONFIG] [--demo PATH/TO/mission-demo] [--out DIR]

It runs the demo as a subprocess (any checkout's `mission-demo`, so a before/after comparison
runs both on the same machine), samples /proc every second for the demo's process tree, and
prints a markdown table. Results of this machine: bench/demo_profile.md.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import tempfile
import threading
import time
from pathlib import Path

TICKS = os.sysconf("SC_CLK_TCK")
ROOT = Path(__file__).resolve().parents[1]


def children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def tree(pid: int) -> list[int]:
    todo, seen = [pid], []
    while todo:
        p = todo.pop()
        seen.append(p)
        todo += children(p)
    return seen


def name_of(pid: int) -> str:
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "?"
    for part in cmd:
        text = part.decode(errors="replace")
        if "/lib/mission_manager/" in text:
            return text.rsplit("/", 1)[1]
    return Path(cmd[0].decode(errors="replace")).name if cmd and cmd[0] else "?"


def cpu(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / TICKS


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", default=str(ROOT / "config" / "mission.yaml"))
    parser.add_argument("--demo", default=str(ROOT / "install/mission_manager/lib/mission_manager/mission-demo"))
    parser.add_argument("--out", default=None)
    parser.add_argument("--speed-up", default=None)
    args = parser.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_demo_"))
    cmd = [args.demo, args.config, "--out", str(out)] + (["--speed-up", args.speed_up] if args.speed_up else [])
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    used: dict[int, tuple[str, float, float]] = {}  # pid -> (name, first cpu, last cpu)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    while proc.poll() is None:
        for pid in tree(proc.pid):
            c = cpu(pid)
            name, first, _ = used.get(pid, (name_of(pid), c, c))
            used[pid] = (name, first, c)
        time.sleep(1.0)
    wall = time.monotonic() - start
    reader.join(timeout=5)
    lines = [line.rstrip() for line in lines]
    flight = [line for line in lines if re.match(r"(tau|sim) +\d", line)]
    per_name: dict[str, float] = {}
    for name, first, last in used.values():
        per_name[name] = per_name.get(name, 0.0) + last - first
    print(
        f"`{' '.join(Path(c).name if i == 0 else c for i, c in enumerate(cmd))}`: exit {proc.returncode}, {wall:.0f} s wall"
    )
    if flight:
        print(f"first / last progress lines: `{flight[0]}` / `{flight[-1]}`")
    print("\n| process | CPU s | % of one core over the run |\n|---|---|---|")
    for name, seconds in sorted(per_name.items(), key=lambda kv: -kv[1]):
        if seconds > 0.05:
            print(f"| {name} | {seconds:.1f} | {100 * seconds / wall:.0f} |")
    print(f"| total | {sum(per_name.values()):.1f} | {100 * sum(per_name.values()) / wall:.0f} (2 cores = 200) |")
    return proc.returncode


if __name__ == "__main__":
    raise SystemExit(main())
