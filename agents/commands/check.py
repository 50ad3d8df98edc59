"""`coopdrive check`: validate a scenario and say what it sets up, the track measured for
its car (length, lanes, tightest radius per lane, narrowest road, friction limits)."""

from __future__ import annotations

import argparse

from cosim.scenario.loader import load_scenario
from cosim.scene.track_report import track_report


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register `check` (its arguments; nothing heavy imported here)."""
    p = sub.add_parser("check", help="validate a scenario file and say what it sets up")
    p.add_argument("scenario", help="scenario name or file (TOML)")
    return p


def run(args: argparse.Namespace) -> int:
    """Print what the scenario sets up; every check of `run` without starting SUMO."""
    from agents.runs.checks import check_scenario

    cfg = load_scenario(args.scenario)
    t = cfg.track
    if cfg.population is not None:
        from agents.runs.checks import check_total_races

        laps = cfg.population.laps_per_participant
        check_total_races(cfg, laps, str(args.scenario), "[population].laps_per_participant")
    # refuses an undrivable track with one line (exit 2); [sumo] gui needs a display in `run`
    probe = check_scenario(cfg, cfg.sumo.gui)
    track = probe.track
    print(f"{cfg.name}: {cfg.description}")
    print(
        f"  track: {t.net.name}, {track.length_m:.1f} m, {track.n_lanes} lanes, "
        f"start {track.start_s_m:.1f} m, finish {track.finish_s_m:.1f} m"
    )
    for line in track_report(track, probe.params).lines():
        print(f"    {line}")
    for v in cfg.vehicles:
        print(f"  vehicle {v.name}: {v.kind}, {v.lane} lane, driver {v.driver}")
    print(f"  v2v: {cfg.v2v.topology}; laps {cfg.laps}; seed {cfg.seed}")
    return 0
