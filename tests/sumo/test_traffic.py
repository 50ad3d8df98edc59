"""Background traffic from [traffic]: flows enter every world, seeded; a single SUMO car
enters where and when asked and stops where asked; bad traffic tables are refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, write_scenario

from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

TRAFFIC = (
    NO_JITTER
    + """
[obstacles]
mode = "none"
[[traffic.vtypes]]
id = "car"
car_follow_model = "IDM"
[[traffic.flows]]
vtype = "car"
vehicles_per_hour = 1200
[[traffic.cars]]
id = "slow"
vtype = "car"
s_m = 150.0
lane = "left"
depart_s = 1.0
stop_s_m = 200.0
stop_duration_s = 100.0
"""
)


def _cars_per_world(world: WorldBatch) -> list[int]:
    cars = world.geometry.sumo_cars
    return [int(np.sum(cars.world == w)) for w in range(world.B)]


def test_flows_fill_every_world_and_are_seeded(tmp_path, closer) -> None:
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, TRAFFIC))
    world = closer(WorldBatch(cfg, 2, agents=()))
    runs = []
    for _ in range(2):
        world.reset(7)
        ids = []
        for _ in range(400):
            world.step()
            ids.append(tuple(sorted(world.geometry.sumo_cars.ids)))
        runs.append(ids)
        assert all(n > 0 for n in _cars_per_world(world))  # every world has traffic
    assert runs[0] == runs[1]  # the same seed, the same cars at every step


def test_a_single_car_enters_and_stops_where_asked(tmp_path, closer) -> None:
    body = TRAFFIC.replace("vehicles_per_hour = 1200", "vehicles_per_hour = 1")
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, body))
    world = closer(WorldBatch(cfg, 1, agents=()))
    world.reset(3)
    seen_at = None
    for step in range(600):
        world.step()
        cars = world.geometry.sumo_cars
        slow = [i for i, vid in enumerate(cars.ids) if "car_slow" in vid]
        if slow and seen_at is None:
            seen_at = step
            s, d, _ = world.track.project(np.array([[cars.x[slow[0]], cars.y[slow[0]]]]))
            assert s[0] == pytest.approx(150.0, abs=3.0) and d[0] > 0  # left lane
    assert seen_at is not None and 9 <= seen_at <= 12  # departs at 1 s (step 10)
    cars = world.geometry.sumo_cars
    k = next(i for i, vid in enumerate(cars.ids) if "car_slow" in vid)
    s, _, _ = world.track.project(np.array([[cars.x[k], cars.y[k]]]))
    assert s[0] == pytest.approx(200.0, abs=3.0) and cars.speed_mps[k] < 0.1  # stopped


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ("[[traffic.flows]]\nvtype = 'nope'\nvehicles_per_hour = 100\n", "[traffic].flows"),
        (
            "[[traffic.vtypes]]\nid = 'car'\n[[traffic.flows]]\nvtype = 'car'\n"
            "vehicles_per_hour = 9000\n",
            "vehicles_per_hour",
        ),
        ("[[traffic.vtypes]]\nid = 'car'\ncar_follow_model = 'Magic'\n", "car_follow_model"),
    ],
)
def test_bad_traffic_is_refused(tmp_path, body, field) -> None:
    with pytest.raises(ConfigError, match=field.replace("[", r"\[").replace("]", r"\]")):
        load_scenario(write_scenario(tmp_path, STAGE1, body))
