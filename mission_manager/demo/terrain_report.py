"""The terrain part of a demo run's report (SPEC section 14): the ground, every UAV's height above
it and its ground GSD along the flight, measured from the simulated poses with the coverage
monitor's own ground model (``monitor.ground``: the same DEM, none of the planner's placement).

``summary`` runs once after the flight (run.json's ``terrain`` and ``terrain.npz``); ``draw``
makes ``terrain.png`` from them; ``section`` is the report's text.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon as PolygonPatch

from ..core.planning.plan import ground_following
from ..core.trajectory.ground import ground_caps, ground_slowdowns, segment_slopes
from ..monitor.ground import Ground


def summary(cfg, tracks: list[np.ndarray], waypoints: np.ndarray, frame: str, out: Path) -> dict | None:
    """Per UAV, from its simulated poses (t, x, y, z, yaw) over the DEM: the lowest and highest
    height above the ground under it and the coarsest ground GSD (its footprint across track,
    cast on the ground, over the image width); and where the ground slows the leader on the
    published ``waypoints`` (``trajectory.ground``). Writes ``terrain.npz`` (the series and the
    ground) for the figure; None on flat ground."""
    terrain = cfg.geometry.terrain
    if terrain.flat:
        return None
    ground = Ground(terrain.x0, terrain.y0, terrain.step, terrain.heights)
    tan_half = 0.5 * cfg.camera.length_per_altitude
    width_px = cfg.camera.image_width_px
    series, agents = {}, []
    for i, tr in enumerate(tracks, start=1):
        if len(tr) == 0:
            agents.append({"agl_min_m": float("nan"), "agl_max_m": float("nan"), "gsd_max_m": float("nan")})
            continue
        t, x, y, z, yaw = tr.T
        agl = z - ground.height(x, y)
        right = np.stack([np.sin(yaw), -np.cos(yaw)], axis=1)
        k = len(t)
        reach = ground.reach(
            np.tile(x, 2), np.tile(y, 2), np.tile(z, 2), np.vstack([right, -right]), np.full(2 * k, tan_half)
        )
        gsd = (reach[:k] + reach[k:]) / width_px
        series[f"uav_{i}"] = np.column_stack([t, agl, gsd])
        agents.append(
            {
                "agl_min_m": float(agl.min()),
                "agl_max_m": float(agl.max()),
                "gsd_max_m": float(np.max(gsd[np.isfinite(gsd)])),
            }
        )
    np.savez_compressed(
        out / "terrain.npz", x0=terrain.x0, y0=terrain.y0, step=terrain.step, heights=terrain.heights, **series
    )
    follow = ground_following(cfg.geometry, frame)
    slopes = segment_slopes(waypoints, follow)
    caps = ground_caps(slopes, follow, cfg.trajectory)
    slow = ground_slowdowns(waypoints, slopes, caps, cfg.trajectory.cruise_speed)
    return {
        "file": getattr(terrain, "source", ""),
        "required_gsd_m": float(cfg.geometry.surveillance_gsd),
        "agents": agents,
        "slowdowns": [w.as_json() for w in slow],
    }


def draw(out: Path, run: dict) -> list[str]:
    """``terrain.png``: the ground under the area with every UAV's track, each UAV's height above
    the ground and its ground GSD against mission time."""
    terrain = run.get("terrain")
    if not terrain:
        return []
    data = np.load(out / "terrain.npz")
    monitor = np.load(out / "monitor.npz")
    poly = monitor["polygon"]
    n = run["fleet_size"]
    fig = plt.figure(figsize=(12, 7))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    h = data["heights"]
    xs = float(data["x0"]) + float(data["step"]) * np.arange(h.shape[1])
    ys = float(data["y0"]) + float(data["step"]) * np.arange(h.shape[0])
    lo, hi = poly.min(axis=0) - 100.0, poly.max(axis=0) + 100.0
    cols, rows = (xs >= lo[0]) & (xs <= hi[0]), (ys >= lo[1]) & (ys <= hi[1])
    filled = ax.contourf(xs[cols], ys[rows], h[np.ix_(rows, cols)], levels=20, cmap="terrain")
    fig.colorbar(filled, ax=ax, label="ground z in map (m)")
    ax.add_patch(PolygonPatch(poly, closed=True, fill=False, lw=2, ec="k"))
    for i in range(1, n + 1):
        tr = monitor[f"uav_{i}"]
        if len(tr):
            ax.plot(tr[:, 1], tr[:, 2], lw=0.7, color=plt.cm.viridis((i - 1) / max(n - 1, 1)), label=f"UAV {i}")
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title("The ground and every UAV's track")
    ax.legend(fontsize=7, loc="upper right")
    agl_ax, gsd_ax = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    for i in range(1, n + 1):
        key = f"uav_{i}"
        if key not in data.files:
            continue
        s = data[key]
        color = plt.cm.viridis((i - 1) / max(n - 1, 1))
        agl_ax.plot(s[:, 0], s[:, 1], lw=0.8, color=color, label=f"UAV {i}")
        gsd_ax.plot(s[:, 0], s[:, 2] * 1000, lw=0.8, color=color)
    env = run["envelope"]
    for bound in (env["min_altitude"], env["max_altitude"]):
        if bound > 0:
            agl_ax.axhline(bound, color="r", ls=":", lw=0.8)
    agl_ax.set_ylabel("height above ground (m)")
    agl_ax.set_title("Height above the ground under each UAV (simulated poses)")
    gsd_ax.axhline(terrain["required_gsd_m"] * 1000, color="r", ls="--", lw=0.8, label="required")
    gsd_ax.set_ylabel("ground GSD (mm/px)")
    gsd_ax.set_xlabel("simulated time (s)")
    gsd_ax.set_title("Ground GSD across track (footprint cast on the DEM)")
    gsd_ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "terrain.png", dpi=130)
    plt.close(fig)
    return ["terrain.png"]


def section(run: dict) -> str:
    """The report's terrain table: empty on flat ground."""
    terrain = run.get("terrain")
    if not terrain:
        return ""
    req = terrain["required_gsd_m"]
    rows = [
        "## Terrain (SPEC §14)",
        "",
        f"Ground: `{terrain['file']}`. Measured on the simulated poses with the monitor's own model of the DEM.",
        "",
        "| agent | height above ground (m) | coarsest ground GSD (mm/px) | vs required |",
        "|---|---|---|---|",
    ]
    for i, a in enumerate(terrain["agents"], start=1):
        rows.append(
            f"| {i} | {a['agl_min_m']:.1f}-{a['agl_max_m']:.1f} | {a['gsd_max_m'] * 1000:.3f} | "
            f"{(a['gsd_max_m'] / req - 1) * 100:+.2f} % |"
        )
    rows.append("")
    sp = run.get("setpoints_ground") or {}
    if sp:
        gap = sp.get("neighbour_gap_max_m")
        rows.append(
            f"The setpoints themselves (every tick of formation/offsets in surveillance, {sp['setpoints']} in all), their "
            f"footprints cast on the same DEM: ground footprint at most {(sp['ground_length_ratio_max'] - 1) * 100:+.4f} % "
            f"of the one asked for, neighbours' footprints {'meeting' if gap is not None and gap <= 1e-6 else 'apart'} "
            f"(largest gap {gap if gap is not None else float('nan'):.2e} m), {sp['agl_min_m']:.1f}-{sp['agl_max_m']:.1f} m "
            "above the ground. The vehicles differ from them by their tracking (the table above)."
        )
        rows.append("")
    slow = terrain.get("slowdowns") or []
    if slow:
        rows.append("Where the ground slows the leader (the plan's report, so no UAV climbs or descends too fast):")
        rows.append("")
        rows.append("| waypoints | from (m) | to (m) | speed (m/s) | steepest slope |")
        rows.append("|---|---|---|---|---|")
        for w in slow:
            rows.append(
                f"| {w['waypoints'][0]}-{w['waypoints'][1]} | ({w['from_xy'][0]:.0f}, {w['from_xy'][1]:.0f}) | "
                f"({w['to_xy'][0]:.0f}, {w['to_xy'][1]:.0f}) | {w['speed_mps']:.2f} | {w['slope'] * 100:.1f} % |"
            )
        rows.append("")
    return "\n".join(rows) + "\n"
