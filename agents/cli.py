"""The `coopdrive` command line: subcommands in one place, ``main(argv) -> exit status``.

Exit status: 0 done; 1 a runtime failure (SUMO died, a file could not be written: one
line saying what failed); 2 bad input (scenario, paths, options: one line on stderr naming
the file and the field, no traceback, nothing written); 130 interrupted (Ctrl-C / SIGINT:
the races finished so far are kept, `--resume` continues).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import typing
from collections.abc import Sequence

from cosim.errors import CoopDriveError, one_line

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
# the subcommands, in --help order: each module of agents/commands/ has add_parser(sub) and
# run(args) -> exit status (`catalog` is `coopdrive scenarios`)
COMMANDS = (
    "run", "train", "replay", "drive", "reproduce", "plot_training", "export", "catalog", "net",
    "check", "evaluate", "drivers", "models",
)  # fmt: skip


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (the command's --help has the rest)."""

    def error(self, message: str) -> typing.NoReturn:
        """Print one line and exit 2 (argparse prints the whole usage)."""
        line = one_line(f"{self.prog}: error: {message} (see {self.prog} --help)", 300)
        self.exit(EXIT_USAGE, line + "\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="coopdrive",
        description="SUMO-based co-simulation for cooperative autonomous driving with deep RL. "
        "Each experiment is a scenario file (TOML); the bundled ones run by name "
        "(`coopdrive scenarios` lists them).",
        epilog="Example: coopdrive run stage4_bidirectional --laps 10 --out runs/stage4",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    p.add_argument(
        "-q", "--quiet", dest="global_quiet", action="store_true",
        help="no progress bars, no warnings (errors still print)",
    )  # fmt: skip
    p.add_argument(
        "-v", "--verbose", dest="verbosity", action="count", default=0,
        help="more log output (-v info, -vv debug)",
    )  # fmt: skip
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"agents.commands.{name}")
        module.add_parser(sub).set_defaults(func=module.run)
    return p


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("coopdrive")
    except PackageNotFoundError:
        return "unknown"


def _verbosity(args: argparse.Namespace) -> None:
    """Apply -q / -v: logging level, warnings, the commands' own --quiet."""
    import logging
    import warnings

    if args.global_quiet:
        if hasattr(args, "quiet"):
            args.quiet = True
        warnings.simplefilter("ignore")
        logging.basicConfig(level=logging.ERROR)
    elif args.verbosity:
        logging.basicConfig(level=logging.DEBUG if args.verbosity > 1 else logging.INFO)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with `argv` (default: sys.argv[1:]); returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    _verbosity(args)
    try:
        return int(args.func(args))
    except CoopDriveError as err:
        status = int(getattr(err, "exit_status", EXIT_USAGE))
        kind = "error" if status == EXIT_USAGE else "failed"
        print(one_line(f"coopdrive: {kind}: {err}"), file=sys.stderr)
        return status
    except KeyboardInterrupt:
        print("coopdrive: interrupted (exit 130)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `coopdrive ... | head`: the reader has gone, so stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as err:  # disk full, permissions, a vanished folder
        print(one_line(f"coopdrive: failed: I/O error: {err}; nothing else was changed"),
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILURE
    except Exception as err:  # a bug: one line (COOPDRIVE_DEBUG=1 shows the traceback)
        if os.environ.get("COOPDRIVE_DEBUG"):
            raise
        print(one_line(f"coopdrive: failed: internal error {type(err).__name__}: {err} "
                       "(a bug: please report it; COOPDRIVE_DEBUG=1 shows the traceback)"),
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
