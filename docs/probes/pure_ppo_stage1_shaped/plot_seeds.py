"""Validation curves of the shaped pure-PPO stage-1 recipe per seed, the potential's end
kept (the old form) and zeroed (`box_in_path_zero_at_end`): seeds.png.

    python docs/probes/pure_ppo_stage1_shaped/plot_seeds.py
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent
RUNS = {  # label -> (evals file, line style)
    "kept": ("evals.csv", "evals_seed{}.csv", "--"),
    "zeroed": ("evals_zero_end_seed0.csv", "evals_zero_end_seed{}.csv", "-"),
}


def _curve(path: Path) -> tuple[list[float], list[float]]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [int(r["timesteps"]) / 1e6 for r in rows], [100 * float(r["crash_free"]) for r in rows]


def main() -> None:
    """Write seeds.png beside this script."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    for ax, (label, (seed0, pattern, style)) in zip(axes, RUNS.items(), strict=True):
        for seed in range(5):
            path = HERE / (seed0 if seed == 0 else pattern.format(seed))
            if path.exists():
                x, y = _curve(path)
                ax.plot(x, y, style, marker="o", ms=3, label=f"seed {seed}")
        ax.axhline(95, color="grey", lw=0.8)
        ax.set_title(f"potential at a run's end {label}")
        ax.set_xlabel("PPO env steps [M]")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("crash-free validation laps [%] (20)")
    fig.tight_layout()
    fig.savefig(HERE / "seeds.png", dpi=110)


if __name__ == "__main__":
    main()
