"""Tables, figures and the report of a batch evaluation (`coopdrive evaluate` output).

`load_results(DIR)` reads ``DIR/matrix.json`` and ``DIR/results.jsonl`` (the contract in
docs/evaluation.md) into a `ResultSet`: the cells by label (`agents.runs.cell.Cell`,
with the V2V settings, control step and reward weights in force) and their races, sorted
by (seed, race), one per identity. `agents.report.tables`, `.figures` and `.build` read it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.runs.cell import Cell
from cosim.errors import CoopDriveError


class ReportError(CoopDriveError):
    """Results that cannot be reported (missing or malformed files)."""


@dataclass(frozen=True)
class Race:
    """One race of a cell: winner, accident and one record (a dict of LapRecord fields)
    per vehicle."""

    seed: int
    race: int
    winner: str | None
    accident: bool
    records: tuple[dict[str, Any], ...]
    duration_s: float = 0.0
    participant: int = 0
    skill: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)

    def record(self, vehicle: str) -> dict[str, Any] | None:
        """The record of `vehicle` (None if it is not in this race)."""
        for r in self.records:
            if r.get("vehicle") == vehicle:
                return r
        return None

    def crashed(self, vehicle: str) -> bool:
        """Whether `vehicle` crashed at least once in this race."""
        r = self.record(vehicle)
        return bool(r and int(r.get("crashes", 0)) > 0)


@dataclass
class ResultSet:
    """The cells (by label, in matrix order) and their ok races; failed races counted."""

    cells: dict[str, Cell]
    races: dict[str, list[Race]]
    failed: dict[str, int]
    folder: Path | None = None

    def has(self, label: str) -> bool:
        """True when the cell exists and has at least one ok race."""
        return bool(self.races.get(label))

    def get(self, label: str) -> list[Race]:
        """The ok races of a cell, sorted by (seed, race); [] if none."""
        return self.races.get(label, [])

    def labels(self) -> list[str]:
        """Labels of the cells with races: matrix order first, then any others."""
        order = [lb for lb in self.cells if self.has(lb)]
        return order + sorted(lb for lb in self.races if lb not in self.cells and self.has(lb))


def race_from_row(row: dict[str, Any]) -> Race:
    """A `Race` from one ok line of results.jsonl (KeyError/ValueError if malformed)."""
    return Race(
        seed=int(row["seed"]),
        race=int(row["race"]),
        winner=row.get("winner"),
        accident=bool(row["accident"]),
        records=tuple(dict(r) for r in row.get("records", [])),
        duration_s=float(row.get("duration_s") or 0.0),
        participant=int(row.get("participant") or 0),
        skill=str(row.get("skill") or ""),
        metrics=dict(row.get("metrics") or {}),
    )


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Lines of a results.jsonl as dicts, the first one per (cell, seed, race), as the
    evaluation engine counts them; a line that is not JSON (a write cut by a kill) is
    skipped."""
    by_id: dict[tuple[str, int, int], dict[str, Any]] = {}
    with path.open(encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                row = json.loads(line)
                ident = (str(row["cell"]), int(row["seed"]), int(row["race"]))
            except (json.JSONDecodeError, KeyError, TypeError, ValueError):
                continue
            by_id.setdefault(ident, row)
    return list(by_id.values())


def load_results(folder: str | Path) -> ResultSet:
    """Read DIR/matrix.json (optional) and DIR/results.jsonl into a `ResultSet`.

    Rows whose cell key is not in matrix.json (left from an older matrix) are ignored."""
    folder = Path(folder)
    jsonl = folder / "results.jsonl"
    if not jsonl.is_file():
        raise ReportError(f"{folder}: no results.jsonl (run `coopdrive evaluate` first)")
    cells: dict[str, Cell] = {}
    matrix = folder / "matrix.json"
    if matrix.is_file():
        try:
            doc = json.loads(matrix.read_text(encoding="utf-8"))
        except json.JSONDecodeError as err:
            raise ReportError(f"{matrix}: not valid JSON ({err})") from None
        items = doc.get("cells", []) if isinstance(doc, dict) else doc
        for d in items:
            try:
                c = Cell.from_json(d, str(matrix))
            except (KeyError, TypeError, ValueError) as err:
                why = err.args[0] if err.args else err
                raise ReportError(f"{why} (an older coopdrive's? evaluate again)") from None
            cells[c.label] = c
    by_key = {c.key: c.label for c in cells.values()}
    races: dict[str, list[Race]] = {}
    failed: dict[str, int] = {}
    for row in read_rows(jsonl):
        key = str(row["cell"])
        if cells:
            if key not in by_key:
                continue
            label = by_key[key]
        else:
            label = str(row.get("label") or key)
        if row.get("status") != "ok":
            failed[label] = failed.get(label, 0) + 1
            continue
        try:
            races.setdefault(label, []).append(race_from_row(row))
        except (KeyError, TypeError, ValueError) as err:
            raise ReportError(f"{jsonl}: malformed row of cell {label!r} ({err})") from None
    for lst in races.values():
        lst.sort(key=lambda r: (r.seed, r.race))
    return ResultSet(cells=cells, races=races, failed=failed, folder=folder)
