"""Episodes of a world batch: full and per-world resets, start poses, crashes, respawns.

`Episodes` is a part the world batch (`cosim.world.batch.WorldBatch`) composes: it owns
each world's episode count and what that episode drew (obstacle layout, start stagger,
`[draws]`), and holds what happens at the edges of an episode, so that the batch keeps
the step pipeline. It writes the batch's `VehicleArrays` in place. A crashed vehicle goes
back to its start pose, or out of the episode with ``end_on_crash``; one whose start spot
is occupied waits out of SUMO until it is free.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from cosim import checkpoints, rewards
from cosim.drivers import DriverContext, make_driver
from cosim.scenario.schema import LANE_INDEX
from cosim.scene.others import SumoCars
from cosim.vehicle import dynamics
from cosim.world.draws import WorldDraw, draw_world
from cosim.world.layout import draw_layout, draw_stagger, draw_start
from cosim.world.status import FINISHED, OUT, RACING, WAITING

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch


class Episodes:
    """The episodes of one `WorldBatch` (see the module docstring)."""

    def __init__(self, world: WorldBatch):
        b = world.B
        self.world = world
        self.vehicles = world.vehicles
        self.number = np.zeros(b, dtype=np.int64)  # (B,) episodes begun per world
        self.layouts: list[tuple] = [() for _ in range(b)]  # this episode's boxes per world
        self.start_stagger: list[tuple[int, float]] = [(0, 0.0)] * b  # (lead lane, gap m)
        self.draws: list[WorldDraw | None] = [None] * b  # this episode's [draws] per world

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Full reset: (re)start SUMO with a seed drawn from `seed`, reset every world."""
        wb = self.world
        if seed is not None:
            wb.rng = np.random.default_rng(seed)
        wb.sumo.start(int(wb.rng.integers(0, 2**31 - 1)))
        wb.traffic.declare_types()
        wb.geometry.set_sumo_cars(SumoCars.empty())
        wb._started = True
        wb.v2v.reset_worlds(np.arange(wb.B))
        self.vehicles.status[:] = FINISHED  # nobody in SUMO yet
        for w in range(wb.B):
            self.reset_world(w)
        wb._observe(first=True)
        return wb.observation.reshape(wb.B, wb.V, -1)

    def reset_worlds(self, worlds: Sequence[int]) -> None:
        """Start a new episode in the given worlds only (SUMO keeps running)."""
        worlds = [int(w) for w in worlds]
        if not worlds:
            return
        self.world.v2v.reset_worlds(np.array(worlds))
        for w in worlds:
            self.reset_world(w)
        self.world._observe(first=True, worlds=worlds)

    def reset_world(self, w: int) -> None:
        """A new episode of world `w`: its draws, boxes, start poses, drivers and sums."""
        wb, veh = self.world, self.vehicles
        self.number[w] += 1
        wb.steps[w] = 0
        if wb.traffic.active:
            wb.traffic.reset_world(w, set(wb.geometry.sumo_cars.ids))
        layout = self._place_obstacles(w)
        if wb.traffic.active:
            wb.traffic.scatter_world(w, wb.rng, [(b.lane, b.s_m) for b in layout])
        self._place_vehicles(w)
        sl = slice(w * wb.V, (w + 1) * wb.V)
        veh.best_s[sl] = veh.s[sl]
        veh.last_gate[sl] = checkpoints.first_gate_index(wb.track.gate_s_m, veh.s[sl])
        veh.crashes[sl] = 0
        veh.finish_step[sl] = -1
        veh.term_sums[sl] = 0.0

    def _place_obstacles(self, w: int) -> tuple:
        """World w's box layout drawn and placed (scene, SUMO, track coordinates)."""
        wb, t = self.world, self.world.track
        layout = draw_layout(wb.cfg.obstacles, wb.rng, wb.file, wb.obstacle_slots)
        self.layouts[w] = layout
        boxes = np.zeros((len(layout), 5))
        for i, box in enumerate(layout):
            x, y, yaw = t.pose_on_lane(box.lane, box.s_m)
            boxes[i] = (x, y, yaw, box.length_m, box.width_m)
        wb.obstacle_boxes[w] = boxes
        wb.obstacle_sd[w] = np.array(
            [(b.s_m, float(t.lane_offsets_m[b.lane, self._s_index(b.s_m)])) for b in layout]
        ).reshape(-1, 2)
        wb.sumo.set_obstacles(w, boxes)
        wb._pending_obstacle_readback[w] = len(boxes) > 0
        wb._any_pending_readback = bool(wb._pending_obstacle_readback.any())
        wb.geometry.set_obstacles(w, boxes)
        return layout

    def _place_vehicles(self, w: int) -> None:
        """World w's lanes, start poses and drivers of this episode (its start draws)."""
        wb, veh, t, cfg = self.world, self.vehicles, self.world.track, self.world.cfg
        shared = draw_start(cfg.start, wb.rng)
        lead, gap_m = draw_stagger(cfg.start, wb.rng)
        self.start_stagger[w] = (lead, gap_m)
        draw = self.draws[w] = draw_world(cfg, wb.agent_slots, wb.rng)
        if cfg.draws is not None:
            wb.v2v.set_world(w, *draw.v2v)
        for v, vc in enumerate(cfg.vehicles):
            g = w * wb.V + v
            lane = LANE_INDEX[vc.lane] ^ int(draw.lanes_swapped)
            veh.lane[g] = lane
            veh.lane_flag[g] = lane
            own = draw_start(cfg.start, wb.rng)
            ahead = gap_m if lane == lead else 0.0
            s0 = t.start_s_m + vc.start_offset_m + shared.ds_m + ahead
            x, y, yaw = t.pose_on_lane(lane, s0, own.dd_m)
            veh.start_pose[g] = (x, y, yaw + own.dyaw_rad)
            if not draw.present[v]:
                self._leave_seat(g)
                continue
            veh.status[g] = RACING
            self._place_at_start(g)
            if vc.name not in wb.agent_names:
                partner = draw.partners[v]
                name, options = (
                    (vc.driver, vc.driver_options)
                    if partner is None
                    else (partner.driver, partner.driver_options)
                )
                self._start_driver(w, g, lane, vc.name, vc.kind, name, options)

    def _start_driver(
        self, w: int, g: int, lane: int, vehicle: str, kind: str, driver: str, options: dict
    ) -> None:
        """The registered driver `driver` for vehicle g of world w, reset for this episode."""
        wb = self.world
        drv = make_driver(driver, options)
        drv.reset(
            DriverContext(
                vehicle_name=vehicle,
                lane=lane,
                kind=kind,
                track=wb.track,
                params=wb.params,
                dt_s=wb.dt_s,
                options=options,
                seed=int(wb.rng.integers(0, 2**31 - 1)),
                world=w,
            )
        )
        wb.drivers[g] = drv

    def _s_index(self, s_m: float) -> int:
        """Index of the track's s grid nearest to `s_m`."""
        s = self.world.track.s
        return int(np.clip(np.searchsorted(s, s_m), 0, len(s) - 1))

    def _leave_seat(self, g: int) -> None:
        """Vehicle g sits this episode out (`[draws]`): at its start pose, out of SUMO,
        seen by no ray, done from the start."""
        self._set_at_start(g)
        self.vehicles.status[g] = OUT
        self.world.drivers.pop(g, None)
        self.world._remove_from_sumo(g)

    def _place_at_start(self, g: int) -> None:
        """Put vehicle g at rest on its start pose, in SUMO too."""
        wb, veh = self.world, self.vehicles
        x, y, yaw = self._set_at_start(g)
        w, v = int(veh.world_of[g]), int(veh.slot_of[g])
        wb.sumo.add_controlled(w, wb.names[v], wb.kind[v], x, y, yaw)

    def _set_at_start(self, g: int) -> tuple[float, float, float]:
        """Vehicle g's state: at rest on its start pose (its pose returned)."""
        veh = self.vehicles
        x, y, yaw = veh.start_pose[g]
        veh.state[g] = 0.0
        veh.state[g, dynamics.X], veh.state[g, dynamics.Y], veh.state[g, dynamics.YAW] = x, y, yaw
        veh.prev_steer[g] = 0.0
        s, d, idx = self.world.track.project(np.array([[x, y]]))
        veh.s[g], veh.d[g], veh.hint[g] = s[0], d[0], idx[0]
        return float(x), float(y), float(yaw)

    def handle_crashes(self, crash: np.ndarray) -> None:
        """Count crashes; send the vehicle back to its start (or out, with end_on_crash).

        A vehicle whose start spot is occupied waits out of SUMO until it is free.
        """
        if not crash.any():
            return
        veh, geometry = self.vehicles, self.world.geometry
        hit = np.flatnonzero(crash != rewards.CRASH_NONE)
        for g in hit:
            veh.crashes[g, crash[g]] += 1
            veh.status[g] = WAITING
            if self.world.cfg.episode.end_on_crash:
                veh.status[g] = OUT
                self.world._remove_from_sumo(int(g))
        if len(hit):
            geometry.update_vehicles(veh.state, veh.status == RACING)
        for g in hit:
            if veh.status[g] != WAITING:
                continue
            if geometry.spawn_is_free(int(g), veh.start_pose[g]):
                veh.status[g] = RACING
                self._place_at_start(int(g))
                geometry.update_vehicles(veh.state, veh.status == RACING)
            else:
                self.world._remove_from_sumo(int(g))

    def retry_waiting(self) -> None:
        """Respawn waiting vehicles whose start spot became free (checked before a step)."""
        veh, geometry = self.vehicles, self.world.geometry
        waiting = veh.status == WAITING
        if not waiting.any():
            return
        for g in np.flatnonzero(waiting):
            if geometry.spawn_is_free(int(g), veh.start_pose[g]):
                veh.status[g] = RACING
                self._place_at_start(int(g))
                geometry.update_vehicles(veh.state, veh.status == RACING)
