"""Episodes of a world batch: full and per-world resets, start poses, crashes, respawns.

`EpisodeMixin` is a part of `cosim.world.batch.WorldBatch` (which owns every array named
here); it holds what happens at the edges of an episode so that `world.py` keeps the
step pipeline. A crashed vehicle goes back to its start pose, or out of the episode with
``end_on_crash``; one whose start spot is occupied waits out of SUMO until it is free.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim import checkpoints, rewards
from cosim.drivers import DriverContext, make_driver
from cosim.sumo.sync import SumoCars
from cosim.vehicle import dynamics
from cosim.world.draws import draw_world
from cosim.world.layout import draw_layout, draw_stagger, draw_start
from cosim.world.status import FINISHED, OUT, RACING, WAITING


class EpisodeMixin:
    """Resets and respawns of `cosim.world.batch.WorldBatch` (see the module docstring)."""

    # set by WorldBatch.__init__ (declared for readers and type checkers)
    cfg: Any
    track: Any
    rng: np.random.Generator
    obstacle_slots: Any

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Full reset: (re)start SUMO with a seed drawn from `seed`, reset every world."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.sumo.start(int(self.rng.integers(0, 2**31 - 1)))
        self.traffic.declare_types()
        self.geometry.set_sumo_cars(SumoCars.empty())
        self._started = True
        self.v2v.reset_worlds(np.arange(self.B))
        self.status[:] = FINISHED  # nobody in SUMO yet
        for w in range(self.B):
            self._reset_world(w)
        self._observe(first=True)
        return self.observation.reshape(self.B, self.V, -1)

    def reset_worlds(self, worlds: Sequence[int]) -> None:
        """Start a new episode in the given worlds only (SUMO keeps running)."""
        worlds = [int(w) for w in worlds]
        if not worlds:
            return
        self.v2v.reset_worlds(np.array(worlds))
        for w in worlds:
            self._reset_world(w)
        self._observe(first=True, worlds=worlds)

    def _reset_world(self, w: int) -> None:
        cfg, t = self.cfg, self.track
        sl = slice(w * self.V, (w + 1) * self.V)
        self.episode[w] += 1
        self.steps[w] = 0
        if self.traffic.active:
            self.traffic.reset_world(w, set(self.geometry.sumo_cars.ids))
        layout = draw_layout(cfg.obstacles, self.rng, self.file, self.obstacle_slots)
        self.layouts[w] = layout
        boxes = np.zeros((len(layout), 5))
        for i, box in enumerate(layout):
            x, y, yaw = t.pose_on_lane(box.lane, box.s_m)
            boxes[i] = (x, y, yaw, box.length_m, box.width_m)
        self.obstacle_boxes[w] = boxes
        self.obstacle_sd[w] = np.array(
            [(b.s_m, float(t.lane_offsets_m[b.lane, self._s_index(b.s_m)])) for b in layout]
        ).reshape(-1, 2)
        self.sumo.set_obstacles(w, boxes)
        self._pending_obstacle_readback[w] = len(boxes) > 0
        self._any_pending_readback = bool(self._pending_obstacle_readback.any())
        self.geometry.set_obstacles(w, boxes)
        if self.traffic.active:
            self.traffic.scatter_world(w, self.rng, [(b.lane, b.s_m) for b in layout])
        shared = draw_start(cfg.start, self.rng)
        lead, gap_m = draw_stagger(cfg.start, self.rng)
        self.start_stagger[w] = (lead, gap_m)
        draw = self.world_draws[w] = draw_world(cfg, self.agent_slots, self.rng)
        if cfg.draws is not None:
            self.v2v.set_world(w, *draw.v2v)
        for v, vc in enumerate(cfg.vehicles):
            g = w * self.V + v
            own = draw_start(cfg.start, self.rng)
            ahead = gap_m if int(self.lane[g]) == lead else 0.0
            s0 = t.start_s_m + vc.start_offset_m + shared.ds_m + ahead
            x, y, yaw = t.pose_on_lane(int(self.lane[g]), s0, own.dd_m)
            self.start_pose[g] = (x, y, yaw + own.dyaw_rad)
            if not draw.present[v]:
                self._leave_seat(g)
                continue
            self.status[g] = RACING
            self._place_at_start(g)
            if vc.name not in self.agent_names:
                partner = draw.partners[v]
                name, options = (
                    (vc.driver, vc.driver_options)
                    if partner is None
                    else (partner.driver, partner.driver_options)
                )
                drv = make_driver(name, options)
                drv.reset(
                    DriverContext(
                        vehicle_name=vc.name,
                        lane=int(self.lane[g]),
                        kind=vc.kind,
                        track=t,
                        params=self.params,
                        dt_s=self.dt_s,
                        options=options,
                        seed=int(self.rng.integers(0, 2**31 - 1)),
                        world=w,
                    )
                )
                self.drivers[g] = drv
        self.best_s[sl] = self.s[sl]
        self.last_gate[sl] = checkpoints.first_gate_index(t.gate_s_m, self.s[sl])
        self.crashes[sl] = 0
        self.finish_step[sl] = -1
        self.term_sums[sl] = 0.0

    def _s_index(self, s_m: float) -> int:
        """Index of the track's s grid nearest to `s_m`."""
        return int(np.clip(np.searchsorted(self.track.s, s_m), 0, len(self.track.s) - 1))

    def _leave_seat(self, g: int) -> None:
        """Vehicle g sits this episode out (`[draws]`): at its start pose, out of SUMO,
        seen by no ray, done from the start."""
        self._set_at_start(g)
        self.status[g] = OUT
        self.drivers.pop(g, None)
        self.sumo.remove_controlled(int(self.world_of[g]), self.names[self.slot_of[g]])

    def _place_at_start(self, g: int) -> None:
        """Put vehicle g at rest on its start pose, in SUMO too."""
        x, y, yaw = self._set_at_start(g)
        w, v = int(self.world_of[g]), int(self.slot_of[g])
        self.sumo.add_controlled(w, self.names[v], self.kind[v], x, y, yaw)

    def _set_at_start(self, g: int) -> tuple[float, float, float]:
        """Vehicle g's state: at rest on its start pose (its pose returned)."""
        x, y, yaw = self.start_pose[g]
        self.state[g] = 0.0
        self.state[g, dynamics.X], self.state[g, dynamics.Y], self.state[g, dynamics.YAW] = (
            x,
            y,
            yaw,
        )
        self.prev_steer[g] = 0.0
        s, d, idx = self.track.project(np.array([[x, y]]))
        self.s[g], self.d[g], self.hint[g] = s[0], d[0], idx[0]
        return float(x), float(y), float(yaw)

    def _handle_crashes(self, crash: np.ndarray) -> None:
        """Count crashes; send the vehicle back to its start (or out, with end_on_crash).

        A vehicle whose start spot is occupied waits out of SUMO until it is free.
        """
        if not crash.any():
            return
        hit = np.flatnonzero(crash != rewards.CRASH_NONE)
        for g in hit:
            self.crashes[g, crash[g]] += 1
            w, v = int(self.world_of[g]), int(self.slot_of[g])
            self.status[g] = WAITING
            if self.cfg.episode.end_on_crash:
                self.status[g] = OUT
                self.sumo.remove_controlled(w, self.names[v])
        if len(hit):
            self.geometry.update_vehicles(self.state, self.status == RACING)
        for g in hit:
            if self.status[g] != WAITING:
                continue
            if self.geometry.spawn_is_free(int(g), self.start_pose[g]):
                self.status[g] = RACING
                self._place_at_start(int(g))
                self.geometry.update_vehicles(self.state, self.status == RACING)
            else:
                self.sumo.remove_controlled(int(self.world_of[g]), self.names[self.slot_of[g]])

    def _retry_waiting(self) -> None:
        """Respawn waiting vehicles whose start spot became free (checked before a step)."""
        waiting = self.status == WAITING
        if not waiting.any():
            return
        for g in np.flatnonzero(waiting):
            if self.geometry.spawn_is_free(int(g), self.start_pose[g]):
                self.status[g] = RACING
                self._place_at_start(int(g))
                self.geometry.update_vehicles(self.state, self.status == RACING)
