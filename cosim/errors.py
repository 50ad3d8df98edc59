"""Exceptions that coopdrive raises on purpose, each with a message a user can act on."""

from __future__ import annotations

from typing import Any

MAX_MESSAGE = 600  # characters of one error line; longer messages are cut


def clip(value: Any, limit: int = 80, *, quote: bool = True) -> str:
    """`value` for a message: a string quoted (repr; unless `quote` is false), anything else
    as str, cut to `limit` characters with the full length said, so a huge value never
    floods a line."""
    if isinstance(value, str) and quote:
        text, n = repr(value[:limit]), len(value)
    else:
        full = str(value)
        text, n = full[:limit], len(full)
    return text + (f"... ({n} characters)" if n > limit else "")


def one_line(message: str, limit: int = MAX_MESSAGE) -> str:
    """`message` on one line (newlines become spaces), cut to `limit` characters."""
    flat = " ".join(message.split())
    return flat if len(flat) <= limit else flat[: limit - 3] + "..."


class CoopDriveError(Exception):
    """Base class of coopdrive's own errors; the CLI prints these as one line and exits
    with `exit_status`: 2 (bad input) unless a subclass says otherwise."""

    exit_status = 2


class ConfigError(CoopDriveError):
    """A scenario (or other config) file is unreadable, malformed or out of range.

    The message names the file, the field and what is wrong: ``file: field: problem``.
    """

    def __init__(self, file: str, field: str, problem: str) -> None:
        self.file = file
        self.field = field
        self.problem = problem
        shown = str(file) if len(str(file)) <= 300 else f"{str(file)[:300]}..."
        where = f"{shown}: {field}" if field else shown
        super().__init__(one_line(f"{where}: {problem}"))


class NetworkError(CoopDriveError):
    """A SUMO network file is missing or not loadable (checked before SUMO sees it)."""


class SimulationError(CoopDriveError):
    """SUMO refused a command, could not start or died; the message says what to fix.

    A runtime failure, not bad input: the CLI exits 1 for it."""

    exit_status = 1


class OutputError(CoopDriveError):
    """An output file or folder could not be written (disk full, permissions): exit 1."""

    exit_status = 1
