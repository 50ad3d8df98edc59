"""`WorldBatch.step` on the fused kernels of `cosim.world.step_kernels` (issue 11).

The same step as `WorldBatch.reference_step` (the module docstring of `cosim.world.batch`
lists its stages), with the numeric work in three numba calls on buffers allocated once
here, and Python left for what needs it: SUMO, drivers, finishes, crash handling and the
rare error paths (which run the reference code so their messages stay the same).
Results are the reference step's, bit for bit (`tests/sumo/test_fused_step.py`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cosim import rewards
from cosim.observation import POSITION_SCALE_M
from cosim.scene.collisions import raise_collision_error
from cosim.scene.track_grid import PROJECT_WINDOW
from cosim.sumo.vehicles import _FEW
from cosim.world import step_kernels, step_state
from cosim.world.reference import StepResult
from cosim.world.status import FINISHED
from cosim.world.step_state import FIELDS, StepState
from cosim.world.views import driver_actions

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch

_NO_ACTIONS = np.zeros(0)


class FusedStep:
    """The fused step of one `WorldBatch` and the scratch buffers it reuses."""

    def __init__(self, world: WorldBatch):
        w, n = world, world.N
        self.world = w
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
        self.n_terms = len(rewards.TERMS)
        self.use_v2v = w.v2v.n_links > 0
        self.link_idx = np.zeros(w.v2v.n_links, dtype=np.int64)
        self.link_slot = np.zeros(w.v2v.n_links, dtype=np.int64)
        self.st: StepState | None = None  # bound at the first step (needs SUMO's lengths)
        self._bound_buf: tuple | None = None
        self._bound_track: object = None

    def _lengths(self) -> np.ndarray:
        w = self.world
        kinds = [w.kind[int(v)] for v in w.vehicles.slot_of]
        return 0.5 * np.array([w.sumo.controlled_length_m(k) for k in kinds])

    def _bound(self) -> bool:
        """True while the struct holds the world's current arrays: bound, and neither the
        rectangle buffer (it grows) nor the track (a caller may swap it) replaced since."""
        w = self.world
        return w.geometry._buf is self._bound_buf and w.track is self._bound_track

    def _bind(self) -> StepState:
        """The `StepState` of the world's arrays (again when the rectangle buffer grew)."""
        w, geo, t = self.world, self.world.geometry, self.world.track
        if self.half_length is None:
            self.half_length = self._lengths()
        grid, v2v, buf, veh = geo.grid, w.v2v, w._buf, w.vehicles
        corners, group, owner, kind = geo._buf
        self._bound_buf, self._bound_track = geo._buf, t
        f = {
            "agent_idx": w._agent_idx, "status": veh.status, "steer": self.steer,
            "throttle": self.throttle, "racing": self.racing, "timed": self.timed,
            "state": veh.state, "packed": w.params._packed, "h": self.h,
            "substeps": self.substeps, "half_length": self.half_length,
            "offsets": self.offsets, "world_of": geo.world_of, "front": self.front,
            "hint": veh.hint, "hint_in": self.hint_in, "s": veh.s, "d": veh.d,
            "ref": t.reference, "nrm": t.reference_normals, "ref_s": t.s,
            "window": PROJECT_WINDOW, "length": geo._length, "width": geo._width,
            "rect_corners": corners, "rect_group": group, "rect_owner": owner,
            "rect_kind": kind, "owner": geo.owner, "lane_grid": t.s, "ds": float(t.ds_m),
            "lane_table": t._lane_table, "lane_now": buf.lane, "grid_params": grid.params,
            "cell_start": grid.cell_start, "cell_items": grid.cell_items,
            "segs": grid.segments, "hit_static": geo._hit_static, "hit_rect": geo._hit_rect,
            "n_vehicles": w.V, "lane_assigned": veh.lane, "gate_s": t.gate_s_m,
            "finish_s": float(t.finish_s_m), "last_gate": veh.last_gate, "best_s": veh.best_s,
            "prev_steer": veh.prev_steer, "partner_w": w._partner_weights,
            "weights": w._weights, "dt_s": float(w.dt_s), "smooth_rad": w._smooth_rad,
            "smooth_min_mps": w._smooth_min_speed_mps, "scratch": buf.scratch,
            "own_gates": buf.own, "other_gates": buf.other, "finished": buf.finished,
            "term_sums": veh.term_sums, "racing_now": self.racing_now,
            "angles": w.ray_angles_rad, "range_m": float(w.range_m), "rays_m": w.rays_m,
            "ray_hit": w.ray_hit, "top_speed_mps": float(w.params.top_speed_mps),
            "payload": w._payload, "sender": v2v.sender, "receiver": v2v.receiver,
            "link_world": v2v.link_world, "loss_prob": v2v.loss_prob,
            "v2v_range_m": v2v.range_m, "latency": v2v.latency_steps,
            "depth": int(v2v._depth), "buf_payload": v2v._payload, "buf_pos": v2v._pos,
            "buf_ok": v2v._ok, "sent": v2v.sent, "delivered": v2v.delivered,
            "link_idx": self.link_idx, "link_slot": self.link_slot,
            "lane_flag": veh.lane_flag, "slots": int(w.layout.partner_slots),
            "scale": POSITION_SCALE_M, "observation": w.observation,
            "done_from": FINISHED, "unwatched": w._unwatched, "steps": w.steps,
            "limit_steps": int(w._limit_steps),
        }  # fmt: skip
        self.st = StepState(*(f[name] for name in FIELDS))
        return self.st

    def step(self, agent_actions: Any) -> StepResult:
        """One world step (see `cosim.world.batch`); the same results as the reference step."""
        w = self.world
        if not w._started:
            raise RuntimeError("call reset() before step()")
        st = self.st if self._bound() else self._bind()
        flat = self._actions(agent_actions)
        do_dynamics = not w.drivers
        code, bad = step_state.front(st, flat, True, do_dynamics)
        if code == step_kernels.HAS_WAITING:
            w.episodes.retry_waiting()
            code, bad = step_state.front(st, flat, False, do_dynamics)
        if code >= 0:
            w._check_actions(agent_actions)  # raises the reference step's error
        racing = self.racing
        if not do_dynamics:
            bad = self._drive(racing)
        self._push(racing, bad)
        w._advance_sumo()
        return self._after_sumo()

    def _actions(self, agent_actions: Any) -> np.ndarray:
        """The agents' actions flat (B * A * 2) as given (checked and clipped in numba)."""
        w = self.world
        if not self.n_actions:
            return _NO_ACTIONS
        acts = None if agent_actions is None else np.asarray(agent_actions, dtype=np.float64)
        if acts is None or acts.size != self.n_actions:
            w._check_actions(agent_actions)  # raises the reference step's error
        assert acts is not None
        return acts.reshape(-1)

    def _drive(self, racing: np.ndarray) -> int:
        """Drivers act on the previous snapshot, then dynamics (the agents' are in place)."""
        w = self.world
        drv_idx = [g for g in w.drivers if racing[g]]
        if drv_idx:
            out = driver_actions(w.snapshot(), [w.drivers[g] for g in drv_idx], drv_idx)
            self.steer[drv_idx] = out[:, 0]
            self.throttle[drv_idx] = out[:, 1]
        return step_state.dynamics(self.st)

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

    def _after_sumo(self) -> StepResult:
        """Projection to scoring (one kernel), finishes and crashes, then observations."""
        w, n = self.world, self.world.N
        st = self.st if self._bound() else self._bind()
        crash = np.empty(n, dtype=np.int64)
        terms = np.empty((n, self.n_terms))
        reward = np.empty(n)
        any_finished, any_crash, err, index = step_state.post(
            st, len(w.geometry._all[0]), crash, terms, reward
        )
        raise_collision_error(err, index)
        w._box_in_path.apply(self.racing, terms, reward, crash, w._buf.finished)
        finished_now = w._buf.finished.copy()
        if any_finished:
            w._mark_finished(finished_now)
        if any_crash:
            w.episodes.handle_crashes(crash)
        done = np.empty(n, dtype=np.bool_)
        truncated = np.empty(w.B, dtype=np.bool_)
        over = np.empty(w.B, dtype=np.bool_)
        self._observe(done, truncated, over)
        obs = w.observation.reshape(w.B, w.V, -1)
        return StepResult.from_flat(
            w.B, w.V, obs, reward, terms, done, crash, finished_now, truncated, over
        )

    def _observe(self, done: np.ndarray, truncated: np.ndarray, over: np.ndarray) -> None:
        """Rays, payload, V2V, observation rows and episode flags (one kernel)."""
        w = self.world
        if self.use_v2v:
            step, draws = w.v2v.begin_exchange(w.rng)
        else:
            step, draws = 0, _NO_ACTIONS
        n_rects = len(w.geometry._all[0])
        err, index = step_state.observe(
            self.st, n_rects, self.use_v2v, draws, step, done, truncated, over
        )
        if err:
            what = {1: "origin/yaw of vehicle", 2: "rect_corners", 3: "angles_rad"}[err]
            raise ValueError(f"{what} [{index}] is NaN or inf")
