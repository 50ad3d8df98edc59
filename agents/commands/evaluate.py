"""`coopdrive evaluate`: every race of an evaluation matrix, in parallel, resumable.

The work is `agents.evaluation.engine.evaluate` (which `coopdrive reproduce` calls too):
the whole matrix validated first, then the races not yet in ``DIR/results.jsonl``.
"""

from __future__ import annotations

import argparse

from agents.commands.options import SubParsers, add_out_folder, add_quiet, command

HELP = "race every cell of an evaluation matrix in parallel (resumable)"
DESCRIPTION = """Race every cell of an evaluation matrix (TOML: scenarios x models x populations
x V2V settings x seeds) on worker processes. Each race's row is appended to OUT/results.jsonl as
it ends; run the same command again after an interruption to finish the rest. Writes
OUT/matrix.json and OUT/summary.json."""
EPILOG = "Example: coopdrive evaluate scenarios/matrices/example.toml --workers 4"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """The `evaluate` subcommand's arguments (called by `agents.cli`)."""
    p = command(sub, "evaluate", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("matrix", help="matrix file (TOML), e.g. scenarios/matrices/example.toml")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel races (default: the file's workers)")  # fmt: skip
    add_out_folder(p, "runs/eval/<name>")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local worker processes (default) or a Ray cluster")  # fmt: skip
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster to join (default: start a local Ray instance)")  # fmt: skip
    add_quiet(p)
    return p


def run(args: argparse.Namespace) -> int:
    """`coopdrive evaluate`: the evaluation engine on the command line's matrix."""
    from agents.evaluation.engine import evaluate

    return evaluate(args.matrix, args.out, workers=args.workers, backend=args.backend,
                    ray_address=args.ray_address, quiet=args.quiet)  # fmt: skip
