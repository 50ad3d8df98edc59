"""Top-down trajectory plots of races: track, borders, obstacles, each vehicle's path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from agents.runs.races import RaceResult
from cosim.scene.rectangles import rectangle_corners
from cosim.scene.track import Track

PAPER_COLOURS = {"blue": "#1f5fd6", "red": "#d62728"}
JUMP_SLACK_M = 3.0  # a step longer than twice the speed times dt plus this is a respawn [m]
OVERVIEW_PAD_M = 10.0  # margin around the track in the overview [m]
FIG_HEIGHT_IN = 6.5
PALETTE = ["#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]


def vehicle_colours(
    names: list[str], overrides: dict[str, str | None] | None = None
) -> dict[str, str]:
    """Blue and red AVs as in the paper, then a palette; scenario colours win."""
    out, k = {}, 0
    for n in names:
        if overrides and overrides.get(n):
            out[n] = str(overrides[n])
        elif n in PAPER_COLOURS:
            out[n] = PAPER_COLOURS[n]
        else:
            out[n] = PALETTE[k % len(PALETTE)]
            k += 1
    return out


def draw_track(ax, track: Track) -> None:
    """Borders (solid), lane divider (dashed), start (green) and finish (black) lines."""
    for border in (track.right_border, track.left_border):
        ax.plot(border[:, 0], border[:, 1], color="0.15", lw=1.2)
    ax.plot(track.reference[:, 0], track.reference[:, 1], color="0.6", lw=0.8, ls="--")
    for s, colour in ((track.start_s_m, "tab:green"), (track.finish_s_m, "black")):
        x0, y0, x1, y1 = track.line_across(s)
        ax.plot([x0, x1], [y0, y1], color=colour, lw=2.5)


def path_with_breaks(traj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y of a trajectory (T, >= 3: time, x, y, ...) with NaN where the vehicle jumped (a
    respawn after a crash), so that a plot breaks the line there instead of drawing one
    straight back to the start."""
    if len(traj) < 2:
        return traj[:, 1].copy(), traj[:, 2].copy()
    step = np.hypot(np.diff(traj[:, 1]), np.diff(traj[:, 2]))
    dt = np.maximum(np.diff(traj[:, 0]), 1e-6)
    speed = traj[:, 4] if traj.shape[1] > 4 else np.zeros(len(traj))
    reach = 2.0 * np.maximum(speed[:-1], speed[1:]) * dt + JUMP_SLACK_M
    cut = np.flatnonzero(step > reach) + 1
    x = np.insert(traj[:, 1].astype(float), cut, np.nan)
    y = np.insert(traj[:, 2].astype(float), cut, np.nan)
    return x, y


def overview_width_in(track: Track, height_in: float) -> float:
    """Width [in] of the overview panel that shows the whole track at equal aspect."""
    pts = np.concatenate([track.right_border, track.left_border])
    dx, dy = np.ptp(pts, axis=0) + 2.0 * OVERVIEW_PAD_M
    return float(np.clip(height_in * dx / max(dy, 1e-6), 3.0, 16.0))


def draw_boxes(ax, boxes: np.ndarray, alpha: float = 1.0) -> None:
    """Static obstacles as grey rectangles."""
    if len(boxes) == 0:
        return
    for c in rectangle_corners(*np.asarray(boxes).T):
        ax.add_patch(Polygon(c, closed=True, fc="0.45", ec="0.1", alpha=alpha, lw=0.6))


def plot_trajectories(
    track: Track,
    results: list[RaceResult],
    path: Path,
    *,
    colours: dict[str, str] | None = None,
    title: str = "",
) -> Path:
    """Write a PNG: the whole track with every race's paths, and a zoom on race 1's boxes."""
    if not results:
        raise ValueError("no races to plot")
    names = [rec.vehicle for rec in results[0].records]
    colours = colours or vehicle_colours(names)
    w_over, w_zoom = overview_width_in(track, FIG_HEIGHT_IN - 1.0), 6.0
    fig, (ax, zoom) = plt.subplots(
        1,
        2,
        figsize=(w_over + w_zoom + 1.5, FIG_HEIGHT_IN),
        gridspec_kw={"width_ratios": [w_over, w_zoom]},
    )
    alpha = max(0.15, 1.0 / max(1, len(results)) ** 0.5)
    for axis in (ax, zoom):
        draw_track(axis, track)
    for r in results:
        draw_boxes(ax, r.obstacles, alpha=min(1.0, alpha + 0.2))
        for name, tr in r.trajectories.items():
            if len(tr):
                ax.plot(*path_with_breaks(tr), color=colours[name], lw=0.9, alpha=alpha)
    first = results[0]
    draw_boxes(zoom, first.obstacles)
    for name, tr in first.trajectories.items():
        if len(tr):
            zoom.plot(*path_with_breaks(tr), color=colours[name], lw=1.6, label=name)
    if len(first.obstacles):
        cx, cy = first.obstacles[:, 0].mean(), first.obstacles[:, 1].mean()
        span = max(40.0, float(np.ptp(first.obstacles[:, :2], axis=0).max()) + 30.0)
    else:
        mid = track.reference[len(track.reference) // 2]
        cx, cy, span = float(mid[0]), float(mid[1]), 80.0
    zoom.set_xlim(cx - span / 2, cx + span / 2)
    zoom.set_ylim(cy - span / 4, cy + span / 4)
    zoom.set_title("race 1, obstacle section")
    zoom.legend(loc="upper left")
    # equal aspect: the overview panel is sized to the track, and what is left over goes to
    # the data limits (never to a strip of white beside the axes)
    ax.margins(0.03)
    ax.set_aspect("equal", adjustable="datalim")
    zoom.set_aspect("equal")
    for axis in (ax, zoom):
        axis.set_xlabel("x [m]")
        axis.set_ylabel("y [m]")
    ax.set_title(title or f"{len(results)} races")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
