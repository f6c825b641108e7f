"""The figures of a demo run's report (paper Figs. 5-6 and the dropout's): the paths and
footprints over the area and its holes, the speeds, the altitudes, the ledger's coverage and the
re-fly. Drawn from the monitor's record (``monitor.npz``) and the run's summary."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon as PolygonPatch
from shapely.geometry import Polygon as ShapelyPolygon

from ..monitor.grid import CameraModel, rectangle


def draw(out: Path, run: dict) -> list[str]:
    """Draw every figure of ``run`` into ``out``; their file names, in the report's order."""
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
    _draw_holes(ax, run)
    if insp.get("accepted"):
        sq = rectangle(insp["center"][0], insp["center"][1], run["lane_axis_yaw"], insp["length"], insp["length"])
        ax.add_patch(PolygonPatch(sq / 1000, closed=True, fill=False, ec="tab:orange", lw=2, label="inspection area"))
    _save_map(fig, ax, "Leader and agent paths, camera footprints", out / "paths.png")

    figures = ["paths.png", "speed.png", "altitude.png"]
    if "frames_uav_1" in data.files:
        _frames_map(out / "frames.png", data, n, poly, run, insp)
        figures.append("frames.png")
    if run.get("sorties"):
        figures += _sortie_figures(out, run, poly, leader)
    if run.get("faults") or run.get("refly"):
        figures += _dropout_figures(out, run, tracks, poly)
    _speed_plot(out / "speed.png", run)
    taus = np.array([row[1] for row in run["speed_log"]]) if run["speed_log"] else np.zeros(0)
    times = np.array([row[0] for row in run["speed_log"]]) if run["speed_log"] else np.zeros(0)
    span = None
    if insp.get("accepted"):
        span = (insp["transition_start"], insp["far_edge_time"])
    _altitude_plot(out / "altitude.png", tracks, times, taus, None, span, "Altitude of every UAV (simulated)")
    if span is not None:
        window = (insp["transition_start"] - 60.0, insp["far_edge_time"] + 120.0)
        _altitude_plot(out / "altitude_inspection.png", tracks, times, taus, window, span, "The inspection dip")
        figures.append("altitude_inspection.png")
    return figures


def _frames_map(path: Path, data, n: int, poly: np.ndarray, run: dict, insp: dict) -> None:
    """Photo mode (SPEC section 13): every frame the monitor took, its footprint at the pose it
    was taken from (an inspection's lower UAVs' frames smaller and closer), one colour a UAV."""
    from matplotlib.collections import PolyCollection

    fig, ax = plt.subplots(figsize=(8, 7))
    ax.add_patch(PolygonPatch(poly / 1000, closed=True, fill=False, lw=2, ec="k", label="surveillance area"))
    for i in range(1, n + 1):
        rows = data[f"frames_uav_{i}"]
        if len(rows) == 0:
            continue
        shapes = [rectangle(x, y, yaw, across, along) / 1000 for _t, x, y, yaw, across, along in rows]
        color = plt.cm.viridis((i - 1) / max(n - 1, 1))
        ax.add_collection(PolyCollection(shapes, facecolors="none", edgecolors=[color], linewidths=0.3))
        ax.plot([], [], color=color, lw=1, label=f"UAV {i}: {len(rows)} frames")
    _draw_holes(ax, run)
    if insp.get("accepted"):
        sq = rectangle(insp["center"][0], insp["center"][1], run["lane_axis_yaw"], insp["length"], insp["length"])
        ax.add_patch(PolygonPatch(sq / 1000, closed=True, fill=False, ec="tab:orange", lw=2, label="inspection area"))
    _save_map(fig, ax, "Frames as taken (footprint outlines at the UAVs' poses)", path)


def _draw_holes(ax, run: dict) -> None:
    """Holes (no-fly red and hatched, with the margin dotted; no-care blue) and the cells."""
    for k, c in enumerate((run.get("cells") or {}).get("polygons", [])):
        label = "cells" if k == 0 else None
        ax.add_patch(PolygonPatch(np.asarray(c) / 1000, closed=True, fill=False, ec="0.5", lw=0.6, ls="-", label=label))
    seen = set()
    for h in run.get("holes", []):
        ring = np.asarray(h["ring"])
        no_fly = h["kind"] == "no_fly"
        label = None if h["kind"] in seen else ("no-fly hole" if no_fly else "no-care hole")
        seen.add(h["kind"])
        ax.add_patch(
            PolygonPatch(
                ring / 1000,
                closed=True,
                fill=no_fly,
                fc=(0.85, 0.1, 0.1, 0.25) if no_fly else "none",
                ec="tab:red" if no_fly else "tab:blue",
                hatch="xx" if no_fly else None,
                lw=1.5,
                ls="-" if no_fly else "--",
                label=label,
            )
        )
        if no_fly and run.get("hole_margin_m", 0.0) > 0.0:
            band = ShapelyPolygon(ring).buffer(run["hole_margin_m"])
            xy = np.asarray(band.exterior.coords)
            ax.plot(xy[:, 0] / 1000, xy[:, 1] / 1000, ":", color="tab:red", lw=0.8)


