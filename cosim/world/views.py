"""Driver views: what each non-learning driver sees at a step, cut from the world's snapshot."""

from __future__ import annotations

import numpy as np

from cosim.drivers import DriverView
from cosim.vehicle import dynamics
from cosim.world.snapshot import WorldSnapshot
from cosim.world.status import RACING


def _others_of_world(world: WorldSnapshot, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows (K, 6) x, y, yaw, length, width, speed of every vehicle of world w, and owners."""
    sl = np.arange(w * world.n_vehicles, (w + 1) * world.n_vehicles)
    mine = sl[world.status[sl] == RACING]
    st = world.state[mine]
    speed = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
    own = np.column_stack(
        [
            st[:, dynamics.X],
            st[:, dynamics.Y],
            st[:, dynamics.YAW],
            np.full(len(mine), world.length_m),
            np.full(len(mine), world.width_m),
            speed,
        ]
    )
    cars = world.sumo_cars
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


def build_views(world: WorldSnapshot, indices: list[int]) -> list[DriverView]:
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
                s_m=float(world.s_m[g]),
                d_m=float(world.d_m[g]),
                obstacles=boxes,
                others=rows[keep],
                others_sd=sd[keep],
                obstacles_sd=world.obstacle_sd[w],
                time_s=world.time_s(w),
            )
        )
    return views


def _project_rows(world: WorldSnapshot, rows: np.ndarray) -> np.ndarray:
    if len(rows) == 0:
        return np.zeros((0, 2))
    s, d, _ = world.track.project(rows[:, :2])
    return np.column_stack([s, d])
