"""`agents.commands.options`: the subcommands' shared registration and options."""

from __future__ import annotations

import argparse

from agents.cli import _parser
from agents.commands.options import add_out_folder, add_quiet, add_seed, command


def test_command_joins_the_description_into_one_paragraph() -> None:
    sub = argparse.ArgumentParser().add_subparsers()
    p = command(sub, "x", help="one line", description="a paragraph\n    over   two lines")
    assert p.description == "a paragraph over two lines"
    add_seed(p)
    add_out_folder(p, "runs/<name>")
    add_quiet(p)
    args = p.parse_args(["--seed", "3", "--quiet"])
    assert (args.seed, args.out, args.quiet) == (3, None, True)
    assert "output folder (default: runs/<name>)" in p.format_help()


def test_every_description_is_one_paragraph_of_single_spaces() -> None:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        if p.description is not None:
            assert p.description == " ".join(p.description.split()), name
