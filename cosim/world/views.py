"""Driver views: what each non-learning driver sees at a step, cut from the world's snapshot."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim.drivers import Driver, DriverView, act_all
from cosim.vehicle import dynamics
from cosim.world.snapshot import WorldSnapshot
from cosim.world.status import RACING


def _others_of_world(world: WorldSnapshot, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows (K, 6) x, y, yaw, length, width, speed of every vehicle of world w, and owners."""
    v = world.n_vehicles
    mine = np.flatnonzero(world.status[w * v : (w + 1) * v] == RACING) + w * v
    cars = world.sumo_cars
    sel = np.flatnonzero(cars.world == w) if len(cars.world) else mine[:0]
    k, n = len(mine), len(mine) + len(sel)
    rows = np.empty((n, 6))
    st = world.state[mine]
    rows[:k, 0] = st[:, dynamics.X]
    rows[:k, 1] = st[:, dynamics.Y]
    rows[:k, 2] = st[:, dynamics.YAW]
    rows[:k, 3] = world.length_m
    rows[:k, 4] = world.width_m
    rows[:k, 5] = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
    owners = np.full(n, -1, dtype=np.int64)
    owners[:k] = mine
    if len(sel):
        for col, a in enumerate((cars.x, cars.y, cars.yaw, cars.length_m, cars.width_m,
                                 cars.speed_mps)):  # fmt: skip
            rows[k:, col] = a[sel]
    return rows, owners


_NO_ROWS = np.zeros((0, 6))
_NO_ROWS.flags.writeable = False
_NO_SD = np.zeros((0, 2))
_NO_SD.flags.writeable = False


def reads_observation_only(driver: object) -> bool:
    """True if the driver's class says `observation_only = True`: it reads nothing of a
    view but `observation` (a trained policy), so its view skips the privileged fields."""
    return bool(getattr(type(driver), "observation_only", False))


def driver_actions(
    world: WorldSnapshot, drivers: Sequence[Driver], indices: list[int]
) -> np.ndarray:
    """(n, 2) steer, throttle in [-1, 1] of `drivers` (driver i drives vehicle
    `indices[i]`), each on its view of `world` (observation-only drivers on light views)."""
    light = [reads_observation_only(d) for d in drivers]
    return np.clip(act_all(drivers, build_views(world, indices, light)), -1.0, 1.0)


def build_views(
    world: WorldSnapshot, indices: list[int], observation_only: Sequence[bool] = ()
) -> list[DriverView]:
    """One `DriverView` per global vehicle index in `indices`. Where `observation_only[i]`
    is True, view i carries the observation, state, s, d and time but no obstacles or
    other vehicles (empty arrays): cutting those is most of a view's cost."""
    per_world: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
    views = []
    for i, g in enumerate(indices):
        w = int(world.world_of[g])
        if i < len(observation_only) and observation_only[i]:
            boxes, others, others_sd, boxes_sd = _NO_ROWS[:, :5], _NO_ROWS, _NO_SD, _NO_SD
        else:
            if w not in per_world:
                rows, owners = _others_of_world(world, w)
                per_world[w] = (rows, owners, _project_rows(world, rows), world.obstacle_boxes[w])
            rows, owners, sd, boxes = per_world[w]
            keep = owners != g
            others, others_sd, boxes_sd = rows[keep], sd[keep], world.obstacle_sd[w]
        views.append(
            DriverView(
                observation=world.observation[g],
                state=world.state[g],
                s_m=float(world.s_m[g]),
                d_m=float(world.d_m[g]),
                obstacles=boxes,
                others=others,
                others_sd=others_sd,
                obstacles_sd=boxes_sd,
                time_s=world.time_s(w),
            )
        )
    return views


def _project_rows(world: WorldSnapshot, rows: np.ndarray) -> np.ndarray:
    if len(rows) == 0:
        return np.zeros((0, 2))
    s, d, _ = world.track.project(rows[:, :2])
    return np.column_stack([s, d])
