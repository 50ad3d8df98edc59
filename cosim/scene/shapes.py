"""The geometric scene of a world batch: what rays hit and what vehicles collide with.

Static: the track's border segments (shared by all worlds, grid-indexed once).
Dynamic, per world: the controlled vehicles, the static obstacles and SUMO's own cars,
all oriented rectangles in one buffer tagged with their world (`group`), their owner
(the global vehicle index for controlled vehicles, -1 otherwise) and their kind. The
controlled vehicles keep fixed slots at the front of the buffer; one that is not racing
gets group -1, so no ray or collision sees it. This runs every step, so it works on
preallocated buffers and calls the numba kernels without per-call validation.
"""

from __future__ import annotations

import numba
import numpy as np

from cosim.rewards import CRASH_BORDER, CRASH_NONE, CRASH_OBSTACLE, CRASH_VEHICLE
from cosim.scene.collisions import check_collisions, collide_into
from cosim.scene.grid import SegmentGrid
from cosim.scene.others import SumoCars
from cosim.scene.rays import Owners, Rects, cast_rays_into, grid_arrays
from cosim.scene.rectangles import fill_rectangle_corners, rectangle_corners
from cosim.scene.track import Track
from cosim.vehicle import dynamics

KIND_CONTROLLED, KIND_OBSTACLE, KIND_SUMO = 0, 1, 2
_HIDDEN = -1  # group of a rectangle nobody sees


