"""The reference step of a world batch: the separate stages the fused kernels reproduce.

`ReferenceStep` is a part the world batch (`cosim.world.batch.WorldBatch`) composes, as
it composes the fused step; `StepResult` is what both steps return. The fused step
(`cosim.world.fused`) must give the same arrays bit for bit; tests compare the two.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cosim import rewards, scoring
from cosim.vehicle import dynamics
from cosim.world.status import FINISHED, RACING, WAITING
from cosim.world.views import driver_actions

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch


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


class ReferenceStep:
    """The reference step of one `WorldBatch` (see the module docstring)."""

    def __init__(self, world: WorldBatch):
        self.world = world

    def step(self, agent_actions: np.ndarray | None = None) -> StepResult:
        """`step` through the separate stages (what the fused kernels must reproduce)."""
        wb, veh = self.world, self.world.vehicles
        if not wb._started:
            raise RuntimeError("call reset() before step()")
        acts = wb._check_actions(agent_actions) if len(wb.agent_slots) else None
        wb.episodes.retry_waiting()
        racing = veh.status == RACING
        timed = veh.status <= WAITING  # the clock runs for a car waiting to restart
        steer, throttle = self._controls(acts, racing)  # 1.-2. agents and drivers
        # 3. dynamics
        dynamics.step(
            veh.state, steer, throttle, wb.params, wb.dt_s, wb.cfg.physics.substeps, active=racing
        )
        # 4. SUMO (background traffic enters before the step)
        wb._push_to_sumo(racing)
        wb._advance_sumo()
        # 5. projection and rays
        pts = np.ascontiguousarray(veh.state[:, dynamics.X : dynamics.Y + 1])
        wb.track.project_into(pts, veh.hint, veh.s, veh.d)
        wb.geometry.update_vehicles(veh.state, racing)
        # 6. collisions, checkpoints, finish, rewards
        lane_now = wb._buf.lane
        wb.track.lane_of_into(veh.s, veh.d, lane_now)
        crash = wb.geometry.collisions(racing, lane_now)  # off the road = border crash
        result = self._score(racing, timed, lane_now, crash)
        # 7. V2V and observations
        wb._observe()
        result.observation = wb.observation.reshape(wb.B, wb.V, -1)
        return result

    def _controls(
        self, acts: np.ndarray | None, racing: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Steer and throttle of every vehicle: the agents' actions, then the drivers'
        (acting on the previous snapshot)."""
        wb = self.world
        steer = np.zeros(wb.N)
        throttle = np.zeros(wb.N)
        if acts is not None:
            steer[wb._agent_idx] = acts[..., 0].reshape(-1)
            throttle[wb._agent_idx] = acts[..., 1].reshape(-1)
        drv_idx = [g for g in wb.drivers if racing[g]]
        if drv_idx:
            out = driver_actions(wb.snapshot(), [wb.drivers[g] for g in drv_idx], drv_idx)
            steer[drv_idx] = out[:, 0]
            throttle[drv_idx] = out[:, 1]
        return steer, throttle

    def _score(
        self, racing: np.ndarray, timed: np.ndarray, lane_now: np.ndarray, crash: np.ndarray
    ) -> StepResult:
        """Checkpoints, finish and reward terms, then crashes and the episode flags."""
        wb, veh, t, b = self.world, self.world.vehicles, self.world.track, self.world._buf
        terms = np.empty((wb.N, len(rewards.TERMS)))
        reward = np.empty(wb.N)
        constants = scoring.RewardConstants(
            wb.V,
            wb._partner_weights,
            wb._weights,
            wb.dt_s,
            wb._smooth_rad,
            wb._smooth_min_speed_mps,
        )
        any_finished = scoring.score_step(
            scoring.ScoreVehicles(veh.s, racing, timed, lane_now, veh.lane, crash, veh.state),
            scoring.ScoreMemory(veh.last_gate, veh.best_s, veh.prev_steer, veh.term_sums),
            scoring.TrackGates(t.gate_s_m, t.finish_s_m),
            constants,
            scoring.ScoreOut(b.scratch, b.own, b.other, b.finished, terms, reward),
        )
        wb._box_in_path.apply(racing, terms, reward, crash, b.finished)
        finished_now = b.finished.copy()
        if any_finished:
            wb._mark_finished(finished_now)
        wb.episodes.handle_crashes(crash)
        done = np.empty(wb.N, dtype=np.bool_)
        truncated = np.empty(wb.B, dtype=np.bool_)
        over = np.empty(wb.B, dtype=np.bool_)
        # done: status >= FINISHED (finished or out)
        limits = (wb._unwatched, wb.steps, wb._limit_steps)
        scoring.episode_flags(wb.V, veh.status, FINISHED, *limits, done, truncated, over)
        return StepResult.from_flat(
            wb.B, wb.V, wb.observation, reward, terms, done, crash, finished_now, truncated, over
        )
