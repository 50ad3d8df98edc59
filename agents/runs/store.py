"""The output folder of `coopdrive run`: checked before anything runs, one file per
finished race, and what `--force` clears and `--resume` continues.

Each race is stored as it ends in ``OUT/races/race_NNNN.npz`` (lossless: its records,
obstacles and float64 trajectories; plain arrays, no pickles), and ``OUT/run.json`` says
which run the folder holds (scenario digest, laps, seed). The results files are always
made from the stored races, so a run interrupted and resumed writes exactly the files of
an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.runs.races import LapRecord, RaceResult
from agents.runs.results_io import atomic_savez
from cosim.errors import ConfigError, clip

RUN_FILE = "run.json"
RACES_DIR = "races"
# what `run` writes (and `--force` clears): files, and the race files of these folders
OWN_FILES = ("results.csv", "results.json", "trajectories.png", RUN_FILE)
OWN_FOLDERS = {
    RACES_DIR: "race_*.npz",
    "replays": "race_*.npz",
    "fcd": "race_*.fcd.xml",
    "sumo": "race_*.xml",  # [sumo] outputs
}


def check_out_folder(out: Path, option: str = "--out") -> None:
    """ConfigError (exit 2, nothing written) unless `out` is, or can be created as, a
    writable folder: not a file, not under a file, not on a read-only file system."""
    shown = clip(out, 200)
    if out.exists() and not out.is_dir():
        raise ConfigError("command line", option, f"{shown} exists and is not a folder")
    probe = out
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(
            "command line", option, f"{shown} cannot be created: {clip(probe, 200)} is a file"
        )
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(
            "command line", option,
            f"{shown} cannot be written: {clip(probe, 200)} is read-only (permissions or a "
            "read-only file system); choose another --out",
        )  # fmt: skip
    for name in OWN_FOLDERS:
        sub = out / name
        if sub.exists() and not sub.is_dir():
            raise ConfigError("command line", option, f"{clip(sub, 200)} is not a folder")


def make_out(out: Path, option: str = "--out") -> None:
    """Create `out` (ConfigError, exit 2, if the system refuses: e.g. under /proc)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(
            "command line", option, f"{clip(out, 200)} cannot be created ({clip(err, 120)})"
        ) from None


def run_identity(cfg: Any, *, laps: int, seed: int, record: bool, scenario_file: str) -> dict:
    """What makes two runs the same run: the validated scenario (digest), laps, seed."""
    digest = hashlib.sha256(repr(cfg).encode("utf-8")).hexdigest()[:16]
    return {
        "scenario": cfg.name,
        "scenario_file": scenario_file,
        "scenario_digest": digest,
        "laps": laps,
        "seed": seed,
        "record": record,
    }


def _own_paths(out: Path) -> list[Path]:
    paths = [out / f for f in OWN_FILES if (out / f).exists()]
    for folder, pattern in OWN_FOLDERS.items():
        paths.extend(sorted((out / folder).glob(pattern)))
    return paths


def _clear_leftovers(out: Path) -> None:
    """Remove temporary files of a write that an interruption cut short."""
    for folder in OWN_FOLDERS:
        for p in (out / folder).glob(".race_*.tmp*"):
            p.unlink(missing_ok=True)
    for name in OWN_FILES:
        for p in out.glob(f".{name}.tmp*"):
            p.unlink(missing_ok=True)


def clear_out(out: Path, *, force: bool) -> None:
    """For commands without --resume (`drive`): refuse a non-empty `out` unless `force`,
    which removes what `run` / `drive` write there first."""
    check_out_folder(out)
    if not (out.is_dir() and any(out.iterdir())):
        return
    if not force:
        raise ConfigError(
            "command line", "--out",
            f"{clip(out, 200)} is not empty; add --force to replace what it holds, or choose "
            "another --out",
        )  # fmt: skip
    _clear_leftovers(out)
    for p in _own_paths(out):
        p.unlink()


