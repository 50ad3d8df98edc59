"""The world notices when SUMO no longer holds what it expects: an obstacle removed behind
the bridge, or SUMO closed mid-race, fail with one line naming what went missing."""

from __future__ import annotations

import pytest
from conftest import STAGE4

from cosim.errors import SimulationError
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch


@pytest.fixture
def world(closer) -> WorldBatch:
    w = closer(WorldBatch(load_scenario(STAGE4), 1, agents=()))
    w.reset(1)
    for _ in range(3):
        w.step()
    return w


def test_an_obstacle_removed_behind_the_bridge_is_named(world) -> None:
    lost = world.sumo._obstacles[0][0]
    world.sumo.bridge.vehicles.remove(lost)  # as another TraCI client could
    with pytest.raises(SimulationError, match=rf"SUMO lost obstacle\(s\) \['{lost}'\] of world 0"):
        for _ in range(3):
            world.step()


TRAFFIC = """
[[traffic.vtypes]]
id = "car"
[[traffic.cars]]
id = "slow"
vtype = "car"
s_m = 150.0
lane = "left"
"""


def test_an_obstacle_removed_among_traffic_is_found_within_the_check_period(
    closer, tmp_path
) -> None:
    from conftest import write_scenario

    from cosim.sumo.sync import _CHECK_EVERY

    cfg = load_scenario(write_scenario(tmp_path, STAGE4, TRAFFIC))
    w = closer(WorldBatch(cfg, 1, agents=()))
    w.reset(2)
    for _ in range(3):
        w.step()
    assert len(w.geometry.sumo_cars.ids) == 1  # the traffic car: the count alone says nothing
    w.sumo.bridge.vehicles.remove(w.sumo._obstacles[0][1])
    with pytest.raises(SimulationError, match="SUMO lost obstacle"):
        for _ in range(_CHECK_EVERY + 1):
            w.step()


def test_sumo_closed_mid_race_says_so(world) -> None:
    world.sumo.bridge._api.close()  # SUMO gone under the bridge
    with pytest.raises(SimulationError, match="SUMO is no longer running"):
        world.step()


def test_an_obstacle_waiting_for_its_spot_is_not_lost(world) -> None:
    # a box put where a car stands (as after a crash, before the car is moved back to the
    # start) waits in SUMO's pending list; it is ours, not lost, and enters once free
    from cosim.vehicle import dynamics

    st = world.vehicles.state[0]
    x, y = float(st[dynamics.X]), float(st[dynamics.Y])
    boxes = world.obstacle_boxes[0].copy()
    boxes[0, :3] = (x, y, float(st[dynamics.YAW]))
    oid = world.sumo.set_obstacles(0, boxes)[0]
    world.sumo.step()
    assert oid in world.sumo.bridge.vehicles.pending_ids()
    world.sumo.check_obstacles()  # no error