def _save_map(fig, ax, title: str, path: Path) -> None:
    """Finish and write a map figure (km, equal axes)."""
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    ax.autoscale_view()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _fault_time(run: dict) -> float | None:
    """The simulated time of the first fault (demo.faults count from the mission's start)."""
    times = [float(f.split()[2]) for f in run.get("faults", []) if len(f.split()) >= 3]
    start = run.get("mission_start_t")
    return min(times) + start if times and start is not None else None


def _dropout_figures(out: Path, run: dict, tracks: list[np.ndarray], poly: np.ndarray) -> list[str]:
    """The re-forming in the altitudes (simulated time around the first fault), the live
    coverage of the ledger, and the gaps with the re-fly's tracks."""
    names = []
    t_fault = _fault_time(run)
    n = len(tracks)
    if t_fault is not None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for i, tr in enumerate(tracks):
            sel = (tr[:, 0] >= t_fault - 60.0) & (tr[:, 0] <= t_fault + 240.0) if len(tr) else []
            if len(tr) and np.any(sel):
                ax.plot(tr[sel, 0], tr[sel, 3], lw=1, label=f"uav {i + 1}", color=plt.cm.viridis(i / max(n - 1, 1)))
        ax.axvline(t_fault, color="tab:red", lw=1, ls="--", label="fault")
        ax.set_xlabel("simulated time (s)")
        ax.set_ylabel("altitude (m)")
        ax.set_title("Re-forming after the dropout: the others climb to cover L between them")
        ax.legend(fontsize=7, ncol=4)
        fig.tight_layout()
        fig.savefig(out / "altitude_dropout.png", dpi=130)
        plt.close(fig)
        names.append("altitude_dropout.png")
    log = np.asarray(run.get("coverage_log") or np.zeros((0, 4)), dtype=float)
    if len(log):
        fig, ax = plt.subplots(figsize=(8, 3.2))
        ax.plot(log[:, 0], log[:, 1] * 100, lw=1, color="tab:blue", label="imaged (coverage/summary)")
        if t_fault is not None:
            ax.axvline(t_fault, color="tab:red", lw=1, ls="--", label="fault")
        refly_t = (run.get("refly") or {}).get("requested_t")
        if refly_t:
            ax.axvline(refly_t, color="tab:green", lw=1, ls="--", label="re-fly planned")
        ax.set_xlabel("simulated time (s)")
        ax.set_ylabel("imaged (%)")
        ax.set_title("Live coverage ledger")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "coverage_live.png", dpi=130)
        plt.close(fig)
        names.append("coverage_live.png")
    r = run.get("refly") or {}
    gaps = (r.get("gaps") or {}).get("polygons", [])
    if gaps:
        fig, ax = plt.subplots(figsize=(8, 7))
        ax.add_patch(PolygonPatch(poly / 1000, closed=True, fill=False, lw=2, ec="k", label="surveillance area"))
        for k, g in enumerate(gaps):
            ax.add_patch(
                PolygonPatch(
                    np.asarray(g) / 1000, closed=True, fc="tab:red", alpha=0.6, label="gaps" if k == 0 else None
                )
            )
        t0 = r.get("requested_t", math.inf)
        for i, tr in enumerate(tracks):
            sel = tr[:, 0] >= t0 if len(tr) else []
            if len(tr) and np.any(sel):
                ax.plot(tr[sel, 1] / 1000, tr[sel, 2] / 1000, lw=0.8, color=plt.cm.viridis(i / max(n - 1, 1)))
        _save_map(fig, ax, "Gaps after the mission and the re-fly's tracks", out / "refly.png")
        names.append("refly.png")
    return names


def _sortie_figures(out: Path, run: dict, poly: np.ndarray, leader: np.ndarray) -> list[str]:
    """The sorties on the map and the energy per UAV and sortie (SPEC section 12)."""
    split = run.get("split") or {}
    _sorties_map(out / "sorties.png", run["sorties"], run["trajectory_duration_s"], poly, leader, split)
    _energy_bars(out / "energy.png", run, split.get("planned") or [])
    return ["sorties.png", "energy.png"]