def prepare_out(out: Path, identity: dict, *, force: bool, resume: bool) -> set[int]:
    """Make `out` ready for the run `identity`; returns the races already finished.

    An empty or missing folder starts fresh. A non-empty one is refused (ConfigError)
    unless `force` (what `run` writes there is removed first) or `resume` (the folder
    must hold this same run; its finished races are kept)."""
    if force and resume:
        raise ConfigError("command line", "--force", "cannot be used with --resume")
    check_out_folder(out)
    busy = out.is_dir() and any(out.iterdir())
    if not busy:
        return set()
    if force or resume:
        _clear_leftovers(out)
    if force:
        for p in _own_paths(out):
            p.unlink()
        for folder in OWN_FOLDERS:
            sub = out / folder
            if sub.is_dir() and not any(sub.iterdir()):
                sub.rmdir()
        return set()
    if not resume:
        raise ConfigError(
            "command line", "--out",
            f"{clip(out, 200)} is not empty; add --resume to continue the run it holds, "
            "--force to replace it, or choose another --out",
        )  # fmt: skip
    held = read_identity(out)
    for key, value in identity.items():
        if key != "scenario_file" and held.get(key) != value:
            raise ConfigError(
                "command line", "--resume",
                f"{clip(out, 200)} holds another run ({key} {clip(held.get(key))}, this one "
                f"{clip(value)}); use --force to replace it or another --out",
            )  # fmt: skip
    return finished_races(out)


def read_identity(out: Path) -> dict:
    """The run.json of a run folder (ConfigError if there is none or it is unreadable)."""
    path = out / RUN_FILE
    if not path.is_file():
        raise ConfigError(
            "command line", "--resume", f"{clip(out, 200)} holds no coopdrive run ({RUN_FILE} "
            "missing); use --force to replace what is there, or another --out",
        )  # fmt: skip
    try:
        doc = json.loads(path.read_text(encoding="utf-8")[:100_000])
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ConfigError(str(path), "", f"unreadable ({clip(err)}); use --force") from None
    if not isinstance(doc, dict):
        raise ConfigError(str(path), "", "not a run description; use --force")
    return doc


def write_identity(out: Path, identity: dict) -> None:
    """Write run.json (atomically)."""
    from agents.runs.results_io import atomic_write_text

    atomic_write_text(out / RUN_FILE, json.dumps(identity, indent=1, allow_nan=False) + "\n")


def race_file(out: Path, race: int) -> Path:
    """Where race `race` (0-based) is stored."""
    return out / RACES_DIR / f"race_{race + 1:04d}.npz"


def finished_races(out: Path) -> set[int]:
    """0-based numbers of the races stored in `out`."""
    done = set()
    for p in (out / RACES_DIR).glob("race_*.npz"):
        stem = p.stem.removeprefix("race_")
        if stem.isdigit():
            done.add(int(stem) - 1)
    return done


def save_race(out: Path, result: RaceResult) -> Path:
    """Store one finished race losslessly (temporary file + rename: never half-written)."""
    names = list(result.trajectories)
    meta = {
        "race": result.race,
        "seed": result.seed,
        "winner": result.winner,
        "accident": result.accident,
        "duration_s": result.duration_s,
        "participant": result.participant,
        "skill": result.skill,
        "names": names,
        "records": [asdict(r) for r in result.records],
    }
    arrays = {
        "meta": np.array(json.dumps(meta, allow_nan=False)),
        "obstacles": np.asarray(result.obstacles, dtype=np.float64),
    }
    for k, name in enumerate(names):
        arrays[f"trajectory_{k}"] = np.asarray(result.trajectories[name], dtype=np.float64)
    path = race_file(out, result.race)
    return atomic_savez(path, arrays)


def load_race(path: Path) -> RaceResult:
    """Read a stored race (ConfigError naming the file if it is not one)."""
    try:
        with np.load(path, allow_pickle=False) as d:
            meta = json.loads(str(d["meta"]))
            trajectories = {n: d[f"trajectory_{k}"] for k, n in enumerate(meta["names"])}
            obstacles = d["obstacles"]
        records = [LapRecord(**r) for r in meta["records"]]
        return RaceResult(
            race=int(meta["race"]),
            seed=int(meta["seed"]),
            records=records,
            winner=meta["winner"],
            accident=bool(meta["accident"]),
            duration_s=float(meta["duration_s"]),
            obstacles=obstacles,
            trajectories=trajectories,
            participant=int(meta["participant"]),
            skill=str(meta["skill"]),
        )
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as err:
        raise ConfigError(
            str(path), "", f"not a stored race ({clip(err)}); delete it to run it again"
        ) from None


def load_races(out: Path, races: Iterable[int]) -> list[RaceResult]:
    """The stored races `races` of `out`, in race order."""
    return [load_race(race_file(out, i)) for i in sorted(races)]
