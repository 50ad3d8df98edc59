"""Every faulty scenario in tests/data/bad_scenarios/ is refused by `coopdrive run` with
exit 2 and one line on stderr naming the file and the field, nothing written.

Each corpus file starts with ``# expect: <substring of the error>``; optional comment
lines after it: ``# file: <name>`` the file the error must name (default: the file itself;
for a value inherited through ``extends``, the file that set it), ``# field: <field>`` a
field the error must name besides the expected text.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import DATA, STAGE4, time_limit

from agents.cli import main

CORPUS = DATA / "bad_scenarios"
FILES = sorted(CORPUS.glob("*.toml"))

# every file of the corpus must be refused by `run` and by `check` with one line
BUGS: dict[str, str] = {}


def _header(path: Path) -> tuple[list[str], str]:
    """(substrings the error must hold, name of the file it must name) from the comments."""
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    assert lines[0].startswith("# expect: "), f"{path.name}: first line must be '# expect: ...'"
    expect = [lines[0].removeprefix("# expect: ").strip()]
    named = path.name
    for line in lines[1:3]:
        if line.startswith("# file: "):
            named = line.removeprefix("# file: ").strip()
        elif line.startswith("# field: "):
            expect.append(line.removeprefix("# field: ").strip())
    return expect, named


CHECK_BUG = ""
CHECK_MISSES: set[str] = set()
HANGS: set[str] = set()
RUN_ONLY = {"agent_driver_in_run.toml"}  # a training scenario is fine for `check`


def _params(check: bool = False) -> list:
    out = []
    for f in FILES:
        if check and f.name in RUN_ONLY | HANGS:
            continue
        reason = CHECK_BUG if check and f.name in CHECK_MISSES else BUGS.get(f.name)
        marks = [pytest.mark.xfail(reason=reason, strict=True)] if reason else []
        out.append(pytest.param(f, marks=marks, id=f.stem))
    return out


@pytest.fixture(scope="module", autouse=True)
def _compiled_kernels() -> None:
    """Build one world first: on a fresh clone numba compiles its kernels (seconds) then,
    and that must not count against the time limits below."""
    from cosim.scenario.loader import load_scenario
    from cosim.world.batch import WorldBatch

    WorldBatch(load_scenario(STAGE4), 1, agents=())


def _run_bad(argv: list[str], capfd, limit_s: float = 10.0) -> tuple[int, list[str]]:
    # validation takes milliseconds; a fault that escapes it runs one race (~1.5 s)
    with time_limit(limit_s):
        rc = main(argv)
    captured = capfd.readouterr()
    return rc, captured.err.splitlines()


def _assert_one_line(lines: list[str], *parts: str) -> None:
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith("coopdrive: error: ")
    assert "Traceback" not in line
    for p in parts:
        assert p in line, (p, line)


def test_corpus_is_big_enough() -> None:
    assert len(FILES) >= 25
    assert set(BUGS) <= {f.name for f in FILES}


@pytest.mark.parametrize("path", _params())
def test_run_refuses_bad_scenario(path: Path, tmp_path, capfd) -> None:
    expect, named = _header(path)
    out = tmp_path / "out"
    argv = ["run", str(path), "--laps", "1", "--out", str(out)]
    # a hang guard, not a speed test: generous for a loaded 2-core machine
    rc, lines = _run_bad(argv, capfd, 1.0 if path.name in HANGS else 20.0)
    assert rc == 2, lines
    named_path = (path.parent / named).resolve() if named != path.name else path
    _assert_one_line(lines, *expect)
    assert str(named_path) in lines[0] or named in lines[0], lines[0]
    assert not out.exists()


@pytest.mark.parametrize("path", _params(check=True))
def test_check_refuses_bad_scenario(path: Path, capfd) -> None:
    expect, named = _header(path)
    rc, lines = _run_bad(["check", str(path)], capfd)
    assert rc == 2, lines
    named_path = (path.parent / named).resolve() if named != path.name else path
    _assert_one_line(lines, *expect)
    assert str(named_path) in lines[0] or named in lines[0], lines[0]


def test_missing_scenario_file(tmp_path, capfd) -> None:
    missing = tmp_path / "nowhere" / "absent.toml"
    out = tmp_path / "out"
    rc, lines = _run_bad(["run", str(missing), "--out", str(out)], capfd)
    assert rc == 2
    _assert_one_line(lines, str(missing), "file not found")
    assert not out.exists()


def test_scenario_path_is_a_folder(tmp_path, capfd) -> None:
    rc, lines = _run_bad(["run", str(tmp_path), "--out", str(tmp_path / "out")], capfd)
    assert rc == 2
    _assert_one_line(lines, str(tmp_path), "directory")


@pytest.mark.parametrize(
    ("option", "value", "expect"),
    [("--laps", "0", "--laps: must be at least 1, got 0"),
     ("--laps", "-3", "--laps: must be at least 1"),
     ("--seed", "-1", "--seed: must be >= 0"),
     ("--laps", "1000000000", "--laps: must be at most 100000, got 1000000000"),
     ("--seed", "2147483648", "--seed: must be at most 2147483647")],
)  # fmt: skip
def test_bad_command_line_numbers(option, value, expect, tmp_path, capfd) -> None:
    out = tmp_path / "out"
    rc, lines = _run_bad(["run", str(STAGE4), option, value, "--out", str(out)], capfd)
    assert rc == 2
    _assert_one_line(lines, "command line", expect)
    assert not out.exists()


def test_non_integer_laps_is_a_usage_error(tmp_path, capfd) -> None:
    out = tmp_path / "out"
    with time_limit(30):
        rc = main(["run", str(STAGE4), "--laps", "two", "--out", str(out)])
    err = capfd.readouterr().err
    assert rc == 2
    assert "--laps" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1  # one line, not argparse's whole usage
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [["run"], ["run", "x.toml", "--laps"], ["run", "x.toml", "--bogus"], ["nosuchcommand"],
     ["run", "x.toml", "--laps", "9" * 5000], ["replay", "r", "--out", "a.gif", "--fps", "nan"],
     ["replay", "r", "--out", "a.gif", "--every", "0"], ["evaluate", "m.toml", "--workers", "1e9"],
     ["evaluate", "m.toml", "--workers", "100000"], ["plot-training", "d", "--bins", "100000"],
     ["drive", "x.toml", "--speed", "inf"], ["reproduce", "--races", "1000000000"],
     ["run", "x.toml", "--force", "--resume"]],
)  # fmt: skip
def test_bad_command_lines_give_one_line(argv, tmp_path, capfd, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    with time_limit(30):
        rc = main(argv)
    lines = capfd.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    assert len(lines[0]) <= 400
    assert sorted(tmp_path.iterdir()) == []


def test_gui_without_a_display(tmp_path, capfd, monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    out = tmp_path / "out"
    rc, lines = _run_bad(["run", str(STAGE4), "--gui", "--laps", "1", "--out", str(out)], capfd)
    assert rc == 2
    assert not out.exists()
    _assert_one_line(lines, "DISPLAY")
