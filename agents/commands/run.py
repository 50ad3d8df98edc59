"""`coopdrive run`: races of a scenario, the per-lap table, CSV/JSON results, a plot,
and a recording of every race for `coopdrive replay`."""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim.errors import ConfigError, CoopDriveError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig
from cosim.world import WorldBatch

if TYPE_CHECKING:
    from agents.races import RaceResult
    from cosim.track import Track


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
    from agents.races import participants, with_participant

    if gui and not os.environ.get("DISPLAY"):
        raise CoopDriveError("--gui needs a display (DISPLAY is not set); run without --gui")
    probe = WorldBatch(cfg, 1, agents=())  # validates; SUMO is not started
    if cfg.population is not None:
        try:
            people = participants(cfg)
        except ValueError as err:
            raise ConfigError(str(cfg.file), "[population]", str(err)) from None
        for number, preset in people:
            WorldBatch(with_participant(cfg, number, preset), 1, agents=())
    return probe


def replay_saver(
    out: Path, cfg: ScenarioConfig, probe: WorldBatch, colours: dict[str, str]
) -> Callable[[RaceResult], None]:
    """A per-race callback writing ``out/replays/race_NNNN.npz`` (`coopdrive replay`)."""
    from agents.replay_io import replay_path, save_replay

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
    from agents.plots import plot_trajectories
    from agents.provenance import provenance
    from agents.results_io import (
        atomic_write_text,
        lap_table,
        results_csv,
        results_json,
        summary_text,
    )

    meta = {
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
    atomic_write_text(out / "results.csv", results_csv(results))
    atomic_write_text(out / "results.json", results_json(results, meta))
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
    """ConfigError naming the command-line option for fewer than 1 lap or a negative seed."""
    if laps < 1:
        raise ConfigError("command line", "--laps", f"must be at least 1, got {laps}")
    if seed < 0:
        raise ConfigError("command line", "--seed", f"must be >= 0, got {seed}")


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


def run_command(args: argparse.Namespace) -> int:
    """Validate everything first, then race, then write the outputs."""
    from tqdm import tqdm

    from agents.plots import vehicle_colours
    from agents.races import participants, run_races

    cfg = load_scenario(args.scenario)
    default_laps = cfg.population.laps_per_participant if cfg.population else cfg.laps
    laps = default_laps if args.laps is None else args.laps
    seed = cfg.seed if args.seed is None else args.seed
    check_laps_and_seed(laps, seed)
    refuse_agents(cfg, args.scenario, "`run` needs a driver for every vehicle")
    gui = bool(args.gui or cfg.sumo.gui)
    cfg = with_gui_delay(cfg, getattr(args, "delay", None), gui)
    out = Path(args.out) if args.out else Path("runs") / cfg.name
    if out.exists() and not out.is_dir():
        raise ConfigError("command line", "--out", f"{out} exists and is not a folder")
    probe = check_scenario(cfg, gui)

    groups = max(1, len(participants(cfg))) if cfg.population else 1
    total = laps * groups
    what = f"{laps} races x {groups} participants" if cfg.population else f"{laps} races"
    print(f"{cfg.name}: {cfg.description} - {what}, seed {seed}", file=sys.stderr)
    log = logging.getLogger("coopdrive")  # -v shows these
    log.info("scenario file %s, output folder %s", cfg.file, out)
    log.info("SUMO options %s, outputs %s", dict(cfg.sumo.options), list(cfg.sumo.outputs))
    colours = vehicle_colours(list(cfg.vehicle_names), {v.name: v.color for v in cfg.vehicles})
    record = not args.no_record
    save = replay_saver(out, cfg, probe, colours)

    def saved(result: RaceResult) -> None:
        bar.update(1)
        if record:
            save(result)

    bar = tqdm(total=total, unit="race", disable=args.quiet, file=sys.stderr)
    fcd = out / "fcd" if cfg.sumo.fcd_output else None
    outputs = out / "sumo" if cfg.sumo.outputs else None
    results = run_races(
        cfg, laps, seed, gui=gui, fcd_dir=fcd, outputs_dir=outputs, on_race=saved,
        record_rays=record,
    )  # fmt: skip
    bar.close()
    write_results(
        out,
        cfg,
        results,
        scenario_file=str(args.scenario),
        laps=laps,
        seed=seed,
        track=probe.track,
        colours=colours,
        recorded=record,
    )
    return 0
