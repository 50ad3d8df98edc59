"""Report tables, figures and `coopdrive reproduce` (agents/report, agents/commands/reproduce).

Tables are checked on hand-made results (known counts: percentages, Wilson intervals by
hand, the significance verdicts); one short real run checks that report.md holds every
table and figure; bad inputs give one line and exit 2.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from agents.cli import main
from agents.report import ReportError, load_results
from agents.report.build import ReportInputs, build_report
from agents.report.conditions import (
    stage_significance,
    summary_points,
    sweep_points,
    sweep_table,
)
from agents.report.figures import summary_figure, sweep_figure
from agents.report.human_tables import best_participant, mixed_table, solo_human_tables
from agents.report.tables import compare, lap_table, stage_table

REPO = Path(__file__).resolve().parents[2]
SCRIPTED = REPO / "tests" / "data" / "scripted"
PNG = b"\x89PNG\r\n\x1a\n"


# -- hand-made results in the contract format --------------------------------------------------
def rec(
    vehicle: str,
    lap: float | None = 60.0,
    crashes: int = 0,
    kind: str = "av",
    participant: int = 0,
    skill: str = "",
    vv: int = 0,
) -> dict[str, Any]:
    """One LapRecord as a dict; `lap` None = did not finish."""
    return {
        "race": 0,
        "seed": 1,
        "vehicle": vehicle,
        "kind": kind,
        "lane": "right",
        "driver": "human" if kind == "human" else "policy",
        "finished": lap is not None,
        "lap_time_s": lap,
        "crashes": crashes,
        "crash_border": crashes - vv,
        "crash_obstacle": 0,
        "crash_vehicle": vv,
        "winner": False,
        "reward": 0.0,
        "status": "finished" if lap is not None else "racing",
        "participant": participant,
        "skill": skill,
    }


def row(
    label: str, race: int, records: list[dict[str, Any]], winner: str | None = None, **extra: Any
) -> dict[str, Any]:
    """A results.jsonl row; accident = any record crashed."""
    out = {
        "cell": f"key_{label}",
        "label": label,
        "seed": 0,
        "race": race,
        "status": "ok",
        "winner": winner,
        "accident": any(r["crashes"] for r in records),
        "duration_s": 70.0,
        "participant": 0,
        "skill": "",
        "records": records,
        "metrics": {},
        "worker": 1,
        "wall_s": 1.0,
    }
    out.update(extra)
    return out


def write_results(
    folder: Path, rows: list[dict[str, Any]], overrides: dict | None = None, tail: str = ""
) -> Path:
    """matrix.json (a cell per label, in first-seen order) and results.jsonl."""
    folder.mkdir(parents=True, exist_ok=True)
    labels = list(dict.fromkeys(r["label"] for r in rows if "label" in r))
    cells = [
        {
            "key": f"key_{lb}",
            "label": lb,
            "scenario": "",
            "scenario_name": lb,
            "models": {},
            "population": None,
            "overrides": (overrides or {}).get(lb, {}),
            "races": 1,
            "seeds": [0],
            # the values in force (evaluate writes them from the loaded scenario)
            "v2v": {
                "topology": "bidirectional",
                "latency_steps": 0,
                "loss_prob": 0.0,
                **(overrides or {}).get(lb, {}).get("v2v", {}),
            },
            "step_length_s": 0.1,
            "reward_weights": {"caring": 1.0},
        }
        for lb in labels
    ]
    (folder / "matrix.json").write_text(json.dumps({"name": "t", "cells": cells}))
    text = "".join(json.dumps(r) + "\n" for r in rows) + tail
    (folder / "results.jsonl").write_text(text)
    return folder


def two_av(
    label: str, n: int, accidents: int, blue_wins_safe: int, blue_wins_crash: int
) -> list[dict[str, Any]]:
    """n races, the first `accidents` with a blue-red crash; blue wins the given number of
    crash-free / crashed races, red the rest."""
    out = []
    for i in range(n):
        crashed = i < accidents
        k = i if crashed else i - accidents
        blue_wins = k < (blue_wins_crash if crashed else blue_wins_safe)
        recs = [rec("blue", 61.0, crashes=int(crashed), vv=int(crashed)), rec("red", 59.0)]
        out.append(row(label, i, recs, "blue" if blue_wins else "red"))
    return out


def stage_rows() -> list[dict[str, Any]]:
    """The paper's Table 3 counts: 13/20, 1/10, 0/10 accidents; blue wins 1 of the 7
    crash-free stage-2 races and 2 of its 13 accident races."""
    return (
        two_av("stage2_no_v2v", 20, 13, 1, 2)
        + two_av("stage3_one_way", 10, 1, 0, 0)
        + two_av("stage4_two_way", 10, 0, 0, 0)
    )


def csv_row(table, **match: Any) -> list[Any]:
    for r in table.csv_rows:
        if all(r[table.csv_headers.index(k)] == v for k, v in match.items()):
            return r
    raise AssertionError(f"no CSV row {match}")


# -- stage statistics (Table 3) ------
def test_stage_table_rates_wilson_and_paper(tmp_path: Path) -> None:
    rs = load_results(write_results(tmp_path, stage_rows()))
    t = stage_table(rs)
    h = t.csv_headers
    r = csv_row(t, condition="stage2_no_v2v", metric="accident %")
    assert (r[h.index("count")], r[h.index("n")]) == (13, 20)
    assert r[h.index("value")] == pytest.approx(0.65)
    assert r[h.index("ci_low")] == pytest.approx(0.4329, abs=1e-3)  # Wilson by hand
    assert r[h.index("ci_high")] == pytest.approx(0.8188, abs=1e-3)
    assert r[h.index("paper")] == "65 %"
    safe = csv_row(t, condition="stage2_no_v2v", metric="safe driving %")
    assert safe[h.index("value")] == pytest.approx(0.35)
    blue = csv_row(t, condition="stage2_no_v2v", metric="blue win % (crash-free races)")
    assert (blue[h.index("count")], blue[h.index("n")]) == (1, 7)
    assert blue[h.index("ci_low")] == pytest.approx(0.0257, abs=1e-3)
    assert blue[h.index("paper")] == "14 %"
    allr = csv_row(t, condition="stage2_no_v2v", metric="blue win % (all races)")
    assert allr[h.index("count")] == 3
    four = csv_row(t, condition="stage4_two_way", metric="accident %")
    assert four[h.index("ci_high")] == pytest.approx(0.2775, abs=1e-3)  # z^2 / (n + z^2)
    md = t.markdown()
    assert "65.0 % [43.3, 81.9] (13/20)" in md and "| 13/20 | 13/20 |" in md
    assert "14.3 % [2.6, 51.3] (1/7)" in md


def test_stage_significance_verdicts(tmp_path: Path) -> None:
    rs = load_results(write_results(tmp_path, stage_rows()))
    t = stage_significance(rs)
    h = t.csv_headers
    no_v2v, one_way = t.csv_rows
    # 13/20 vs 1/10: pooled p = 14/30, z = 0.55 / sqrt(p(1-p)(1/20 + 1/10)) = 2.846
    assert no_v2v[h.index("p_value")] == pytest.approx(0.00442, abs=2e-4)
    assert no_v2v[h.index("significant")] == 1
    # 1/10 vs 0/10: z = 0.1 / sqrt(0.0475 * 0.2) = 1.026, p = 0.305
    assert one_way[h.index("p_value")] == pytest.approx(0.305, abs=2e-3)
    assert one_way[h.index("significant")] == 0
    assert "significant (p = 0.00442)" in t.markdown()
    assert compare(5, 10, 5, 10).verdict() == "not significant (p = 1)"


# -- per-lap table (A.1) ---------------------------------------------------------------------------
def test_lap_table_first_ten_and_summary(tmp_path: Path) -> None:
    laps = [60.0 + i for i in range(12)]
    rows = [
        row("stage1_blue_solo", i, [rec("blue", t, crashes=int(i == 11))], "blue")
        for i, t in enumerate(laps)
    ]
    rs = load_results(write_results(tmp_path, rows))
    t = lap_table(rs, "stage1_blue_solo", paper_laps=(59.74,) * 10, paper_ref="Table A.1")
    md = t.markdown()
    assert "| lap 10 | 69.00 s | no | 59.74 s | no |" in md and "lap 11" not in md
    assert "| lap 1 |" in md and "yes (border 1)" not in md
    assert "| **mean lap** | 65.50 s |" in md  # (60 + ... + 71) / 12
    assert "| **min lap** | 60.00 s |" in md and "| **max lap** | 71.00 s |" in md
    assert "8.3 % [1.5, 35.4] (1/12)" in md  # Wilson(1, 12) = [0.0149, 0.3539]
    assert len([r for r in t.csv_rows if str(r[0]).isdigit()]) == 12  # CSV: every lap


# -- the human-driver tables (A.3, 2, 4) -----------------------------------------------------------
def human_rows() -> list[dict[str, Any]]:
    solo = [row("stage1_blue_solo", i, [rec("blue", 60.0)], "blue") for i in range(3)]
    laps = {
        1: ("pro", [59.0, 60.0, 61.5]),
        2: ("intermediate", [62.0, 63.0, 64.0]),
        3: ("beginner", [None, 70.0, 71.0]),
    }
    crashes = {3: [0, 1, 1]}  # participant 3 crashes its two finished laps: no clean lap
    out, i = [], 0
    for num, (skill, times) in laps.items():
        for k, t in enumerate(times):
            c = crashes.get(num, [0, 0, 0])[k]
            h = rec("human", t, crashes=c, kind="human", participant=num, skill=skill)
            out.append(row("solo_humans", i, [h], "human", participant=num, skill=skill))
            i += 1
    return solo + out


def test_solo_humans_tables(tmp_path: Path) -> None:
    rs = load_results(write_results(tmp_path, human_rows()))
    a3, t2 = solo_human_tables(rs)
    h = a3.csv_headers
    p1, p2, p3 = a3.csv_rows
    assert p1[h.index("mean_clean_lap_s")] == pytest.approx((59.0 + 60.0 + 61.5) / 3)
    assert p1[h.index("winner")] == "model"  # 60.17 s is not below the AV's 60.0 s
    assert p2[h.index("winner")] == "model"
    assert p3[h.index("clean_laps")] == 0 and p3[h.index("mean_clean_lap_s")] is None
    assert p1[h.index("paper_mean_lap_s")] == 59.39 and p1[h.index("paper_winner")] == "human"
    assert "| participant 3 | beginner | 0/3 | N/A |" in a3.markdown()
    g = t2.csv_headers
    pro = csv_row(t2, skill="pro")
    assert pro[g.index("human_laps_faster")] == 1 and pro[g.index("human_laps")] == 3
    assert pro[g.index("paper_human_wins")] == 2 and pro[g.index("paper_participants")] == 5
    total = csv_row(t2, skill="all")
    assert (total[g.index("av_wins")], total[g.index("participants")]) == (3, 3)
    best = best_participant(rs, "solo_humans")
    assert best is not None and best.number == 1 and best.best_clean_s == 59.0
    assert best.best_race is not None and best.best_race.race == 0


def test_mixed_traffic_cooperation(tmp_path: Path) -> None:
    def mixed(i: int, skill: str, human: dict, av: dict) -> dict[str, Any]:
        return row("mixed_traffic", i, [human, av], "red", participant=1, skill=skill)

    def hum(lap: float | None = 60.0, c: int = 0) -> dict[str, Any]:
        return rec("human", lap, crashes=c, kind="human", participant=1)

    rows = [
        mixed(0, "pro", hum(), rec("red")),
        mixed(1, "pro", hum(), rec("red")),
        mixed(2, "pro", hum(), rec("red")),
        mixed(3, "pro", hum(c=1), rec("red")),
        mixed(4, "intermediate", hum(), rec("red")),
        mixed(5, "intermediate", hum(), rec("red", crashes=1)),
        mixed(6, "beginner", hum(None), rec("red")),  # no crash, but did not finish
        mixed(7, "beginner", hum(c=2), rec("red", crashes=1, vv=1)),
    ]
    t = mixed_table(load_results(write_results(tmp_path, rows)))
    h = t.csv_headers
    pro, inter, beg, total = t.csv_rows
    assert (pro[h.index("laps")], pro[h.index("successful")]) == (4, 3)
    assert pro[h.index("ci_low")] == pytest.approx(0.3006, abs=1e-3)  # Wilson(3, 4)
    assert pro[h.index("paper_successful")] == 22 and pro[h.index("paper_laps")] == 25
    assert (inter[h.index("successful")], inter[h.index("av_crashed")]) == (1, 1)
    assert (beg[h.index("successful")], beg[h.index("human_crashed")]) == (0, 1)
    assert (total[h.index("laps")], total[h.index("successful")]) == (8, 4)
    assert "75.0 % [30.1, 95.4] (3/4)" in t.markdown() and "22 laps (88 %)" in t.markdown()


# -- loader, sweep, figures, report ------
def test_load_results_identity_cut_line_and_stale_cells(tmp_path: Path) -> None:
    rows = two_av("stage3_one_way", 3, 0, 0, 0)
    dup = dict(rows[0], accident=True)  # same identity later: the first row counts
    stale = dict(rows[1], cell="old_key")  # a cell no longer in matrix.json
    failed = {
        "cell": "key_stage3_one_way",
        "seed": 0,
        "race": 7,
        "status": "failed",
        "error": "boom",
    }
    folder = write_results(tmp_path, [*rows, dup, stale, failed], tail='{"cell": "key_st')
    rs = load_results(folder)
    races = rs.get("stage3_one_way")
    assert [r.race for r in races] == [0, 1, 2] and not races[0].accident
    assert rs.failed == {"stage3_one_way": 1}
    with pytest.raises(ReportError, match=r"no results\.jsonl"):
        load_results(tmp_path / "nothing")


def sweep_rows() -> tuple[list[dict[str, Any]], dict[str, Any]]:
    rows, over = [], {}
    for lat, loss, acc in ((0, 0.0, 0), (5, 0.0, 2), (0, 0.3, 1), (5, 0.3, 4)):
        label = f"v2v_sweep_lat{lat:02d}_loss{int(loss * 100):02d}"
        rows += two_av(label, 4, acc, 0, 0)
        over[label] = {"v2v": {"latency_steps": lat, "loss_prob": loss}}
    return rows, over


def test_sweep_table_and_figures(tmp_path: Path) -> None:
    rows, over = sweep_rows()
    rs = load_results(write_results(tmp_path / "r", rows + stage_rows(), over))
    pts = sweep_points(rs)
    assert [(p.latency_steps, p.loss_prob, p.accidents) for p in pts] == [
        (0, 0.0, 0),
        (5, 0.0, 2),
        (0, 0.3, 1),
        (5, 0.3, 4),
    ]
    md = sweep_table(rs).markdown()
    assert "| 5 steps | 50.0 % [15.0, 85.0] (2/4) | 100.0 % [51.0, 100.0] (4/4) |" in md
    for png in (
        sweep_figure(pts, tmp_path / "s.png"),
        summary_figure(summary_points(rs), tmp_path / "f6.png"),
    ):
        assert png.read_bytes()[:8] == PNG and png.stat().st_size > 5000
    keys = {p.key: p for p in summary_points(rs)}
    assert keys["stage2_no_v2v"].safe == 7 and keys["stage2_no_v2v"].paper == 0.35
    assert not any(k.startswith("v2v_sweep") for k in keys)


def test_build_report_has_every_table_and_figure(tmp_path: Path) -> None:
    rows, over = sweep_rows()
    mixed = [
        row(
            "mixed_traffic",
            i,
            [rec("human", 62.0, kind="human", participant=1), rec("red")],
            "red",
            participant=1,
            skill="pro",
        )
        for i in range(3)
    ]
    out = write_results(tmp_path, stage_rows() + human_rows() + mixed + rows, over)
    report = build_report(load_results(out), out, ReportInputs(settings=[("commit", "abc")]))
    text = report.read_text()
    for name in (
        "tableA1_stage1_blue_solo",
        "table3_stages",
        "table3_significance",
        "tableA3_solo_humans",
        "table2_solo_humans",
        "table4_mixed",
        "table4_significance",
        "v2v_sweep",
        "all_conditions",
    ):
        assert f"(tables/{name}.csv)" in text, name
        assert (out / "tables" / f"{name}.csv").is_file()
    for fig in ("figure6_summary", "v2v_sweep"):
        assert f"](figures/{fig}.png)" in text and (out / "figures" / f"{fig}.png").is_file()
    assert "| commit | abc |" in text and "## 7. Beyond the paper" in text
    assert "not evaluated" in text  # stage2_red_solo has no results


# -- bad input: one line, exit 2, nothing written ------
@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--races", "0"], "--races: must be at least 1"),
        (["--workers", "0"], "--workers: must be at least 1"),
        (["--models", "stage1"], "expected NAME=PATH"),
        (["--models", "stage1=/nonexistent/policy.npz"], "stage1: no file"),
        (["--matrix", "/nonexistent/m.toml"], "file not found"),
        (["--training", "EMPTY"], "no */episodes.csv"),
    ],
)
def test_reproduce_bad_input(tmp_path: Path, capsys, argv: list[str], needle: str) -> None:
    (tmp_path / "empty").mkdir()
    argv = [str(tmp_path / "empty") if a == "EMPTY" else a for a in argv]
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and err.startswith("coopdrive: error:")
    assert not out.exists()


# -- a tiny real run ------
def _scenarios(folder: Path) -> Path:
    """A matrix of the paper's cells on the real scenarios, with a 3-participant
    population (one of each skill) for the human cells."""
    base = os.path.relpath(REPO / "scenarios" / "base_urban_track.toml", folder)
    pop = '[population]\nvehicle = "human"\npro = 1\nintermediate = 1\nbeginner = 1\n'
    human = (
        '[[vehicles]]\nname = "human"\nlane = "right"\nkind = "human"\ndriver = "lane_keeping"\n'
    )
    (folder / "solo.toml").write_text(f'extends = "{base}"\nname = "solo"\n{human}{pop}')
    (folder / "mixed.toml").write_text(
        f'extends = "{base}"\nname = "mixed"\n[v2v]\ntopology = "unidirectional"\n'
        f'sender = "human"\nreceiver = "red"\n{human}[[vehicles]]\nname = "red"\n'
        f'lane = "left"\n{pop}'
    )
    cells = [
        ("stage1_blue_solo", "stage1_blue_solo", 'blue = "stage1"'),
        ("stage2_red_solo", "stage2_red_solo", ""),
        ("stage2_no_v2v", "stage2_two_avs_no_v2v", ""),
        ("stage3_one_way", "stage3_unidirectional", ""),
        ("stage4_two_way", "stage4_bidirectional", ""),
    ]
    text = 'name = "tiny"\nraces = 1\n'
    for label, scen, models in cells:
        text += (
            f'[[cells]]\nlabel = "{label}"\nscenario = "{REPO / "scenarios" / scen}.toml"'
            f"\nmodels = {{ {models} }}\n"
        )
    text += '[[cells]]\nlabel = "solo_humans"\nscenario = "solo.toml"\n'
    text += '[[cells]]\nlabel = "mixed_traffic"\nscenario = "mixed.toml"\n'
    (folder / "matrix.toml").write_text(text)
    return folder / "matrix.toml"


def _training(folder: Path) -> Path:
    from cosim.rewards import TERMS

    (folder / "stage1").mkdir(parents=True)
    lines = ["stage,timesteps,reward,length,status,crashes," + ",".join(TERMS)]
    lines += [
        f"stage1,{100 * i},{i}.0,10,finished,0," + ",".join(["1.0"] * len(TERMS)) for i in range(20)
    ]
    (folder / "stage1" / "episodes.csv").write_text("\n".join(lines) + "\n")
    return folder


def test_reproduce_report_only_uses_existing_results(tmp_path: Path) -> None:
    out = write_results(tmp_path / "out", stage_rows())
    matrix = tmp_path / "m.toml"
    cells = (
        ("stage2_no_v2v", "stage2_two_avs_no_v2v"),
        ("stage3_one_way", "stage3_unidirectional"),
        ("stage4_two_way", "stage4_bidirectional"),
    )
    text = 'name = "x"\nraces = 1\n'
    for label, scen in cells:
        text += (
            f'[[cells]]\nlabel = "{label}"\nscenario = "{SCRIPTED / scen}.toml"\n'
            'models = { blue = "no_such_model" }\n'
        )
    matrix.write_text(text)
    before = (out / "results.jsonl").read_text()
    argv = ["reproduce", "--matrix", str(matrix), "--out", str(out), "--report-only"]
    assert main(argv) == 0
    text = (out / "report.md").read_text()
    assert "65.0 % [43.3, 81.9] (13/20)" in text and "skipped (--report-only)" in text
    assert (
        "`stage2_no_v2v`: no model no_such_model for blue (drives with its scenario's "
        "`lane_keeping`)" in text
    )
    assert "Figure 5 (trajectories): not drawn" in text
    assert (out / "results.jsonl").read_text() == before
    assert "[[cells]]" in (out / "reproduce_matrix.toml").read_text()


@pytest.mark.slow
def test_reproduce_tiny_run_writes_the_whole_report(tmp_path: Path) -> None:
    matrix = _scenarios(tmp_path)
    out = tmp_path / "out"
    argv = [
        "reproduce",
        "--matrix",
        str(matrix),
        "--races",
        "2",
        "--workers",
        "1",
        "--out",
        str(out),
        "--training",
        str(_training(tmp_path / "train")),
        "--quiet",
    ]
    assert main(argv) == 0
    text = (out / "report.md").read_text()
    for name in (
        "tableA1_stage1_blue_solo",
        "tableA2_stage2_red_solo",
        "table3_stages",
        "table3_significance",
        "tableA3_solo_humans",
        "table2_solo_humans",
        "table4_mixed",
        "table4_significance",
        "all_conditions",
    ):
        assert f"(tables/{name}.csv)" in text, name
    for fig in ("figure5_trajectories", "figure6_summary", "training_curves"):
        assert f"](figures/{fig}.png)" in text, fig
        assert (out / "figures" / f"{fig}.png").read_bytes()[:8] == PNG
    assert "`solo_humans`: 3 participants x 1 laps = 3" in text
    assert "`stage2_no_v2v`: 2" in text and "| commit |" in text
    n_rows = len((out / "results.jsonl").read_text().splitlines())
    assert n_rows == 5 * 2 + 3 + 3
    assert main(argv) == 0  # resumed: nothing new to race
    assert len((out / "results.jsonl").read_text().splitlines()) == n_rows


def test_generalisation_table_and_section(tmp_path: Path) -> None:
    """gen_* cells: accidents, AV laps finished / crash-free and (with a human) the
    cooperation, in report.md's own section and not among the beyond-the-paper cells."""
    from agents.report.generalisation import generalisation_table

    rows = two_av("gen_courses_two_way", 4, 1, 1, 0)
    rows += two_av("gen_courses_two_way_dist", 2, 0, 0, 0)
    rows += [
        row("gen_humans", i, [rec("red", 70.0, crashes=int(i == 0)), rec("h", 80.0, kind="human")])
        for i in range(2)
    ]
    folder = write_results(tmp_path / "r", rows)
    rs = load_results(folder)
    table = generalisation_table(rs)
    by = {r[0]: r for r in table.rows}
    assert by["`gen_courses_two_way`"][2].endswith("(1/4)")
    assert by["`gen_courses_two_way`"][4].endswith("(7/8)")  # one crashed AV lap of 8
    assert by["`gen_courses_two_way`"][5] == "-"
    assert by["`gen_humans`"][5].endswith("(1/2)")
    assert by["`gen_courses_two_way_dist`"][6] == by["`gen_courses_two_way`"][6] == "<= 5 %"
    text = build_report(rs, tmp_path / "out").read_text()
    assert "## 8. Generalisation" in text and "Beyond the paper" not in text
