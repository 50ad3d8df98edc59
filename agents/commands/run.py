"""`coopdrive run`: races of a scenario, the per-lap table, CSV/JSON results, a plot,
and a recording of every race for `coopdrive replay`."""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.commands.options import SubParsers, add_out_folder, add_quiet, add_seed, command
from agents.runs.checks import (
    check_laps_and_seed,
    check_scenario,
    check_total_races,
    refuse_agents,
    with_gui_delay,
)
from agents.runs.output import replay_saver, run_meta, write_results, write_tables
from cosim.errors import ConfigError, SimulationError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig

if TYPE_CHECKING:
    from agents.runs.races import RaceResult
    from cosim.world.batch import WorldBatch


HELP = "run the races of a scenario and write per-lap results and a trajectory plot"
DESCRIPTION = """Run the races of a scenario: each race starts every vehicle at the start line
and ends when all have finished or the time limit is reached. Prints a per-lap table and writes
results.csv, results.json and trajectories.png into --out. Each race is stored in OUT/races/ as
it ends: after an interruption (exit 130), the same command with --resume runs only the rest.
Exit status: 0 done, 1 runtime failure (SUMO died, I/O), 2 bad input (nothing written), 130
interrupted."""


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register `run` (its arguments; nothing heavy imported here)."""
    p = command(sub, "run", help=HELP, description=DESCRIPTION)
    p.add_argument(
        "scenario", help="scenario name (e.g. stage4_bidirectional) or file (TOML)"
    )
    p.add_argument(
        "--laps", type=int, default=None, help="number of races (default: the file's laps)"
    )
    add_seed(p)
    add_out_folder(p, "runs/<scenario name>")
    p.add_argument("--gui", action="store_true", help="watch in sumo-gui (needs a display)")
    p.add_argument(
        "--delay", type=float, default=None, metavar="MS",
        help="with --gui: wait MS milliseconds per 0.1 s step (default 100: real time)",
    )  # fmt: skip
    add_quiet(p)
    p.add_argument(
        "--no-record", action="store_true", help="do not write replays/race_NNNN.npz recordings"
    )
    again = p.add_mutually_exclusive_group()
    again.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run in --out: only the races not yet stored there run "
        "(same results as an uninterrupted run)",
    )
    again.add_argument(
        "--force",
        action="store_true",
        help="replace what an earlier run wrote into --out (a non-empty --out is refused "
        "otherwise)",
    )
    return p


@dataclass(frozen=True)
class _Plan:
    """A validated run: what `run_command` checked before anything is written."""

    cfg: ScenarioConfig
    laps: int
    seed: int
    total: int  # races in all (laps x participants)
    gui: bool
    out: Path
    probe: WorldBatch
    record: bool


def _plan(args: argparse.Namespace) -> _Plan:
    """Every check of a run (scenario, options, output folder) before anything runs."""
    from agents.runs import store as run_store

    cfg = load_scenario(args.scenario)
    default_laps = cfg.population.laps_per_participant if cfg.population else cfg.laps
    laps = default_laps if args.laps is None else args.laps
    seed = cfg.seed if args.seed is None else args.seed
    check_laps_and_seed(laps, seed)
    refuse_agents(cfg, args.scenario, "`run` needs a driver for every vehicle")
    keys = [v.name for v in cfg.vehicles if v.driver == "keyboard"]
    if keys:
        raise ConfigError(
            str(args.scenario), "vehicles", f"{keys} have driver 'keyboard', which reads the "
            "keys of the `coopdrive drive` window; drive this scenario with `coopdrive drive`",
        )  # fmt: skip
    gui = bool(args.gui or cfg.sumo.gui)
    cfg = with_gui_delay(cfg, getattr(args, "delay", None), gui)
    out = Path(args.out) if args.out else Path("runs") / cfg.name
    run_store.check_out_folder(out)
    if args.laps is None:
        where = (str(args.scenario), "[population].laps_per_participant")
    else:
        where = ("command line", "--laps")
    total = check_total_races(cfg, laps, *where)
    probe = check_scenario(cfg, gui)
    return _Plan(cfg, laps, seed, total, gui, out, probe, record=not args.no_record)


def run(args: argparse.Namespace) -> int:
    """Validate everything (the output folder too), then race, storing each race as it
    ends, then write the outputs from the stored races (`agents.runs.store`)."""
    from agents.runs import store as run_store

    plan = _plan(args)
    cfg, out = plan.cfg, plan.out
    identity = run_store.run_identity(
        cfg, laps=plan.laps, seed=plan.seed, record=plan.record, scenario_file=str(args.scenario)
    )
    force, resume = getattr(args, "force", False), getattr(args, "resume", False)
    done = run_store.prepare_out(out, identity, force=force, resume=resume)
    if resume and done:
        identity["scenario_file"] = run_store.read_identity(out).get(
            "scenario_file", identity["scenario_file"]
        )  # the results name the file as the first part of the run did
    run_store.make_out(out)
    run_store.write_identity(out, identity)
    done = {i for i in done if i < plan.total}
    groups = plan.total // plan.laps
    what = f"{plan.laps} races x {groups} participants" if cfg.population else f"{plan.laps} races"
    resumed = f", {len(done)} done before" if done else ""
    print(f"{cfg.name}: {one_line_of(cfg.description)} - {what}, seed {plan.seed}{resumed}",
          file=sys.stderr)  # fmt: skip
    log = logging.getLogger("coopdrive")  # -v shows these
    log.info("scenario file %s, output folder %s", cfg.file, out)
    log.info("SUMO options %s, outputs %s", dict(cfg.sumo.options), list(cfg.sumo.outputs))
    from agents.viz.plots import vehicle_colours

    colours = vehicle_colours(list(cfg.vehicle_names), {v.name: v.color for v in cfg.vehicles})
    meta = run_meta(cfg, scenario_file=identity["scenario_file"], laps=plan.laps, seed=plan.seed)
    _race(plan, done, colours, meta, quiet=args.quiet)
    write_results(
        out,
        cfg,
        run_store.load_races(out, range(plan.total)),
        scenario_file=identity["scenario_file"],
        laps=plan.laps,
        seed=plan.seed,
        track=plan.probe.track,
        colours=colours,
        recorded=plan.record,
    )
    return 0


def _race(
    plan: _Plan, done: set[int], colours: dict[str, str], meta: dict[str, Any], *, quiet: bool
) -> None:
    """Run the races not in `done`, storing each as it ends; on SIGINT / SIGTERM or a SUMO
    failure the stored races stay (and the tables hold them) and the error goes on."""
    from tqdm import tqdm

    from agents.runs import store as run_store
    from agents.runs.races import run_races

    cfg, out, total = plan.cfg, plan.out, plan.total
    save = replay_saver(out, cfg, plan.probe, colours)
    tables = _TableWriter(out, meta, run_store.load_races(out, done) if done else [])

    def saved(result: RaceResult) -> None:
        if plan.record:
            save(result)
        run_store.save_race(out, result)  # from here on the race counts as done
        tables.add(result)
        bar.update(1)

    bar = tqdm(total=total, initial=len(done), unit="race", disable=quiet, file=sys.stderr)
    fcd = out / "fcd" if cfg.sumo.fcd_output else None
    outputs = out / "sumo" if cfg.sumo.outputs else None
    try:
        with interruptible():
            run_races(cfg, plan.laps, plan.seed, gui=plan.gui, fcd_dir=fcd, outputs_dir=outputs,
                      on_race=saved, record_rays=plan.record, skip=done, keep=False)  # fmt: skip
    except KeyboardInterrupt:
        bar.close()
        stored = run_store.finished_races(out)
        tables.results = [_light(r) for r in run_store.load_races(out, stored)]
        tables.flush()  # the tables hold every stored race
        print(f"interrupted: {len(stored)} of {total} races are stored in {out}; run the same "
              "command with --resume to finish the others", file=sys.stderr)  # fmt: skip
        raise
    except SimulationError as err:  # SUMO died: a runtime failure (exit 1), not bad input
        bar.close()
        n = len(run_store.finished_races(out))
        raise SimulationError(
            f"{err} (runtime failure; {n} of {total} races are stored in {out}: run the same "
            "command with --resume to finish the others)"
        ) from None
    bar.close()


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """While inside: SIGINT and SIGTERM end the run as Ctrl-C does (finished races kept,
    exit 130), even when the shell started us with SIGINT ignored (a background job of a
    script). The previous handlers come back on the way out."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    old_term = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)


def one_line_of(text: str, limit: int = 200) -> str:
    """`text` flattened to one line of at most `limit` characters (for the console)."""
    from cosim.errors import one_line

    return one_line(text, limit)


class _TableWriter:
    """Keeps results.csv / results.json up to date while races end: rewritten after each
    race, at most every few seconds for long runs (and at the end)."""

    def __init__(self, out: Path, meta: dict[str, Any], done: list[RaceResult]):
        import time

        self.out, self.meta = out, meta
        # records only: the tables need no trajectories
        self.results = [_light(r) for r in done]
        self._clock = time.monotonic
        self._last = -math.inf

    def add(self, result: RaceResult) -> None:
        """Count a finished race; rewrite the tables if the last write is old enough."""
        self.results.append(_light(result))
        if self._clock() - self._last >= (0.0 if len(self.results) <= 200 else 5.0):
            self.flush()

    def flush(self) -> None:
        """Rewrite the tables now (races in race order)."""
        self.results.sort(key=lambda r: r.race)
        write_tables(self.out, self.results, self.meta)
        self._last = self._clock()


def _light(result: RaceResult) -> RaceResult:
    from dataclasses import replace

    return replace(result, trajectories={}, rays=None, sumo_cars=result.sumo_cars[:0])
