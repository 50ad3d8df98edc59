"""Crash kinds of red on stage 3's validation (20 races, the curriculum's selection seed 7)
for several red weights, blue the frozen pure-PPO stage 1 (issue 12 probe):

    SEED=7 python docs/probes/pure_ppo_stage3_gamma/crash_kinds.py start=RUN/stage2/policy.npz \
        final=RUN/stage3/candidate.npz ...

RUN is a `coopdrive train --out` folder; BLUE names blue's weights (default: the shipped
agents/models/pure_ppo_stage1/policy.npz, which the probe runs copied as their stage 1).
"""

import os
import sys
from pathlib import Path

from agents.runs.races import run_races
from agents.training.evaluation import with_policies
from cosim.scenario.loader import load_scenario

KINDS = ("border", "obstacle", "vehicle")


def crash_counts(red: str, blue: str, races: int, seed: int) -> tuple[int, dict, dict]:
    """(red's crash-free races, red's crashes by kind, blue's crashes by kind)."""
    cfg = with_policies(
        load_scenario("scenarios/validation/stage3_val.toml"),
        {"blue": Path(blue), "red": Path(red)},
    )
    counts = {"red": dict.fromkeys(KINDS, 0), "blue": dict.fromkeys(KINDS, 0)}
    clean = 0
    for result in run_races(cfg, races, seed, record=False):
        for rec in result.records:
            for kind in KINDS:
                counts[rec.vehicle][kind] += getattr(rec, f"crash_{kind}")
            if rec.vehicle == "red":
                clean += rec.finished and rec.crashes == 0
    return clean, counts["red"], counts["blue"]


def main() -> None:
    blue = os.environ.get("BLUE", "agents/models/pure_ppo_stage1/policy.npz")
    seed = int(os.environ.get("SEED", "7"))
    for label, red in (a.split("=", 1) for a in sys.argv[1:]):
        clean, mine, theirs = crash_counts(red, blue, 20, seed)
        print(f"{label}: red crash-free {clean}/20, red crashes {mine}, blue crashes {theirs}")


if __name__ == "__main__":
    main()
