"""`coopdrive` CLI in-process: `run` outputs, `check`, `drivers`, and the help texts."""

from __future__ import annotations

import argparse
import csv
import io
import json
import struct

import pytest
from conftest import STAGE1, STAGE4

from agents.cli import _parser, main
from agents.runs.results_io import COLUMNS

EXPECTED_COLUMNS = [
    "race", "seed", "vehicle", "kind", "lane", "driver", "finished", "lap_time_s", "crashes",
    "crash_border", "crash_obstacle", "crash_vehicle", "winner", "reward", "status", "participant",
    "skill", "drawn_driver",
]  # fmt: skip


@pytest.fixture(scope="module")
def stage4_run(tmp_path_factory):
    """One `coopdrive run stage4 --laps 2` shared by the output checks."""
    out = tmp_path_factory.mktemp("run") / "out"
    capture = pytest.MonkeyPatch()
    stdout, stderr = io.StringIO(), io.StringIO()
    capture.setattr("sys.stdout", stdout)
    capture.setattr("sys.stderr", stderr)
    try:
        rc = main(["run", str(STAGE4), "--laps", "2", "--out", str(out), "--quiet"])
    finally:
        capture.undo()
    return rc, stdout.getvalue(), stderr.getvalue(), out


def test_run_returns_zero_and_prints_the_lap_table(stage4_run) -> None:
    rc, stdout, stderr, out = stage4_run
    assert rc == 0, stderr
    lines = stdout.splitlines()
    head = lines[0].split()
    assert head[0] == "race" and head[-1] == "winner"
    assert "blue lap [s]" in lines[0] and "red lap [s]" in lines[0]
    assert set(lines[1]) == {"-"}
    rows = [ln.split() for ln in lines[2:4]]
    assert [r[0] for r in rows] == ["1", "2"]
    with (out / "results.csv").open() as fh:
        recs = list(csv.DictReader(fh))
    for race, row in enumerate(rows, start=1):  # 1-based in the CSV as in the table
        by = {r["vehicle"]: r for r in recs if int(r["race"]) == race}
        assert row[1] == f"{float(by['blue']['lap_time_s']):.2f}"
        assert row[2] == f"{float(by['red']['lap_time_s']):.2f}"
        assert row[3] == "no" and row[4] == "no"
        winner = [v for v, r in by.items() if r["winner"] == "1"]
        assert row[5] == winner[0]
    assert "accidents: 0/2 races" in stdout
    assert "stage4_bidirectional" in stderr and "2 races" in stderr


def test_results_csv(stage4_run) -> None:
    _, _, _, out = stage4_run
    text = (out / "results.csv").read_text()
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == EXPECTED_COLUMNS == COLUMNS
    body = [dict(zip(rows[0], r, strict=True)) for r in rows[1:]]
    assert len(body) == 4  # two rows (blue, red) per race
    assert [(r["race"], r["vehicle"]) for r in body] == [
        ("1", "blue"), ("1", "red"), ("2", "blue"), ("2", "red")
    ]  # fmt: skip
    for r in body:
        assert r["kind"] == "av" and r["driver"] == "lane_keeping"
        assert r["lane"] == {"blue": "right", "red": "left"}[r["vehicle"]]
        assert r["finished"] == "1" and r["status"] == "finished"
        assert 55.0 < float(r["lap_time_s"]) < 90.0
        assert r["crashes"] == r["crash_border"] == r["crash_obstacle"] == "0"
        assert len(r["lap_time_s"].split(".")[1]) == 3  # fixed float format
    for race in ("1", "2"):
        pair = [r for r in body if r["race"] == race]
        assert pair[0]["seed"] == pair[1]["seed"]
        assert sum(r["winner"] == "1" for r in pair) == 1
        fastest = min(pair, key=lambda r: float(r["lap_time_s"]))
        assert fastest["winner"] == "1"
    assert body[0]["seed"] != body[2]["seed"]


def test_results_json(stage4_run) -> None:
    _, _, _, out = stage4_run
    doc = json.loads((out / "results.json").read_text())
    meta, summary = doc["meta"], doc["summary"]
    assert meta["scenario"] == "stage4_bidirectional"
    assert meta["laps"] == 2 and meta["seed"] == 0 and meta["v2v"] == "bidirectional"
    assert meta["vehicles"]["red"] == {
        "lane": "left", "kind": "av", "driver": "lane_keeping", "driver_options": {}
    }  # fmt: skip
    assert summary["races"] == 2 and summary["accident_races"] == 0
    lo, hi = summary["accident_rate_ci95"]
    assert lo == 0.0 and 0.5 < hi < 0.8  # Wilson 95 % interval of 0/2: [0, 0.658]
    assert hi == pytest.approx(0.6576, abs=1e-3)
    races = doc["races"]
    assert len(races) == 2
    for name, v in summary["vehicles"].items():
        times = [rec["lap_time_s"] for r in races for rec in r["records"] if rec["vehicle"] == name]
        assert v["finished"] == 2
        assert v["mean_lap_time_s"] == pytest.approx(sum(times) / 2)
        assert v["min_lap_time_s"] == min(times) and v["max_lap_time_s"] == max(times)
        c_lo, c_hi = v["crash_rate_ci95"]
        w_lo, w_hi = v["win_rate_ci95"]
        assert 0.0 <= c_lo <= c_hi <= 1.0 and 0.0 <= w_lo <= w_hi <= 1.0
    assert sum(v["wins"] for v in summary["vehicles"].values()) == 2
    for r in races:
        assert len(r["obstacles"]) == 2 and all(len(b) == 5 for b in r["obstacles"])
        assert r["accident"] is False
        assert r["duration_s"] == pytest.approx(max(rec["lap_time_s"] for rec in r["records"]))


