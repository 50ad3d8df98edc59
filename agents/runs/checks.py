"""Checks of a scenario and a run before anything races: the scenario against its track
and drivers (every participant's too), the run's size, seeds, --gui and --delay.

Each raises `cosim.errors.ConfigError` (exit 2, one line naming the file or option) or
`CoopDriveError`; `coopdrive run`, `drive`, `check` and the evaluation matrix call them.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from cosim.errors import ConfigError, CoopDriveError
from cosim.scenario.schema import ScenarioConfig

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch


def check_scenario(cfg: ScenarioConfig, gui: bool = False) -> WorldBatch:
    """Every check that can run without SUMO: the scenario against its track, the drivers'
    options (each participant's too), obstacle placement, a display for --gui. Returns
    the (not started) world, for its track and settings."""
    from agents.runs.races import participants, with_participant
    from cosim.world.batch import WorldBatch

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
    from agents.runs.limits import MAX_LAPS
    from agents.runs.races import participants

    groups = max(1, len(participants(cfg))) if cfg.population else 1
    total = laps * groups
    if total > MAX_LAPS:
        raise ConfigError(
            where, field, f"{laps} races x {groups} participants = {total} races; a run "
            f"has at most {MAX_LAPS}",
        )  # fmt: skip
    return total



def check_laps_and_seed(laps: int, seed: int) -> None:
    """ConfigError naming the command-line option for a lap count outside 1..MAX_LAPS or a
    seed outside 0..2**31-1."""
    from agents.runs.limits import MAX_LAPS, MAX_SEED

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
