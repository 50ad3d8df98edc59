"""Evaluation results on disk: cell keys, the append-only ``results.jsonl`` store (resume
after a kill), ``summary.json`` and the console table.

The identity of a race is (cell key, seed, race). Rows are appended by one process as
races end, each flushed and fsync'd; a line cut short by a kill is dropped on the next
load (and rewritten by the run that follows). The format is the shared results contract
(docs/evaluation.md).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import types
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from agents.runs.races import LapRecord, RaceResult
from cosim.errors import CoopDriveError

Identity = tuple[str, int, int]  # (cell key, seed, race)
_LAP_FIELDS = {f.name for f in fields(LapRecord)}


def stable_key(payload: Any) -> str:
    """12 hex digits of the SHA-256 of a canonical JSON form of `payload`."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def canonical(value: Any) -> Any:
    """A JSON-able form of a scenario config for the cell key: file paths by name, policy
    files by content hash (a retrained model gives a new key), the source file left out."""
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: canonical(getattr(value, f.name)) for f in fields(value)
                if f.name != "file"}  # fmt: skip
    if isinstance(value, (dict, types.MappingProxyType)):
        out = {}
        for k, v in value.items():
            file = _policy_file(str(k), v)
            out[str(k)] = f"sha256:{_sha256(file)}" if file else canonical(v)
        return out
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if isinstance(value, Path):
        return value.name
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def _policy_file(key: str, value: Any) -> Path | None:
    """The policy file named by a driver option ``model_path`` or ``model`` (shipped)."""
    if not isinstance(value, str):
        return None
    if key == "model_path" and Path(value).is_file():
        return Path(value)
    if key == "model":
        from agents.policy_io import shipped_models

        return shipped_models().get(value)
    return None


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def identity(row: dict[str, Any]) -> Identity:
    """(cell, seed, race) of a results row."""
    return str(row["cell"]), int(row["seed"]), int(row["race"])


class ResultStore:
    """``results.jsonl``: rows by identity (the first row of an identity wins), appended
    durably. Open with `load()` (which also repairs a cut last line), then `append()`."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.rows: dict[Identity, dict[str, Any]] = {}
        self._fh: IO[str] | None = None

    def load(self) -> dict[Identity, dict[str, Any]]:
        """Read every complete row; a last line without its newline (a kill during the
        write) is cut off the file. A broken complete line is an error, never skipped."""
        self.rows = {}
        if not self.path.exists():
            return self.rows
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1  # bytes up to and including the last newline
        if end < len(data):
            with self.path.open("r+b") as fh:
                fh.truncate(end)
                fh.flush()
                os.fsync(fh.fileno())
        for n, line in enumerate(data[:end].decode("utf-8", "replace").splitlines(), 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
                ident = identity(row)
                if row.get("status") not in ("ok", "failed"):
                    raise ValueError(f"status {row.get('status')!r}")
            except (ValueError, KeyError, TypeError) as err:
                raise CoopDriveError(
                    f"{self.path}: line {n}: not a results row ({err}); remove that line "
                    "to go on (its race is then run again)"
                ) from None
            self.rows.setdefault(ident, row)
        return self.rows

    def append(self, row: dict[str, Any]) -> None:
        """Write one row as a line, flush and fsync; a row already present is ignored."""
        ident = identity(row)
        if ident in self.rows:
            return
        if self._fh is None:
            new = not self.path.exists()
            self._fh = self.path.open("a", encoding="utf-8")
            if new:  # make the new file's name durable too
                fd = os.open(self.path.parent, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
        self._fh.write(json.dumps(row, separators=(",", ":"), allow_nan=False) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.rows[ident] = row

    def close(self) -> None:
        """Close the file (safe twice)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def lock_folder(out: Path) -> IO[str]:
    """Hold an exclusive lock on ``out/.lock`` (released when the process ends, even on
    SIGKILL), so two runs never append to the same results at once."""
    fh = (out / ".lock").open("a")
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise CoopDriveError(f"{out}: another `coopdrive evaluate` is writing there") from None
    return fh


def _race_result(row: dict[str, Any]) -> RaceResult:
    records = [LapRecord(**{k: v for k, v in r.items() if k in _LAP_FIELDS})
               for r in row["records"]]  # fmt: skip
    return RaceResult(
        race=int(row["race"]),
        seed=int(row["seed"]),
        records=records,
        winner=row.get("winner"),
        accident=bool(row["accident"]),
        duration_s=float(row["duration_s"]),
        obstacles=np.zeros((0, 5)),
    )


def summarise_cells(matrix: Any, rows: dict[Identity, dict[str, Any]]) -> dict[str, Any]:
    """``summary.json``: per cell (matrix order) the races done, failed, accidents with a
    95 % Wilson interval, per-vehicle crashed laps / wins / lap times, metric totals."""
    from agents.runs.results_io import summarise

    cells = []
    for cell in matrix.cells:
        mine = [r for (key, _, _), r in sorted(rows.items()) if key == cell.key]
        ok = [r for r in mine if r["status"] == "ok"]
        entry: dict[str, Any] = {
            "key": cell.key,
            "label": cell.label,
            "scenario_name": cell.scenario_name,
            "expected": cell.races_per_seed * len(cell.seeds),
            "failed": len(mine) - len(ok),
        }
        entry |= summarise([_race_result(r) for r in ok])
        entry["metrics"] = _metric_totals(ok)
        cells.append(entry)
    complete = all(c["races"] + c["failed"] == c["expected"] for c in cells)
    return {"matrix": matrix.name, "file": str(matrix.file), "complete": complete, "cells": cells}


def _metric_totals(ok: list[dict[str, Any]]) -> dict[str, Any]:
    """Sum of close calls and the least TTC over the races that report them."""
    out: dict[str, Any] = {}
    calls = [r["metrics"]["close_calls"] for r in ok if "close_calls" in r.get("metrics", {})]
    if calls:
        out["close_calls"] = int(sum(calls))
    ttcs = [r["metrics"]["min_ttc_s"] for r in ok
            if r.get("metrics", {}).get("min_ttc_s") is not None]  # fmt: skip
    if ttcs:
        out["min_ttc_s"] = float(min(ttcs))
    return out


def summary_table(summary: dict[str, Any]) -> str:
    """Console table: per cell races, failed, accident % with its 95 % CI, and per vehicle
    wins and mean lap time."""
    rows = [("cell", "races", "failed", "accidents [95% CI]", "per vehicle: wins, mean lap")]
    for c in summary["cells"]:
        lo, hi = c["accident_rate_ci95"]
        acc = f"{100 * c['accident_rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"
        per = []
        for name, v in c["vehicles"].items():
            lap = "-" if v["mean_lap_time_s"] is None else f"{v['mean_lap_time_s']:.2f} s"
            per.append(f"{name} {v['wins']} wins {lap}")
        done = f"{c['races']}/{c['expected']}"
        rows.append((c["label"], done, str(c["failed"]), acc, " | ".join(per) or "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(line.rstrip() for line in lines)