def _sorties_map(path: Path, sorties: list[dict], duration: float, poly, leader, split: dict) -> None:
    """The leader's path cut at every seam (where a sortie left the line), the landing spots."""
    colours = [plt.cm.tab20(k % 20) for k in range(len(sorties))]  # distinct up to 20 sorties
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.add_patch(PolygonPatch(poly / 1000, closed=True, fill=False, lw=2, ec="k", label="surveillance area"))
    taus = np.linspace(0.0, duration, len(leader))
    start = 0.0
    for k, s in enumerate(sorties):
        sel = (taus >= start) & (taus <= s["tau"])
        ax.plot(leader[sel, 0] / 1000, leader[sel, 1] / 1000, lw=1.2, color=colours[k], label=f"sortie {s['sortie']}")
        if np.any(sel) and s["tau"] < taus[-1]:
            x, y = leader[sel][-1]
            ax.plot(x / 1000, y / 1000, "o", ms=5, mfc="w", mec=colours[k])
        start = s["tau"]
    spots = np.asarray(split.get("home_spots") or np.zeros((0, 2)), dtype=float)
    if len(spots):
        ax.plot(spots[:, 0] / 1000, spots[:, 1] / 1000, "k^", ms=5, label="landing spots")
    _save_map(fig, ax, "Sorties: the leader's path by sortie, each seam circled", path)


def _energy_bars(path: Path, run: dict, planned: list[dict]) -> None:
    """What each battery gave per sortie: the capacity less what mission/state says is left on
    landing (the reports' estimate where a UAV reports, so a pack that drains fast shows; else
    the model's), the plan's figure where the sorties flown are the planned ones."""
    sorties = run["sorties"]
    left = np.array([s["energy_remaining_j"] for s in sorties], dtype=float)
    used = (run["battery_j"] - left) / 1000.0  # [sortie, uav] kJ
    n_sorties, n_uavs = used.shape
    plan = np.array([p["energy_j"] for p in planned], dtype=float) / 1000.0 if len(planned) == n_sorties else None
    fig, ax = plt.subplots(figsize=(8, 3.6))
    width = 0.8 / n_uavs
    for i in range(n_uavs):
        x = np.arange(n_sorties) + (i - (n_uavs - 1) / 2) * width
        ax.bar(x, used[:, i], width, color=plt.cm.viridis(i / max(n_uavs - 1, 1)), label=f"uav {i + 1}")
        if plan is not None:  # not after an early return: its sorties are not the planned ones
            ax.plot(x, plan[:, i], "_", color="k", ms=6, label="planned" if i == 0 else None)
    ax.axhline(run["battery_j"] / 1000, color="k", lw=1, label="battery")
    ax.axhline(run["usable_j"] / 1000, color="tab:red", lw=1, ls="--", label="usable (above the reserve)")
    ax.set_xticks(np.arange(n_sorties), [str(s["sortie"]) for s in sorties])
    ax.set_xlabel("sortie")
    ax.set_ylabel("energy used (kJ)")
    ax.set_title("Energy per UAV and sortie against the battery (mission/state on landing)")
    ax.set_ylim(0.0, 1.45 * run["battery_j"] / 1000)  # room above the battery's line for the legend
    ax.legend(fontsize=7, ncol=5, loc="upper center")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _speed_plot(path: Path, run: dict) -> None:
    """Leader speed as flown (r |sigma'|) against node time, the pause shaded."""
    log = np.asarray(run["speed_log"]) if run["speed_log"] else np.zeros((0, 4))
    fig, ax = plt.subplots(figsize=(8, 3.2))
    if len(log):
        t0 = log[0, 0]
        ax.plot(log[:, 0] - t0, log[:, 2], lw=1, color="tab:red", label="leader speed as flown")
        p = run.get("pause") or {}
        if "requested_t" in p and "resume_sent" in p:
            ax.axvspan(p["requested_t"] - t0, p["resume_sent"] - t0, color="tab:grey", alpha=0.25, label="pause")
            ax.set_xlim(max(0.0, p["requested_t"] - t0 - 30.0), p["resume_sent"] - t0 + 30.0)
    ax.set_xlabel("time since the first setpoint (s)")
    ax.set_ylabel("speed (m/s)")
    ax.set_title("Pause and resume: the mission clock ramps within the acceleration limit")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _altitude_plot(
    path: Path,
    tracks: list[np.ndarray],
    times: np.ndarray,
    taus: np.ndarray,
    window: tuple[float, float] | None,
    span: tuple[float, float] | None,
    title: str,
) -> None:
    """Altitude against mission time of every track (node time mapped to tau through the
    offsets' log), the inspection span shaded."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    n = len(tracks)
    for i, tr in enumerate(tracks):
        if len(tr) == 0 or len(times) < 2:
            continue
        t = np.interp(tr[:, 0], times, taus)
        sel = np.ones(len(t), bool) if window is None else (t >= window[0]) & (t <= window[1])
        sel &= tr[:, 0] <= times[-1]  # the first mission only (a re-fly's tau starts again)
        ax.plot(t[sel], tr[sel, 3], lw=1, label=f"uav {i + 1}", color=plt.cm.viridis(i / max(n - 1, 1)))
    if span is not None:
        ax.axvspan(*span, color="tab:orange", alpha=0.15, label="inspection (transition to far edge)")
    ax.set_xlabel("mission time τ (s)")
    ax.set_ylabel("altitude (m)")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
