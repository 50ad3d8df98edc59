"""`coopdrive scenarios`: the bundled scenario files, by the name that runs them."""

from __future__ import annotations

import argparse

from agents.commands.options import SubParsers, command

HELP = "list the bundled scenarios (run any by name: coopdrive run NAME)"
DESCRIPTION = """List the scenario files shipped with coopdrive, with the name that finds them
from any folder (`coopdrive run stage4_bidirectional`), and the bundled matrices (`coopdrive
evaluate paper`) and curricula (`coopdrive train curriculum`)."""


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """The `scenarios` subcommand."""
    p = command(sub, "scenarios", help=HELP, description=DESCRIPTION)
    p.add_argument("--paths", action="store_true", help="also print each file's path")
    return p


def _describe(path) -> str | None:
    """The scenario's description, or None for a file that is not a whole scenario."""
    import tomllib

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return None
    if "stages" in data:
        return f"curriculum: {len(data['stages'])} stages"
    if "cells" in data or "grid" in data:
        return f"matrix: {data.get('description', '')}"
    if "name" not in data:
        return None
    from cosim.scenario.loader import load_scenario

    try:
        return load_scenario(path).description or "-"
    except Exception as err:  # a broken bundled file is shown, not fatal for the listing
        return f"(invalid: {err})"


def run(args: argparse.Namespace) -> int:
    """Print name, description (and path) of each bundled file."""
    from cosim.catalog import MATRIX_DIRS, SCENARIO_DIRS, bundled

    found = bundled(SCENARIO_DIRS + MATRIX_DIRS)
    if not found:
        print("no bundled scenarios found (is the `scenarios` package installed?)")
    for name, path in found.items():
        desc = _describe(path)
        if desc is None:
            continue
        print(f"{name:34s} {desc}" + (f"  [{path}]" if args.paths else ""))
    return 0
