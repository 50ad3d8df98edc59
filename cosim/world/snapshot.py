"""`WorldSnapshot`: what code outside the world reads of a `WorldBatch`, in one frozen object.

Races, recordings, render frames, driver views and the envs' info dicts read the world
through it instead of reaching into the batch's attributes. Its fields cannot be rebound
and its arrays cannot be written: they are read-only views of the world's own arrays, so
they follow the world step by step (copy what must outlive a step). `WorldBatch.snapshot()`
builds it once and again only when the world's track or scene is replaced, so reading it
costs the step no allocation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from cosim.scenario.schema import ScenarioConfig
    from cosim.scene.others import SumoCars
    from cosim.scene.track import Track


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of `a` that cannot be written (the data stays shared)."""
    v = a.view()
    v.flags.writeable = False
    return v


@dataclass(frozen=True, eq=False)
class WorldSnapshot:
    """A read-only window on a world batch (see the module docstring); per-vehicle arrays
    are (N, ...) with N = B * V, vehicle v of world w at row w * V + v."""

    cfg: ScenarioConfig
    n_worlds: int  # B
    n_vehicles: int  # V, vehicles per world
    names: tuple[str, ...]  # the V vehicle names, in the scenario's order
    kinds: tuple[str, ...]  # their kinds
    dt_s: float  # control step [s]
    length_m: float  # the controlled vehicles' body length [m]
    width_m: float  # and width [m]
    obs_dim: int  # length of one observation row
    range_m: float  # ray range [m]
    ray_angles_rad: np.ndarray  # (R,) ray angles relative to the heading [rad]
    track: Track
    state: np.ndarray  # (N, 7) vehicle state (cosim.vehicle.state columns)
    status: np.ndarray  # (N,) int8 status codes (cosim.world.status)
    s_m: np.ndarray  # (N,) arc length on the track [m]
    d_m: np.ndarray  # (N,) lateral offset [m]
    lane: np.ndarray  # (N,) assigned lane this episode (0 right, 1 left; [draws] may swap)
    world_of: np.ndarray  # (N,) the world of each row
    observation: np.ndarray  # (N, obs_dim) float32, the last step's observations
    rays_m: np.ndarray  # (N, R) ray distances [m]
    crashes: np.ndarray  # (N, 4) crash counts by CRASH_* code this episode
    finish_step: np.ndarray  # (N,) step a vehicle finished at (-1: not yet)
    term_sums: np.ndarray  # (N, n_terms) reward terms summed over the episode
    steps: np.ndarray  # (B,) steps since each world's episode began
    obstacle_boxes: Sequence[np.ndarray]  # per world (K, 5) boxes, replaced at each reset
    obstacle_sd: Sequence[np.ndarray]  # per world (K, 2) their (s, d) [m]
    geometry: Any = field(repr=False)  # the world's SceneGeometry (for `sumo_cars`)

    @property
    def sumo_cars(self) -> SumoCars:
        """SUMO's own cars of the last step."""
        return self.geometry.sumo_cars

    def time_s(self, world: int = 0) -> float:
        """Time since world `world`'s episode began [s] (as `WorldBatch.time_s`)."""
        return float(self.steps[world]) * self.dt_s


def snapshot_of(w: Any) -> WorldSnapshot:
    """The snapshot of world batch `w` (`WorldBatch.snapshot` caches it)."""
    return WorldSnapshot(
        cfg=w.cfg,
        n_worlds=w.B,
        n_vehicles=w.V,
        names=tuple(w.names),
        kinds=tuple(w.kind),
        dt_s=w.dt_s,
        length_m=w.params.length_m,
        width_m=w.params.width_m,
        obs_dim=w.layout.dim,
        range_m=w.range_m,
        ray_angles_rad=read_only(w.ray_angles_rad),
        track=w.track,
        state=read_only(w.vehicles.state),
        status=read_only(w.vehicles.status),
        s_m=read_only(w.vehicles.s),
        d_m=read_only(w.vehicles.d),
        lane=read_only(w.vehicles.lane),
        world_of=read_only(w.vehicles.world_of),
        observation=read_only(w.observation),
        rays_m=read_only(w.rays_m),
        crashes=read_only(w.vehicles.crashes),
        finish_step=read_only(w.vehicles.finish_step),
        term_sums=read_only(w.vehicles.term_sums),
        steps=read_only(w.steps),
        obstacle_boxes=w.obstacle_boxes,
        obstacle_sd=w.obstacle_sd,
        geometry=w.geometry,
    )
