"""Reading config files safely: regular files only, at most 1 MiB, UTF-8, bounded nesting.

Every check raises `cosim.errors.ConfigError` naming the file, so a device, a pipe, a
folder or a huge file given as a scenario is one line, never a hang or a MemoryError.
`toml_value` writes values back as TOML (the matrices `reproduce` writes, the tests'
generated scenarios).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from cosim.errors import ConfigError, clip

MAX_FILE_BYTES = 1 << 20  # a scenario / matrix / curriculum file is at most 1 MiB
MAX_NESTING = 32  # tables and arrays nested deeper than this are refused


def file_problem(path: Path, what: str = "file") -> str | None:
    """Why `path` cannot be read as a file (None if it is a regular file)."""
    try:
        if path.is_file():
            return None
        if path.is_dir():
            return f"is a directory, not a {what}"
        if path.exists():
            return f"is not a regular file (a device, pipe or socket), not a {what}"
    except (OSError, ValueError) as err:
        return f"cannot be read ({err})"
    return "file not found"


def read_capped(path: Path, shown: str, limit: int = MAX_FILE_BYTES, what: str = "file") -> bytes:
    """The bytes of a regular file of at most `limit` bytes; ConfigError otherwise."""
    problem = file_problem(path, what)
    if problem:
        raise ConfigError(shown, "", problem)
    try:
        with path.open("rb") as fh:
            data = fh.read(limit + 1)
    except OSError as err:
        raise ConfigError(shown, "", f"cannot read: {clip(err)}") from None
    if len(data) > limit:
        raise ConfigError(shown, "", f"larger than {limit / 2**20:g} MiB, not a {what}")
    return data


def _depth(value: Any) -> int:
    """How deeply tables and arrays nest in `value` (iterative: no recursion limit)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_NESTING:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def read_toml(path: Path, shown: str, what: str = "scenario file") -> dict[str, Any]:
    """Parse a TOML file; ConfigError (file named as `shown`) if it is missing, not a
    regular file, larger than 1 MiB, not UTF-8, malformed or nested too deeply."""
    import tomllib

    raw = read_capped(path, shown, MAX_FILE_BYTES, what)
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ConfigError(shown, "", f"not UTF-8 text ({err.reason} at byte {err.start})") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(shown, "", f"not valid TOML: {clip(err, 200)}") from None
    except RecursionError:
        raise ConfigError(shown, "", f"nested more than {MAX_NESTING} levels deep") from None
    if _depth(data) > MAX_NESTING:
        raise ConfigError(shown, "", f"nested more than {MAX_NESTING} levels deep")
    return data


def toml_value(v: Any) -> str:
    """`v` as TOML text: booleans, integers, floats (inf, nan), strings, arrays and inline
    tables nested to any depth; TypeError for anything else."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        text = repr(v)  # inf, -inf and nan are TOML's own words
        return text if any(c in text for c in ".ein") else text + ".0"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string (surrogates make it invalid: refused)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        keys = [k if re.fullmatch(r"[A-Za-z0-9_\-]+", k) else json.dumps(k) for k in v]
        pairs = (f"{k} = {toml_value(x)}" for k, x in zip(keys, v.values(), strict=True))
        return "{ " + ", ".join(pairs) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
