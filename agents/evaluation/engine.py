"""The evaluation engine: every race of a matrix, in parallel, resumable; one race again.

`evaluate` validates the whole matrix first (nothing is written on bad input), then runs
the races not yet in ``OUT/results.jsonl`` on local worker processes or on Ray, appending
each race's row as it ends, and writes ``matrix.json`` (the cells, `agents.runs.cell`)
and ``summary.json``. `coopdrive evaluate` and `coopdrive reproduce` both call it;
`rerun_race` races one race of a cell again in this process (the report's figures).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.evaluation.runner import RaceBatch
from agents.runs.limits import MAX_WORKERS, check_range
from cosim.errors import ConfigError

if TYPE_CHECKING:
    from agents.evaluation.matrix import Matrix
    from agents.evaluation.results import Identity
    from agents.runs.cell import Cell
    from agents.runs.races import RaceResult
    from cosim.scenario.schema import ScenarioConfig
    from cosim.scene.track import Track


def all_tasks(matrix: Matrix) -> list[Identity]:
    """Every race identity (cell key, seed, race) of the matrix, cell by cell."""
    return [(c.key, s, i) for c in matrix.cells for s in c.seeds for i in range(c.races_per_seed)]


def _checked(matrix: Matrix, workers: int | None, backend: str, ray_address: str | None,
             out: str | Path | None) -> tuple[int, Path]:  # fmt: skip
    """The worker count and output folder, checked before anything is written."""
    workers = matrix.workers if workers is None else workers
    if workers < 1:
        raise ConfigError("command line", "--workers", f"must be at least 1, got {workers}")
    check_range("--workers", workers, 1, MAX_WORKERS)
    if ray_address is not None and backend != "ray":
        raise ConfigError("command line", "--ray-address", "needs --backend ray")
    if backend == "ray":
        from agents.evaluation.ray_backend import import_ray

        import_ray()
    folder = Path(out) if out else Path("runs") / "eval" / matrix.name
    if folder.exists() and not folder.is_dir():
        raise ConfigError("command line", "--out", f"{folder} exists and is not a folder")
    from agents.runs.store import check_out_folder

    check_out_folder(folder)
    return workers, folder


def evaluate(
    matrix_file: str | Path,
    out: str | Path | None = None,
    *,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    quiet: bool = False,
) -> int:
    """Validate, resume, race, summarise (module docstring). 0; 1 if a race failed."""
    from tqdm import tqdm

    from agents.evaluation.matrix import load_matrix
    from agents.evaluation.results import ResultStore, lock_folder, summarise_cells, summary_table
    from agents.provenance import provenance
    from agents.runs.results_io import atomic_write_text, strict_json

    matrix = load_matrix(matrix_file)
    workers, folder = _checked(matrix, workers, backend, ray_address, out)
    folder.mkdir(parents=True, exist_ok=True)
    lock = lock_folder(folder)
    store = ResultStore(folder / "results.jsonl")
    try:
        done = store.load()  # first: a broken results file changes nothing
        prov = provenance(matrix.file)
        doc = {"name": matrix.name, "description": matrix.description, "file": str(matrix.file),
               "provenance": prov, "cells": [c.to_json() for c in matrix.cells]}  # fmt: skip
        atomic_write_text(folder / "matrix.json", json.dumps(doc, indent=1) + "\n")
        tasks = all_tasks(matrix)
        todo = [t for t in tasks if t not in done]
        print(f"{matrix.name}: {len(matrix.cells)} cells, {len(tasks)} races "
              f"({len(tasks) - len(todo)} done, {len(todo)} to run) on {workers} "
              f"{backend} workers -> {folder}", file=sys.stderr)  # fmt: skip
        bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="race",
                   disable=quiet, file=sys.stderr, smoothing=0.1)  # fmt: skip

        def on_row(row: dict[str, Any]) -> None:
            store.append(row)
            bar.update(1)

        cells = {c.key: c for c in matrix.cells}
        batch = RaceBatch(todo, cells, workers, str(folder), on_row)
        if todo and backend == "ray":
            from agents.evaluation.ray_backend import run_ray

            run_ray(batch, address=ray_address)
        elif todo:
            from agents.evaluation.runner import run_local

            run_local(batch)
        bar.close()
        summary: dict[str, Any] = {**summarise_cells(matrix, store.rows), "provenance": prov}
        atomic_write_text(folder / "summary.json", strict_json(summary, indent=1) + "\n")
    finally:
        store.close()
        lock.close()
    print(summary_table(summary))
    failed = sum(c["failed"] for c in summary["cells"])
    print(f"wrote {folder / 'results.jsonl'}, {folder / 'matrix.json'}, {folder / 'summary.json'}"
          + (f"; {failed} races failed (see their rows' error)" if failed else ""))  # fmt: skip
    return 1 if failed else 0


def matrix_cells(matrix_file: str | Path) -> dict[str, Cell]:
    """The cells of a matrix file by label (validated as `evaluate` validates them)."""
    from agents.evaluation.matrix import load_matrix

    return {c.label: c for c in load_matrix(matrix_file).cells}


def rerun_race(
    cell: Cell, seed: int, race: int, *, like: Cell | None = None
) -> tuple[RaceResult, Track, ScenarioConfig]:
    """Race `race` of run `seed` of `cell` again here, recorded: (result, track, scenario).

    With `like`, race `cell`'s scenario (no participant) on the start and obstacle layout
    of that race of `like` (its race seed): two cells compared on the same race."""
    from agents.evaluation.worker import cell_config, race_plan
    from agents.runs.races import run_race
    from cosim.world.batch import WorldBatch

    number, _, race_seed = race_plan(like or cell, seed, race)
    cfg = cell_config(cell, 0 if like is not None else number)
    world = WorldBatch(cfg, 1, agents=())
    try:
        return run_race(world, race, race_seed, record=True), world.track, cfg
    finally:
        world.close()
