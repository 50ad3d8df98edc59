"""[traffic.scatter]: SUMO cars spread along the course at every episode start, their
number drawn per world and episode from a range (none to dense), seeded."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, write_scenario

from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

SCATTER = (
    NO_JITTER
    + """
[obstacles]
mode = "none"
[[traffic.vtypes]]
id = "car"
max_speed_mps = 8.0
[traffic.scatter]
vtype = "car"
count = [0, 20]
min_gap_m = 20.0
"""
)


def _cars(world: WorldBatch) -> list[int]:
    cars = world.geometry.sumo_cars
    return [int(np.sum(cars.world == w)) for w in range(world.B)]


def test_scattered_cars_per_world_are_drawn_and_seeded(tmp_path, closer) -> None:
    """4 worlds: car counts within [0, 20] that differ between worlds, every car on the
    course clear of the start line, the same seed the same cars; a new episode redraws."""
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, SCATTER))
    world = closer(WorldBatch(cfg, 4, agents=()))
    runs = []
    for _ in range(2):
        world.reset(11)
        world.step()
        counts = _cars(world)
        ids = tuple(sorted(world.geometry.sumo_cars.ids))
        runs.append((counts, ids))
    assert runs[0] == runs[1]
    counts = runs[0][0]
    assert all(0 <= n <= 20 for n in counts) and len(set(counts)) > 1
    s_start = world.track.start_s_m
    cars = world.geometry.sumo_cars
    s, _, _ = world.track.project(np.column_stack([cars.x, cars.y]))
    assert np.all(s > s_start + 20.0)
    world.reset_worlds([0, 1, 2, 3])
    world.step()
    assert _cars(world) != counts


def test_scatter_needs_a_known_type_and_an_ordered_range(tmp_path) -> None:
    bad = write_scenario(
        tmp_path, STAGE1, SCATTER.replace('vtype = "car"\ncount', 'vtype = "bus"\ncount')
    )
    with pytest.raises(ConfigError, match="scatter"):
        load_scenario(bad)
    bad = write_scenario(tmp_path, STAGE1, SCATTER.replace("[0, 20]", "[20, 5]"), "b.toml")
    with pytest.raises(ConfigError, match="count"):
        load_scenario(bad)


def test_no_scattered_car_next_to_a_box(tmp_path) -> None:
    """SUMO would insert a car into a stopped box vehicle and remove both: every spot
    keeps BOX_CLEARANCE_M from the boxes of its lane."""
    from cosim.scene.track import load_track
    from cosim.sumo.traffic import BOX_CLEARANCE_M, scatter_spots

    cfg = load_scenario(write_scenario(tmp_path, STAGE1, SCATTER.replace("[0, 20]", "[200, 200]")))
    t = load_track(cfg.track.net, cfg.track.route)
    boxes = [(0, 120.0), (1, 300.0)]
    spots = scatter_spots(cfg.traffic.scatter, t, np.random.default_rng(0), boxes)
    assert len(spots) > 20
    for lane, s in spots:
        assert all(bl != lane or abs(bs - s) > BOX_CLEARANCE_M for bl, bs in boxes)
