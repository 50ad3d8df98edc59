"""`coopdrive run`: races of a scenario, the per-lap table, CSV/JSON results, a plot,
and a recording of every race for `coopdrive replay`."""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim.errors import ConfigError, CoopDriveError, SimulationError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig
from cosim.world.batch import WorldBatch

if TYPE_CHECKING:
    from agents.runs.races import RaceResult
    from cosim.scene.track import Track


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
            cwd=Path(__file__).resolve().parent,
        )  # fmt: skip
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def check_scenario(cfg: ScenarioConfig, gui: bool = False) -> WorldBatch:
    """Every check that can run without SUMO: the scenario against its track, the drivers'
    options (each participant's too), obstacle placement, a display for --gui. Returns
    the (not started) world, for its track and settings."""
    from agents.runs.races import participants, with_participant

    if gui and not os.environ.get("DISPLAY"):
        raise CoopDriveError(
            "--gui ([sumo] gui = true) needs a display (DISPLAY is not set); run without it"
        )
    probe = WorldBatch(cfg, 1)  # validates (driver 'agent': the caller acts); no SUMO yet
    if cfg.population is not None:
        from cosim.world.checks import check_driver_options

        try:
            people = participants(cfg)
        except ValueError as err:
            raise ConfigError(str(cfg.file), "[population]", str(err)) from None
        # a participant changes one vehicle's driver only: the world checks above hold for
        # every participant, their drivers' options are checked one by one (fast)
        agents = [v.name for v in cfg.vehicles if v.driver == "agent"]
        for number, preset in people:
            check_driver_options(with_participant(cfg, number, preset), agents, str(cfg.file))
    return probe


def check_total_races(cfg: ScenarioConfig, laps: int, where: str, field: str) -> int:
    """The races of a run (laps x participants); ConfigError beyond MAX_LAPS."""
    from agents.commands.limits import MAX_LAPS
    from agents.runs.races import participants

    groups = max(1, len(participants(cfg))) if cfg.population else 1
    total = laps * groups
    if total > MAX_LAPS:
        raise ConfigError(
            where, field, f"{laps} races x {groups} participants = {total} races; a run "
            f"has at most {MAX_LAPS}",
        )  # fmt: skip
    return total


def replay_saver(
    out: Path, cfg: ScenarioConfig, probe: WorldBatch, colours: dict[str, str]
) -> Callable[[RaceResult], None]:
    """A per-race callback writing ``out/replays/race_NNNN.npz`` (`coopdrive replay`)."""
    from agents.runs.replay_io import replay_path, save_replay

    def save(result: RaceResult) -> None:
        save_replay(
            replay_path(out, result.race + 1),
            result,
            scenario=cfg.name,
            track=probe.track,
            kinds=[v.kind for v in cfg.vehicles],
            colours=[colours[n] for n in cfg.vehicle_names],
            dt_s=cfg.physics.control_dt_s,
            ray_angles_rad=probe.ray_angles_rad,
            vehicle_size_m=(probe.params.length_m, probe.params.width_m),
        )

    return save


def run_meta(
    cfg: ScenarioConfig,
    *,
    scenario_file: str,
    laps: int,
    seed: int,
    meta_extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The `meta` block of results.json: the run's settings and provenance (no wall time,
    no dates: the same run writes the same bytes)."""
    from agents.provenance import provenance

    return {
        "scenario": cfg.name,
        "scenario_file": scenario_file,
        "laps": laps,
        "seed": seed,
        "commit": _commit(),
        "provenance": provenance(cfg.file),
        "vehicles": {
            v.name: {
                "lane": v.lane,
                "kind": v.kind,
                "driver": v.driver,
                "driver_options": dict(v.driver_options),
            }
            for v in cfg.vehicles
        },
        "v2v": cfg.v2v.topology,
        "population": None
        if cfg.population is None
        else vars(cfg.population) | {"behaviours": list(cfg.population.behaviours)},
    } | dict(meta_extra or {})


def write_tables(out: Path, results: list[RaceResult], meta: dict[str, Any]) -> None:
    """Write results.csv and results.json (atomically) for the races in `results`."""
    from agents.runs.results_io import atomic_write_text, results_csv, results_json

    atomic_write_text(out / "results.csv", results_csv(results))
    atomic_write_text(out / "results.json", results_json(results, meta))


def write_results(
    out: Path,
    cfg: ScenarioConfig,
    results: list[RaceResult],
    *,
    scenario_file: str,
    laps: int,
    seed: int,
    track: Track,
    colours: dict[str, str],
    recorded: bool,
    meta_extra: dict[str, Any] | None = None,
) -> None:
    """Write results.csv, results.json and trajectories.png into `out`; print the per-lap
    table, the summary and what was written (shared by `run` and `drive`)."""
    from agents.runs.results_io import lap_table, summary_text
    from agents.viz.plots import plot_trajectories

    meta = run_meta(cfg, scenario_file=scenario_file, laps=laps, seed=seed, meta_extra=meta_extra)
    write_tables(out, results, meta)
    plot_trajectories(
        track,
        results,
        out / "trajectories.png",
        colours=colours,
        title=f"{cfg.name}: {len(results)} races",
    )
    print(lap_table(results))
    print(summary_text(results))
    extra = f", {out / 'replays'}/" if recorded else ""
    print(f"wrote {out / 'results.csv'}, {out / 'results.json'}, {out / 'trajectories.png'}{extra}")


def check_laps_and_seed(laps: int, seed: int) -> None:
    """ConfigError naming the command-line option for a lap count outside 1..MAX_LAPS or a
    seed outside 0..2**31-1."""
    from agents.commands.limits import MAX_LAPS, MAX_SEED

    if laps < 1:
        raise ConfigError("command line", "--laps", f"must be at least 1, got {laps}")
    if laps > MAX_LAPS:
        raise ConfigError("command line", "--laps", f"must be at most {MAX_LAPS}, got {laps}")
    if seed < 0:
        raise ConfigError("command line", "--seed", f"must be >= 0, got {seed}")
    if seed > MAX_SEED:
        raise ConfigError("command line", "--seed", f"must be at most {MAX_SEED}, got {seed}")


def refuse_agents(cfg: ScenarioConfig, scenario: str | Path, why: str) -> None:
    """ConfigError if a vehicle has driver 'agent' (nobody would act for it here)."""
    agents = [v.name for v in cfg.vehicles if v.driver == "agent"]
    if agents:
        raise ConfigError(
            str(scenario), "vehicles", f"{agents} have driver 'agent'; {why} "
            "(e.g. driver = \"policy\" with a model)"
        )  # fmt: skip


def with_gui_delay(cfg: ScenarioConfig, delay_ms: float | None, gui: bool) -> ScenarioConfig:
    """`cfg` with --delay MS as its sumo-gui delay (ConfigError without a GUI or out of range)."""
    if delay_ms is None:
        return cfg
    if not gui:
        raise ConfigError("command line", "--delay", "only applies with --gui (sumo-gui)")
    if not 0.0 <= delay_ms <= 10000.0:
        raise ConfigError("command line", "--delay", f"must be 0..10000 ms, got {delay_ms}")
    from dataclasses import replace

    return replace(cfg, sumo=replace(cfg.sumo, gui_delay_ms=float(delay_ms)))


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


def run_command(args: argparse.Namespace) -> int:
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
