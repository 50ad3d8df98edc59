"""The expert for imitation: a lane-keeping driver per world and trainee, shadowing it.

DAgger asks the expert what it would do in the states the learner visits; the expert
reads the same privileged view a scripted driver gets (cosim.world.views).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.drivers.lane_keeping import LaneKeepingDriver
from cosim.drivers import DriverContext
from cosim.world.batch import WorldBatch
from cosim.world.views import build_views


class ExpertPanel:
    """One lane-keeping expert per world of a batch and vehicle of `slots` (the trainees
    of one shared policy; entries world-major, as `BatchedVecEnv`'s)."""

    def __init__(self, world: WorldBatch, slots: Sequence[int]):
        self.world = world
        self.slots = [int(s) for s in slots]
        self.experts = [LaneKeepingDriver() for _ in range(world.B * len(self.slots))]
        self._episode = np.full(world.B, -1, dtype=np.int64)

    def _reset_world(self, b: int) -> None:
        w = self.world
        for t, slot in enumerate(self.slots):
            self.experts[b * len(self.slots) + t].reset(
                DriverContext(
                    vehicle_name=w.names[slot],
                    lane=int(w.vehicles.lane[b * w.V + slot]),
                    kind="av",
                    track=w.track,
                    params=w.params,
                    dt_s=w.dt_s,
                    options={},
                    seed=0,
                    world=int(b),
                )
            )
        self._episode[b] = w.episodes.number[b]

    def actions(self) -> np.ndarray:
        """The experts' (steer, throttle) for every world's trainees now, (B x T, 2)."""
        w = self.world
        for b in np.flatnonzero(w.episodes.number != self._episode):
            self._reset_world(int(b))
        vehicles = [b * w.V + slot for b in range(w.B) for slot in self.slots]
        views = build_views(w.snapshot(), vehicles)
        return np.array([e.act(v) for e, v in zip(self.experts, views, strict=True)])
