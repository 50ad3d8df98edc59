"""The report's figures (PNG, matplotlib Agg): AV vs best human trajectories (paper
Figure 5), the summary of all experiments (Figure 6) and the V2V impairment sweep."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from agents.report import ResultSet
from agents.report.conditions import SafePoint, SweepPoint
from agents.runs.races import RaceResult
from agents.runs.stats import wilson_interval
from agents.viz.plots import draw_boxes, draw_track
from cosim.scene.track import Track

AV_COLOUR = "#d62728"  # paper Figure 5: the AV is the red line
HUMAN_COLOUR = "#1f5fd6"  # ... the best HDV the blue one
SHARP_CURVATURE = 1.0 / 30.0  # [1/m]: the turns panel shows where the lane bends tighter
MAX_PANEL_RATIO = 2.5  # a longer, flatter window is stretched sideways (and says so)


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110) -> Path:
    """Save a PNG (cropped to what is drawn, legends outside the axes included) through a
    temporary file and a rename; closes the figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
    return path


def _bbox(points: np.ndarray, pad_m: float) -> tuple[float, float, float, float]:
    lo, hi = points.min(axis=0) - pad_m, points.max(axis=0) + pad_m
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def turns_window(track: Track, pad_m: float = 8.0) -> tuple[float, float, float, float]:
    """x0, x1, y0, y1 [m] around the part of the track where lane 0 bends sharply
    (|curvature| above 1/30 m), or the middle third of a track without sharp turns."""
    sharp = np.abs(track.lane_curvature[0]) > SHARP_CURVATURE
    if sharp.any():
        s = track.s[sharp]
        sel = (track.s >= s.min() - 10.0) & (track.s <= s.max() + 10.0)
    else:
        n = len(track.s)
        sel = np.zeros(n, dtype=bool)
        sel[n // 3 : 2 * n // 3] = True
    return _bbox(track.reference[sel], pad_m)


def obstacles_window(
    track: Track, boxes: np.ndarray, margin_m: float = 30.0, pad_m: float = 8.0
) -> tuple[float, float, float, float]:
    """x0, x1, y0, y1 [m] around the road from `margin_m` before the first obstacle to
    `margin_m` after the last (the last 150 m of road without any)."""
    if len(boxes):
        s, _, _ = track.project(np.ascontiguousarray(np.asarray(boxes)[:, :2], dtype=np.float64))
        sel = (track.s >= float(np.min(s)) - margin_m) & (track.s <= float(np.max(s)) + margin_m)
    else:
        sel = track.s >= track.s[-1] - 150.0
    return _bbox(track.reference[sel], pad_m)


def _draw_paths(
    ax, av: RaceResult, human: RaceResult, av_name: str, human_name: str, labels: tuple[str, str]
) -> None:
    for race, name, colour, label in (
        (human, human_name, HUMAN_COLOUR, labels[1]),
        (av, av_name, AV_COLOUR, labels[0]),
    ):
        tr = race.trajectories.get(name)
        if tr is not None and len(tr):
            ax.plot(tr[:, 1], tr[:, 2], color=colour, lw=1.6, label=label)


def trajectory_figure(
    track: Track,
    av: RaceResult,
    human: RaceResult,
    path: Path,
    *,
    av_name: str,
    human_name: str,
    labels: tuple[str, str] = ("AV", "best human"),
    title: str = "",
) -> Path:
    """Two zoomed panels, (a) through the turns and (b) through the obstacles, of the AV's
    and the human's recorded paths (paper Figure 5a/5b)."""
    for race, name in ((av, av_name), (human, human_name)):
        if name not in race.trajectories:
            raise ValueError(f"race {race.race} has no recorded trajectory of {name!r}")
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    windows = (turns_window(track), obstacles_window(track, human.obstacles))
    names = ("(a) trajectories through the turns", "(b) trajectories through the obstacles")
    for ax, (x0, x1, y0, y1), name in zip(axes, windows, names, strict=True):
        draw_track(ax, track)
        draw_boxes(ax, human.obstacles)
        _draw_paths(ax, av, human, av_name, human_name, labels)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        stretch = max(1.0, round((x1 - x0) / (y1 - y0) / MAX_PANEL_RATIO, 1))
        ax.set_aspect(stretch)
        ax.set_title(name + (f" (lateral scale x{stretch:g})" if stretch > 1 else ""))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    handles, texts = axes[0].get_legend_handles_labels()
    fig.legend(handles, texts, loc="lower center", ncol=2)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, path)


