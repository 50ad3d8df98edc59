"""Per 100k PPO steps of a training stage's episodes.csv: episodes, the share that finish,
and the mean of each crash and V2V term per episode (what the probe's README tables show).
    python episode_terms.py RUN/stage3/episodes.csv
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

TERMS = ("hit_border", "hit_vehicle", "hit_obstacle", "checkpoint_other", "caring", "box_in_path")


def main(path: str) -> None:
    bins: dict[int, list[dict[str, str]]] = defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            bins[int(row["timesteps"]) // 100_000].append(row)
    print("steps_k,episodes,finished," + ",".join(TERMS))
    for b in sorted(bins):
        rows = bins[b]
        fin = sum(r["status"] == "finished" for r in rows) / len(rows)
        means = [sum(float(r[t]) for r in rows) / len(rows) for t in TERMS]
        print(f"{b * 100},{len(rows)},{fin:.2f}," + ",".join(f"{m:.2f}" for m in means))


if __name__ == "__main__":
    main(sys.argv[1])
