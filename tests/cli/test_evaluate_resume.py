"""`coopdrive evaluate` killed with SIGKILL at random moments and run again finishes the
matrix with exactly the races of an uninterrupted run: nothing lost, nothing twice."""

from __future__ import annotations

import io
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import DATA, REPO, SCRIPTED, time_limit

from agents.cli import main

SMALL = DATA / "matrices" / "small.toml"
RACES = 6  # the small matrix with seed 0 only: 2 cells x 3 races


@pytest.fixture(scope="module")
def matrix(tmp_path_factory) -> Path:
    """small.toml with one seed (6 races), written with absolute scenario paths."""
    text = SMALL.read_text().replace('"../scripted/', f'"{SCRIPTED}/')
    path = tmp_path_factory.mktemp("matrix") / "resume.toml"
    path.write_text(text.replace("seeds = [0, 1]", "seeds = [0]"))
    return path


def outcome(row: dict) -> tuple:
    """Identity, winner, accident and each vehicle's lap time and crashes of a race."""
    laps = tuple((r["vehicle"], r["lap_time_s"], r["crashes"]) for r in row["records"])
    return (row["cell"], row["seed"], row["race"], row["winner"], row["accident"], laps)


def complete_rows(out: Path) -> list[dict]:
    """The complete lines of out/results.jsonl (a line being written is left out)."""
    path = out / "results.jsonl"
    if not path.exists():
        return []
    text = path.read_text()
    return [json.loads(x) for x in text[: text.rfind("\n") + 1].splitlines()]


def evaluate_here(matrix: Path, out: Path) -> int:
    """`coopdrive evaluate MATRIX --out out` in this process, output swallowed."""
    mp = pytest.MonkeyPatch()
    mp.setattr("sys.stdout", io.StringIO())
    mp.setattr("sys.stderr", io.StringIO())
    try:
        with time_limit(120):
            return main(["evaluate", str(matrix), "--workers", "2", "--out", str(out), "--quiet"])
    finally:
        mp.undo()


def _group_alive(pgid: int) -> bool:
    """Whether any process of the group is still running (zombies do not count)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def run_and_kill(matrix: Path, out: Path, at_rows: int) -> int:
    """Start the command in a subprocess, SIGKILL only it once `at_rows` rows exist; wait
    until its orphaned workers have stopped by themselves. Returns the rows then."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "agents.cli", "evaluate", str(matrix), "--workers", "2",
         "--out", str(out), "--quiet"],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while len(complete_rows(out)) < at_rows and proc.poll() is None:
        assert time.monotonic() < deadline, "no progress"
        time.sleep(0.02)
    assert proc.poll() is None, f"finished before the kill: {proc.stderr.read().decode()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stderr.close()
    n = len(complete_rows(out))
    deadline = time.monotonic() + 20
    while _group_alive(proc.pid):  # workers see their pipe close and exit
        if time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail("worker processes outlived the killed parent by 20 s")
        time.sleep(0.05)
    return n


@pytest.fixture(scope="module")
def whole(matrix, tmp_path_factory) -> Path:
    """The output folder of one uninterrupted run of the matrix."""
    out = tmp_path_factory.mktemp("whole") / "out"
    assert evaluate_here(matrix, out) == 0
    assert len(complete_rows(out)) == RACES
    return out


@pytest.fixture(scope="module")
def uninterrupted(whole) -> set[tuple]:
    """The races of the uninterrupted run."""
    return {outcome(r) for r in complete_rows(whole)}


# slow (22 s): the one-kill test below stays in the default suite
@pytest.mark.slow
def test_killed_twice_and_rerun_gives_the_uninterrupted_races(
    matrix, uninterrupted, tmp_path
) -> None:
    rng = random.Random()
    out = tmp_path / "out"
    first = run_and_kill(matrix, out, rng.randint(1, 2))
    second = run_and_kill(matrix, out, first + rng.randint(1, 2))
    assert 1 <= first < second < RACES, (first, second)
    assert evaluate_here(matrix, out) == 0
    rows = complete_rows(out)
    ids = [(r["cell"], r["seed"], r["race"]) for r in rows]
    assert len(ids) == len(set(ids)) == RACES, f"killed at {first} and {second} rows"
    assert {outcome(r) for r in rows} == uninterrupted, f"killed at {first} and {second} rows"
    assert (out / "results.jsonl").read_text().endswith("\n")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and sum(c["races"] for c in summary["cells"]) == RACES


def test_a_line_cut_by_a_kill_is_dropped_and_its_race_run_again(
    matrix, whole, uninterrupted, tmp_path
) -> None:
    out = tmp_path / "out"
    shutil.copytree(whole, out)
    path = out / "results.jsonl"
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    cut = json.loads(lines[-1])
    path.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])  # a torn write
    assert evaluate_here(matrix, out) == 0
    rows = complete_rows(out)
    assert len(rows) == RACES and {outcome(r) for r in rows} == uninterrupted
    assert outcome(rows[-1]) == outcome(cut)  # the torn race was run again, at the end