def test_trajectories_png(stage4_run) -> None:
    _, _, _, out = stage4_run
    data = (out / "trajectories.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert width >= 300 and height >= 200
    assert len(data) > 20_000
    assert sorted(p.name for p in out.iterdir()) == [
        "races", "replays", "results.csv", "results.json", "run.json", "trajectories.png"
    ]  # fmt: skip
    assert sorted(p.name for p in (out / "replays").iterdir()) == [
        "race_0001.npz", "race_0002.npz"
    ]  # fmt: skip


def test_help_texts(capsys) -> None:
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    for word in ("coopdrive", "run", "check", "drivers"):
        assert word in text
    assert main(["run", "--help"]) == 0
    text = capsys.readouterr().out
    for opt in ("--laps", "--seed", "--out", "--gui", "--quiet", "scenario"):
        assert opt in text
    assert main(["check", "--help"]) == 0
    assert "scenario" in capsys.readouterr().out
    assert main(["drivers", "--help"]) == 0
    assert "drivers" in capsys.readouterr().out
    assert main(["--version"]) == 0
    assert "coopdrive" in capsys.readouterr().out


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_every_subcommand_help_lists_its_options(capsys) -> None:
    """Whatever subcommands exist: `X --help` exits 0 and shows each of X's options."""
    subs = _subcommands()
    assert {"run", "check", "drivers"} <= set(subs)
    assert main(["--help"]) == 0
    top = capsys.readouterr().out
    for name, parser in subs.items():
        assert name in top
        assert main([name, "--help"]) == 0
        text = capsys.readouterr().out
        for action in parser._actions:
            for opt in action.option_strings or [action.dest]:
                assert opt in text, (name, opt)


def test_no_command_prints_help_and_fails(capsys) -> None:
    assert main([]) == 2
    assert "run" in capsys.readouterr().out
    assert main(["fly"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_check(capsys) -> None:
    assert main(["check", str(STAGE4)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("stage4_bidirectional: bidirectional V2V")
    assert "2 lanes" in text
    assert "vehicle blue: av, right lane, driver lane_keeping" in text
    assert "vehicle red: av, left lane, driver lane_keeping" in text
    assert "v2v: bidirectional; laps 10; seed 0" in text
    assert main(["check", str(STAGE1)]) == 0
    assert "vehicle red" not in capsys.readouterr().out


def test_drivers(capsys) -> None:
    assert main(["drivers"]) == 0
    names = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()]
    assert {"lane_keeping", "idle", "agent"} <= set(names)


def test_models_lists_the_shipped_models_with_their_manifests(capsys) -> None:
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    by_name = {ln.split()[0]: ln for ln in lines}
    for stage in ("stage1", "stage2", "stage3", "stage4"):
        assert "crash-free of 20 laps" in by_name[stage] and "commit " in by_name[stage]


def test_out_that_is_a_file_is_rejected(tmp_path, capsys) -> None:
    target = tmp_path / "taken"
    target.write_text("x")
    assert main(["run", str(STAGE1), "--laps", "1", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and len(err.strip().splitlines()) == 1
    assert target.read_text() == "x"


def test_models_shows_imitation_only_beside_the_shipped_weights(capsys) -> None:
    # the same evaluation before any PPO update (evals.csv's step-0 row for manifests that
    # predate start_evaluation): stage 3's PPO took validation from 70 to 90 %, the
    # no-caring stage 3 (the same imitated start) from 70 to 80 %
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    same = {lines[i - 1].split()[0]: ln for i, ln in enumerate(lines) if "same evaluation" in ln}
    assert set(same) >= {"stage1", "stage2", "stage3", "stage4"}
    assert "imitation only (PPO step 0) 70 % crash-free" in same["stage3"]
    assert "shipped (PPO step 300000) 90 %" in same["stage3"]
    assert "imitation only (PPO step 0) 70 % crash-free" in same["stage3_nocaring"]
    assert "shipped (PPO step 400000) 80 %" in same["stage3_nocaring"]
