"""The scripted lane_keeping driver completes the paper's solo stages without crashing."""

from __future__ import annotations

import pytest
from conftest import STAGE1, STAGE2_RED

from agents.drivers.lane_keeping import LaneKeepingParams, make_lane_keeping
from agents.runs.races import run_races
from cosim.scenario.loader import load_scenario


@pytest.mark.parametrize(("scenario", "lane"), [(STAGE1, "right"), (STAGE2_RED, "left")],
                         ids=["stage1-right", "stage2-left"])  # fmt: skip
def test_one_race_per_lane(scenario, lane) -> None:
    (race,) = run_races(load_scenario(scenario), 1, seed=5)
    (rec,) = race.records
    assert rec.lane == lane and rec.driver == "lane_keeping"
    assert rec.finished and rec.status == "finished"
    assert rec.crashes == 0 and not race.accident
    assert 55.0 < rec.lap_time_s < 90.0
    assert race.winner == rec.vehicle
    assert race.obstacles.shape == (2, 5)  # two boxes on the course, passed safely
    traj = race.trajectories[rec.vehicle]
    assert traj.shape[1] == 6 and traj[-1, 0] == pytest.approx(rec.lap_time_s)


def test_driver_options_are_checked() -> None:
    assert make_lane_keeping({"speed_factor": 0.8}).p.speed_factor == 0.8
    assert LaneKeepingParams.from_options({}) == LaneKeepingParams()
    with pytest.raises(ValueError, match="unknown lane_keeping option"):
        make_lane_keeping({"speed": 1.0})
    for bad in (-1.0, float("nan"), True, "fast"):
        with pytest.raises(ValueError, match="speed_factor"):
            make_lane_keeping({"speed_factor": bad})


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [STAGE1, STAGE2_RED], ids=["stage1-right", "stage2-left"])
def test_twenty_races_per_lane_without_a_crash(scenario) -> None:
    results = run_races(load_scenario(scenario), 20, seed=2024, record=False)
    recs = [r.records[0] for r in results]
    assert sum(r.crashes for r in recs) == 0
    assert all(r.finished for r in recs)
    assert all(55.0 < r.lap_time_s < 90.0 for r in recs)
    assert len({r.seed for r in recs}) == 20
