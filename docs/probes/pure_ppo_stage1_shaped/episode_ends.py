"""How a training run's episodes end, per 0.5M env steps: finished, box hit, border hit.

python docs/probes/pure_ppo_stage1_shaped/episode_ends.py runs/x/stage1/episodes.csv
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

BIN = 500_000


def main(path: str) -> None:
    """Print one row per bin of `timesteps`."""
    bins: dict[int, list[dict[str, str]]] = defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            bins[int(row["timesteps"]) // BIN].append(row)
    print("steps      episodes  finished  box hit  border hit  mean length [steps]")
    for k in sorted(bins):
        rows = bins[k]
        n = len(rows)
        fin = sum(r["status"] == "finished" for r in rows) / n
        box = sum(float(r["hit_obstacle"]) < 0 for r in rows) / n
        border = sum(float(r["hit_border"]) < 0 for r in rows) / n
        length = sum(int(r["length"]) for r in rows) / n
        print(f"{k * BIN / 1e6:4.1f}M {n:12d} {fin:9.2f} {box:8.2f} {border:11.2f} {length:10.0f}")


if __name__ == "__main__":
    main(sys.argv[1])
