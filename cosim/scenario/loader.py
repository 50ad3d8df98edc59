"""Read a scenario TOML file into a validated :class:`ScenarioConfig`.

A file may start from another with ``extends = "base.toml"`` (path relative to it):
tables merge key by key, arrays and values replace. Errors name the file that set
the offending field.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cosim.catalog import resolve_file
from cosim.drivers import available_drivers, has_driver
from cosim.errors import ConfigError, clip
from cosim.scenario.schema import ScenarioConfig
from cosim.scenario.validate import Context, build, file_problem, read_toml

_MAX_EXTENDS_DEPTH = 8


def _merge(base: dict, top: dict, origins: dict[str, str], shown: str, prefix: str = "") -> dict:
    out = dict(base)
    for key, value in top.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value, origins, shown, f"{dotted}.")
        else:
            out[key] = value
            _mark(value, dotted, origins, shown)
    return out


def _mark(value: Any, dotted: str, origins: dict[str, str], shown: str) -> None:
    """Record that `shown` set `dotted` (and everything below it)."""
    origins[dotted] = shown
    if isinstance(value, dict):
        for k, v in value.items():
            _mark(v, f"{dotted}.{k}", origins, shown)


def _load_raw(
    path: Path, shown: str, depth: int, origins: dict[str, str], chain: list[str] | None = None
) -> dict[str, Any]:
    """The merged table of `path` and the files it extends; `chain` gets the file names,
    the base first."""
    chain = [] if chain is None else chain
    data = read_toml(path, shown)
    parent = data.pop("extends", None)
    if parent is None:
        _mark_all(data, origins, shown)
        chain.append(shown)
        return data
    if not isinstance(parent, str) or not parent or len(parent) > 4096 or "\0" in parent:
        raise ConfigError(shown, "extends", f"must be a file path string, got {clip(parent)}")
    if depth >= _MAX_EXTENDS_DEPTH:
        raise ConfigError(shown, "extends", f"more than {_MAX_EXTENDS_DEPTH} levels (a cycle?)")
    try:
        parent_path = (path.parent / parent).resolve()
    except (OSError, RuntimeError, ValueError) as err:
        raise ConfigError(shown, "extends", f"not a usable path: {clip(err)}") from None
    problem = file_problem(parent_path, "scenario file")
    if problem == "file not found":
        looked = clip(parent_path, 300)
        raise ConfigError(
            shown, "extends", f"file not found: {clip(parent, quote=False)} (looked for {looked})"
        )
    if problem:
        raise ConfigError(shown, "extends", f"{clip(parent, quote=False)} {problem}")
    base = _load_raw(parent_path, str(parent_path), depth + 1, origins, chain)
    chain.append(shown)
    return _merge(base, data, origins, shown)


def _mark_all(data: dict, origins: dict[str, str], shown: str) -> None:
    for k, v in data.items():
        _mark(v, k, origins, shown)


def load_scenario(path: str | Path, overrides: Mapping[str, Any] | None = None) -> ScenarioConfig:
    """Load, merge (`extends`), validate and cross-check one scenario file (a path, or the
    name of a bundled scenario: `cosim.catalog`)."""
    path = resolve_file(path)
    shown = str(path)
    origins: dict[str, str] = {}
    try:
        path = path.resolve()
    except (OSError, RuntimeError) as err:  # a symlink loop, a name too long
        raise ConfigError(shown, "", f"cannot be read ({clip(err)})") from None
    chain: list[str] = []
    data = _load_raw(path, shown, 0, origins, chain)
    if overrides:
        data = _merge(data, dict(overrides), origins, "command line")
        chain.append("command line")
    ctx = Context(shown, path.parent, origins)
    cfg = build(ScenarioConfig, data, ctx)
    _cross_check(cfg, ctx)
    from dataclasses import replace

    cfg = replace(cfg, vehicles=_resolve_option_paths(cfg, ctx), file=path.resolve())
    cfg = _resolve_partner_paths(cfg, ctx)
    if cfg.track.generator is None:
        return cfg
    if cfg.track.net is not None or cfg.track.route:
        # the file later in the extends chain decides; one file must not set both
        gen_file, net_file = ctx.origin_of("track.generator"), ctx.origin_of("track.net")
        rank = {name: i for i, name in enumerate(chain)}
        if gen_file == net_file:
            raise ctx.fail("track.generator", "give either net + route or a generator, not both")
        if rank.get(net_file, len(chain)) > rank.get(gen_file, len(chain)):
            return replace(cfg, track=replace(cfg.track, generator=None))
        cfg = replace(cfg, track=replace(cfg.track, net=None, route=()))
    from cosim.scene.courses import resolve_generator

    return resolve_generator(cfg)


def _resolve_option_paths(cfg: ScenarioConfig, ctx: Context) -> tuple:
    """Driver options named ``*_path`` (e.g. ``model_path``) are files relative to the
    scenario file that sets them, as every path of a scenario: made absolute here."""
    from dataclasses import replace

    return tuple(
        replace(v, driver_options=_absolute_paths(v.driver_options, f"vehicles[{i}]", ctx))
        for i, v in enumerate(cfg.vehicles)
    )


def _absolute_paths(options: Any, where: str, ctx: Context) -> Any:
    """`options` with every ``*_path`` made absolute (relative to the file that set it)."""
    from types import MappingProxyType

    opts = dict(options)
    for key, value in opts.items():
        if key.endswith("_path") and isinstance(value, str) and value and "\0" not in value:
            try:
                p = Path(value).expanduser()
            except RuntimeError:  # ~user that does not exist: the driver says so
                continue
            if not p.is_absolute():
                base = ctx.base_of(f"{where}.driver_options.{key}")
                opts[key] = str((base / p).resolve())
    return MappingProxyType(opts)


def _resolve_partner_paths(cfg: ScenarioConfig, ctx: Context) -> ScenarioConfig:
    """[[draws.partners]] model paths, as the vehicles' (relative to their file)."""
    from dataclasses import replace

    if cfg.draws is None or not cfg.draws.partners:
        return cfg
    partners = tuple(
        replace(p, driver_options=_absolute_paths(p.driver_options, f"draws.partners[{i}]", ctx))
        for i, p in enumerate(cfg.draws.partners)
    )
    return replace(cfg, draws=replace(cfg.draws, partners=partners))


