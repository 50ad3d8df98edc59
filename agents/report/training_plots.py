"""Training curves of a `coopdrive train --out DIR` folder (paper Figure A.5).

Per stage (``DIR/<stage>/episodes.csv``, one row per finished training episode): the
episode reward against environment steps with a trailing rolling mean over episodes,
the evaluations' crash-free share (``evals.csv``) on a second axis, and the mean
per-episode contribution of each reward term (`cosim.rewards.TERMS`) in bins of steps,
stacked (positive terms up, negative down).

The x axis counts every environment step from the start of the stage: the imitation
(DAgger) warm-up first (shaded; its episodes from ``imitation_episodes.csv``), then PPO,
so that a policy that already drives when PPO starts does not read as RL from scratch.
The imitation's step count comes from ``imitation.csv``, else ``manifest.json`` or
``state.json``; where none says it (older logs) the figure says so and its x axis is PPO
steps only. The shipped point (the kept weights, ``manifest.json`` ``evaluation``) is
marked.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter

from agents.report import ReportError
from agents.report.figures import save_figure
from cosim.rewards import TERMS

DEFAULT_WINDOW = 50  # episodes in the rolling mean
DEFAULT_BINS = 20  # step bins of the stacked reward terms


def rolling_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over the last `window` values (fewer at the start): out[i] is the
    mean of values[max(0, i - window + 1) : i + 1]."""
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1:
        raise ValueError(f"values must be 1-D, got shape {v.shape}")
    c = np.concatenate([[0.0], np.cumsum(v)])
    i = np.arange(1, len(v) + 1)
    lo = np.maximum(0, i - window)
    return (c[i] - c[lo]) / (i - lo)


@dataclass
class StageCurves:
    """One stage's episodes: steps, rewards, term sums and the evaluations."""

    name: str
    timesteps: np.ndarray  # (E,) PPO steps when each episode ended
    reward: np.ndarray  # (E,) episode reward
    terms: dict[str, np.ndarray]  # term -> (E,) per-episode sum
    eval_steps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    eval_crash_free: np.ndarray = field(default_factory=lambda: np.zeros(0))
    imitation_steps: int | None = None  # env steps of the warm-up; None: not recorded
    imitation_source: str = ""  # which file said it
    imitation_x: np.ndarray = field(default_factory=lambda: np.zeros(0))  # its episodes
    imitation_reward: np.ndarray = field(default_factory=lambda: np.zeros(0))
    shipped_x: float | None = None  # x of the kept weights' evaluation (None: unknown)
    shipped_crash_free: float | None = None

    @property
    def offset(self) -> int:
        """Steps before PPO's step 0 on the x axis (0 when the imitation is unknown)."""
        return self.imitation_steps or 0