class SceneGeometry:
    """Rectangles of every world and the static border grid, rebuilt as things move."""

    def __init__(
        self, track: Track, n_worlds: int, n_vehicles: int, params: dynamics.VehicleParams
    ):
        self.track = track
        self.B, self.V = n_worlds, n_vehicles
        self.N = n = n_worlds * n_vehicles
        self.grid = SegmentGrid.build(np.ascontiguousarray(track.border_segments, dtype=np.float64))
        self._grid_arrays = grid_arrays(self.grid)
        self.length_m = params.length_m
        self.width_m = params.width_m
        self._length = np.full(n, params.length_m)
        self._width = np.full(n, params.width_m)
        self.world_of = np.repeat(np.arange(n_worlds), n_vehicles).astype(np.int64)
        self.owner = np.arange(n, dtype=np.int64)
        self._owners: Owners = (self.world_of, self.owner)  # who casts rays, who collides
        self._obstacles = [np.zeros((0, 5)) for _ in range(n_worlds)]
        self._sumo = SumoCars.empty()
        # all rectangles in one buffer: the controlled vehicles' fixed slots, then the
        # obstacles, then SUMO's cars; the buffer only grows (doubling), and the arrays the
        # kernels see are views of its head, so a step rewrites them in place
        self._n_obs = 0
        self._n_cars = 0
        self._alloc(n + 64)
        self._hit_static = np.zeros(n, dtype=np.bool_)
        self._hit_rect = np.zeros(n, dtype=np.int64)

    def _alloc(self, capacity: int) -> None:
        """(Re)allocate the rectangle buffer for `capacity` rows, keeping what is in use."""
        old = getattr(self, "_buf", None)
        corners = np.zeros((capacity, 4, 2))
        group = np.full(capacity, _HIDDEN, dtype=np.int64)
        owner = np.full(capacity, -1, dtype=np.int64)
        kind = np.full(capacity, KIND_SUMO, dtype=np.int64)
        owner[: self.N] = self.owner
        kind[: self.N] = KIND_CONTROLLED
        if old is not None:
            used = self.N + self._n_obs + self._n_cars
            for new_arr, old_arr in zip((corners, group, owner, kind), old, strict=True):
                new_arr[:used] = old_arr[:used]
        self._buf = (corners, group, owner, kind)
        self._veh_corners, self._veh_group = corners[: self.N], group[: self.N]
        self._set_views()

    def _set_views(self) -> None:
        used = self.N + self._n_obs + self._n_cars
        corners, group, owner, kind = (a[:used] for a in self._buf)
        self._all = (corners, group, owner, kind)
        self._seen: Rects = (corners, group, owner)  # what rays and collisions see

    # -- updates -------------------------------------------------------------------------
    def set_obstacles(self, world: int, boxes: np.ndarray) -> None:
        """World `world`'s static obstacles: (M, 5) x, y, yaw, length, width."""
        self._obstacles[world] = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
        obs = [b for b in self._obstacles if len(b)]
        groups = [np.full(len(b), w, np.int64) for w, b in enumerate(self._obstacles) if len(b)]
        n_obs = sum(len(b) for b in obs)
        self._n_cars = 0  # the cars' rows move: they are written again below
        self._n_obs = 0
        self._reserve(n_obs + len(self._sumo.ids))
        n = self.N
        if n_obs:
            box = np.concatenate(obs)
            corners, group, _, kind = self._buf
            corners[n : n + n_obs] = rectangle_corners(*box.T)
            group[n : n + n_obs] = np.concatenate(groups)
            kind[n : n + n_obs] = KIND_OBSTACLE
        self._n_obs = n_obs
        self._write_cars(self._sumo)

    def set_sumo_cars(self, cars: SumoCars) -> None:
        """SUMO's own cars (local coordinates) as rectangles."""
        self._sumo = cars
        if len(cars.ids) == 0 and self._n_cars == 0:
            return
        self._write_cars(cars)

    def _reserve(self, extra: int) -> None:
        need = self.N + extra
        if need > self._buf[0].shape[0]:
            self._alloc(max(need, 2 * self._buf[0].shape[0]))

    def _write_cars(self, cars: SumoCars) -> None:
        """SUMO's cars into the rows after the obstacles (numba, no per-car Python)."""
        k = len(cars.ids)
        self._reserve(self._n_obs + k)
        lo = self.N + self._n_obs
        corners, group, owner, kind = self._buf
        if k and not fill_rectangle_corners(
            *(np.ascontiguousarray(a, dtype=np.float64)
              for a in (cars.x, cars.y, cars.yaw, cars.length_m, cars.width_m)),
            corners[lo : lo + k],
        ):  # fmt: skip
            raise ValueError("length and width must be >= 0 [m]")
        group[lo : lo + k] = cars.world
        owner[lo : lo + k] = -1
        kind[lo : lo + k] = KIND_SUMO
        self._n_cars = k
        self._set_views()

    def update_vehicles(self, state: np.ndarray, racing: np.ndarray) -> None:
        """Rectangles of the controlled vehicles from the state array; non-racing hidden."""
        fill_rectangle_corners(
            state[:, dynamics.X],
            state[:, dynamics.Y],
            state[:, dynamics.YAW],
            self._length,
            self._width,
            self._veh_corners,
        )
        _groups_into(racing, self.world_of, self._veh_group)

    def _rects(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All rectangles: corners (M,4,2), group, owner, kind (controlled ones first)."""
        return self._all

    # -- queries -------------------------------------------------------------------------
    def cast(
        self,
        state: np.ndarray,
        racing: np.ndarray,
        angles_rad: np.ndarray,
        range_m: float,
        out_dist: np.ndarray,
        out_hit: np.ndarray,
    ) -> None:
        """Rays of every vehicle into `out_dist` / `out_hit`; non-racing ones read `range_m`."""
        cast_rays_into(
            np.ascontiguousarray(state[:, dynamics.X : dynamics.Y + 1]),
            np.ascontiguousarray(state[:, dynamics.YAW]),
            angles_rad,
            range_m,
            self._grid_arrays,
            self._seen,
            self._owners,
            out_dist,
            out_hit,
        )
        if not racing.all():
            out_dist[~racing] = range_m
            out_hit[~racing] = -1

    def collisions(self, racing: np.ndarray, lane_now: np.ndarray) -> np.ndarray:
        """CRASH_* code (N,) of each racing vehicle: vehicle beats obstacle beats border;
        a vehicle in no lane (`lane_now` < 0: off the road) has hit the border."""
        collide_into(
            self._veh_corners,
            self._grid_arrays,
            self._seen,
            self._owners,
            self._hit_static,
            self._hit_rect,
        )
        code = np.empty(self.N, dtype=np.int64)
        _crash_codes(self._hit_static, self._hit_rect, self._all[3], racing, lane_now, code)
        return code

    def spawn_is_free(self, g: int, pose: np.ndarray) -> bool:
        """True if vehicle g can be put at `pose` (x, y, yaw) without touching anything."""
        corners, group, owner, _ = self._rects()
        rect = rectangle_corners(pose[0], pose[1], pose[2], self.length_m + 1.0, self.width_m + 0.2)
        _, hit_rect = check_collisions(
            rect,
            self.grid,
            self.grid.segments,
            corners,
            group,
            owner,
            self.world_of[g : g + 1],
            np.array([g], dtype=np.int64),
        )
        return not bool(hit_rect[0] >= 0)

    @property
    def sumo_cars(self) -> SumoCars:
        """SUMO's own cars of the last step (local coordinates)."""
        return self._sumo


@numba.njit(cache=True)
def _crash_codes(
    hit_static: np.ndarray,
    hit_rect: np.ndarray,
    rect_kind: np.ndarray,
    racing: np.ndarray,
    lane_now: np.ndarray,
    out: np.ndarray,
) -> None:
    """CRASH_* per vehicle from the collision kernel's hits (see `SceneGeometry.collisions`)."""
    for i in range(out.shape[0]):
        code = CRASH_NONE
        if racing[i]:
            h = hit_rect[i]
            if h >= 0:
                code = CRASH_OBSTACLE if rect_kind[h] == KIND_OBSTACLE else CRASH_VEHICLE
            elif hit_static[i] or lane_now[i] < 0:
                code = CRASH_BORDER
        out[i] = code


@numba.njit(cache=True)
def _groups_into(racing: np.ndarray, world_of: np.ndarray, out: np.ndarray) -> None:
    """Group of each controlled vehicle's rectangle: its world if racing, else hidden."""
    for i in range(out.shape[0]):
        out[i] = world_of[i] if racing[i] else _HIDDEN
