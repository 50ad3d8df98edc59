"""Validation curves of several training runs in one figure: crash-free share of the
validation races against PPO steps, one line per evals.csv. Probe tool of issue 12.

    python docs/probes/pure_ppo_lanes/plot_evals.py OUT.png "label=path/evals.csv" ...
"""

from __future__ import annotations

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read_curve(path: str) -> tuple[list[float], list[float]]:
    """(PPO steps in millions, crash-free %) of one evals.csv, in step order."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["timesteps"]))
    return [int(r["timesteps"]) / 1e6 for r in rows], [100 * float(r["crash_free"]) for r in rows]


def main(argv: list[str]) -> int:
    """Write the figure named by argv[0] from the label=path pairs after it."""
    if len(argv) < 2 or any("=" not in a for a in argv[1:]):
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for pair in argv[1:]:
        label, path = pair.split("=", 1)
        x, y = read_curve(path)
        ax.plot(x, y, marker="o", label=label)
    ax.set_xlabel("PPO steps of the stage [millions]")
    ax.set_ylabel("crash-free validation races [%]")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(argv[0], dpi=120)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