def _natural(name: str) -> list[object]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def stage_folders(folder: Path) -> list[Path]:
    """The stage folders of a training output (those holding episodes.csv), in natural
    order; ReportError with one line if there is none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ReportError(f"{folder}: not a folder (expected a `coopdrive train --out` folder)")
    dirs = sorted((p.parent for p in folder.glob("*/episodes.csv")), key=lambda p: _natural(p.name))
    if not dirs:
        raise ReportError(
            f"{folder}: no */episodes.csv (expected a `coopdrive train --out` folder)"
        )
    return dirs


def _floats(rows: list[dict[str, str]], col: str, path: Path) -> np.ndarray:
    try:
        return np.array([float(r[col]) if r.get(col) not in (None, "") else 0.0 for r in rows])
    except ValueError as err:
        raise ReportError(f"{path}: column {col!r}: {err}") from None


def _json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    except (OSError, ValueError) as err:
        raise ReportError(f"{path}: not readable JSON ({err})") from None
    return data if isinstance(data, dict) else {}


def imitation_steps(stage_dir: Path) -> tuple[int | None, str]:
    """The env steps of a stage's imitation warm-up and where that was read: the
    per-iteration log, the manifest, the run state; (None, "") if no file records it."""
    log = stage_dir / "imitation.csv"
    if log.is_file():
        with log.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        if rows:
            return int(_floats(rows, "env_steps", log).max()), "imitation.csv"
    manifest = _json(stage_dir / "manifest.json")
    steps = manifest.get("steps", {})
    if isinstance(steps, dict) and "imitation" in steps:
        return int(steps["imitation"]), "manifest.json"
    state = _json(stage_dir / "state.json")
    if state:  # a run of this code: no "imitation" entry means no warm-up
        return int(state.get("imitation", {}).get("env_steps", 0)), "state.json"
    return None, ""


def _read_episodes(path: Path) -> tuple[list[dict[str, str]], np.ndarray]:
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = {"timesteps", "reward"} - set(reader.fieldnames or [])
        if missing:
            raise ReportError(f"{path}: missing column(s) {sorted(missing)}")
        rows = list(reader)
    steps = _floats(rows, "timesteps", path)
    return rows, np.argsort(steps, kind="stable")


def read_stage(stage_dir: Path) -> StageCurves:
    """Read a stage's episodes.csv (and evals.csv, the imitation logs and the manifest
    when present), sorted by steps; x values count imitation steps first."""
    path = stage_dir / "episodes.csv"
    rows, order = _read_episodes(path)
    steps, source = imitation_steps(stage_dir)
    off = steps or 0
    cur = StageCurves(
        name=stage_dir.name,
        timesteps=_floats(rows, "timesteps", path)[order] + off,
        reward=_floats(rows, "reward", path)[order],
        terms={t: _floats(rows, t, path)[order] for t in TERMS},
        imitation_steps=steps,
        imitation_source=source,
    )
    im = stage_dir / "imitation_episodes.csv"
    if im.is_file():
        irows, iorder = _read_episodes(im)
        cur.imitation_x = _floats(irows, "timesteps", im)[iorder]
        cur.imitation_reward = _floats(irows, "reward", im)[iorder]
    evals = stage_dir / "evals.csv"
    if evals.is_file():
        with evals.open(newline="", encoding="utf-8") as fh:
            erows = [r for r in csv.DictReader(fh) if r.get("crash_free") not in (None, "")]
        cur.eval_steps = _floats(erows, "timesteps", evals) + off
        cur.eval_crash_free = _floats(erows, "crash_free", evals)
    kept = _json(stage_dir / "manifest.json").get("evaluation")
    if isinstance(kept, dict) and kept.get("timesteps") is not None:
        cur.shipped_x = float(kept["timesteps"]) + off
        cur.shipped_crash_free = kept.get("crash_free")
    return cur


def term_bins(
    cur: StageCurves, bins: int = DEFAULT_BINS
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Bin centres [steps] and, per term, the mean per-episode sum of the episodes that
    ended in each of `bins` equal step ranges (NaN-free: empty bins are dropped)."""
    if len(cur.timesteps) == 0:
        return np.zeros(0), {t: np.zeros(0) for t in TERMS}
    lo, hi = float(cur.timesteps.min()), float(cur.timesteps.max())
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, max(1, bins) + 1)
    idx = np.clip(np.searchsorted(edges, cur.timesteps, side="right") - 1, 0, len(edges) - 2)
    used = np.unique(idx)
    centres = 0.5 * (edges[used] + edges[used + 1])
    means = {t: np.array([cur.terms[t][idx == b].mean() for b in used]) for t in TERMS}
    return centres, means


def term_colour(term: str) -> tuple[float, ...]:
    """A fixed colour per reward term (the same in every panel): tab10, then tab20b's."""
    i = TERMS.index(term)
    return plt.get_cmap("tab10")(i) if i < 10 else plt.get_cmap("tab20b")((4 * i + 1) % 20)


def _steps_axis(ax) -> None:
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1e3:g}k" if x else "0"))


def x_label(cur: StageCurves) -> str:
    """The x axis of a stage: every env step, or PPO steps only if imitation is unknown."""
    if cur.imitation_steps is None:
        return "PPO steps (imitation steps not recorded)"
    return "env steps from stage start (imitation, then PPO)"


def _imitation_span(ax, cur: StageCurves) -> None:
    if cur.imitation_steps is None:
        ax.text(
            0.02, 0.97, "imitation steps not recorded in these logs:\nx axis starts at PPO step 0",
            transform=ax.transAxes, va="top", fontsize=7, color="#b22222",
        )  # fmt: skip
        return
    if cur.imitation_steps > 0:
        ax.axvspan(0, cur.imitation_steps, color="#f2e6c9", alpha=0.6, lw=0, label="imitation")
        note = f"imitation: {cur.imitation_steps / 1e3:g}k steps ({cur.imitation_source})"
        if not len(cur.imitation_x):
            note += "\nits episodes were not logged"
        ax.text(0.02, 0.97, note, transform=ax.transAxes, va="top", fontsize=7)
    if len(cur.imitation_x):
        ax.plot(cur.imitation_x, cur.imitation_reward, ".", color="#d9a441", ms=2)


