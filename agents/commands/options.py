"""What the subcommands' argument tables share (each `agents/commands/*.add_parser`).

`command` registers a subcommand from its one-line help and its description: one
paragraph that argparse re-wraps to the terminal, so it is written as one triple-quoted
string (its line breaks and indentation become single spaces). The `add_*` functions add an
option that several commands take, with one help text.
"""

from __future__ import annotations

import argparse

SubParsers = argparse._SubParsersAction


def command(
    sub: SubParsers, name: str, *, help: str, description: str, epilog: str | None = None
) -> argparse.ArgumentParser:
    """The parser of subcommand `name` (its options are added by the caller); the
    description's line breaks and indentation become single spaces."""
    return sub.add_parser(name, help=help, description=" ".join(description.split()), epilog=epilog)


def add_seed(p: argparse.ArgumentParser) -> None:
    """`--seed`: the run seed, by default the scenario file's."""
    p.add_argument("--seed", type=int, default=None, help="run seed (default: the file's seed)")


def add_out_folder(p: argparse.ArgumentParser, default: str) -> None:
    """`--out`: the output folder; `default` says what it is when not given."""
    p.add_argument("--out", default=None, help=f"output folder (default: {default})")


def add_quiet(p: argparse.ArgumentParser) -> None:
    """`--quiet`: no progress bar."""
    p.add_argument("--quiet", action="store_true", help="no progress bar")
