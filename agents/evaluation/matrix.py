"""Evaluation matrix files (TOML): the schema, validation and expansion into cells.

A matrix names scenarios to race many times, each as a *cell*: a scenario file, the
models that drive its vehicles, an optional population override and optional
overrides merged into the scenario (as ``extends`` merges). Cells are given one by one
(``[[cells]]``) or as a ``[grid]`` (scenarios x models x populations x v2v x seeds).
Everything is checked before any race runs; a problem is one ``file: field: problem``
line (`cosim.errors.ConfigError`). The format is in docs/evaluation.md.
"""

from __future__ import annotations

import copy
import itertools
import re
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.evaluation.results import canonical, stable_key
from agents.policy_formats import SUFFIXES, load_actor
from agents.policy_io import PolicyFileError, resolve_model
from agents.runs.cell import Cell, effective_values
from cosim.catalog import MATRIX_DIRS, resolve_file
from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig
from cosim.scenario.validate import Context, build, read_toml, spec

LABEL_PATTERN = r"[A-Za-z0-9_.,=+\-]{1,160}"


def _empty() -> types.MappingProxyType:
    return types.MappingProxyType({})


@dataclass(frozen=True)
class CellSpec:
    """One ``[[cells]]`` table: a scenario and what to change in it."""

    label: str = spec(doc="the cell's name in tables and results (unique)", pattern=LABEL_PATTERN)
    scenario: Path = spec(doc="scenario file, relative to the matrix file")
    models: dict[str, Any] = spec(
        doc="vehicle -> shipped model name, or a policy file (.npz, relative to the matrix)",
        default_factory=_empty,
    )
    population: dict[str, Any] | None = spec(
        None, doc="merged into the scenario's [population] (pro, intermediate, beginner, ...)"
    )
    overrides: dict[str, Any] = spec(
        doc="tables merged into the scenario as `extends` merges, e.g. {v2v = {loss_prob = 0.1}}",
        default_factory=_empty,
    )
    races: int | None = spec(None, doc="races per seed (default: the matrix's)", ge=1, le=100000)
    seeds: tuple[int, ...] | None = spec(
        None, doc="run seeds (default: the matrix's)", ge=0, lt=2**31, min_len=1
    )


@dataclass(frozen=True)
class GridSpec:
    """A ``[grid]``: every combination of its lists becomes a cell with a generated label."""

    scenarios: tuple[Path, ...] = spec(doc="scenario files, relative to the matrix", min_len=1)
    models: tuple[dict[str, Any], ...] = spec(
        doc="model assignments ({} = the scenario's own drivers)",
        default_factory=lambda: (_empty(),),
        min_len=1,
    )
    populations: tuple[dict[str, Any], ...] = spec(
        doc="population overrides ({} = the scenario's own)",
        default_factory=lambda: (_empty(),),
        min_len=1,
    )
    v2v: tuple[dict[str, Any], ...] = spec(
        doc="[v2v] overrides ({} = the scenario's own)",
        default_factory=lambda: (_empty(),),
        min_len=1,
    )
    seeds: tuple[int, ...] | None = spec(
        None, doc="one cell per seed (default: each cell runs the matrix's seeds)", ge=0, lt=2**31
    )
    overrides: dict[str, Any] = spec(
        doc="merged into every grid cell's scenario", default_factory=_empty
    )


@dataclass(frozen=True)
class MatrixConfig:
    """A whole matrix file."""

    name: str = spec(doc="matrix name (default output folder runs/eval/<name>)",
                     pattern=r"[A-Za-z0-9_.\-]{1,64}")  # fmt: skip
    races: int = spec(doc="races per cell and seed (with a population: per participant)",
                      ge=1, le=100000)  # fmt: skip
    description: str = spec("", doc="one line shown by the command")
    seeds: tuple[int, ...] = spec((0,), doc="run seeds of every cell", ge=0, lt=2**31, min_len=1)
    workers: int = spec(1, doc="worker processes (--workers overrides)", ge=1, le=256)
    cells: tuple[CellSpec, ...] = spec((), doc="[[cells]] tables")
    grid: GridSpec | None = spec(None, doc="[grid] table")


@dataclass(frozen=True)
class Matrix:
    """A validated, expanded matrix: its cells in file order (explicit cells, then the grid)."""

    name: str
    description: str
    file: Path
    workers: int
    cells: tuple[Cell, ...] = field(default_factory=tuple)

    @property
    def total_races(self) -> int:
        """Races in the whole matrix (every cell, seed and participant)."""
        return sum(c.races_per_seed * len(c.seeds) for c in self.cells)


