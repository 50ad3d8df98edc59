"""Evaluate shipped models on a small matrix: two-way V2V with the stage-4/stage-3 pair,
with an ideal and a lossy radio, several races each, in worker processes.

    python examples/evaluate_matrix.py [RACES]   # default 5 per cell

The matrix format is in docs/evaluation.md; `coopdrive evaluate my_matrix.toml` runs the
same file (and resumes it after an interruption).
"""

import json
import sys
from pathlib import Path

from agents.cli import main
from cosim.catalog import resolve_file

MATRIX = """\
name = "my_matrix"
description = "stage 4 pair, ideal and lossy V2V"
races = {races}
seeds = [0]
workers = 2

[grid]
scenarios = ["{scenario}"]
models = [{{ blue = "stage4", red = "stage3" }}]
v2v = [{{}}, {{ loss_prob = 0.5 }}]
"""


def run() -> int:
    """Write the matrix, evaluate it, print each cell's accident rate."""
    races = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    scenario = resolve_file("stage4_bidirectional").resolve().as_posix()
    Path("my_matrix.toml").write_text(MATRIX.format(races=races, scenario=scenario))
    rc = main(["evaluate", "my_matrix.toml", "--out", "eval_out", "--quiet"])
    for cell in json.loads(Path("eval_out/summary.json").read_text())["cells"]:
        lo, hi = cell["accident_rate_ci95"]
        print(f"{cell['label']}: {cell['races']} races, accidents {cell['accident_rate']:.0%} "
              f"(95 % CI {lo:.0%}-{hi:.0%}), failed {cell['failed']}")  # fmt: skip
    return rc


if __name__ == "__main__":  # needed: the workers are spawned processes that import this file
    sys.exit(run())
