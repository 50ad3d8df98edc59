"""`coopdrive reproduce`: every experiment of the paper through the evaluation engine
(`coopdrive evaluate`, resumable), then ``OUT/report.md`` with the paper's tables and
figures, the paper's numbers beside ours (docs/reproduce.md).

The matrices (scenarios/matrices/paper.toml, and beyond.toml unless --paper-only) are first
*resolved* into ``OUT/reproduce_matrix.toml``: cells whose scenario file does not exist
yet are skipped, a model that is neither shipped nor given with --models is dropped (the
vehicle keeps its scenario's driver) and --races sets the races per cell. The report says
all of it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.commands.options import SubParsers, add_quiet, command
from agents.runs.limits import MAX_LAPS, MAX_WORKERS, check_range
from cosim.errors import ConfigError
from cosim.scenario.files import toml_value

REPO = Path(__file__).resolve().parents[2]
PAPER_MATRIX = REPO / "scenarios" / "matrices" / "paper.toml"
BEYOND_MATRIX = REPO / "scenarios" / "matrices" / "beyond.toml"
GENERALISATION_MATRIX = REPO / "scenarios" / "matrices" / "generalisation.toml"
RESOLVED = "reproduce_matrix.toml"
# cells that mean nothing without their own models (caring is a training-time reward)
NEEDS_OWN_MODELS = frozenset({"caring_off"})


HELP = "run every experiment of the paper and write OUT/report.md (resumable)"
DESCRIPTION = """Run the paper's experiments (scenarios/matrices/paper.toml) with the shipped
models through `coopdrive evaluate` (rerun to continue after an interruption), then write
OUT/report.md: per-lap tables, the stage statistics, the solo race and mixed traffic against the
human-driver population, trajectories, the summary figure and (with --training) the training
curves, each beside the paper's numbers with 95 % confidence intervals."""
EPILOG = "Example: coopdrive reproduce --races 100 --out runs/reproduce"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register the `reproduce` subcommand (light: no heavy imports here)."""
    p = command(sub, "reproduce", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument(
        "--races",
        type=int,
        default=None,
        help="races per condition (default: the matrices', 100 for the paper); "
        "population cells: laps in all, spread over the participants",
    )
    p.add_argument("--out", default="runs/reproduce", help="output folder (default: %(default)s)")
    p.add_argument(
        "--workers", type=int, default=None, help="parallel races (default: the CPU count)"
    )
    p.add_argument(
        "--models",
        nargs="+",
        default=[],
        metavar="NAME=PATH",
        help="policy file for a model name, e.g. stage1=runs/cur/stage1/policy.npz",
    )
    p.add_argument(
        "--training",
        default=None,
        metavar="DIR",
        help="a `coopdrive train --out` folder: add its training curves (default: the shipped "
        "models' training logs in agents/models/)",
    )
    p.add_argument(
        "--paper-only",
        action="store_true",
        help="only the paper's experiments, without the beyond-the-paper cells "
        "(scenarios/matrices/beyond.toml: V2V latency x loss sweep, caring off, four AVs, "
        "SUMO traffic), which run by default",
    )
    p.add_argument(
        "--generalisation",
        action="store_true",
        help="add scenarios/matrices/generalisation.toml (the shipped models on the track "
        "zoo's test courses: boxes anywhere, staggered starts, 4 AVs, SUMO traffic, humans) "
        "and its table",
    )
    p.add_argument(
        "--matrix",
        action="append",
        default=None,
        metavar="FILE",
        help="matrix file(s) instead of the paper's (repeatable)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="no new races: rebuild the report from OUT's results",
    )
    add_quiet(p)
    return p


def parse_models(items: list[str]) -> dict[str, Path]:
    """NAME=PATH pairs -> {name: absolute policy file}; ConfigError for a bad one."""
    out: dict[str, Path] = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name) or not path:
            raise ConfigError("command line", "--models", f"{item!r}: expected NAME=PATH")
        p = Path(path).expanduser().resolve()
        if not p.is_file():
            raise ConfigError("command line", "--models", f"{name}: no file {path}")
        out[name] = p
    return out


@dataclass
class Plan:
    """The resolved cells (matrix-file tables) and what the report must say about them."""

    cells: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    races: dict[str, str] = field(default_factory=dict)  # label -> "100" / "11 x 10"


def _read_matrix(path: Path) -> dict[str, Any]:
    from cosim.scenario.validate import read_toml

    doc = read_toml(path, str(path), "matrix file")  # capped, regular file, UTF-8
    cells = doc.get("cells")
    if not isinstance(cells, list) or not all(isinstance(c, dict) for c in cells):
        raise ConfigError(str(path), "cells", "reproduce needs [[cells]] tables")
    for i, c in enumerate(cells):
        if not isinstance(c.get("label"), str) or not isinstance(c.get("scenario"), str):
            raise ConfigError(str(path), f"cells[{i}]", "needs a label and a scenario")
    return doc


def _resolve_models(
    cell: dict[str, Any], names: tuple[str, ...], given: dict[str, Path], plan: Plan, base: Path
) -> tuple[dict[str, str], list[tuple[str, str]]]:
    """Vehicle -> model (shipped name or absolute file) of a cell, and the (vehicle,
    model) pairs whose model is not available."""
    from agents.policy_io import shipped_models

    shipped = shipped_models()
    out: dict[str, str] = {}
    missing: list[tuple[str, str]] = []
    for veh, model in dict(cell.get("models") or {}).items():
        if veh not in names:
            plan.notes.append(
                f"`{cell['label']}`: no vehicle {veh!r} in its scenario; model {model} not used"
            )
        elif model in given:
            out[veh] = str(given[model])
        elif model in shipped:
            out[veh] = model
        elif "/" in str(model) or str(model).endswith(".npz"):  # a file, relative to the matrix
            out[veh] = str((base / str(model)).expanduser().resolve())
        else:
            missing.append((str(veh), str(model)))
    return out, missing


def plan_cells(files: list[Path], races: int | None, models: dict[str, Path]) -> Plan:
    """Resolve the cells of the matrix files (see the module docstring)."""
    from agents.runs.races import participants
    from cosim.scenario.loader import load_scenario

    plan = Plan()
    seen: set[str] = set()
    for mfile in files:
        doc = _read_matrix(mfile)
        for cell in doc["cells"]:
            label = cell["label"]
            if label in seen:
                raise ConfigError(str(mfile), "cells", f"label {label!r} used twice")
            seen.add(label)
            scen = (mfile.parent / cell["scenario"]).resolve()
            over = dict(cell.get("overrides") or {})
            if cell.get("population") is not None:
                over["population"] = cell["population"]
            try:
                cfg = load_scenario(scen, overrides=over)
            except ConfigError as err:
                if "file not found" not in err.problem:
                    raise
                plan.notes.append(f"`{label}` skipped: {err} (not written yet?)")
                continue
            resolved, missing = _resolve_models(cell, cfg.vehicle_names, models, plan, mfile.parent)
            if missing and label in NEEDS_OWN_MODELS:
                plan.notes.append(
                    f"`{label}` skipped: needs its own models, not available: "
                    f"{', '.join(m for _, m in missing)} (give them with --models)"
                )
                continue
            if missing:
                drivers = {v.name: v.driver for v in cfg.vehicles}
                plan.notes.append(
                    f"`{label}`: no model "
                    + ", ".join(
                        f"{model} for {veh} (drives with its scenario's `{drivers[veh]}`)"
                        for veh, model in missing
                    )
                )
            n_people = len(participants(cfg)) if cfg.population is not None else 0
            n = int(cell.get("races") or doc.get("races") or 1)
            if n_people:
                n = math.ceil(races / n_people) if races else n
                plan.races[label] = f"{n_people} participants x {n} laps = {n_people * n}"
            else:
                n = races or n
                plan.races[label] = str(n)
            out = {
                "label": label,
                "scenario": str(scen),
                "models": resolved,
                "overrides": dict(cell.get("overrides") or {}),
                "races": n,
                "seeds": list(cell.get("seeds") or doc.get("seeds") or [0]),
            }
            if cell.get("population") is not None:
                out["population"] = cell["population"]
            plan.cells.append(out)
    if not plan.cells:
        raise ConfigError("command line", "--matrix", "no cell left to evaluate")
    return plan


def matrix_toml(cells: list[dict[str, Any]], name: str = "reproduce") -> str:
    """The resolved matrix as a `coopdrive evaluate` file (every cell explicit)."""
    lines = [
        f"# written by `coopdrive reproduce`; evaluate with: coopdrive evaluate {RESOLVED}",
        f"name = {json.dumps(name)}",
        f"races = {max(c['races'] for c in cells)}",
        "",
    ]
    for c in cells:
        lines.append("[[cells]]")
        lines += [f"{k} = {toml_value(v)}" for k, v in c.items() if v not in ({}, None)]
        lines.append("")
    return "\n".join(lines)


def _checked(args: argparse.Namespace) -> tuple[int, Path]:
    """The worker count and the output folder, checked before anything is written."""
    from agents.runs.store import check_out_folder

    if args.races is not None and args.races < 1:
        raise ConfigError("command line", "--races", f"must be at least 1, got {args.races}")
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 1:
        raise ConfigError("command line", "--workers", f"must be at least 1, got {workers}")
    check_range("--workers", workers, 1, MAX_WORKERS)
    if args.races is not None:
        check_range("--races", args.races, 1, MAX_LAPS)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError("command line", "--out", f"{out} exists and is not a folder")
    check_out_folder(out)
    return workers, out


def _settings(
    args: argparse.Namespace,
    files: list[Path],
    plan: Plan,
    models: dict[str, Path],
    workers: int,
    wall: float,
) -> list[tuple[str, str]]:
    """The report's settings table: commit, versions, command, matrices, races, seeds."""
    from agents.provenance import git_commit, package_version, versions

    return [
        ("commit", git_commit()),
        ("coopdrive", package_version()),
        ("versions", ", ".join(f"{k} {v}" for k, v in versions().items() if v)),
        ("command", f"`{command_line(args)}`"),
        ("matrices", ", ".join(str(_rel(f)) for f in files)),
        ("resolved matrix", f"[{RESOLVED}]({RESOLVED}) (`coopdrive evaluate` input)"),
        ("races per condition", "; ".join(f"`{k}`: {v}" for k, v in plan.races.items())),
        ("seeds", ", ".join(sorted({str(s) for c in plan.cells for s in c["seeds"]}))),
        ("workers", str(workers)),
        (
            "evaluation wall time",
            "skipped (--report-only)"
            if args.report_only
            else f"{wall:.0f} s (races already in results.jsonl are not rerun)",
        ),
        (
            "models",
            ", ".join(f"{k} = {_rel(v)}" for k, v in models.items())
            or "shipped models only (agents/models/)",
        ),
        (
            "results",
            "[results.jsonl](results.jsonl), [matrix.json](matrix.json), "
            "[summary.json](summary.json)",
        ),
    ]


