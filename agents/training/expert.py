"""The expert for imitation: a lane-keeping driver per world, shadowing the trainee.

DAgger asks the expert what it would do in the states the learner visits; the expert
reads the same privileged view a scripted driver gets (cosim.world.views).
"""

from __future__ import annotations

import numpy as np

from agents.drivers.lane_keeping import LaneKeepingDriver
from cosim.drivers import DriverContext
from cosim.world.batch import WorldBatch
from cosim.world.views import build_views


class ExpertPanel:
    """One lane-keeping expert per world of a batch, for the vehicle in `slot`."""

    def __init__(self, world: WorldBatch, slot: int):
        self.world = world
        self.slot = slot
        self.experts = [LaneKeepingDriver() for _ in range(world.B)]
        self._episode = np.full(world.B, -1, dtype=np.int64)

    def actions(self) -> np.ndarray:
        """The experts' (steer, throttle) for every world's trainee now, (B, 2)."""
        w = self.world
        for b in np.flatnonzero(w.episodes.number != self._episode):
            g = b * w.V + self.slot
            self.experts[b].reset(
                DriverContext(
                    vehicle_name=w.names[self.slot],
                    lane=int(w.vehicles.lane[g]),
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
        views = build_views(w.snapshot(), [b * w.V + self.slot for b in range(w.B)])
        return np.array([e.act(v) for e, v in zip(self.experts, views, strict=True)])
