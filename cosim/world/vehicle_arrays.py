"""`VehicleArrays`: the per-vehicle state of a world batch, one row per vehicle.

Vehicle `v` of world `w` is row ``g = w * V + v`` of every array. The world batch owns
one `VehicleArrays`; the episode resets, the step (reference and fused: the fused step
binds these very arrays into its kernel struct, so every write is in place) and the
snapshot read and write it here instead of some two dozen loose attributes of the world.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cosim.vehicle.state import STATE_DIM
from cosim.world.status import RACING


@dataclass(eq=False)
class VehicleArrays:
    """Per-vehicle arrays of B worlds x V vehicles (N = B * V rows), SI units."""

    world_of: np.ndarray  # (N,) int64 world of each row
    slot_of: np.ndarray  # (N,) int64 vehicle slot (scenario order) of each row
    lane: np.ndarray  # (N,) int64 assigned lane this episode (0 right, 1 left)
    lane_flag: np.ndarray  # (N,) float32 the same, the observation's lane flag
    state: np.ndarray  # (N, 7) float64 dynamics state (cosim.vehicle.state columns)
    status: np.ndarray  # (N,) int8 status codes (cosim.world.status)
    start_pose: np.ndarray  # (N, 3) x [m], y [m], yaw [rad] of this episode's start
    s: np.ndarray  # (N,) arc length along the track [m]
    d: np.ndarray  # (N,) signed lateral offset from the reference line [m]
    hint: np.ndarray  # (N,) int64 last projection segment (the next projection's hint)
    best_s: np.ndarray  # (N,) furthest arc length reached this episode [m]
    last_gate: np.ndarray  # (N,) int64 index of the last checkpoint gate passed
    prev_steer: np.ndarray  # (N,) previous step's steering action (smoothness term)
    crashes: np.ndarray  # (N, n crash codes) int64 crashes this episode per code
    finish_step: np.ndarray  # (N,) int64 step of the finish this episode, -1 if none
    term_sums: np.ndarray  # (N, n terms) reward terms summed over this episode

    @classmethod
    def allocate(
        cls, n_worlds: int, lanes: Sequence[int], n_terms: int, n_crash_codes: int
    ) -> VehicleArrays:
        """Arrays for `n_worlds` worlds of the vehicles whose scenario lanes are `lanes`;
        every vehicle racing at rest at the origin until an episode reset places it."""
        n_vehicles = len(lanes)
        n = n_worlds * n_vehicles
        lane = np.tile(np.asarray(lanes, dtype=np.int64), n_worlds)
        return cls(
            world_of=np.repeat(np.arange(n_worlds), n_vehicles),
            slot_of=np.tile(np.arange(n_vehicles), n_worlds),
            lane=lane,
            lane_flag=lane.astype(np.float32),
            state=np.zeros((n, STATE_DIM)),
            status=np.full(n, RACING, dtype=np.int8),
            start_pose=np.zeros((n, 3)),
            s=np.zeros(n),
            d=np.zeros(n),
            hint=np.zeros(n, dtype=np.int64),
            best_s=np.zeros(n),
            last_gate=np.full(n, -1, dtype=np.int64),
            prev_steer=np.zeros(n),
            crashes=np.zeros((n, n_crash_codes), dtype=np.int64),
            finish_step=np.full(n, -1, dtype=np.int64),
            term_sums=np.zeros((n, n_terms)),
        )

    @property
    def n(self) -> int:
        """Rows: vehicles of all worlds."""
        return len(self.status)
