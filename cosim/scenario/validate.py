"""Turn plain TOML data into frozen dataclasses, rejecting anything unexpected.

Each dataclass field may carry metadata made by :func:`spec` (doc, unit, bounds,
pattern). Validation walks the annotations: unknown keys, wrong types, out-of-range
values and missing required fields raise :class:`cosim.errors.ConfigError` naming the
file and the dotted field (``[obstacles].count``), never a traceback for the user.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Literal, Union

from cosim.errors import ConfigError, clip
from cosim.scenario.files import (  # noqa: F401 (read_toml, MAX_*: this module's API too)
    MAX_FILE_BYTES,
    MAX_NESTING,
    file_problem,
    read_capped,
    read_toml,
)

_MISSING = dataclasses.MISSING

# bounds of every number that its field does not bound itself: far beyond any real
# scenario, small enough that sums over a long run stay finite
FLOAT_LIMIT = 1e6
INT_LIMIT = 2**31 - 1
MAX_ITEMS = 10_000  # entries of an array whose field sets no max_len
MAX_STR = 1_000  # characters of a string whose field sets no max_len or pattern


def spec(
    default: Any = _MISSING,
    *,
    doc: str,
    unit: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    pattern: str | None = None,
    min_len: int | None = None,
    max_len: int | None = None,
    default_factory: Callable[[], Any] | None = None,
    allow_inf: bool = False,
) -> Any:
    """A dataclass field with documentation and the checks the validator applies."""
    meta = {
        "doc": doc,
        "unit": unit,
        "ge": ge,
        "gt": gt,
        "le": le,
        "lt": lt,
        "pattern": pattern,
        "min_len": min_len,
        "max_len": max_len,
        "allow_inf": allow_inf,
    }
    if default_factory is not None:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class FieldError(ValueError):
    """A cross-field check of a config dataclass failed: `field` is wrong, and the file to
    name is the one that set `blame` (a sibling field that made `field` necessary)."""

    def __init__(self, field: str, problem: str, blame: str | None = None) -> None:
        super().__init__(f"{field}: {problem}")
        self.field, self.problem, self.blame = field, problem, blame


class Context:
    """Where a value came from: the file to name in errors and the folder for paths."""

    def __init__(self, file: str, base_dir: Path, origins: Mapping[str, str] | None = None):
        self.file = file
        self.base_dir = base_dir
        self.origins = dict(origins or {})

    def origin_of(self, path: str) -> str:
        """The file that set the dotted `path` (or one of its parents); default: the top file."""
        probe = path
        while probe:
            if probe in self.origins:
                return self.origins[probe]
            shorter = re.sub(r"(\.[^.\[]*|\[\d+\])$", "", probe)
            if shorter == probe:  # a top-level key nobody set
                break
            probe = shorter
        return self.file

    def base_of(self, path: str) -> Path:
        """The folder that relative paths in the dotted field `path` are relative to: that
        of the file that set the field."""
        origin = self.origin_of(path)
        return Path(origin).resolve().parent if origin != self.file else self.base_dir

    def fail(self, path: str, problem: str, blame: str | None = None) -> ConfigError:
        """Build the error for the dotted `path`, naming the file that set it (`extends`).

        `blame`: the dotted field whose file to name instead (for a missing key that
        another key requires).
        """
        return ConfigError(self.origin_of(blame or path), _display(path), problem)


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string {clip(value)}"
    if isinstance(value, int):
        return f"integer {_num(value)}"
    if isinstance(value, float):
        return f"number {value}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _display(path: str) -> str:
    """`obstacles.count` -> `[obstacles].count`; top-level keys stay bare."""
    if "." not in path:
        return path
    head, _, rest = path.rpartition(".")
    return f"[{head}].{rest}"


def _num(v: float) -> str:
    """A number as a person writes it: 2147483648, 0.25, 1e-06 (huge integers cut)."""
    if isinstance(v, int) or (math.isfinite(v) and float(v).is_integer() and abs(v) < 1e15):
        text = str(int(v)) if abs(v) < 10**60 else f"{str(int(v))[:20]}... ({len(str(v))} digits)"
        return text
    return repr(float(v))


def _check_bounds(value: float, meta: Mapping[str, Any], ctx: Context, path: str) -> None:
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if isinstance(value, float) and math.isnan(value):
        raise ctx.fail(path, "must be a number, not nan")
    if isinstance(value, float) and math.isinf(value) and not meta.get("allow_inf"):
        raise ctx.fail(path, f"must be finite, got {value}")
    checks = (
        ("ge", lambda v, b: v >= b, "at least"),
        ("gt", lambda v, b: v > b, "greater than"),
        ("le", lambda v, b: v <= b, "at most"),
        ("lt", lambda v, b: v < b, "less than"),
    )
    for key, ok, words in checks:
        bound = meta.get(key)
        if bound is not None and not ok(value, bound):
            raise ctx.fail(path, f"must be {words} {_num(bound)}{unit}, got {_num(value)}")
    if math.isinf(value):
        return
    # numbers the field does not bound itself are bounded all the same
    limit = INT_LIMIT if isinstance(value, int) else FLOAT_LIMIT
    if meta.get("le") is None and meta.get("lt") is None and value > limit:
        raise ctx.fail(path, f"must be at most {_num(limit)}{unit}, got {_num(value)}")
    if meta.get("ge") is None and meta.get("gt") is None and value < -limit:
        raise ctx.fail(path, f"must be at least {_num(-limit)}{unit}, got {_num(value)}")


def _bundled_file(value: str) -> Path | None:
    """A bundled network (``urban_track``) or scenario (``stage4_bidirectional``) by name."""
    from cosim.catalog import resolve_file, resolve_network

    net = resolve_network(value)
    if net is not None:
        return net.resolve()
    found = resolve_file(value)
    return found.resolve() if found.is_file() else None


def convert(tp: Any, value: Any, ctx: Context, path: str, meta: Mapping[str, Any]) -> Any:
    """Check `value` against the annotation `tp` and return it in its frozen form."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return _freeze(value)
    if origin in (Union, types.UnionType):
        return _convert_union(args, value, ctx, path, meta)
    if origin is Literal:
        if value not in args or isinstance(value, bool) != any(isinstance(a, bool) for a in args):
            choices = ", ".join(repr(a) for a in args)
            raise ctx.fail(path, f"must be one of {choices}, got {_describe(value)}")
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ctx.fail(path, f"must be a table, got {_describe(value)}")
        return build(tp, value, ctx, path)
    if origin is tuple:
        return _convert_tuple(args, value, ctx, path, meta)
    if origin is dict or tp is dict:
        if not isinstance(value, dict):
            raise ctx.fail(path, f"must be a table, got {_describe(value)}")
        return types.MappingProxyType({str(k): _freeze(v) for k, v in value.items()})
    if tp is bool:
        if not isinstance(value, bool):
            raise ctx.fail(path, f"must be true or false, got {_describe(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ctx.fail(path, f"must be an integer, got {_describe(value)}")
        _check_bounds(value, meta, ctx, path)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ctx.fail(path, f"must be a number, got {_describe(value)}")
        if isinstance(value, int) and abs(value) > 10**300:
            raise ctx.fail(path, f"must be a finite number, got {_describe(value)}")
        _check_bounds(float(value), meta, ctx, path)
        return float(value)
    if tp is str:
        return _convert_str(value, ctx, path, meta)
    if tp is Path:
        return _convert_path(value, ctx, path)
    raise TypeError(f"validator does not know the annotation {tp!r} at {path}")


def _convert_union(
    args: tuple[Any, ...], value: Any, ctx: Context, path: str, meta: Mapping[str, Any]
) -> Any:
    """`value` as the first member of a union that takes it (None for ``X | None``)."""
    if value is None and type(None) in args:
        return None
    choices = [a for a in args if a is not type(None)]
    if len(choices) == 1:  # X | None: X's own error, with its field path
        return convert(choices[0], value, ctx, path, meta)
    errors = []
    for arg in args:
        if arg is type(None):
            continue
        try:
            return convert(arg, value, ctx, path, meta)
        except ConfigError as err:
            errors.append(err.problem)
    raise ctx.fail(path, " or ".join(dict.fromkeys(errors)))


def _convert_tuple(
    args: tuple[Any, ...], value: Any, ctx: Context, path: str, meta: Mapping[str, Any]
) -> tuple:
    """An array as a tuple: ``tuple[X, ...]`` or fixed-length, entry counts and bounds checked."""
    if not isinstance(value, list):
        raise ctx.fail(path, f"must be an array, got {_describe(value)}")
    if len(value) > (meta.get("max_len") or MAX_ITEMS):
        n_max = meta.get("max_len") or MAX_ITEMS
        raise ctx.fail(path, f"takes at most {n_max} entries, got {len(value)}")
    if len(args) == 2 and args[1] is Ellipsis:
        items = [convert(args[0], v, ctx, _join(path, i), {}) for i, v in enumerate(value)]
    else:
        if len(value) != len(args):
            raise ctx.fail(path, f"must be an array of {len(args)} values, got {len(value)}")
        items = [
            convert(a, v, ctx, _join(path, i), {})
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        ]
    n_min, n_max = meta.get("min_len"), meta.get("max_len") or MAX_ITEMS
    if n_min is not None and len(items) < n_min:
        raise ctx.fail(path, f"needs at least {n_min} entries, got {len(items)}")
    if n_max is not None and len(items) > n_max:
        raise ctx.fail(path, f"takes at most {n_max} entries, got {len(items)}")
    for i, item in enumerate(items):
        if isinstance(item, (int, float)) and not isinstance(item, bool):
            _check_bounds(item, meta, ctx, _join(path, i))
    return tuple(items)


def _convert_str(value: Any, ctx: Context, path: str, meta: Mapping[str, Any]) -> str:
    """A string within its length limit and pattern."""
    if not isinstance(value, str):
        raise ctx.fail(path, f"must be a string, got {_describe(value)}")
    n_max = meta.get("max_len") or MAX_STR
    if len(value) > n_max:
        raise ctx.fail(
            path, f"must be at most {n_max} characters, got {len(value)} ({clip(value)})"
        )
    pat = meta.get("pattern")
    if pat and not re.fullmatch(pat, value):
        raise ctx.fail(path, f"{clip(value)} does not match the pattern {pat}")
    return value


def _convert_path(value: Any, ctx: Context, path: str) -> Path:
    """A readable file relative to the file that sets it, or a bundled one by name."""
    if not isinstance(value, str) or not value:
        raise ctx.fail(path, f"must be a file path string, got {_describe(value)}")
    if len(value) > 4096 or "\0" in value:
        raise ctx.fail(path, f"is not a usable file path: {clip(value)}")
    try:
        resolved = (ctx.base_of(path) / value).resolve()
    except (OSError, RuntimeError) as err:  # a symlink loop
        why = f"{clip(value, quote=False)} cannot be read ({clip(err)})"
        raise ctx.fail(path, why) from None
    problem = file_problem(resolved)
    if problem == "file not found":
        found = _bundled_file(value)  # a bundled network or scenario by name
        if found is not None:
            return found
        shown, looked = clip(value, quote=False), clip(resolved, 300)
        raise ctx.fail(path, f"file not found: {shown} (looked for {looked})")
    if problem:
        raise ctx.fail(path, f"{clip(value, quote=False)} {problem}")
    return resolved


def _freeze(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return types.MappingProxyType({str(k): _freeze(v) for k, v in value.items()})
    return value


def build(cls: type, data: Mapping[str, Any], ctx: Context, path: str = "") -> Any:
    """Build dataclass `cls` from a TOML table; rejects unknown and missing keys."""
    hints = typing.get_type_hints(cls)
    fields = {
        f.name: f for f in dataclasses.fields(cls) if f.init and not f.metadata.get("internal")
    }
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = str(unknown[0])
        close = difflib.get_close_matches(key[:100], list(fields), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        shown = key if len(key) <= 80 else f"{key[:80]}(+{len(key) - 80} characters)"
        table = f"[{path}]" if path else "the top level"
        known = ", ".join(sorted(fields))
        raise ctx.fail(
            _join(path, shown),
            f"unknown key in {table}{hint}; known keys: {known}",
            blame=_join(path, key),
        )
    kwargs = {}
    for name, f in fields.items():
        sub = _join(path, name)
        if name in data:
            kwargs[name] = convert(hints[name], data[name], ctx, sub, f.metadata)
        elif f.default is _MISSING and f.default_factory is _MISSING:
            raise ctx.fail(sub, "is required but missing")
    try:
        return cls(**kwargs)
    except FieldError as err:
        blame = _join(path, err.blame) if err.blame else None
        raise ctx.fail(_join(path, err.field), err.problem, blame=blame) from None
    except ValueError as err:
        # a cross-field check says "field: problem"; name that field (and its file)
        msg = str(err)
        head, sep, rest = msg.partition(": ")
        if sep and head in fields:
            raise ctx.fail(_join(path, head), rest) from None
        raise ctx.fail(path, msg) from None
