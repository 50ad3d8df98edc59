"""The reference step of a world batch: the separate stages the fused kernels reproduce.

`ReferenceStepMixin` is a part of `cosim.world.batch.WorldBatch` (which owns every array
named here); `StepResult` is what both steps return. The fused step (`cosim.world.fused`)
must give the same arrays bit for bit; tests compare the two.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim import rewards, scoring
from cosim.drivers import act_all
from cosim.vehicle import dynamics
from cosim.world.status import FINISHED, RACING, WAITING
from cosim.world.views import build_views


@dataclass
class StepResult:
    """What a batch step returns; per-vehicle arrays are (B, V, ...)."""

    observation: np.ndarray  # (B, V, obs_dim) float32
    reward: np.ndarray  # (B, V)
    terms: np.ndarray  # (B, V, n_terms) this step's weighted terms
    done: np.ndarray  # (B, V) bool: the vehicle finished or left the episode this step or before
    crash: np.ndarray  # (B, V) CRASH_* code of this step
    finished_now: np.ndarray  # (B, V) bool
    truncated: np.ndarray  # (B,) bool: time limit reached
    over: np.ndarray  # (B,) bool: the world's episode has ended

    @classmethod
    def from_flat(
        cls,
        n_worlds: int,
        n_vehicles: int,
        observation: np.ndarray,
        reward: np.ndarray,
        terms: np.ndarray,
        done: np.ndarray,
        crash: np.ndarray,
        finished_now: np.ndarray,
        truncated: np.ndarray,
        over: np.ndarray,
    ) -> StepResult:
        """The result from the step's flat per-vehicle (N, ...) arrays (`observation` as given)."""
        bv = (n_worlds, n_vehicles)
        return cls(
            observation=observation,
            reward=reward.reshape(bv),
            terms=terms.reshape(*bv, -1),
            done=done.reshape(bv),
            crash=crash.reshape(bv),
            finished_now=finished_now.reshape(bv),
            truncated=truncated,
            over=over,
        )


class StepBuffers:
    """Per-step scratch arrays of the scoring stage, allocated once."""

    def __init__(self, n: int):
        self.own = np.zeros(n, dtype=np.int64)
        self.other = np.zeros(n, dtype=np.int64)
        self.finished = np.zeros(n, dtype=np.bool_)
        self.scratch = np.zeros((4, n))  # progress, partners finished, steer change, speed
        self.lane = np.zeros(n, dtype=np.int64)


class ReferenceStepMixin:
    """`WorldBatch.reference_step` and its stages (see the module docstring)."""

    # set by WorldBatch.__init__ (declared for readers and type checkers)
    cfg: Any
    track: Any
    rng: np.random.Generator
    _box_in_path: Any

    def reference_step(self, agent_actions: np.ndarray | None = None) -> StepResult:
        """`step` through the separate stages (what the fused kernels must reproduce)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        acts = self._check_actions(agent_actions) if len(self.agent_slots) else None
        self._retry_waiting()
        racing = self.status == RACING
        timed = self.status <= WAITING  # the clock runs for a car waiting to restart
        # 1. agents' actions
        steer = np.zeros(self.N)
        throttle = np.zeros(self.N)
        if acts is not None:
            steer[self._agent_idx] = acts[..., 0].reshape(-1)
            throttle[self._agent_idx] = acts[..., 1].reshape(-1)
        # 2. drivers act on the previous snapshot
        drv_idx = [g for g in self.drivers if racing[g]]
        if drv_idx:
            views = build_views(self.snapshot(), drv_idx)
            out = np.clip(act_all([self.drivers[g] for g in drv_idx], views), -1.0, 1.0)
            steer[drv_idx] = out[:, 0]
            throttle[drv_idx] = out[:, 1]
        # 3. dynamics
        dynamics.step(
            self.state,
            steer,
            throttle,
            self.params,
            self.dt_s,
            self.cfg.physics.substeps,
            active=racing,
        )
        # 4. SUMO (background traffic enters before the step)
        self._push_to_sumo(racing)
        self._advance_sumo()
        # 5. projection and rays
        self._project(racing)
        self.geometry.update_vehicles(self.state, racing)
        # 6. collisions, checkpoints, finish, rewards
        lane_now = self._buf.lane
        self.track.lane_of_into(self.s, self.d, lane_now)
        crash = self.geometry.collisions(racing, lane_now)  # off the road = border crash
        result = self._score(racing, timed, lane_now, crash)
        # 7. V2V and observations
        self._observe()
        result.observation = self.observation.reshape(self.B, self.V, -1)
        return result

    def _project(self, racing: np.ndarray) -> None:
        """Track-relative (s, d) of every vehicle (non-racing ones have not moved)."""
        pts = np.ascontiguousarray(self.state[:, dynamics.X : dynamics.Y + 1])
        self.track.project_into(pts, self.hint, self.s, self.d)

    def _score(
        self, racing: np.ndarray, timed: np.ndarray, lane_now: np.ndarray, crash: np.ndarray
    ) -> StepResult:
        t, b = self.track, self._buf
        terms = np.empty((self.N, len(rewards.TERMS)))
        reward = np.empty(self.N)
        any_finished = scoring.score_step(
            scoring.ScoreVehicles(self.s, racing, timed, lane_now, self.lane, crash, self.state),
            scoring.ScoreMemory(self.last_gate, self.best_s, self.prev_steer, self.term_sums),
            scoring.TrackGates(t.gate_s_m, t.finish_s_m),
            scoring.RewardConstants(
                self.V,
                self._partner_weights,
                self._weights,
                self.dt_s,
                self._smooth_rad,
                self._smooth_min_speed_mps,
            ),
            scoring.ScoreOut(b.scratch, b.own, b.other, b.finished, terms, reward),
        )
        self._box_in_path.apply(racing, terms, reward)
        finished_now = b.finished.copy()
        if any_finished:
            self._mark_finished(finished_now)
        self._handle_crashes(crash)
        done = np.empty(self.N, dtype=np.bool_)
        truncated = np.empty(self.B, dtype=np.bool_)
        over = np.empty(self.B, dtype=np.bool_)
        scoring.episode_flags(
            self.V,
            self.status,
            FINISHED,  # FINISHED or OUT
            self._unwatched,
            self.steps,
            self._limit_steps,
            done,
            truncated,
            over,
        )
        return StepResult.from_flat(
            self.B,
            self.V,
            self.observation,
            reward,
            terms,
            done,
            crash,
            finished_now,
            truncated,
            over,
        )
