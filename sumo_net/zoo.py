"""The track zoo: committed sets of generated-course seeds, built on demand.

``sumo_net/track_zoo/train.toml`` (200 seeds) and ``sumo_net/track_zoo/test.toml``
(20 seeds, disjoint) hold only parameters; `build_zoo_course` builds a course once into the cache
(`sumo_net.course.generate_course`). The urban track (``sumo_net/urban_track.net.xml``) is
the test set's fixed extra member (see docs/tracks.md).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from sumo_net.course import BuiltCourse, generate_course
from sumo_net.generator import GeneratorParams

ZOO_DIR = Path(__file__).resolve().parent / "track_zoo"
SETS = ("train", "test")


@dataclass(frozen=True)
class ZooEntry:
    """One course of a zoo set: its seed and generator parameters."""

    set_name: str
    seed: int
    params: GeneratorParams


@lru_cache(maxsize=4)
def zoo_entries(set_name: str) -> tuple[ZooEntry, ...]:
    """The entries of set `set_name` ('train' or 'test'), in file order."""
    if set_name not in SETS:
        raise ValueError(f"zoo set must be one of {SETS}, got {set_name!r}")
    data = tomllib.loads((ZOO_DIR / f"{set_name}.toml").read_text(encoding="utf-8"))
    raw = dict(data.get("params", {}))
    if "features" in raw:
        raw["features"] = tuple(raw["features"])
    params = GeneratorParams(**raw)
    return tuple(ZooEntry(set_name, int(s), params) for s in data["seeds"])


def build_zoo_course(entry: ZooEntry) -> BuiltCourse:
    """The built course of a zoo entry (from the cache after the first build)."""
    return generate_course(entry.seed, entry.params)


@dataclass(frozen=True)
class ZooCourse:
    """A zoo course ready to drive: its name, network and route."""

    name: str
    net_file: Path
    route: tuple[str, ...]


def zoo_courses(set_name: str, *, with_urban: bool = True) -> list[ZooCourse]:
    """Built courses of a set (cached); the test set ends with the urban track."""
    out = []
    for entry in zoo_entries(set_name):
        b = build_zoo_course(entry)
        out.append(ZooCourse(f"{set_name}_{entry.seed}", b.net_file, b.route))
    if set_name == "test" and with_urban:
        from sumo_net.build import urban_track_net
        from sumo_net.design import route

        out.append(ZooCourse("urban_track", urban_track_net(), tuple(route())))
    return out
