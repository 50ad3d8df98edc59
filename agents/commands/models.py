"""`coopdrive models`: the shipped trained models and how they were made."""

from __future__ import annotations

import argparse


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
        crash_free_s = f"{100 * crash_free:.0f} %" if isinstance(crash_free, float | int) else "?"
        lap_s = f"{lap:.2f} s" if isinstance(lap, float | int) else "-"
        print(
            f"{name:16s} trainee {m.get('trainee', '?')}, {steps} steps, "
            f"{m.get('wall_time_s', '?')} s, commit {str(m.get('commit', '?'))[:10]}, "
            f"eval {crash_free_s} crash-free of {ev.get('laps', '?')} laps, mean lap {lap_s}"
        )
        sel = m.get("selection")
        if isinstance(sel, dict):
            chosen = f"{sel.get('layouts', '?')} layouts of {sel.get('scenario', '?')}"
        else:  # made before validation layouts existed
            chosen = f"{m.get('eval_scenario', '?')} (no selection record: the test layouts)"
        print(f"{'':16s} mode {m.get('mode', 'imitation_ppo')}, weights selected on {chosen}")
        if path.with_name("policy.zip").is_file():
            print(f"{'':16s} files: {path} (.npz), {path.with_name('policy.zip')} (PPO.load)")
    return 0
