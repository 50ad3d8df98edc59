"""Per-lap results: the console table, CSV and JSON files, and the run summary.

Race numbers in the files are 1-based, as in the table and ``replay --race N``
(`RaceResult.race` stays the 0-based index). Files are written deterministically
(fixed column order, fixed float formatting, no timestamps in the CSV), so the same
scenario, laps and seed give a byte-identical CSV.
Writes go to a temporary file first and are renamed into place (nothing half-written).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

from agents.runs.races import LapRecord, RaceResult
from agents.runs.stats import wilson_interval

COLUMNS = [f.name for f in fields(LapRecord)]


def atomic_write_text(path: Path, text: str) -> None:
    """Write `text` to `path` via a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def atomic_savez(path: Path, arrays: dict[str, Any]) -> Path:
    """Write `arrays` as a compressed .npz to `path` via a temporary file and a rename."""
    import numpy as np

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.npz")
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)
    return path


def finite(value: Any) -> Any:
    """`value` with every NaN or infinite float (at any depth) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value


def strict_json(doc: Any, **kw: Any) -> str:
    """JSON text that strict parsers accept: no NaN / Infinity (they become null)."""
    return json.dumps(finite(doc), allow_nan=False, **kw)


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return f"{value:.3f}" if math.isfinite(value) else ""  # no inf / nan in a CSV
    return str(value)


def results_csv(results: list[RaceResult]) -> str:
    """CSV text: one row per vehicle per race."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for race in results:
        for rec in race.records:
            w.writerow([_fmt(rec.race + 1 if c == "race" else getattr(rec, c)) for c in COLUMNS])
    return buf.getvalue()


def summarise(results: list[RaceResult]) -> dict[str, Any]:
    """Per-vehicle and per-run statistics with 95 % Wilson intervals."""
    n = len(results)
    vehicles = [r.vehicle for r in results[0].records] if results else []
    out: dict[str, Any] = {"races": n, "vehicles": {}}
    accidents = sum(r.accident for r in results)
    lo, hi = wilson_interval(accidents, n)
    out["accident_races"] = accidents
    out["accident_rate"] = accidents / n if n else 0.0
    out["accident_rate_ci95"] = [lo, hi]
    for name in vehicles:
        recs = [rec for r in results for rec in r.records if rec.vehicle == name]
        times = [rec.lap_time_s for rec in recs if rec.lap_time_s is not None]
        crashed = sum(rec.crashes > 0 for rec in recs)
        wins = sum(rec.winner for rec in recs)
        c_lo, c_hi = wilson_interval(crashed, n)
        w_lo, w_hi = wilson_interval(wins, n)
        out["vehicles"][name] = {
            "finished": len(times),
            "crashed_laps": crashed,
            "crash_rate_ci95": [c_lo, c_hi],
            "wins": wins,
            "win_rate_ci95": [w_lo, w_hi],
            "mean_lap_time_s": sum(times) / len(times) if times else None,
            "min_lap_time_s": min(times) if times else None,
            "max_lap_time_s": max(times) if times else None,
        }
    return out


def results_json(results: list[RaceResult], meta: dict[str, Any]) -> str:
    """JSON text: run settings, every record, the summary."""
    doc = {
        "meta": meta,
        "summary": summarise(results),
        "races": [
            {
                "race": r.race + 1,
                "seed": r.seed,
                "winner": r.winner,
                "accident": r.accident,
                "duration_s": round(r.duration_s, 3),
                "obstacles": [[round(float(v), 3) for v in box] for box in r.obstacles],
                "records": [asdict(rec) | {"race": rec.race + 1} for rec in r.records],
            }
            for r in results
        ],
    }
    return strict_json(doc, indent=2) + "\n"


def lap_table(results: list[RaceResult]) -> str:
    """The per-lap console table: lap time and crash per vehicle, and the winner."""
    if not results:
        return "(no races)"
    names = [rec.vehicle for rec in results[0].records]
    people = any(r.participant for r in results)
    head = ["race"] + (["participant"] if people else [])
    head += [f"{n} lap [s]" for n in names] + [f"{n} crash" for n in names] + ["winner"]
    rows = []
    for r in results:
        by = {rec.vehicle: rec for rec in r.records}
        times = [
            f"{by[n].lap_time_s:.2f}" if by[n].lap_time_s is not None else "DNF" for n in names
        ]
        crashes = ["yes" if by[n].crashes else "no" for n in names]
        who = [f"{r.participant} ({r.skill})"] if people else []
        rows.append([str(r.race + 1), *who, *times, *crashes, r.winner or "-"])
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head)]
    line = "  ".join(h.rjust(w) for h, w in zip(head, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows]
    return "\n".join(out)


def summary_text(results: list[RaceResult]) -> str:
    """A few lines under the table: accidents and per-vehicle lap statistics."""
    s = summarise(results)
    lo, hi = s["accident_rate_ci95"]
    lines = [
        f"accidents: {s['accident_races']}/{s['races']} races "
        f"({100 * s['accident_rate']:.0f} %, 95 % CI {100 * lo:.0f}-{100 * hi:.0f} %)"
    ]
    for name, v in s["vehicles"].items():
        mean = f"{v['mean_lap_time_s']:.2f} s" if v["mean_lap_time_s"] is not None else "-"
        lines.append(
            f"{name}: finished {v['finished']}/{s['races']}, crashed laps {v['crashed_laps']}, "
            f"wins {v['wins']}, mean lap {mean}"
        )
    return "\n".join(lines)
