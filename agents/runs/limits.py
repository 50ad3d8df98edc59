"""Bounds of the command-line numbers: what one machine can do in reasonable time and memory.

Each check raises `ConfigError("command line", "--option", ...)`: exit 2, one line.
"""

from __future__ import annotations

import math

from cosim.errors import ConfigError

MAX_LAPS = 100_000  # races of one run (the scenario field `laps` has the same bound)
MAX_SEED = 2**31 - 1  # SUMO's --seed is a C int
MAX_WORKERS = 256


def check_range(option: str, value: float, low: float, high: float) -> None:
    """ConfigError unless low <= value <= high (and finite)."""
    if not (isinstance(value, int) or math.isfinite(value)):
        raise ConfigError("command line", option, f"must be a finite number, got {value}")
    if value < low:
        raise ConfigError("command line", option, f"must be at least {low:g}, got {value:g}")
    if value > high:
        raise ConfigError("command line", option, f"must be at most {high:g}, got {value:g}")
