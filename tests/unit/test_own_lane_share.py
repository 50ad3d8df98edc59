"""The evaluation's own-lane share: how much of its racing time the trainee spends in its
assigned lane (a crash-free policy may race the other lane), and evals.csv rows that keep
an older file's columns on resume."""

from __future__ import annotations

import csv
from types import SimpleNamespace

import numpy as np
from conftest import STAGE2_RED, write_scenario

from agents.training.evaluation import OwnLaneCounter, evaluate_policies
from agents.training.stage_eval import EVAL_COLUMNS, append_eval_row
from cosim.world.status import FINISHED, RACING


def _world(lane_now: int, assigned: int, status: int = RACING) -> SimpleNamespace:
    track = SimpleNamespace(lane_of=lambda s, d: np.array([lane_now]))
    snap = SimpleNamespace(
        track=track, s_m=np.zeros(1), d_m=np.zeros(1), lane=np.array([assigned]),
        status=np.array([status]),
    )  # fmt: skip
    return SimpleNamespace(snapshot=lambda: snap)


def test_counter_counts_racing_steps_in_the_assigned_lane() -> None:
    c = OwnLaneCounter(0)
    assert c.share() is None
    for lane_now in (1, 1, 1, 0):
        c(_world(lane_now, assigned=1))
    c(_world(0, assigned=1, status=FINISHED))  # not racing: not counted
    assert c.share() == 0.75


def test_a_scripted_red_keeps_its_lane_and_a_swapped_one_is_told(tmp_path) -> None:
    """The lane-keeping red stays in its assigned lane all race, and so it does when a lane
    swap assigns it the right lane (its driver is told the drawn lane)."""
    plain = write_scenario(tmp_path, STAGE2_RED, "[obstacles]\nmode = \"none\"\n", "a.toml")
    res = evaluate_policies(str(plain), {}, "red", 1, 0)
    assert res["crash_free"] == 1.0 and res["own_lane_share"] > 0.98
    swapped = write_scenario(
        tmp_path, STAGE2_RED, "[obstacles]\nmode = \"none\"\n[draws]\nlane_swap_prob = 1.0\n",
        "b.toml",
    )  # fmt: skip
    assert evaluate_policies(str(swapped), {}, "red", 1, 0)["own_lane_share"] > 0.98


def test_resumed_evals_csv_keeps_its_columns(tmp_path) -> None:
    old = tmp_path / "old.csv"
    old.write_text(",".join(EVAL_COLUMNS[:-1]) + "\n", encoding="utf-8")
    res = {"crash_free": 1.0, "crashed_laps": 0, "finished": 2, "accidents": 0,
           "mean_lap_time_s": 60.0, "own_lane_share": 0.9}  # fmt: skip
    append_eval_row(old, "stage1", 10, res)
    new = tmp_path / "new.csv"
    append_eval_row(new, "stage1", 10, res)
    rows_old = list(csv.reader(old.open()))
    rows_new = list(csv.reader(new.open()))
    assert len(rows_old[1]) == len(EVAL_COLUMNS) - 1
    assert rows_new[0] == EVAL_COLUMNS and rows_new[1][-1] == "0.9"


def test_selection_prefers_an_evaluation_in_lane() -> None:
    from agents.training.stage_eval import in_lane, is_better

    wrong_lane = {"crash_free": 1.0, "mean_lap_time_s": 60.0, "own_lane_share": 0.2}
    in_lane_a = {"crash_free": 0.3, "mean_lap_time_s": 65.0, "own_lane_share": 0.9}
    in_lane_b = {"crash_free": 0.6, "mean_lap_time_s": 66.0, "own_lane_share": 0.8}
    assert is_better(in_lane_a, wrong_lane, 0.75) and not is_better(wrong_lane, in_lane_a, 0.75)
    assert is_better(in_lane_b, in_lane_a, 0.75) and not is_better(in_lane_a, in_lane_b, 0.75)
    assert is_better(wrong_lane, in_lane_a)  # 0: the old rule, crash-free first
    assert not in_lane({"crash_free": 1.0}, 0.5) and in_lane({"crash_free": 1.0}, 0.0)


def test_eval_summary_rounds_the_log_line() -> None:
    """The training log's evaluation line rounds lap time and lane share (no float noise)."""
    from agents.training.stage_eval import eval_summary

    res = {"crash_free": 1.0, "laps": 20, "mean_lap_time_s": 63.785000000000004}
    line = eval_summary({**res, "own_lane_share": 0.2084})
    assert line == "100 % crash-free of 20 laps, mean lap 63.8 s, own lane 0.21"
    assert "mean lap none, own lane none" in eval_summary(
        {"crash_free": 0.0, "laps": 20, "mean_lap_time_s": None}
    )