def _cross_check(cfg: ScenarioConfig, ctx: Context) -> None:
    names = cfg.vehicle_names
    seen: set[str] = set()
    for i, v in enumerate(cfg.vehicles):
        if v.name in seen:
            raise ctx.fail(f"vehicles[{i}].name", f"duplicate vehicle name {clip(v.name)}")
        seen.add(v.name)
        if not has_driver(v.driver):
            known = ", ".join(["agent", *available_drivers()])
            raise ctx.fail(
                f"vehicles[{i}].driver", f"unknown driver {clip(v.driver)}; known: {known}"
            )
    pop = cfg.population
    if pop is not None and pop.vehicle not in names:
        raise ctx.fail(
            "population.vehicle",
            f"no vehicle named {clip(pop.vehicle)}; vehicles: {', '.join(names)}",
        )
    draws = cfg.draws
    for i, who in enumerate(draws.partner_seats if draws is not None else ()):
        if who not in names:
            raise ctx.fail(
                f"draws.partner_seats[{i}]",
                f"no vehicle named {clip(who)}; vehicles: {', '.join(names)}",
            )
    v2v = cfg.v2v
    if v2v.topology == "unidirectional":
        for key in ("sender", "receiver"):
            who = getattr(v2v, key)
            if who is None:
                raise ctx.fail(
                    f"v2v.{key}",
                    "is required for topology = 'unidirectional'",
                    blame="v2v.topology",
                )
            if who not in names:
                raise ctx.fail(
                    f"v2v.{key}", f"no vehicle named {clip(who)}; vehicles: {', '.join(names)}"
                )
        if v2v.sender == v2v.receiver:
            raise ctx.fail("v2v.receiver", "must differ from the sender")
    if v2v.topology == "bidirectional" and len(names) != 2 and v2v.sender is None:
        raise ctx.fail(
            "v2v.topology",
            f"'bidirectional' links exactly two vehicles, the scenario has {len(names)}; "
            "name them with sender/receiver, or use 'all' or 'custom'",
            blame="vehicles",
        )
    if v2v.topology == "custom" and not v2v.links:
        raise ctx.fail(
            "v2v.links",
            "topology = 'custom' needs at least one [sender, receiver] link",
            blame="v2v.topology",
        )
    for i, (a, b) in enumerate(v2v.links):
        for who in (a, b):
            if who not in names:
                raise ctx.fail(f"v2v.links[{i}]", f"no vehicle named {clip(who)}")
        if a == b:
            raise ctx.fail(f"v2v.links[{i}]", "a vehicle cannot send to itself")
    if v2v.links and v2v.topology != "custom":
        raise ctx.fail("v2v.links", "only used with topology = 'custom'")
