"""The scripted lane_keeping driver completes the paper's solo stages without crashing."""

from __future__ import annotations

import pytest
from conftest import SCENARIOS, STAGE1, STAGE2_RED, write_scenario

from agents.drivers.lane_keeping import G_MPS2, LaneKeepingParams, make_lane_keeping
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


def _pair_scenario(folder, boxes: list[tuple[str, float]]):
    """Two lane_keeping cars abreast on the urban track with boxes at fixed places."""
    placed = "".join(f'[[obstacles.placements]]\nlane = "{ln}"\ns_m = {s}\n' for ln, s in boxes)
    body = (
        f'name = "pair"\ndescription = "pair"\n[obstacles]\nmode = "fixed"\n{placed}'
        '[[vehicles]]\nname = "blue"\nlane = "right"\ndriver = "lane_keeping"\n'
        '[[vehicles]]\nname = "red"\nlane = "left"\ndriver = "lane_keeping"\n'
    )
    return write_scenario(folder, SCENARIOS / "base_urban_track.toml", body, "pair.toml")


@pytest.mark.parametrize(
    "boxes",
    [[("left", 250.0)], [("left", 350.0), ("right", 385.0)], [("left", 420.0)]],
    ids=["left-bend", "both-lanes", "left-straight"],
)
def test_a_box_beside_the_partner_is_passed_behind_it(tmp_path, boxes) -> None:
    """Red meets a box in its lane with blue beside it: it holds back, stops short
    with room to change lanes, lets blue by and passes behind (before the fix: a border
    slide under full braking, or the hold released mid-ramp into blue, in each case)."""
    (race,) = run_races(load_scenario(_pair_scenario(tmp_path, boxes)), 1, seed=3)
    assert not race.accident, [(r.vehicle, r.crash_border, r.crash_vehicle) for r in race.records]
    assert all(r.finished for r in race.records)


def test_the_throttle_keeps_inside_the_friction_ellipse() -> None:
    """Braking or driving is capped to what `grip_fraction` of the ellipse leaves beside
    the cornering in use: all of it on a straight, none at the cap's lateral limit."""
    from types import SimpleNamespace

    from cosim.scenario.schema import PhysicsConfig
    from cosim.vehicle.params import vehicle_params

    params = vehicle_params(PhysicsConfig())
    drv = make_lane_keeping({})
    drv.ctx = SimpleNamespace(params=params)  # type: ignore[assignment]
    mu_g = drv.p.grip_fraction * params.tyre.mu_peak * G_MPS2
    full = mu_g * params.mass_kg / params.max_brake_force_n
    assert drv._grip_capped(-1.0, 10.0, 0.0) == pytest.approx(-min(1.0, full))
    assert drv._grip_capped(-1.0, 10.0, mu_g / 10.0) == pytest.approx(0.0, abs=1e-9)
    assert drv._grip_capped(-0.05, 10.0, 0.0) == -0.05  # inside the ellipse: untouched
    assert abs(drv._grip_capped(1.0, 10.0, 0.6 * mu_g / 10.0)) < 1.0
