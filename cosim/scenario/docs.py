"""Write docs/scenario_format.md from the scenario dataclasses (python -m cosim.scenario.docs)."""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

from cosim.scenario import placement_tables, schema, traffic_tables

_HEADER = """# Scenario file format

A scenario is a TOML file (data only: no code, drivers and policies by registered
name). `coopdrive check FILE` validates one. Unknown keys, wrong types, out-of-range
values and missing files are refused with one line naming the file and the field.

A file may start from another one with `extends = "other.toml"` (relative to the file):
tables merge key by key, other values (arrays included) replace. Paths are relative to
the file that sets them.

Limits, so that no file can hang a run or exhaust memory: a scenario file (and each
file it extends, at most 8 deep) is a regular UTF-8 file of at most 1 MiB, nested at most
32 levels; every number is finite (only the keys that say `inf` allow it) and, where a
key names no bound of its own, at most 1e6 in size (integers: 2**31 - 1); reward weights
are at most 1e4 in size; a string is at most 1000 characters and an array at most 10000
entries unless the key says less. Driver options whose name ends in `_path` (e.g.
`model_path`) are files relative to the scenario file that sets them, as every path here.

This page is generated from `cosim/scenario/schema.py`, `placement_tables.py` and
`traffic_tables.py` by
`python -m cosim.scenario.docs`; do not edit it by hand.
"""


def describe_schema(cls: type, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """Rows (key, type, default, doc) documenting a config dataclass, for the docs."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init or f.metadata.get("internal"):
            continue
        tp = hints[f.name]
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp):
            rows.extend(describe_schema(typing.cast(type, tp), f"{key}."))
            continue
        if f.default is not dataclasses.MISSING:
            default = repr(f.default)
        elif f.default_factory is not dataclasses.MISSING:
            default = repr(f.default_factory())
        else:
            default = "required"
        doc = f.metadata.get("doc", "")
        unit = f.metadata.get("unit", "")
        rows.append((key, _type_name(tp), default, f"{doc} [{unit}]" if unit else doc))
    return rows


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in args)
    if origin in (Union, types.UnionType):
        return " | ".join(_type_name(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"array of {_type_name(args[0])}"
        return "[" + ", ".join(_type_name(a) for a in args) + "]"
    if tp is type(None):
        return "none"
    if dataclasses.is_dataclass(tp):
        return "table"
    return getattr(tp, "__name__", str(tp))


def _table(cls: type, title: str) -> str:
    rows = describe_schema(cls)
    hints = typing.get_type_hints(cls)
    nested = {f.name for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}
    rows = [r for r in rows if r[0].split(".")[0] not in nested]
    out = [
        f"\n## {title}\n",
        inspect.cleandoc(cls.__doc__ or ""),
        "",
        "| key | type | default | meaning |",
        "|---|---|---|---|",
    ]
    for key, tp, default, doc in rows:
        default = default.replace("mappingproxy({})", "{}")
        out.append(f"| `{key}` | {tp.replace('|', '/')} | `{default}` | {doc} |")
    return "\n".join(out) + "\n"


def render() -> str:
    """The whole page as Markdown."""
    parts = [_HEADER, _table(schema.ScenarioConfig, "Top level")]
    tables = [
        ("[track]", schema.TrackConfig),
        ("[track.generator]", schema.CourseGeneratorConfig),
        ("[physics]", schema.PhysicsConfig),
        ("[sensors]", schema.SensorConfig),
        ("[v2v]", schema.V2VConfig),
        ("[rewards]", schema.RewardConfig),
        ("[episode]", schema.EpisodeConfig),
        ("[start]", placement_tables.StartConfig),
        ("[obstacles]", placement_tables.ObstacleConfig),
        ("[[obstacles.placements]]", placement_tables.ObstaclePlacement),
        ("[[vehicles]]", schema.VehicleConfig),
        ("[traffic]", traffic_tables.TrafficConfig),
        ("[[traffic.vtypes]]", traffic_tables.VehicleTypeConfig),
        ("[[traffic.flows]]", traffic_tables.FlowConfig),
        ("[[traffic.cars]]", traffic_tables.SumoCarConfig),
        ("[population]", traffic_tables.PopulationConfig),
        ("[sumo]", traffic_tables.SumoConfig),
    ]
    for title, cls in tables:
        parts.append(_table(cls, title))
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    """Write (or with --check, compare) the generated page."""
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument(
        "--out", default=str(Path(__file__).resolve().parents[2] / "docs" / "scenario_format.md")
    )
    p.add_argument("--check", action="store_true", help="exit 1 if the page is out of date")
    args = p.parse_args(argv)
    text = render()
    path = Path(args.out)
    if args.check:
        return 0 if path.exists() and path.read_text() == text else 1
    path.write_text(text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
