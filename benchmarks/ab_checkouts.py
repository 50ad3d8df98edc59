"""A/B: step throughput of two checkouts of coopdrive, side by side in one run.

Each round runs every case once per checkout, alternating, each in a fresh process with
that checkout first on PYTHONPATH, so machine noise hits both alike; prints medians and
the ratio B / A. Cases: ``stage4`` (the two-AV stage-4 world, world steps/s),
``vec8`` / ``vec16`` (the batched VecEnv with 8 / 16 stage-1 worlds, agent-steps/s) and
``traffic`` (2 AVs among ~100 SUMO cars, world steps/s), as in step_throughput.py, and
``dagger`` (the imitation warm-up's collection on the zoo's stage 3: 16 worlds, the expert
labelling red, the shipped dist_stage1 driving blue; env steps/s, `dagger_case.py`).

    git worktree add /tmp/base HEAD~3
    python benchmarks/ab_checkouts.py /tmp/base . --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

_CASE = r"""
import json, sys, time
if sys.argv[2] == "cpu":  # the case's own timers read this thread's CPU time
    time.perf_counter = time.thread_time
sys.path.insert(0, "benchmarks")
import step_throughput as st
case = sys.argv[1]
if case in ("stage4", "traffic"):
    c = st.WorldCase("stage4" if case == "stage4" else "scale_2_100", "controller")
    c.run(300, 10000)
    out = [700 / c.run(700, s)["elapsed_s"] for s in range(4 if case == "stage4" else 3)]
elif case == "dagger":  # imitation collection: expert labels + a frozen policy partner
    sys.path.append(sys.argv[3])  # this script's folder: an older checkout may lack the case
    import dagger_case
    print(json.dumps(dagger_case.rates(sys.argv[2] == "cpu")))
    raise SystemExit
else:
    c = st.VecCase(int(case[3:]), "controller")
    c.run(100, 10000)
    out = [r["agent_steps"] / r["elapsed_s"] for r in (c.run(700, s) for s in range(3))]
c.close()
print(json.dumps(out))
"""


def run_case(tree: Path, case: str, clock: str = "wall") -> list[float]:
    """Rates of one case in a fresh process of checkout `tree` (`clock`: wall or cpu)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run(
        [sys.executable, "-c", _CASE, case, clock, str(Path(__file__).resolve().parent)],
        cwd=tree, env=env, capture_output=True,
        text=True,
    )  # fmt: skip
    if out.returncode != 0:
        raise SystemExit(f"{tree}: case {case} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run the rounds, print medians and ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="checkout A (the baseline)")
    ap.add_argument("b", type=Path, help="checkout B")
    ap.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    ap.add_argument("--cases", nargs="+", default=["stage4", "vec16"],
                    choices=["stage4", "vec8", "vec16", "traffic", "dagger"])  # fmt: skip
    ap.add_argument("--cpu-time", action="store_true",
                    help="time the steps by the process thread's CPU time, not wall time (on "
                         "a loaded machine: the time the step itself ran)")  # fmt: skip
    args = ap.parse_args(argv)
    clock = "cpu" if args.cpu_time else "wall"
    trees = {"A": args.a.resolve(), "B": args.b.resolve()}
    rates: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.rounds):
        for name, tree in trees.items():
            for case in args.cases:
                rates.setdefault((name, case), []).extend(run_case(tree, case, clock))
    for case in args.cases:
        med = {n: statistics.median(rates[(n, case)]) for n in trees}
        unit = {"vec": "agent-steps/s", "dag": "env steps/s"}.get(case[:3], "world steps/s")
        ratio = med["B"] / med["A"]
        print(f"{case}: A {med['A']:,.0f}  B {med['B']:,.0f} {unit}  ratio B/A {ratio:.3f}"
              f"  ({clock} time)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
