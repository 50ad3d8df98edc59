"""`coopdrive run` output folders: checked before anything runs, a non-empty --out refused
unless --force / --resume, each race stored as it ends, SIGINT keeps the finished races
(exit 130), and --resume then gives the files of an uninterrupted run, byte for byte."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import STAGE1, write_scenario

from agents.cli import main
from cosim.errors import SimulationError

# short races (the time limit ends them), so that a run of several takes seconds
SHORT = "[episode]\ntime_limit_s = 8.0\n"


def _coopdrive(*args: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from agents.cli import main; sys.exit(main())",
            *args]  # fmt: skip


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def _one_error_line(capfd) -> str:
    lines = capfd.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("coopdrive: ") and "Traceback" not in lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory) -> Path:
    return write_scenario(tmp_path_factory.mktemp("scenario"), STAGE1, SHORT)


def test_sigint_then_resume_gives_the_uninterrupted_files(short_scenario, tmp_path, capfd) -> None:
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    base = ["run", str(short_scenario), "--laps", "3", "--quiet"]
    assert main([*base, "--out", str(whole)]) == 0

    proc = subprocess.Popen(_coopdrive(*base, "--out", str(cut)), stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True)  # fmt: skip
    first = cut / "races" / "race_0001.npz"
    deadline = time.monotonic() + 240
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)  # mid-race: race 2 is running
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "--resume" in err
    stored = sorted(p.name for p in (cut / "races").glob("race_*.npz"))
    assert 1 <= len(stored) < 3, stored
    # the finished races are in the results files already
    rows = (cut / "results.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + len(stored)
    capfd.readouterr()

    assert main([*base, "--out", str(cut)]) == 2  # not silently reused
    assert "--resume" in _one_error_line(capfd)
    assert main([*base, "--out", str(cut), "--resume"]) == 0
    assert f"{len(stored)} done before" in capfd.readouterr().err
    a, b = _files(whole), _files(cut)
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], f"{name} differs after the resume"


def test_non_empty_out_is_refused_and_left_alone(short_scenario, tmp_path, capfd) -> None:
    out = tmp_path / "out"
    (out / "replays").mkdir(parents=True)
    (out / "replays" / "race_0009.npz").write_bytes(b"stale")
    before = _files(out)
    assert main(["run", str(short_scenario), "--laps", "1", "--out", str(out)]) == 2
    assert "is not empty" in _one_error_line(capfd)
    assert _files(out) == before


def test_force_clears_what_run_writes_only(short_scenario, tmp_path, capfd) -> None:
    out = tmp_path / "out"
    (out / "replays").mkdir(parents=True)
    (out / "replays" / "race_0009.npz").write_bytes(b"stale")
    (out / "notes.txt").write_text("mine")
    argv = ["run", str(short_scenario), "--laps", "1", "--out", str(out), "--quiet", "--force"]
    assert main(argv) == 0
    assert sorted(p.name for p in (out / "replays").iterdir()) == ["race_0001.npz"]
    assert (out / "notes.txt").read_text() == "mine"


def test_resume_of_another_run_is_refused(short_scenario, tmp_path, capfd) -> None:
    out = tmp_path / "out"
    assert main(["run", str(short_scenario), "--laps", "1", "--out", str(out), "--quiet"]) == 0
    capfd.readouterr()
    before = _files(out)
    argv = ["run", str(short_scenario), "--laps", "1", "--seed", "5", "--out", str(out)]
    assert main([*argv, "--resume"]) == 2
    assert "holds another run (seed 0" in _one_error_line(capfd)
    assert _files(out) == before
    assert main([*argv, "--resume", "--force"]) == 2  # one or the other
    capfd.readouterr()
    # a resume of a finished run runs nothing and writes the same files
    assert main(["run", str(short_scenario), "--laps", "1", "--out", str(out), "--resume",
                 "--quiet"]) == 0  # fmt: skip
    assert _files(out) == before


@pytest.mark.parametrize("where", ["file", "under_file"])
def test_out_that_cannot_be_a_folder(short_scenario, tmp_path, capfd, where) -> None:
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    out = blocker if where == "file" else blocker / "sub" / "out"
    assert main(["run", str(short_scenario), "--laps", "1", "--out", str(out)]) == 2
    assert "--out" in _one_error_line(capfd)
    assert blocker.read_text() == "x" and sorted(tmp_path.iterdir()) == [blocker]


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_read_only_out_is_refused_before_racing(short_scenario, tmp_path, capfd) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main(["run", str(short_scenario), "--laps", "1", "--out", str(ro / "o")]) == 2
        assert "cannot be written" in _one_error_line(capfd)
    finally:
        ro.chmod(0o755)


def test_sumo_failure_mid_run_exits_1(short_scenario, tmp_path, capfd, monkeypatch) -> None:
    import agents.runs.races

    def dies(*args, **kwargs):
        raise SimulationError("SUMO step 12 failed: connection lost")

    monkeypatch.setattr(agents.runs.races, "run_races", dies)
    out = tmp_path / "out"
    assert main(["run", str(short_scenario), "--laps", "1", "--out", str(out), "--quiet"]) == 1
    lines = capfd.readouterr().err.strip().splitlines()
    assert len(lines) == 2, lines  # the run's banner, then the failure
    line = lines[1]
    assert line.startswith("coopdrive: failed: ") and "SUMO step 12" in line
    assert "--resume" in line


def test_resume_removes_what_an_interrupted_write_left(short_scenario, tmp_path, capfd) -> None:
    out = tmp_path / "out"
    argv = ["run", str(short_scenario), "--laps", "1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    before = _files(out)
    (out / ".results.csv.tmp4242").write_text("half")
    (out / "replays" / ".race_0002.tmp4242.npz").write_bytes(b"half")
    (out / "races" / ".race_0002.tmp4242.npz").write_bytes(b"half")
    assert main([*argv, "--resume"]) == 0
    assert _files(out) == before
