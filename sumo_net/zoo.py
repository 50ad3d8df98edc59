"""The track zoo: committed sets of generated-course seeds, built on demand.

``sumo_net/track_zoo/train.toml`` (200 seeds), ``validation.toml`` (20 seeds: model
selection) and ``test.toml`` (20 seeds) hold only parameters; the three seed sets are
disjoint, checked whenever a set is read (`zoo_entries`); `build_zoo_course` builds a
course once into the cache (`sumo_net.course.generate_course`). The urban track
(``sumo_net/urban_track.net.xml``) is the test set's fixed extra member (docs/tracks.md).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from sumo_net.course import BuiltCourse, generate_course
from sumo_net.generator import GeneratorParams

ZOO_DIR = Path(__file__).resolve().parent / "track_zoo"
SETS = ("train", "validation", "test")


@dataclass(frozen=True)
class ZooEntry:
    """One course of a zoo set: its seed and generator parameters."""

    set_name: str
    seed: int
    params: GeneratorParams


def _read_set(set_name: str) -> tuple[ZooEntry, ...]:
    data = tomllib.loads((ZOO_DIR / f"{set_name}.toml").read_text(encoding="utf-8"))
    raw = dict(data.get("params", {}))
    if "features" in raw:
        raw["features"] = tuple(raw["features"])
    params = GeneratorParams(**raw)
    return tuple(ZooEntry(set_name, int(s), params) for s in data["seeds"])


@lru_cache(maxsize=1)
def _all_sets() -> dict[str, tuple[ZooEntry, ...]]:
    """Every set, checked: no seed in two sets (ValueError naming the seeds)."""
    sets = {name: _read_set(name) for name in SETS}
    for i, a in enumerate(SETS):
        for b in SETS[i + 1 :]:
            both = {e.seed for e in sets[a]} & {e.seed for e in sets[b]}
            if both:
                raise ValueError(f"track zoo sets {a!r} and {b!r} share seeds {sorted(both)}")
    return sets


def zoo_entries(set_name: str) -> tuple[ZooEntry, ...]:
    """The entries of set `set_name` ('train', 'validation' or 'test'), in file order."""
    if set_name not in SETS:
        raise ValueError(f"zoo set must be one of {SETS}, got {set_name!r}")
    return _all_sets()[set_name]


def zoo_set_of(seed: int) -> str | None:
    """The zoo set that holds course seed `seed` (None if no set does)."""
    for name, entries in _all_sets().items():
        if any(e.seed == seed for e in entries):
            return name
    return None


def build_zoo_course(entry: ZooEntry) -> BuiltCourse:
    """The built course of a zoo entry (from the cache after the first build)."""
    return generate_course(entry.seed, entry.params)


@dataclass(frozen=True)
class ZooCourse:
    """A zoo course ready to drive: its name, network and route."""

    name: str
    net_file: Path
    route: tuple[str, ...]
    attempt: int = 0  # the seed's RNG stream that gave the course (`draw_course`)


def zoo_courses(set_name: str, *, with_urban: bool = True) -> list[ZooCourse]:
    """Built courses of a set (cached); the test set ends with the urban track."""
    out = []
    for entry in zoo_entries(set_name):
        b = build_zoo_course(entry)
        out.append(ZooCourse(f"{set_name}_{entry.seed}", b.net_file, b.route, b.attempt))
    if set_name == "test" and with_urban:
        from sumo_net.build import urban_track_net
        from sumo_net.design import route

        out.append(ZooCourse("urban_track", urban_track_net(), tuple(route())))
    return out