def thaw(value: Any) -> Any:
    """Plain dicts and lists from the validator's frozen mappings and tuples."""
    if isinstance(value, (dict, types.MappingProxyType)):
        return {str(k): thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [thaw(v) for v in value]
    return value


def load_matrix(path: str | Path) -> Matrix:
    """Read, validate and expand a matrix file (a path or a bundled name, e.g. ``paper``);
    every cell is checked against its scenario."""
    path = resolve_file(path, MATRIX_DIRS)
    shown = str(path)
    ctx = Context(shown, path.resolve().parent)
    cfg: MatrixConfig = build(MatrixConfig, read_toml(path.resolve(), shown, "matrix file"), ctx)
    _no_duplicates(cfg.seeds, ctx, "seeds")
    if not cfg.cells and cfg.grid is None:
        raise ctx.fail("cells", "the matrix has no cells: give [[cells]] tables or a [grid]")
    raws = [_explicit(i, c, cfg, ctx) for i, c in enumerate(cfg.cells)]
    if cfg.grid is not None:
        raws.extend(_grid_cells(cfg.grid, cfg, ctx))
    seen: dict[str, str] = {}
    cells = []
    for raw in raws:
        if raw["label"] in seen:
            raise ctx.fail(raw["where"], f"duplicate label {raw['label']!r} "
                           f"(also {seen[raw['label']]}); labels must be unique")  # fmt: skip
        seen[raw["label"]] = raw["where"]
        cells.append(build_cell(raw, ctx))
    return Matrix(cfg.name, cfg.description, path.resolve(), cfg.workers, tuple(cells))


def _no_duplicates(seeds: tuple[int, ...] | None, ctx: Context, where: str) -> None:
    if seeds is not None and len(set(seeds)) != len(seeds):
        raise ctx.fail(where, f"holds a seed twice: {list(seeds)}")


def _explicit(i: int, c: CellSpec, cfg: MatrixConfig, ctx: Context) -> dict[str, Any]:
    where = f"cells[{i}]"
    _no_duplicates(c.seeds, ctx, f"{where}.seeds")
    return {
        "where": where,
        "where_models": f"{where}.models",
        "where_population": f"{where}.population",
        "where_overrides": f"{where}.overrides",
        "label": c.label,
        "scenario": c.scenario,
        "models": thaw(c.models),
        "population": None if c.population is None else thaw(c.population),
        "overrides": thaw(c.overrides),
        "races": c.races if c.races is not None else cfg.races,
        "seeds": tuple(c.seeds if c.seeds is not None else cfg.seeds),
    }


def _grid_cells(g: GridSpec, cfg: MatrixConfig, ctx: Context) -> list[dict[str, Any]]:
    _no_duplicates(g.seeds, ctx, "grid.seeds")
    seeds: list[tuple[int, ...]] = [(s,) for s in g.seeds] if g.seeds else [tuple(cfg.seeds)]
    names = [_scenario_label(p) for p in g.scenarios]
    out = []
    combos = itertools.product(
        enumerate(g.scenarios), enumerate(g.models), enumerate(g.populations),
        enumerate(g.v2v), seeds,
    )  # fmt: skip
    for (si, scen), (mi, models), (pi, pop), (vi, v2v), cell_seeds in combos:
        parts = [names[si]]
        if len(g.models) > 1:
            parts.append(_part(thaw(models), _model_short))
        if len(g.populations) > 1:
            parts.append("pop-" + _part(thaw(pop)))
        if len(g.v2v) > 1:
            parts.append("v2v-" + _part(thaw(v2v)))
        if g.seeds and len(g.seeds) > 1:
            parts.append(f"seed{cell_seeds[0]}")
        label = _sanitise("__".join(parts))
        overrides = copy.deepcopy(thaw(g.overrides))
        if v2v:
            merged = dict(overrides.get("v2v", {}))
            merged.update(thaw(v2v))
            overrides["v2v"] = merged
        out.append({
            "where": "grid",
            "where_models": f"grid.models[{mi}]",
            "where_population": f"grid.populations[{pi}]",
            "where_overrides": f"grid (overrides, v2v[{vi}], cell {label})",
            "label": label,
            "scenario": scen,
            "models": thaw(models),
            "population": thaw(pop) if pop else None,
            "overrides": overrides,
            "races": cfg.races,
            "seeds": cell_seeds,
        })  # fmt: skip
    return out


def _scenario_label(path: Path) -> str:
    """The scenario's `name` if the file says one at the top, else the file stem."""
    try:
        name = read_toml(path, str(path)).get("name")
    except ConfigError:
        name = None
    return name if isinstance(name, str) and name else path.stem


def _model_short(value: Any) -> str:
    text = str(value)
    if "/" in text or text.endswith(".npz"):
        p = Path(text)
        return p.parent.name if p.stem == "policy" and p.parent.name else p.stem
    return text


def _part(table: dict[str, Any], short: Any = None, prefix: str = "") -> str:
    """A label part from a table: ``k=v,k2=v2`` (nested keys dotted); {} -> ``default``."""
    if not table:
        return "default"
    items = []
    for k in sorted(table):
        v = table[k]
        if isinstance(v, dict):
            items.append(_part(v, short, f"{prefix}{k}."))
        elif isinstance(v, list):
            items.append(f"{prefix}{k}=" + "+".join(str(x) for x in v))
        else:
            items.append(f"{prefix}{k}={short(v) if short else v}")
    return ",".join(items)


def _sanitise(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.,=+\-]", "-", label)[:160]


def _model_file(value: Any, ctx: Context, where: str) -> Path:
    """The policy file of a ``models`` entry, loaded once to prove it is a policy."""
    if not isinstance(value, str) or not value:
        raise ctx.fail(where, "must be a shipped model name or a policy file path (string)")
    if "/" in value or Path(value).suffix.lower() in SUFFIXES:
        path = (ctx.base_dir / value).expanduser().resolve()
        if not path.is_file():
            raise ctx.fail(where, f"policy file not found: {value} (looked for {path})")
    else:
        try:
            path = resolve_model(value, None)
        except ValueError as err:
            raise ctx.fail(where, str(err)) from None
    try:
        load_actor(path)
    except PolicyFileError as err:
        raise ctx.fail(where, str(err)) from None
    return path


def _load(raw: dict[str, Any], overrides: dict[str, Any], ctx: Context) -> ScenarioConfig:
    """The cell's scenario; an error in what the matrix set names the matrix file."""
    try:
        return load_scenario(raw["scenario"], overrides=overrides)
    except ConfigError as err:
        if err.file != "command line":
            raise
        where = raw["where_overrides"]
        if err.field.startswith("[population]") and raw["population"] is not None:
            where = raw["where_population"]
        raise ConfigError(ctx.file, f"{where} {err.field}", err.problem) from None


def build_cell(raw: dict[str, Any], ctx: Context) -> Cell:
    """Validate one cell against its scenario (models, overrides, population, drivers, the
    policies' observation size) and give it its stable key; nothing starts SUMO."""
    from agents.runs.checks import check_scenario
    from agents.runs.races import participants
    from agents.training.evaluation import with_policies

    overrides = copy.deepcopy(raw["overrides"])
    if raw["population"] is not None:
        if "population" in overrides:
            raise ctx.fail(raw["where_population"], "given twice (also in overrides); keep one")
        overrides["population"] = raw["population"]
    cfg = _load(raw, overrides, ctx)
    names = cfg.vehicle_names
    files: dict[str, Path] = {}
    for veh, value in raw["models"].items():
        field_ = f"{raw['where_models']}.{veh}"
        if veh not in names:
            raise ctx.fail(field_, f"no vehicle named {veh!r} in scenario {cfg.name!r}; "
                           f"vehicles: {', '.join(names)}")  # fmt: skip
        if cfg.population is not None and cfg.population.vehicle == veh:
            raise ctx.fail(field_, "this vehicle is driven by the population's participants")
        files[str(veh)] = _model_file(value, ctx, field_)
    cfg = with_policies(cfg, files)
    agents = [v.name for v in cfg.vehicles if v.driver == "agent"]
    if agents:
        raise ctx.fail(raw["where_models"], f"vehicles {agents} have driver 'agent' in "
                       f"{cfg.name!r}; give each a model")  # fmt: skip
    obs_dim = check_scenario(cfg).layout.dim
    for veh, path in files.items():
        took = load_actor(path).obs_dim
        if took != obs_dim:
            raise ctx.fail(f"{raw['where_models']}.{veh}", f"the policy takes {took} "
                           f"observations, scenario {cfg.name!r} gives {obs_dim}")  # fmt: skip
    people = tuple(participants(cfg)) if cfg.population is not None else ()
    pop = None
    if cfg.population is not None:
        pop = vars(cfg.population) | {"behaviours": list(cfg.population.behaviours)}
    key = stable_key({"label": raw["label"], "races": raw["races"], "config": canonical(cfg)})
    return Cell(
        key=key,
        label=raw["label"],
        scenario=str(Path(raw["scenario"]).resolve()),
        scenario_name=cfg.name,
        models={str(k): str(v) for k, v in raw["models"].items()},
        model_files={k: str(v) for k, v in files.items()},
        population=copy.deepcopy(raw["population"]),
        overrides=copy.deepcopy(raw["overrides"]),
        races=int(raw["races"]),
        seeds=tuple(int(s) for s in raw["seeds"]),
        participants=tuple((int(n), str(p)) for n, p in people),
        effective_population=pop,
        **effective_values(cfg),
    )
