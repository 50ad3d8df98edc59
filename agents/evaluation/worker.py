"""What runs in a worker process: one race of a cell, its results row and metrics.

A worker keeps the `WorldBatch` (and its SUMO) of the cell it last raced, so a run of
races of one cell starts SUMO once; libsumo allows one simulation per process, so a
new cell closes the old world first. A race's seed comes from its identity alone
(`agents.runs.races.race_seeds(seed, races)[race]`), so its result does not depend on which
worker runs it or in which order.

Test-only fault injection: ``COOPDRIVE_TEST_CRASH_RACE=<label>:<race>[:always][,...]``
makes the worker `os._exit(1)` when it starts that race (any seed) - the first time
only (a marker file under ``DIR/.test_crash/`` remembers it), or every time with
``:always``. It exists to test the replacement of dead workers; never set it otherwise.
"""

from __future__ import annotations

import math
import os
import signal
import time
import traceback
from dataclasses import asdict, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

from agents.runs.cell import Cell
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig

CRASH_ENV = "COOPDRIVE_TEST_CRASH_RACE"
_WORLD: dict[str, Any] = {"id": None, "world": None}  # the world this process keeps


def cell_config(cell: Cell, participant: int = 0) -> ScenarioConfig:
    """The cell's scenario with its models (and participant `participant`, if > 0)."""
    from agents.runs.races import with_participant
    from agents.training.evaluation import with_policies

    cfg = load_scenario(cell.scenario, overrides=cell.scenario_overrides())
    cfg = with_policies(cfg, {k: Path(v) for k, v in cell.model_files.items()})
    if participant:
        cfg = with_participant(cfg, participant, dict(cell.participants)[participant])
    return cfg


@lru_cache(maxsize=64)
def _seeds(seed: int, n: int) -> tuple[int, ...]:
    from agents.runs.races import race_seeds

    return tuple(race_seeds(seed, n))


def race_plan(cell: Cell, seed: int, race: int) -> tuple[int, str, int]:
    """(participant number or 0, preset or "", race seed) of race `race` of run `seed`:
    the numbering and seeds of `coopdrive run` (`agents.runs.races.run_races`)."""
    if not 0 <= race < cell.races_per_seed:
        raise ValueError(f"race must be in [0, {cell.races_per_seed}), got {race}")
    race_seed = _seeds(seed, cell.races_per_seed)[race]
    if not cell.participants:
        return 0, "", race_seed
    number, preset = cell.participants[race // cell.races]
    return number, preset, race_seed


def race_metrics(result: Any) -> dict[str, Any]:
    """Per-race safety metrics between the controlled vehicles (`agents.runs.metrics`):
    ``close_calls`` (episodes of time-to-collision < 1.5 s, summed over vehicle pairs) and
    ``min_ttc_s`` (the least TTC [s] over pairs; null if no pair ever was on a collision
    course)."""
    from agents.runs.metrics import pair_safety

    names = list(result.trajectories)
    calls, least = 0, math.inf
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ttc, n = pair_safety(result.trajectories[a], result.trajectories[b])
            calls, least = calls + int(n), min(least, float(ttc))
    return {"close_calls": calls, "min_ttc_s": _plain(least)}


def _plain(value: Any) -> Any:
    """JSON-safe: numpy scalars to Python, NaN / inf to None."""
    if hasattr(value, "item") and callable(value.item):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _maybe_crash(cell: Cell, seed: int, race: int, out_dir: str | None) -> None:
    """The test-only fault injection (module docstring)."""
    spec = os.environ.get(CRASH_ENV, "")
    for item in filter(None, (s.strip() for s in spec.split(","))):
        always = item.endswith(":always")
        label, _, number = item.removesuffix(":always").rpartition(":")
        if label != cell.label or number != str(race):
            continue
        if not always:
            marker = Path(out_dir or ".") / ".test_crash" / f"{cell.key}_{seed}_{race}"
            if marker.exists():
                return
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.touch()
        os._exit(1)


def _world_for(cell: Cell, participant: int) -> Any:
    from cosim.world.batch import WorldBatch

    wanted = (cell.key, participant)
    if _WORLD["id"] != wanted:
        close_world()
        _WORLD["world"] = WorldBatch(cell_config(cell, participant), 1, agents=())
        _WORLD["id"] = wanted
    return _WORLD["world"]


def close_world() -> None:
    """Close the kept world and its SUMO (safe to call when there is none)."""
    world, _WORLD["world"], _WORLD["id"] = _WORLD["world"], None, None
    if world is not None:
        world.close()


def run_task(cell: Cell, seed: int, race: int, worker: int, out_dir: str | None) -> dict:
    """Run race `race` of run `seed` of `cell` here; its results row (status ok)."""
    from agents.runs.races import on_drawn_course, run_race

    _maybe_crash(cell, seed, race, out_dir)
    number, preset, race_seed = race_plan(cell, seed, race)
    t0, c0 = time.perf_counter(), time.process_time()
    world = _world_for(cell, number)
    try:
        world = _WORLD["world"] = on_drawn_course(world, world.cfg, race_seed, False)
        res = run_race(world, race, race_seed, record=True)
    except BaseException:
        close_world()  # a world that failed mid-race is not reused
        raise
    records = res.records
    if number:
        pop_vehicle = world.cfg.population.vehicle
        records = [replace(r, participant=number, skill=preset) if r.vehicle == pop_vehicle
                   else r for r in records]  # fmt: skip
        res.participant, res.skill, res.records = number, preset, records
    return {
        "cell": cell.key,
        "label": cell.label,
        "seed": seed,
        "race": race,
        "status": "ok",
        "winner": res.winner,
        "accident": bool(res.accident),
        "duration_s": round(float(res.duration_s), 3),
        "participant": number,
        "skill": preset,
        "records": [{k: _plain(v) for k, v in asdict(r).items()} for r in records],
        "metrics": race_metrics(res),
        "worker": worker,
        "wall_s": round(time.perf_counter() - t0, 3),
        "cpu_s": round(time.process_time() - c0, 3),  # CPU time of this process for the race
    }


def safe_run(cell: Cell, seed: int, race: int, worker: int, out_dir: str | None) -> dict:
    """`run_task`, with an exception turned into ``{"status": "error", "error": line}``
    (the parent retries the race once, then records it as failed)."""
    try:
        return run_task(cell, seed, race, worker, out_dir)
    except Exception as err:  # a race's failure must not end the worker
        last = traceback.extract_tb(err.__traceback__)[-1:]
        where = f" ({Path(last[0].filename).name}:{last[0].lineno})" if last else ""
        msg = " ".join(f"{type(err).__name__}: {err}".split())
        return {"cell": cell.key, "seed": seed, "race": race, "status": "error",
                "error": msg[:500] + where}  # fmt: skip


def worker_main(conn: Any, worker: int, out_dir: str) -> None:
    """A local worker: receive ``(cell, seed, race)`` tasks, send back rows; stop on
    ``None`` or when the parent is gone (the pipe closes, even if it was SIGKILLed)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            row = safe_run(*task, worker=worker, out_dir=out_dir)
            try:
                conn.send(row)
            except (BrokenPipeError, OSError):
                break
    finally:
        close_world()


def ray_task(cell: Cell, seed: int, race: int, out_dir: str) -> dict:
    """The Ray backend's task (the worker number is the process id)."""
    return safe_run(cell, seed, race, os.getpid(), out_dir)
