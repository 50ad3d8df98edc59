"""`coopdrive evaluate`: every race of an evaluation matrix, in parallel, resumable.

Validates the whole matrix first (nothing is written on bad input), then runs the races
not yet in ``DIR/results.jsonl`` on local worker processes or on Ray, appending each
race's row as it ends, and writes ``summary.json`` and a console table at the end.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.commands.limits import MAX_WORKERS, check_range
from cosim.errors import ConfigError

if TYPE_CHECKING:  # the parser is built without the heavy imports
    from agents.evaluation.matrix import Matrix
    from agents.evaluation.results import Identity


def add_evaluate_parser(sub: Any) -> argparse.ArgumentParser:
    """The `evaluate` subcommand's arguments (called by `agents.cli`)."""
    p = sub.add_parser(
        "evaluate",
        help="race every cell of an evaluation matrix in parallel (resumable)",
        description="Race every cell of an evaluation matrix (TOML: scenarios x models x "
        "populations x V2V settings x seeds) on worker processes. Each race's row is "
        "appended to OUT/results.jsonl as it ends; run the same command again after an "
        "interruption to finish the rest. Writes OUT/matrix.json and OUT/summary.json.",
        epilog="Example: coopdrive evaluate scenarios/matrices/example.toml --workers 4",
    )
    p.add_argument("matrix", help="matrix file (TOML), e.g. scenarios/matrices/example.toml")
    p.add_argument("--workers", type=int, default=None,
                   help="parallel races (default: the file's workers)")  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default: runs/eval/<name>)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local worker processes (default) or a Ray cluster")  # fmt: skip
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster to join (default: start a local Ray instance)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def all_tasks(matrix: Matrix) -> list[Identity]:
    """Every race identity (cell key, seed, race) of the matrix, cell by cell."""
    return [(c.key, s, i) for c in matrix.cells for s in c.seeds for i in range(c.races_per_seed)]


def evaluate_command(args: argparse.Namespace) -> int:
    """Validate, resume, race, summarise. Exit 0; 1 if a race of the matrix failed."""
    from tqdm import tqdm

    from agents.evaluation.matrix import load_matrix
    from agents.evaluation.results import ResultStore, lock_folder, summarise_cells, summary_table
    from agents.runs.results_io import atomic_write_text, strict_json

    matrix = load_matrix(args.matrix)
    workers = matrix.workers if args.workers is None else args.workers
    if workers < 1:
        raise ConfigError("command line", "--workers", f"must be at least 1, got {workers}")
    check_range("--workers", workers, 1, MAX_WORKERS)
    if args.ray_address is not None and args.backend != "ray":
        raise ConfigError("command line", "--ray-address", "needs --backend ray")
    if args.backend == "ray":
        from agents.evaluation.ray_backend import import_ray

        import_ray()
    out = Path(args.out) if args.out else Path("runs") / "eval" / matrix.name
    if out.exists() and not out.is_dir():
        raise ConfigError("command line", "--out", f"{out} exists and is not a folder")
    from agents.runs.store import check_out_folder

    check_out_folder(out)

    from agents.provenance import provenance

    out.mkdir(parents=True, exist_ok=True)
    lock = lock_folder(out)
    store = ResultStore(out / "results.jsonl")
    try:
        done = store.load()  # first: a broken results file changes nothing
        prov = provenance(matrix.file)
        doc = {"name": matrix.name, "description": matrix.description, "file": str(matrix.file),
               "provenance": prov, "cells": [c.to_json() for c in matrix.cells]}  # fmt: skip
        atomic_write_text(out / "matrix.json", json.dumps(doc, indent=1) + "\n")
        tasks = all_tasks(matrix)
        todo = [t for t in tasks if t not in done]
        print(f"{matrix.name}: {len(matrix.cells)} cells, {len(tasks)} races "
              f"({len(tasks) - len(todo)} done, {len(todo)} to run) on {workers} "
              f"{args.backend} workers -> {out}", file=sys.stderr)  # fmt: skip
        bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="race",
                   disable=args.quiet, file=sys.stderr, smoothing=0.1)  # fmt: skip

        def on_row(row: dict[str, Any]) -> None:
            store.append(row)
            bar.update(1)

        cells = {c.key: c for c in matrix.cells}
        if todo and args.backend == "ray":
            from agents.evaluation.ray_backend import run_ray

            run_ray(todo, cells, workers, str(out), on_row, address=args.ray_address)
        elif todo:
            from agents.evaluation.runner import run_local

            run_local(todo, cells, workers, str(out), on_row)
        bar.close()
        summary = summarise_cells(matrix, store.rows) | {"provenance": prov}
        atomic_write_text(out / "summary.json", strict_json(summary, indent=1) + "\n")
    finally:
        store.close()
        lock.close()
    print(summary_table(summary))
    failed = sum(c["failed"] for c in summary["cells"])
    print(f"wrote {out / 'results.jsonl'}, {out / 'matrix.json'}, {out / 'summary.json'}"
          + (f"; {failed} races failed (see their rows' error)" if failed else ""))  # fmt: skip
    return 1 if failed else 0
