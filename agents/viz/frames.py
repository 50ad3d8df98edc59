"""What a drawn race frame holds, without pygame: the track's lines, one `Frame` per step
(from a recording or a live world) and the camera that maps metres to pixels."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cosim.world.status import FINISHED

if TYPE_CHECKING:
    from agents.runs.replay_io import Replay
    from cosim.scene.track import Track
    from cosim.world.snapshot import WorldSnapshot

FOLLOW_PX_PER_M = 6.0


@dataclass(frozen=True)
class TrackLines:
    """The static lines of a track [m]: borders, divider, start and finish segments."""

    right_border: np.ndarray  # (P, 2)
    left_border: np.ndarray  # (P, 2)
    divider: np.ndarray  # (P, 2) lane 0 / lane 1 divider
    start_line: np.ndarray  # (4,) x0, y0, x1, y1
    finish_line: np.ndarray  # (4,)

    @classmethod
    def from_track(cls, track: Track) -> TrackLines:
        """The lines of a loaded `Track`."""
        return cls(
            np.asarray(track.right_border, dtype=np.float64),
            np.asarray(track.left_border, dtype=np.float64),
            np.asarray(track.reference, dtype=np.float64),
            track.line_across(track.start_s_m),
            track.line_across(track.finish_s_m),
        )

    @classmethod
    def from_replay(cls, replay: Replay) -> TrackLines:
        """The lines stored in a recording."""
        return cls(
            replay.right_border,
            replay.left_border,
            replay.divider,
            replay.start_line,
            replay.finish_line,
        )


@dataclass(frozen=True)
class Frame:
    """Everything drawn at one instant of a race (SI units, world frame)."""

    scenario: str
    time_s: float
    names: tuple[str, ...]
    kinds: tuple[str, ...]  # "av" or "human"
    colours: tuple[str, ...]  # '#rrggbb' or a CSS name, as in the plots
    poses: np.ndarray  # (V, 5) x, y [m], yaw [rad], speed [m/s], status code
    vehicle_size_m: tuple[float, float]  # length, width
    sumo_cars: np.ndarray  # (K, 6) x, y, yaw, length, width, speed of SUMO's cars
    obstacles: np.ndarray  # (M, 5) x, y, yaw, length, width
    lap_times_s: tuple[float | None, ...]  # per vehicle, None until it has finished
    track: TrackLines
    rays_m: np.ndarray | None = None  # (V, R) ray distances [m]
    ray_angles_rad: np.ndarray | None = None  # (R,) relative to the heading, + left
    ray_range_m: float = 50.0
    title: str = ""  # extra HUD line, e.g. "race 3"


class ReplayFrames:
    """Frames of one recording, with SUMO's cars indexed by step (fast random access)."""

    def __init__(self, replay: Replay):
        self.replay = replay
        self.track = TrackLines.from_replay(replay)
        steps = replay.sumo_cars[:, 0] if len(replay.sumo_cars) else np.zeros(0)
        self._car_bounds = np.searchsorted(steps, np.arange(replay.n_steps + 1) - 0.5)
        rays = replay.rays
        self.range_m = float(rays.max()) if rays is not None and rays.size else 50.0

    def __len__(self) -> int:
        return self.replay.n_steps

    def frame(self, step: int) -> Frame:
        """The frame of recorded step `step` (0 = the start)."""
        r = self.replay
        if not 0 <= step < r.n_steps:
            raise IndexError(f"step {step} outside 0..{r.n_steps - 1}")
        poses = r.poses[:, step, 1:6]
        a, b = self._car_bounds[step], self._car_bounds[step + 1]
        laps = tuple(
            r.lap_times_s.get(n) if poses[v, 4] == FINISHED else None for v, n in enumerate(r.names)
        )
        return Frame(
            scenario=r.scenario,
            time_s=float(r.poses[0, step, 0]),
            names=r.names,
            kinds=r.kinds,
            colours=r.colours,
            poses=poses,
            vehicle_size_m=(float(r.vehicle_size_m[0]), float(r.vehicle_size_m[1])),
            sumo_cars=r.sumo_cars[a:b, 1:7],
            obstacles=r.obstacles,
            lap_times_s=laps,
            track=self.track,
            rays_m=None if r.rays is None else r.rays[step],
            ray_angles_rad=r.ray_angles_rad,
            ray_range_m=self.range_m,
            title=f"race {r.race + 1}",
        )


def frame_from_world(
    world: WorldSnapshot,
    colours: tuple[str, ...],
    track: TrackLines | None = None,
    w: int = 0,
    title: str = "",
) -> Frame:
    """The current frame of world `w` of a running batch (read through its snapshot)."""
    from cosim.vehicle import dynamics

    sl = slice(w * world.n_vehicles, (w + 1) * world.n_vehicles)
    st = world.state[sl]
    speed = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
    status = world.status[sl].astype(np.float64)
    poses = np.column_stack([st[:, dynamics.X], st[:, dynamics.Y], st[:, dynamics.YAW], speed])
    cars = world.sumo_cars
    sel = cars.world == w
    sumo = np.column_stack(
        [cars.x[sel], cars.y[sel], cars.yaw[sel], cars.length_m[sel], cars.width_m[sel],
         cars.speed_mps[sel]]
    ).reshape(-1, 6)  # fmt: skip
    fin = world.finish_step[sl]
    laps = tuple(
        float(fin[v]) * world.dt_s if status[v] == FINISHED else None
        for v in range(world.n_vehicles)
    )
    return Frame(
        scenario=world.cfg.name,
        time_s=world.time_s(w),
        names=world.names,
        kinds=world.kinds,
        colours=tuple(colours),
        poses=np.column_stack([poses, status]),
        vehicle_size_m=(world.length_m, world.width_m),
        sumo_cars=sumo,
        obstacles=world.obstacle_boxes[w],
        lap_times_s=laps,
        track=track or TrackLines.from_track(world.track),
        rays_m=world.rays_m[sl],
        ray_angles_rad=world.ray_angles_rad,
        ray_range_m=float(world.range_m),
        title=title,
    )


@dataclass(frozen=True)
class Camera:
    """World [m] to screen [px]: the view's centre and scale; north (+y) is up."""

    centre_x_m: float
    centre_y_m: float
    px_per_m: float

    def to_screen(self, xy: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """Pixel coordinates (..., 2) of world points (..., 2)."""
        out = np.empty_like(np.asarray(xy, dtype=np.float64))
        out[..., 0] = size[0] / 2 + (xy[..., 0] - self.centre_x_m) * self.px_per_m
        out[..., 1] = size[1] / 2 - (xy[..., 1] - self.centre_y_m) * self.px_per_m
        return out


def follow_camera(frame: Frame, index: int, px_per_m: float = FOLLOW_PX_PER_M) -> Camera:
    """A camera centred on vehicle `index` of `frame`."""
    x, y = frame.poses[index, 0], frame.poses[index, 1]
    return Camera(float(x), float(y), px_per_m)


def whole_track_camera(track: TrackLines, size: tuple[int, int], margin_px: int = 12) -> Camera:
    """A camera that fits both borders of the track into `size` pixels."""
    pts = np.concatenate([track.right_border, track.left_border])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-6)
    avail = np.maximum(np.array(size, dtype=np.float64) - 2 * margin_px, 1.0)
    k = float(np.min(avail / span))
    mid = (lo + hi) / 2
    return Camera(float(mid[0]), float(mid[1]), k)
