"""report.md and figures of a demo run, in the layout of the paper's tables I-IV and Figs. 5-6."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon as PolygonPatch

from ..monitor.grid import CameraModel, rectangle


def _tables(run: dict) -> str:
    insp = run.get("inspection") or {}
    steady = run.get("inspection_offsets")
    rows = [
        "## Surveillance (the paper's Tables I / III)",
        "",
        "| UAVs | L (m) | l_i (m) | GSD (mm/px) | Alt (m) | ΣDist (km) | ΣTime (h), d / cruise | trajectory (h) |",
        "|---|---|---|---|---|---|---|---|",
        f"| {run['fleet_size']} | {run['coverage_length_m']:.2f} | {run['per_agent_length_m']:.2f} | {run['gsd_m'] * 1000:.2f} | "
        f"{run['altitude_m']:.2f} | {run['path_length_m'] / 1000:.2f} | {run['paper_time_s'] / 3600:.2f} | "
        f"{run['trajectory_duration_s'] / 3600:.2f} |",
        "",
    ]
    if insp.get("accepted") and steady:
        lengths = np.asarray(steady["coverage_lengths"])
        gsd = np.asarray(steady["gsd"])
        assigned = np.asarray(steady["assigned"], dtype=bool)
        ua = ", ".join(f"{v:.2f}" for v in lengths[~assigned])
        ug = ", ".join(f"{v * 1000:.2f}" for v in gsd[~assigned])
        rows += [
            "## Inspection (the paper's Tables II / IV), as flown (formation/offsets at steady state)",
            "",
            "| ΣUAV assigned | assigned l_i (m) | assigned GSD (mm/px) | unassigned l_i (m) | unassigned GSD (mm/px) |",
            "|---|---|---|---|---|",
            f"| {int(assigned.sum())} | {lengths[assigned].mean():.2f} | {gsd[assigned].mean() * 1000:.2f} | {ua} | {ug} |",
            "",
            f"Request at mission time {insp['mission_time_s']:.0f} s on lane {insp['lane']}: centre "
            f"({insp['center'][0]:.1f}, {insp['center'][1]:.1f}) m, l_insp = {insp['length']:.1f} m, "
            f'agents {insp["assigned_ids"]}. Service answer: "{insp["message"]}".',
            "",
        ]
    elif insp:
        rows += ["## Inspection", "", f'Request rejected: "{insp.get("message", "")}"', ""]
    return "\n".join(rows)


def _coverage(run: dict) -> str:
    m = run["monitor"]
    rows = [
        "## Coverage, measured by the independent monitor (simulated poses + camera model only)",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| polygon area | {m['polygon_area_m2'] / 1e6:.3f} km² (raster cell {m['cell_m']:.2f} m) |",
        f"| imaged | {m['imaged_fraction'] * 100:.3f} % |",
        f"| gap area | {m['gap_area_m2']:.1f} m² ({m['gap_fraction'] * 100:.4f} %) |",
        f"| imaged at ≤ surveillance GSD {m['required_gsd_m'] * 1000:.2f} mm/px | {m['area_at_required_gsd_fraction'] * 100:.3f} % |",
        f"| simultaneous overlap (max / mean over instants) | {m['overlap_max_m2']:.1f} m² / {m['overlap_mean_m2']:.1f} m² |",
    ]
    for insp in m.get("inspections", []):
        rows.append(
            f"| inspection {insp['id']}: area imaged at ≤ {insp['inspection_gsd_m'] * 1000:.2f} mm/px | "
            f"{insp['inspection_fraction_at_gsd'] * 100:.3f} % of {insp['inspection_area_m2']:.0f} m² |"
        )
    rows += [
        "",
        f"Leader dense check: max speed {run['max_speed_mps']:.3f} m/s, max acceleration {run['max_acceleration_mps2']:.3f} m/s². "
        f"Wall time {run['wall_time_s']:.0f} s at up to {run['speed_up']:g}x real time.",
        "",
    ]
    return "\n".join(rows)


def _figures(out: Path, run: dict) -> list[str]:
    data = np.load(out / "monitor.npz")
    poly = data["polygon"]
    n = run["fleet_size"]
    tracks = [data[f"uav_{i}"] for i in range(1, n + 1)]
    leader = np.asarray(run["leader"])
    insp = run.get("inspection") or {}
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.add_patch(PolygonPatch(poly / 1000, closed=True, fill=False, lw=2, ec="k", label="surveillance area"))
    camera = CameraModel(
        run["camera"]["horizontal_fov"], run["camera"]["vertical_fov"], run["camera"]["image_width_px"]
    )
    for i, tr in enumerate(tracks):
        if len(tr) == 0:
            continue
        ax.plot(tr[:, 1] / 1000, tr[:, 2] / 1000, lw=0.5, color=plt.cm.viridis(i / max(n - 1, 1)))
        step = max(1, len(tr) // 150)
        for _t, x, y, z, yaw in tr[::step]:
            length, width = camera.footprint(z)
            ax.add_patch(
                PolygonPatch(rectangle(x, y, yaw, length, width) / 1000, closed=True, alpha=0.15, lw=0, fc="tab:blue")
            )
    ax.plot(leader[:, 0] / 1000, leader[:, 1] / 1000, "r--", lw=0.8, label="virtual leader")
    if insp.get("accepted"):
        sq = rectangle(insp["center"][0], insp["center"][1], run["lane_axis_yaw"], insp["length"], insp["length"])
        ax.add_patch(PolygonPatch(sq / 1000, closed=True, fill=False, ec="tab:orange", lw=2, label="inspection area"))
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_title("Leader and agent paths, camera footprints")
    ax.legend(loc="upper right", fontsize=8)
    ax.autoscale_view()
    fig.tight_layout()
    fig.savefig(out / "paths.png", dpi=130)
    plt.close(fig)

    start = run["mission_start_s"]
    log = run.get("altitude_log") or []
    insp_t = [t for t, mode, _ in log if mode == 2]
    span = (min(insp_t), max(insp_t)) if insp_t else None
    _altitude_plot(out / "altitude.png", tracks, start, None, span, "Altitude of every UAV (simulated)")
    if span is None:
        return ["paths.png", "altitude.png"]
    window = (span[0] - 60.0, span[1] + 90.0)
    _altitude_plot(out / "altitude_inspection.png", tracks, start, window, span, "The inspection dip")
    return ["paths.png", "altitude.png", "altitude_inspection.png"]


def _altitude_plot(
    path: Path,
    tracks: list[np.ndarray],
    start: float,
    window: tuple[float, float] | None,
    span: tuple[float, float] | None,
    title: str,
) -> None:
    """Altitude against mission time of every track, the inspection span shaded."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    n = len(tracks)
    for i, tr in enumerate(tracks):
        t = tr[:, 0] - start if len(tr) else np.zeros(0)
        sel = np.ones(len(t), bool) if window is None else (t >= window[0]) & (t <= window[1])
        ax.plot(
            t[sel], tr[sel, 3] if len(tr) else t, lw=1, label=f"uav {i + 1}", color=plt.cm.viridis(i / max(n - 1, 1))
        )
    if span is not None:
        ax.axvspan(*span, color="tab:orange", alpha=0.15, label="inspection")
    ax.set_xlabel("mission time (s)")
    ax.set_ylabel("altitude (m)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def write(out: Path, run: dict) -> Path:
    figures = _figures(out, run)
    text = [f"# Mission report: {Path(run['config']).name}", "", _tables(run), _coverage(run), "## Figures", ""]
    text += [f"![{f}]({f})" for f in figures]
    path = out / "report.md"
    path.write_text("\n".join(text) + "\n")
    return path
