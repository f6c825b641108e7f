"""The README's table of the paper's scenarios, from the demo runs (out/<scenario>/run.json).

    python scripts/results_table.py [out]

Run `make demo SCENARIO=<name>` for every scenario first; the computed columns (L, l_i, GSD,
altitude, the inspection layouts) are also checked against the core by test/test_readme.py.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

SCENARIOS = ("scenario1_low", "scenario1_high", "scenario2", "scenario2_large")


def r2(x: float) -> str:
    """Two decimals, halves rounded up (the paper's 28.125 mm/px is printed 28.13)."""
    return f"{math.floor(x * 100.0 + 0.5 + 1e-9) / 100.0:.2f}"


def row(name: str, run: dict) -> str:
    insp = run["inspection"]
    ids = set(insp["assigned_ids"])
    gsd = insp["gsd"]
    width = run["camera"]["image_width_px"]
    assigned = [g for i, g in enumerate(gsd, start=1) if i in ids]
    unassigned = [g for i, g in enumerate(gsd, start=1) if i not in ids]
    m = run["monitor"]
    label = name
    return (
        f"| {label} | {run['coverage_length_m']:.0f} | {r2(run['per_agent_length_m'])} | {r2(run['gsd_m'] * 1000)} | "
        f"{r2(run['altitude_m'])} | {run['path_length_m'] / 1000:.2f} | {run['trajectory_length_m'] / 1000:.2f} | "
        f"{run['paper_time_s'] / 3600:.2f} | {r2(assigned[0] * width)} m / {r2(assigned[0] * 1000)} | "
        f"{r2(unassigned[0] * width)} m / {r2(unassigned[0] * 1000)} | {m['imaged_fraction'] * 100:.3f} % | "
        f"{m['gap_area_m2']:.0f} m² | {insp['coverage']['fraction_at_gsd'] * 100:.1f} % | {run['wall_time_s']:.0f} s |"
    )


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
    print(
        "| scenario | L (m) | l_i (m) | GSD (mm/px) | Alt (m) | ΣDist (km) | leader flown (km) | ΣTime (h) "
        "| assigned l_i / GSD | unassigned l_i / GSD | imaged | gap | inspection at its GSD | demo wall time |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in SCENARIOS:
        print(row(name, json.loads((out / name / "run.json").read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
