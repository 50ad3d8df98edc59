"""Driver views: what each non-learning driver sees at a step, cut from the batch arrays."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from cosim.drivers import DriverView
from cosim.vehicle import dynamics
from cosim.world.status import RACING


class WorldBatch(Protocol):
    """What the views read of a `cosim.world.batch.WorldBatch` (so this module does not
    import the batch that calls it)."""

    V: int
    status: np.ndarray
    state: np.ndarray
    s: np.ndarray
    d: np.ndarray
    world_of: np.ndarray
    observation: np.ndarray
    obstacle_boxes: list[np.ndarray]
    obstacle_sd: list[np.ndarray]
    params: Any
    geometry: Any
    track: Any

    def time_s(self, world: int = 0) -> float: ...


def _others_of_world(world: WorldBatch, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows (K, 6) x, y, yaw, length, width, speed of every vehicle of world w, and owners."""
    sl = np.arange(w * world.V, (w + 1) * world.V)
    mine = sl[world.status[sl] == RACING]
    st = world.state[mine]
    speed = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
    own = np.column_stack(
        [
            st[:, dynamics.X],
            st[:, dynamics.Y],
            st[:, dynamics.YAW],
            np.full(len(mine), world.params.length_m),
            np.full(len(mine), world.params.width_m),
            speed,
        ]
    )
    cars = world.geometry.sumo_cars
    sel = cars.world == w
    sumo = np.column_stack(
        [
            cars.x[sel],
            cars.y[sel],
            cars.yaw[sel],
            cars.length_m[sel],
            cars.width_m[sel],
            cars.speed_mps[sel],
        ]
    ).reshape(-1, 6)
    rows = np.concatenate([own, sumo]) if len(sumo) else own
    owners = np.concatenate([mine, np.full(len(sumo), -1, dtype=np.int64)])
    return rows, owners


def build_views(world: WorldBatch, indices: list[int]) -> list[DriverView]:
    """One `DriverView` per global vehicle index in `indices`."""
    per_world: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
    views = []
    for g in indices:
        w = int(world.world_of[g])
        if w not in per_world:
            rows, owners = _others_of_world(world, w)
            sd = _project_rows(world, rows)
            boxes = world.obstacle_boxes[w]
            per_world[w] = (rows, owners, sd, boxes)
        rows, owners, sd, boxes = per_world[w]
        keep = owners != g
        views.append(
            DriverView(
                observation=world.observation[g],
                state=world.state[g],
                s_m=float(world.s[g]),
                d_m=float(world.d[g]),
                obstacles=boxes,
                others=rows[keep],
                others_sd=sd[keep],
                obstacles_sd=world.obstacle_sd[w],
                time_s=world.time_s(w),
            )
        )
    return views


def _project_rows(world: WorldBatch, rows: np.ndarray) -> np.ndarray:
    if len(rows) == 0:
        return np.zeros((0, 2))
    s, d, _ = world.track.project(rows[:, :2])
    return np.column_stack([s, d])
