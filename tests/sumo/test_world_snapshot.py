"""`WorldBatch.snapshot()`: one frozen, read-only window on the world that follows it step
by step, built once (again only when the track is replaced)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import STAGE4

from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch


@pytest.fixture(scope="module")
def world():
    w = WorldBatch(load_scenario(STAGE4), 2, agents=("blue", "red"))
    w.reset(3)
    yield w
    w.close()


def test_snapshot_follows_the_world_and_cannot_write_it(world: WorldBatch) -> None:
    snap = world.snapshot()
    assert world.snapshot() is snap  # cached: reading it allocates nothing per step
    before = snap.state.copy()
    for _ in range(5):
        world.step(np.full((2, 2, 2), [0.0, 0.8]))
    assert world.snapshot() is snap
    assert not np.array_equal(snap.state, before)  # a view: it shows the world now
    veh = world.vehicles
    owners = {"state": veh, "status": veh, "crashes": veh, "term_sums": veh,
              "observation": world, "rays_m": world, "steps": world}  # fmt: skip
    for name, owner in owners.items():
        arr = getattr(snap, name)
        assert np.shares_memory(arr, getattr(owner, name))
        with pytest.raises(ValueError, match="read-only"):
            arr.flat[0] = 0
    np.testing.assert_array_equal(snap.s_m, world.vehicles.s)
    np.testing.assert_array_equal(snap.d_m, world.vehicles.d)
    assert (snap.n_worlds, snap.n_vehicles, snap.names) == (2, 2, tuple(world.names))
    assert snap.obs_dim == world.layout.dim
    assert snap.time_s(1) == world.time_s(1)
    assert snap.sumo_cars is world.geometry.sumo_cars
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.dt_s = 1.0  # type: ignore[misc]


def test_snapshot_is_built_again_for_a_new_track(world: WorldBatch) -> None:
    snap = world.snapshot()
    track = world.track
    try:
        world.track = dataclasses.replace(track)
        fresh = world.snapshot()
        assert fresh is not snap and fresh.track is world.track
    finally:
        world.track = track
