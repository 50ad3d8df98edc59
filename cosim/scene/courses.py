"""Generated courses in scenarios: ``[track] generator`` resolved to a built net and route.

A scenario with ``generator = {seed = 7}`` drives that course; with ``seeds = [...]`` or
``zoo = "train"`` it draws one from the set: per env (``draw = "world"``: the env's index
and the scenario seed pick it) or at every full reset (``draw = "episode"``). Courses are
built once into the cache (`sumo_net.course.generate_course`); the loader resolves the
first pick so that every command sees a complete [track].
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cosim.errors import ConfigError, NetworkError
from cosim.scenario.schema import CourseGeneratorConfig, ScenarioConfig


def course_pool(g: CourseGeneratorConfig) -> tuple[tuple[int, ...], object]:
    """(seeds, GeneratorParams) the generator draws from."""
    from sumo_net.generator import GeneratorParams
    from sumo_net.zoo import zoo_entries

    if g.zoo != "none":
        entries = zoo_entries(g.zoo)
        return tuple(e.seed for e in entries), entries[0].params
    params = GeneratorParams(
        min_length_m=g.min_length_m,
        max_length_m=g.max_length_m,
        min_radius_m=g.min_radius_m,
        max_radius_m=g.max_radius_m,
        features=g.features,
    )
    return ((g.seed,) if g.seed is not None else g.seeds), params


def zoo_sets_drawn(g: CourseGeneratorConfig) -> frozenset[str]:
    """The track zoo sets ('train', 'validation', 'test') whose courses `g` may drive: its
    zoo set, or the sets holding any of its seeds (whatever its parameters: strict)."""
    from sumo_net.zoo import zoo_set_of

    if g.zoo != "none":
        return frozenset({g.zoo})
    seeds = (g.seed,) if g.seed is not None else g.seeds
    return frozenset(s for s in (zoo_set_of(int(x)) for x in seeds) if s is not None)


def is_distribution(cfg: ScenarioConfig) -> bool:
    """True when the scenario draws its course from a set (seeds or zoo)."""
    g = cfg.track.generator
    return g is not None and g.seed is None


def world_course_seed(cfg: ScenarioConfig, index: int) -> int:
    """The course seed of env number `index` (draw = 'world'): seeded by (scenario seed, index)."""
    g = cfg.track.generator
    assert g is not None
    seeds, _ = course_pool(g)
    return int(seeds[int(np.random.default_rng([cfg.seed, index]).integers(len(seeds)))])


def episode_course_seed(cfg: ScenarioConfig, rng: np.random.Generator) -> int:
    """A course seed drawn for an episode (draw = 'episode')."""
    g = cfg.track.generator
    assert g is not None
    seeds, _ = course_pool(g)
    return int(seeds[int(rng.integers(len(seeds)))])


def with_course(cfg: ScenarioConfig, seed: int) -> ScenarioConfig:
    """`cfg` with [track].net and .route set to generated course `seed` (built if needed)."""
    from sumo_net.course import generate_course

    g = cfg.track.generator
    assert g is not None
    _, params = course_pool(g)
    file = str(cfg.file or cfg.name)
    try:
        built = generate_course(seed, params)  # type: ignore[arg-type]
    except ValueError as err:
        raise ConfigError(file, "[track].generator", str(err)) from None
    except NetworkError as err:
        raise ConfigError(file, "[track].generator", f"course {seed}: {err}") from None
    return replace(cfg, track=replace(cfg.track, net=built.net_file, route=built.route))


def resolve_generator(cfg: ScenarioConfig) -> ScenarioConfig:
    """The loader's step: the single course, or the pick of env 0 for a set."""
    g = cfg.track.generator
    if g is None:
        return cfg
    return with_course(cfg, g.seed if g.seed is not None else world_course_seed(cfg, 0))


def in_one_process(cfg: ScenarioConfig) -> ScenarioConfig:
    """`cfg` with ``courses_at_once = 1``: every world in this process, on one course (the
    imitation warm-up needs its worlds here; it redraws the course per iteration)."""
    g = cfg.track.generator
    if g is None or g.courses_at_once == 1:
        return cfg
    return replace(cfg, track=replace(cfg.track, generator=replace(g, courses_at_once=1)))


def draws_per_episode(cfg: ScenarioConfig) -> bool:
    """True when the scenario moves to a new course at every full reset."""
    g = cfg.track.generator
    return is_distribution(cfg) and g is not None and g.draw == "episode"