def _mark_shipped(ax2, cur: StageCurves) -> None:
    if cur.shipped_x is None:
        return
    ax2.axvline(cur.shipped_x, color="#8b008b", lw=1.0, ls=":")
    y = 100 * float(cur.shipped_crash_free or 0.0)
    ax2.plot([cur.shipped_x], [y], "*", color="#8b008b", ms=12, label="kept (shipped) weights")


def _reward_panel(ax, cur: StageCurves, window: int) -> None:
    _imitation_span(ax, cur)
    if len(cur.reward) == 0:
        ax.text(0.5, 0.5, "no episodes yet", ha="center", va="center", transform=ax.transAxes)
    else:
        w = min(window, len(cur.reward))
        ax.plot(cur.timesteps, cur.reward, ".", color="0.75", ms=2, label="episode")
        ax.plot(
            cur.timesteps,
            rolling_mean(cur.reward, w),
            color="#1f5fd6",
            lw=1.8,
            label=f"rolling mean ({w} episodes)",
        )
    if len(cur.eval_steps) or cur.shipped_x is not None:
        ax2 = ax.twinx()
        if len(cur.eval_steps):
            ax2.plot(
                cur.eval_steps,
                100 * cur.eval_crash_free,
                "s--",
                color="#2ca02c",
                ms=4,
                label="evaluation crash-free",
            )
        _mark_shipped(ax2, cur)
        ax2.set_ylim(0, 105)
        ax2.set_ylabel("evaluation crash-free laps [%]", color="#2ca02c", fontsize=8)
        ax2.legend(loc="lower left", fontsize=7)
    ax.set_title(f"{cur.name}: mean episode reward")
    ax.set_xlabel(x_label(cur))
    ax.set_ylabel("episode reward")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=7)


def _terms_panel(ax, cur: StageCurves, bins: int) -> None:
    centres, means = term_bins(cur, bins)
    if len(centres) == 0:
        ax.text(0.5, 0.5, "no episodes yet", ha="center", va="center", transform=ax.transAxes)
        return
    width = (centres[1] - centres[0]) * 0.9 if len(centres) > 1 else 1.0
    up, down = np.zeros(len(centres)), np.zeros(len(centres))
    for t in TERMS:
        v = means[t]
        if not np.any(v):
            continue
        pos, neg = np.where(v > 0, v, 0.0), np.where(v < 0, v, 0.0)
        ax.bar(centres, pos, width, bottom=up, color=term_colour(t))
        ax.bar(centres, neg, width, bottom=down, color=term_colour(t))
        up, down = up + pos, down + neg
    ax.axhline(0, color="black", lw=0.8)
    ax.set_title(f"{cur.name}: reward terms per episode (PPO)")
    ax.set_xlabel(x_label(cur))
    ax.set_ylabel("mean per-episode sum")


def training_figure(
    folder: Path, out: Path, *, window: int = DEFAULT_WINDOW, bins: int = DEFAULT_BINS
) -> Path:
    """Write the PNG: per stage (columns) the reward curve (top) and the stacked reward
    terms (bottom). ReportError for a folder without stages."""
    if window < 1 or bins < 1:
        raise ReportError(f"window and bins must be >= 1, got {window} and {bins}")
    stages = [read_stage(d) for d in stage_folders(folder)]
    n = len(stages)
    fig, axes = plt.subplots(2, n, figsize=(5.2 * n, 8), squeeze=False)
    for j, cur in enumerate(stages):
        _reward_panel(axes[0, j], cur, window)
        _terms_panel(axes[1, j], cur, bins)
        for ax in axes[:, j]:
            _steps_axis(ax)
            ax.set_xlim(left=0)
    used = [t for t in TERMS if any(np.any(c.terms[t]) for c in stages)]
    fig.legend(
        [Patch(color=term_colour(t)) for t in used],
        used,
        loc="lower center",
        ncol=min(len(used), 10) or 1,
        fontsize=8,
        title="reward terms",
    )
    fig.suptitle(f"Training curves: {Path(folder).name} (paper Figure A.5)")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return save_figure(fig, out)
