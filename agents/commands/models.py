"""`coopdrive models`: the shipped trained models and how they were made."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register `models`."""
    return sub.add_parser("models", help="list the shipped trained models and how they were made")


def run(args: argparse.Namespace) -> int:
    """List the shipped models: steps, time, commit, evaluation, how they were selected."""
    from agents.policy_io import read_manifest, shipped_models

    found = shipped_models()
    if not found:
        print("no shipped models (train with: coopdrive train scenarios/curriculum.toml --ship)")
    for name, path in found.items():
        m = read_manifest(path)
        ev = m.get("evaluation") or {}
        steps = (m.get("steps") or {}).get("total", "?")
        crash_free, lap = ev.get("crash_free"), ev.get("mean_lap_time_s")
        crash_free_s = _pct(crash_free)
        lap_s = f"{lap:.2f} s" if isinstance(lap, float | int) else "-"
        print(
            f"{name:16s} trainee {m.get('trainee', '?')}, {steps} steps, "
            f"{m.get('wall_time_s', '?')} s, commit {str(m.get('commit', '?'))[:10]}, "
            f"eval {crash_free_s} crash-free of {ev.get('laps', '?')} laps, mean lap {lap_s}"
        )
        _print_start(m, path, ev, crash_free_s, lap_s)
        sel = m.get("selection")
        if isinstance(sel, dict):
            chosen = f"{sel.get('layouts', '?')} layouts of {sel.get('scenario', '?')}"
        else:  # made before validation layouts existed
            chosen = f"{m.get('eval_scenario', '?')} (no selection record: the test layouts)"
        print(f"{'':16s} mode {m.get('mode', 'imitation_ppo')}, weights selected on {chosen}")
        if path.with_name("policy.zip").is_file():
            print(f"{'':16s} files: {path} (.npz), {path.with_name('policy.zip')} (PPO.load)")
    return 0


def _print_start(m: dict, path: Path, ev: dict, crash_free_s: str, lap_s: str) -> None:
    """The imitation-only (or pure-PPO start) evaluation beside the shipped weights'."""
    start = _start_evaluation(m, path)
    if start is None:
        return
    what = "imitation only" if m.get("mode", "imitation_ppo") != "pure_ppo" else "start"
    kept = ev.get("timesteps", "?")
    lap0 = start.get("mean_lap_time_s")
    lap0_s = f"{lap0:.2f} s" if isinstance(lap0, float | int) else "-"
    print(
        f"{'':16s} same evaluation: {what} (PPO step 0) {_pct(start.get('crash_free'))}"
        f" crash-free, lap {lap0_s}; shipped (PPO step {kept}) {crash_free_s}, "
        f"lap {lap_s}"
    )


def _pct(x: object) -> str:
    return f"{100 * x:.0f} %" if isinstance(x, float | int) else "?"


def _start_evaluation(manifest: dict, policy: Path) -> dict | None:
    """The stage's evaluation before any PPO update (the imitation result, or the start
    weights in pure-PPO mode): the manifest's ``start_evaluation``, else the step-0 row of
    the evals.csv beside the policy (older manifests); None if neither has it."""
    start = manifest.get("start_evaluation")
    if isinstance(start, dict):
        return start
    evals = policy.with_name("evals.csv")
    if not evals.is_file():
        return None
    with evals.open(newline="") as fh:
        for row in csv.DictReader(fh):
            if row.get("timesteps") == "0":
                try:
                    lap = row.get("mean_lap_time_s") or None
                    return {
                        "crash_free": float(row["crash_free"]),
                        "mean_lap_time_s": float(lap) if lap else None,
                    }
                except (KeyError, ValueError):
                    return None
    return None
