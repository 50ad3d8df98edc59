"""`WorldBatch.step` on the fused kernels of `cosim.step_kernels` (issue 11).

The same step as `WorldBatch.reference_step` (the module docstring of `cosim.world`
lists its stages), with the numeric work in three numba calls on buffers allocated once
here, and Python left for what needs it: SUMO, drivers, finishes, crash handling and the
rare error paths (which run the reference code so their messages stay the same).
Results are the reference step's, bit for bit (`tests/sumo/test_fused_step.py`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cosim import rewards, step_kernels
from cosim.drivers import act_all
from cosim.observation import POSITION_SCALE_M
from cosim.sumo_vehicles import _FEW
from cosim.track import PROJECT_WINDOW
from cosim.world_episodes import FINISHED
from cosim.world_views import build_views

if TYPE_CHECKING:
    from cosim.world import StepResult, WorldBatch

_NO_ACTIONS = np.zeros(0)


class FusedStep:
    """The fused step of one `WorldBatch` and the scratch buffers it reuses."""

    def __init__(self, world: WorldBatch):
        from cosim.world import StepResult  # loaded: the world being built imports us

        w, n = world, world.N
        self.world = w
        self._result = StepResult
        self.steer = np.zeros(n)
        self.throttle = np.zeros(n)
        self.racing = np.zeros(n, dtype=np.bool_)
        self.timed = np.zeros(n, dtype=np.bool_)
        self.racing_now = np.zeros(n, dtype=np.bool_)
        self.front = np.zeros((n, 3))
        self.hint_in = np.zeros(n, dtype=np.int64)
        self.half_length: np.ndarray | None = None  # from SUMO's types, at the first step
        self.offsets = w.sumo.offsets if w.B > 1 else np.zeros((0, 2))
        self.n_actions = w.B * len(w.agent_slots) * 2
        self.h = float(w.dt_s) / int(w.cfg.physics.substeps)
        self.substeps = int(w.cfg.physics.substeps)
        t, grid = w.track, w.geometry.grid
        self.grid = (grid.params, grid.cell_start, grid.cell_items, grid.segments)
        self.project = (t.reference, t.reference_normals, t.s, PROJECT_WINDOW)
        self.lane_table = (t.s, float(t.ds_m), t._lane_table)
        self.score = (
            w.V, w.lane, t.gate_s_m, float(t.finish_s_m), w.last_gate, w.best_s, w.prev_steer,
            w._partner_weights, w._weights, float(w.dt_s), w._smooth_rad,
            w._smooth_min_speed_mps, w._buf.scratch, w._buf.own, w._buf.other,
            w._buf.finished,
        )  # fmt: skip
        self.n_terms = len(rewards.TERMS)
        v2v = w.v2v
        self.use_v2v = v2v.n_links > 0
        self.v2v = (v2v.sender, v2v.receiver, v2v.link_world)
        self.v2v_bufs = (v2v._payload, v2v._pos, v2v._ok, v2v.sent, v2v.delivered)
        self.link_idx = np.zeros(v2v.n_links, dtype=np.int64)
        self.flags = (w.V, FINISHED, w._unwatched)

    def _lengths(self) -> np.ndarray:
        w = self.world
        kinds = [w.kind[int(v)] for v in w.slot_of]
        return 0.5 * np.array([w.sumo.controlled_length_m(k) for k in kinds])

    def step(self, agent_actions: Any) -> StepResult:
        """One world step (see `cosim.world`); the same results as the reference step."""
        w = self.world
        if not w._started:
            raise RuntimeError("call reset() before step()")
        if self.half_length is None:
            self.half_length = self._lengths()
        flat = self._actions(agent_actions)
        do_dynamics = not w.drivers
        front_args = (
            self.steer, self.throttle, self.racing, self.timed, do_dynamics, w.state,
            w.params._packed, self.h, self.substeps, self.half_length, self.offsets,
            w.geometry.world_of, self.front,
        )  # fmt: skip
        code, bad = step_kernels.step_front(flat, w._agent_idx, w.status, True, *front_args)
        if code == step_kernels.HAS_WAITING:
            w._retry_waiting()
            code, bad = step_kernels.step_front(flat, w._agent_idx, w.status, False, *front_args)
        if code >= 0:
            w._check_actions(agent_actions)  # raises the reference step's error
        racing = self.racing
        if not do_dynamics:
            bad = self._drive(racing)
        self._push(racing, bad)
        if w.traffic.active:
            w.traffic.step(w.steps * w.dt_s, w.rng)
        w.sumo.step()
        w.steps += 1
        cars = w.sumo.read_cars()
        if w._any_pending_readback:
            w._readback_obstacles()
        w.geometry.set_sumo_cars(cars)
        return self._after_sumo(racing)

    def _actions(self, agent_actions: Any) -> np.ndarray:
        """The agents' actions flat (B * A * 2) as given (checked and clipped in numba)."""
        w = self.world
        if not self.n_actions:
            return _NO_ACTIONS
        acts = None if agent_actions is None else np.asarray(agent_actions, dtype=np.float64)
        if acts is None or acts.size != self.n_actions:
            w._check_actions(agent_actions)  # raises the reference step's error
        return acts.reshape(-1)

    def _drive(self, racing: np.ndarray) -> int:
        """Drivers act on the previous snapshot, then dynamics (the agents' are in place)."""
        w = self.world
        drv_idx = [g for g in w.drivers if racing[g]]
        if drv_idx:
            views = build_views(w, drv_idx)
            out = np.clip(act_all([w.drivers[g] for g in drv_idx], views), -1.0, 1.0)
            self.steer[drv_idx] = out[:, 0]
            self.throttle[drv_idx] = out[:, 1]
        return step_kernels.step_dynamics(
            w.state, self.steer, self.throttle, w.params._packed, self.h, self.substeps,
            racing, self.half_length, self.offsets, w.geometry.world_of, self.front,
        )  # fmt: skip

    def _push(self, racing: np.ndarray, bad: int) -> None:
        """The racing vehicles' poses into SUMO: the kernel's SUMO poses for as many as the
        bridge converts with `math` (the same floats), the reference path otherwise."""
        w = self.world
        n_racing = int(np.count_nonzero(racing))
        if bad >= 0 or n_racing > _FEW:
            w._push_to_sumo(racing)  # numpy's conversion, or the reference error
            return
        if n_racing == w.N:
            w.sumo.move_front(w._sumo_ids, self.front.tolist())
            return
        idx = np.flatnonzero(racing)
        ids = w._sumo_ids
        w.sumo.move_front([ids[g] for g in idx.tolist()], self.front[idx].tolist())

    def _after_sumo(self, racing: np.ndarray) -> StepResult:
        """Projection to scoring (one kernel), finishes and crashes, then observations."""
        w, geo, n = self.world, self.world.geometry, self.world.N
        crash = np.empty(n, dtype=np.int64)
        terms = np.empty((n, self.n_terms))
        reward = np.empty(n)
        corners, group, owner, kind = geo._all
        any_finished, any_crash, err, index = step_kernels.step_post(
            w.state, racing, self.timed, w.hint, self.hint_in, w.s, w.d, *self.project,
            geo._length, geo._width, geo._veh_corners, geo._veh_group, geo.world_of,
            geo.owner, *self.lane_table, w._buf.lane, *self.grid, corners, group, owner, kind,
            geo._hit_static, geo._hit_rect, crash, *self.score, terms, w.term_sums, reward,
        )  # fmt: skip
        if err:
            what = "corners" if err == 1 else "rect_corners"
            raise ValueError(f"{what}[{index}] contain NaN or inf")
        finished_now = w._buf.finished.copy()
        if any_finished:
            for g in np.flatnonzero(finished_now):
                w.status[g] = FINISHED
                w.finish_step[g] = w.steps[w.world_of[g]]
                w.sumo.remove_controlled(int(w.world_of[g]), w.names[w.slot_of[g]])
        if any_crash:
            w._handle_crashes(crash)
        done = np.empty(n, dtype=np.bool_)
        truncated = np.empty(w.B, dtype=np.bool_)
        over = np.empty(w.B, dtype=np.bool_)
        self._observe(done, truncated, over)
        bv = (w.B, w.V)
        return self._result(
            observation=w.observation.reshape(w.B, w.V, -1),
            reward=reward.reshape(bv),
            terms=terms.reshape(*bv, -1),
            done=done.reshape(bv),
            crash=crash.reshape(bv),
            finished_now=finished_now.reshape(bv),
            truncated=truncated,
            over=over,
        )

    def _observe(self, done: np.ndarray, truncated: np.ndarray, over: np.ndarray) -> None:
        """Rays, payload, V2V, observation rows and episode flags (one kernel)."""
        w, geo = self.world, self.world.geometry
        if self.use_v2v:
            v2v = w.v2v
            slot, arrive, draws = v2v.begin_exchange(w.rng)
            v2v_args = (True, *self.v2v, draws, v2v.cfg.loss_prob, v2v.cfg.range_m, slot, arrive)
        else:
            v2v_args = (False, *self.v2v, _NO_ACTIONS, 0.0, np.inf, 0, -1)
        corners, group, owner, _ = geo._all
        err, index = step_kernels.step_observe(
            w.status, self.racing_now, w.state, w.ray_angles_rad, w.range_m, *self.grid,
            corners, group, owner, geo.world_of, geo.owner, w.rays_m, w.ray_hit,
            w.params.top_speed_mps, w._payload, *v2v_args, *self.v2v_bufs, self.link_idx,
            w._lane_flag, w.layout.partner_slots, POSITION_SCALE_M, w.observation,
            *self.flags, w.steps, w._limit_steps, done, truncated, over,
        )  # fmt: skip
        if err:
            what = {1: "origin/yaw of vehicle", 2: "rect_corners", 3: "angles_rad"}[err]
            raise ValueError(f"{what} [{index}] is NaN or inf")