def summary_figure(points: Sequence[SafePoint], path: Path, title: str = "") -> Path:
    """Bars per experiment: ours (safe share green, accidents red on top, 95 % Wilson
    error bar at the boundary) beside the paper's safe share (hatched)."""
    if not points:
        raise ValueError("no experiments to summarise")
    x = np.arange(len(points))
    w = 0.38
    safe = np.array([100.0 * p.safe / p.n if p.n else 0.0 for p in points])
    ci = np.array([wilson_interval(p.safe, p.n) for p in points]) * 100.0
    fig, ax = plt.subplots(figsize=(max(7.0, 1.2 * len(points) + 2), 5))
    ax.bar(x - w / 2, safe, w, color="#2ca02c", label="ours: safe")
    ax.bar(
        x - w / 2,
        100.0 - safe,
        w,
        bottom=safe,
        color="#d62728",
        alpha=0.75,
        label="ours: accident / failed",
    )
    ax.errorbar(
        x - w / 2,
        safe,
        yerr=np.maximum(0.0, [safe - ci[:, 0], ci[:, 1] - safe]),
        fmt="none",
        ecolor="black",
        capsize=4,
        lw=1.2,
        label="95 % CI",
    )
    paper = [p.paper for p in points]
    px = [xi + w / 2 for xi, v in zip(x, paper, strict=True) if v is not None]
    pv = [100.0 * v for v in paper if v is not None]
    if pv:
        ax.bar(px, pv, w, color="white", edgecolor="#2ca02c", hatch="//", label="paper: safe")
    for xi, p, s in zip(x, points, safe, strict=True):
        ax.text(xi - w / 2, 101.5, f"{s:.0f}%\nn={p.n}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x)
    ax.set_xticklabels([p.title for p in points], fontsize=8)
    ax.set_ylim(0, 118)
    ax.set_ylabel("share of laps / races [%]")
    ax.set_title(title or "Summary of all experiments (paper Figure 6)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def sweep_figure(
    points: Sequence[SweepPoint],
    path: Path,
    title: str = "Two-way V2V + caring under latency and packet loss",
) -> Path:
    """Accident rate against V2V latency (each cell's steps times its control step), one
    line per packet-loss level, with 95 % Wilson bands."""
    if not points:
        raise ValueError("no sweep cells to plot")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    losses = sorted({p.loss_prob for p in points})
    span_ms = max(p.latency_steps * p.step_length_s for p in points) * 1000.0 or 100.0
    for k, loss in enumerate(losses):
        pts = sorted((p for p in points if p.loss_prob == loss), key=lambda p: p.latency_steps)
        # lines side by side (+-1 % of the axis) so that equal ones stay visible
        dodge = (k - (len(losses) - 1) / 2) * 0.01 * span_ms
        lat = np.array([p.latency_steps * p.step_length_s * 1000.0 for p in pts]) + dodge
        r = np.array([100.0 * p.accidents / p.races for p in pts])
        ci = np.array([wilson_interval(p.accidents, p.races) for p in pts]) * 100.0
        (line,) = ax.plot(lat, r, marker="o", label=f"loss {100 * loss:.0f} %")
        ax.fill_between(lat, ci[:, 0], ci[:, 1], color=line.get_color(), alpha=0.12)
    ax.set_xlabel("V2V latency [ms]")
    ax.set_ylabel("accident rate [%]")
    ax.set_ylim(0, 100)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def figure5(out: Path, matrix_file: Path, rs: ResultSet) -> tuple[Path | None, str]:
    """Paper Figure 5 from an evaluation: race again, recorded, the best human's fastest
    clean lap (cell `solo_humans`) and the solo AV (`stage1_blue_solo`) on the same race
    seed, so the same start and obstacle layout, and draw both. `matrix_file` is the
    evaluated matrix (its cells rebuild the scenarios). Returns (PNG or None, a note)."""
    from agents.evaluation.engine import matrix_cells, rerun_race
    from agents.report.human_tables import best_participant
    from agents.report.tables import human_record

    cells = matrix_cells(matrix_file)
    if "solo_humans" not in cells or "stage1_blue_solo" not in cells:
        return None, "It needs the cells `solo_humans` and `stage1_blue_solo`."
    best = best_participant(rs, "solo_humans")
    if best is None or best.best_race is None:
        return None, "No participant finished a clean lap."
    race = best.best_race
    rec = human_record(race)
    hcell, acell = cells["solo_humans"], cells["stage1_blue_solo"]
    hres, track, _ = rerun_race(hcell, race.seed, race.race)
    ares, _, acfg = rerun_race(acell, race.seed, race.race, like=hcell)
    av = next(v.name for v in acfg.vehicles if v.kind == "av")
    lap_h = next(r.lap_time_s for r in hres.records if r.vehicle == rec["vehicle"])
    lap_a = next(r.lap_time_s for r in ares.records if r.vehicle == av)
    note = (
        f"Best human: participant {best.number} ({best.skill}), fastest clean lap "
        f"{rec['lap_time_s']:.2f} s (race {race.race + 1}, seed {race.seed}); the AV "
        f"(`stage1_blue_solo`, {av}) raced on the same start and obstacle layout: "
        + (f"{lap_a:.2f} s." if lap_a is not None else "did not finish.")
    )
    if lap_h is None or abs(lap_h - float(rec["lap_time_s"])) > 0.05:
        note += f" (The recorded rerun of the human's lap gave {lap_h} s.)"
    png = trajectory_figure(
        track,
        ares,
        hres,
        out / "figures" / "figure5_trajectories.png",
        av_name=av,
        human_name=rec["vehicle"],
        labels=(f"AV ({av})", f"best human (participant {best.number})"),
        title="AV vs best human driver (paper Figure 5)",
    )
    return png, note
