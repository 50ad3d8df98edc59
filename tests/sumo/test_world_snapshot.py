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


def test_views_of_observation_only_drivers_leave_out_the_privileged_fields(
    world: WorldBatch,
) -> None:
    from agents.drivers.lane_keeping import LaneKeepingDriver
    from agents.drivers.policy import PolicyDriver
    from cosim.world.views import build_views, reads_observation_only

    assert reads_observation_only(PolicyDriver.__new__(PolicyDriver))
    assert not reads_observation_only(LaneKeepingDriver())
    snap = world.snapshot()
    idx = list(range(snap.n_worlds * snap.n_vehicles))
    full = build_views(snap, idx)
    light = build_views(snap, idx, [g % 2 == 1 for g in idx])
    for g, (f, v) in enumerate(zip(full, light, strict=True)):
        assert np.array_equal(f.observation, v.observation) and f.s_m == v.s_m
        assert np.array_equal(f.state, v.state) and f.time_s == v.time_s
        if g % 2 == 0:  # as before: the world's boxes and the other vehicles
            assert np.array_equal(f.others, v.others) and len(v.obstacles) > 0
            assert np.array_equal(f.others_sd, v.others_sd)
        else:
            assert len(f.others) == 1 and len(f.obstacles) > 0
            assert v.others.shape == (0, 6) and v.obstacles.shape == (0, 5)
            assert v.others_sd.shape == v.obstacles_sd.shape == (0, 2)
