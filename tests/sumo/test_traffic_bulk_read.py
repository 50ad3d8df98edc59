"""The bulk read of SUMO's cars and the in-place rectangle buffer give bit for bit what the
per-car path gave before them (kept here as the reference): poses, rectangles and rays
of a traffic-heavy world, one world and several."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import STAGE4, write_scenario

from cosim.scenario.loader import load_scenario
from cosim.scene.others import SumoCars
from cosim.scene.rays import cast_rays
from cosim.scene.rectangles import rectangle_corners
from cosim.scene.shapes import KIND_CONTROLLED, KIND_OBSTACLE, KIND_SUMO, SceneGeometry
from cosim.sumo.coords import front_bumper_to_centre, sumo_angle_deg_to_yaw
from cosim.vehicle import dynamics
from cosim.vehicle.params import vehicle_params
from cosim.world.batch import WorldBatch

HEAVY = """
[[traffic.vtypes]]
id = "car"
max_speed_mps = 11.0
speed_dev = 0.1

[[traffic.vtypes]]
id = "slow"
max_speed_mps = 5.0
sigma = 0.3

[[traffic.flows]]
vtype = "car"
vehicles_per_hour = 2400.0
depart_lane = "random"
depart_speed_mps = 8.0
begin_s = 0.0

[[traffic.flows]]
vtype = "slow"
vehicles_per_hour = 900.0
depart_lane = "best"
depart_speed_mps = 4.0
begin_s = 1.0

[[traffic.cars]]
id = "stopper"
vtype = "slow"
s_m = 150.0
lane = "right"
speed_mps = 4.0
stop_s_m = 200.0
stop_duration_s = 5.0
"""


def _reference_read(world: WorldBatch) -> tuple:
    """The per-car read of the bridge and SumoSync before the bulk read: (world, x, y,
    yaw, speed, length, width) arrays and ids, in SUMO's id order."""
    sync, bridge = world.sumo, world.sumo.bridge
    veh = bridge._api.vehicle
    ids = [v for v in veh.getIDList() if v not in sync._exclude]
    if not ids:
        z = np.zeros(0)
        return (np.zeros(0, np.int64), z, z, z, z, z, z), ()
    raw = np.array(
        [(*veh.getPosition(v), veh.getAngle(v), veh.getSpeed(v)) for v in ids], dtype=np.float64
    )
    on_net = raw[:, 0] > -1e9
    ids = [v for v, ok in zip(ids, on_net.tolist(), strict=True) if ok]
    raw = raw[on_net]
    dims = np.array([bridge.vehicles._type_dims[bridge.vehicles._type_of(v)] for v in ids])
    yaw = sumo_angle_deg_to_yaw(raw[:, 2])
    cx, cy = front_bumper_to_centre(raw[:, 0], raw[:, 1], yaw, dims[:, 0])
    w = np.array(
        [sync._world_from_id(v, x) for v, x in zip(ids, raw[:, 0].tolist(), strict=True)], np.int64
    )
    off = sync.offsets[w]
    return (w, cx - off[:, 0], cy - off[:, 1], yaw, raw[:, 3], dims[:, 0], dims[:, 1]), tuple(ids)


def _reference_rects(geo: SceneGeometry, cars: tuple) -> tuple:
    """The rectangle buffer as the old rebuild concatenated it: controlled, obstacles, cars."""
    w, x, y, yaw, _, length, width = cars
    boxes = [b for b in geo._obstacles if len(b)]
    groups = [np.full(len(b), k, np.int64) for k, b in enumerate(geo._obstacles) if len(b)]
    obs = np.concatenate(boxes) if boxes else np.zeros((0, 5))
    corners = np.concatenate(
        [
            geo._veh_corners,
            rectangle_corners(*obs.T) if len(obs) else np.zeros((0, 4, 2)),
            rectangle_corners(x, y, yaw, length, width) if len(x) else np.zeros((0, 4, 2)),
        ]
    )
    group = np.concatenate([geo._veh_group, *groups, w])
    owner = np.concatenate([geo.owner, np.full(len(obs) + len(x), -1, np.int64)])
    kind = np.concatenate(
        [
            np.full(geo.N, KIND_CONTROLLED),
            np.full(len(obs), KIND_OBSTACLE),
            np.full(len(x), KIND_SUMO),
        ]
    ).astype(np.int64)
    return corners, group, owner, kind


@pytest.mark.parametrize("n_worlds", [1, 3])
def test_bulk_read_matches_the_per_car_path(tmp_path, closer, n_worlds) -> None:
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, HEAVY))
    world = closer(WorldBatch(cfg, n_worlds, agents=()))
    world.reset(seed=7)
    most = 0
    for _ in range(150):
        res = world.step()
        cars = world.geometry.sumo_cars
        ref, ref_ids = _reference_read(world)
        assert cars.ids == ref_ids
        got = (cars.world, cars.x, cars.y, cars.yaw, cars.speed_mps, cars.length_m, cars.width_m)
        for a, b in zip(got, ref, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        rects = _reference_rects(world.geometry, ref)
        for a, b in zip(world.geometry._rects(), rects, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        corners, group, owner, _ = rects
        st, racing = world.vehicles.state, world.vehicles.status == 0
        dist, hit = cast_rays(
            st[:, dynamics.X : dynamics.Y + 1], st[:, dynamics.YAW], world.ray_angles_rad,
            world.range_m, world.geometry.grid, world.geometry.grid.segments, corners, group,
            owner, world.geometry.world_of, world.geometry.owner,
        )  # fmt: skip
        dist[~racing], hit[~racing] = world.range_m, -1
        assert np.array_equal(dist, world.rays_m) and np.array_equal(hit, world.ray_hit)
        most = max(most, len(cars.ids))
        if res.over.any():
            world.reset_worlds(np.flatnonzero(res.over))
    assert most >= 10 * n_worlds  # the worlds really were full of SUMO's cars
    assert (world.ray_hit >= 0).any()


def test_rectangle_buffer_grows_and_shrinks_like_the_rebuild(tmp_path) -> None:
    """Many cars (the buffer doubles), few, none, obstacles replaced in between: the
    rectangles are always the old concatenation, bit for bit."""
    cfg = load_scenario(STAGE4)
    world = WorldBatch(cfg, 2, agents=())  # not started: only its track and geometry
    geo = SceneGeometry(world.track, 2, world.V, vehicle_params(cfg.physics))
    rng = np.random.default_rng(3)
    racing = np.ones(geo.N, dtype=bool)
    state = np.zeros((geo.N, 7))
    state[:, :3] = rng.uniform(-50.0, 50.0, (geo.N, 3))
    for k, n_obs in ((300, 2), (5, 0), (0, 3), (700, 1), (40, 2)):
        w = np.sort(rng.integers(0, 2, k))
        x, y, yaw = (rng.uniform(-100.0, 100.0, k) for _ in range(3))
        length, width = np.full(k, 4.5), np.full(k, 1.9)
        boxes = np.column_stack([rng.uniform(-9, 9, (n_obs, 3)), np.full((n_obs, 2), 2.0)])
        geo.set_obstacles(int(k % 2), boxes)
        cars = SumoCars(w, x, y, yaw, np.zeros(k), length, width, tuple(map(str, range(k))))
        geo.set_sumo_cars(cars)
        geo.update_vehicles(state, racing)
        ref = _reference_rects(geo, (w, x, y, yaw, None, length, width))
        for a, b in zip(geo._rects(), ref, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