def run(args: argparse.Namespace) -> int:
    """Check everything, evaluate the resolved matrix, then write the report."""
    from agents.evaluation.engine import evaluate
    from agents.report import load_results
    from agents.report.build import ReportInputs, build_report
    from agents.report.figures import figure5
    from agents.report.training_plots import stage_folders, training_figure
    from agents.runs.results_io import atomic_write_text

    workers, out = _checked(args)
    models = parse_models(args.models)
    training = Path(args.training) if args.training else _shipped_training()
    if training is not None:
        stage_folders(training)  # one-line error for a folder without stages
    files = [Path(m).resolve() for m in args.matrix] if args.matrix else [PAPER_MATRIX]
    if not args.matrix and not args.paper_only:
        files.append(BEYOND_MATRIX)
    if args.generalisation:
        files.append(GENERALISATION_MATRIX)
    plan = plan_cells(files, args.races, models)
    out.mkdir(parents=True, exist_ok=True)
    resolved = out / RESOLVED
    atomic_write_text(resolved, matrix_toml(plan.cells))
    t0 = time.perf_counter()
    rc = 0
    if not args.report_only:
        rc = evaluate(resolved, out, workers=workers, quiet=args.quiet)
        if rc not in (0, 1):  # 1: some races failed; still report the others
            return rc
    wall = time.perf_counter() - t0
    rs = load_results(out)
    inp = ReportInputs(notes=plan.notes)
    inp.settings = _settings(args, files, plan, models, workers, wall)
    try:
        inp.trajectories_png, inp.trajectories_note = figure5(out, resolved, rs)
    except (ValueError, KeyError) as err:
        inp.trajectories_note = f"The rerun of the races failed: {err}"
    if training is not None:
        inp.training_png = training_figure(training, out / "figures" / "training_curves.png")
        inp.training_note = f"Training folder: {_rel(training)}."
    report = build_report(rs, out, inp)
    print(f"wrote {report} ({len(rs.labels())} cells with results; evaluation {wall:.0f} s)")
    return rc


def command_line(args: argparse.Namespace) -> str:
    """The reproduce command as given (options in a fixed order)."""
    parts = ["coopdrive", "reproduce"]
    for opt in ("races", "out", "workers", "training"):
        if getattr(args, opt) is not None:
            parts += [f"--{opt}", str(getattr(args, opt))]
    for m in args.matrix or []:
        parts += ["--matrix", m]
    if args.models:
        parts += ["--models", *args.models]
    parts += [f"--{f.replace('_', '-')}" for f in ("paper_only", "report_only") if getattr(args, f)]
    return " ".join(parts)


def _rel(p: Path) -> Path:
    try:
        return p.resolve().relative_to(REPO)
    except ValueError:
        return p


def _shipped_training() -> Path | None:
    """agents/models/ when the shipped models carry their training logs (episodes.csv)."""
    from agents.policy_io import MODELS_DIR

    return MODELS_DIR if any(MODELS_DIR.glob("*/episodes.csv")) else None
