"""Batched core for a vectorised env: B worlds, one trainee each, one SUMO simulation.

libsumo allows one simulation per process; B worlds share it, each on its own copy of
the network, so a single process steps B episodes at once without subprocesses. The
semantics follow stable-baselines3's `VecEnv`: a world whose episode ends is reset at
once and its last observation is returned in ``info["terminal_observation"]``.
The SB3 adapter (which imports stable-baselines3) lives in `agents.training.vec_env`.
A scenario that draws its course uses one course for all B worlds (``course_index``
picks it for ``draw = "world"``; ``draw = "episode"`` redraws it at each full reset).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.envs.common import (
    action_array,
    action_space,
    as_config,
    observation_space,
    vehicle_info,
)
from cosim.scenario.schema import ScenarioConfig
from cosim.scene.courses import episode_course_seed, is_distribution, with_course, world_course_seed
from cosim.world.batch import WorldBatch


class BatchedCore:
    """B independent episodes of one trainee; arrays in, arrays out."""

    render_mode = None  # no rendering from a batch

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig,
        n_worlds: int,
        trainee: str,
        *,
        course_index: int = 0,
    ):
        cfg = as_config(scenario)
        self._course_cfg = cfg if is_distribution(cfg) else None  # draws its course
        if self._course_cfg is not None and cfg.track.generator.draw == "world":
            cfg = with_course(cfg, world_course_seed(cfg, course_index))
        if trainee not in cfg.vehicle_names:
            raise ValueError(f"trainee {trainee!r} is not a vehicle of the scenario {cfg.name}")
        self.cfg = cfg
        self.trainee = trainee
        self.world = WorldBatch(cfg, n_worlds, agents=(trainee,))
        self.slot = cfg.vehicle_names.index(trainee)
        self.n_worlds = n_worlds
        self.observation_space = observation_space(self.world.layout.dim)
        self.action_space = action_space()
        self._ep_return = np.zeros(n_worlds)
        self._ep_len = np.zeros(n_worlds, dtype=np.int64)

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every world (SUMO restarted); observations (B, obs_dim) float32.

        With ``draw = "episode"`` all B worlds move to a course drawn from `seed` (the
        worlds share one SUMO network, so a course changes only here, not per world).
        """
        g = self._course_cfg.track.generator if self._course_cfg is not None else None
        if g is not None and g.draw == "episode":
            rng = np.random.default_rng(seed)
            cfg = with_course(self._course_cfg, episode_course_seed(self._course_cfg, rng))
            if cfg.track.net != self.cfg.track.net:
                self.world.close()
                self.cfg = cfg
                self.world = WorldBatch(cfg, self.n_worlds, agents=(self.trainee,))
        obs = self.world.reset(seed)
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        return obs[:, self.slot].copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """One step of every world: (obs (B, d), reward (B,), done (B,), infos)."""
        shape = (self.n_worlds, 2)
        acts = action_array(actions, shape, f"actions of {self.n_worlds} worlds").reshape(
            self.n_worlds, 1, 2
        )
        res = self.world.step(acts)
        rew = res.reward[:, self.slot].astype(np.float32)
        term = res.done[:, self.slot]
        over = res.over | term
        self._ep_return += rew
        self._ep_len += 1
        obs = res.observation[:, self.slot].copy()
        infos: list[dict] = [{} for _ in range(self.n_worlds)]
        ended = np.flatnonzero(over)
        for w in ended:
            info = vehicle_info(self.world, int(w), self.slot, res)
            info["terminal_observation"] = obs[w].copy()
            info["TimeLimit.truncated"] = bool(res.truncated[w]) and not bool(term[w])
            info["episode"] = {"r": float(self._ep_return[w]), "l": int(self._ep_len[w])}
            infos[w] = info
        if len(ended):
            self._ep_return[ended] = 0.0
            self._ep_len[ended] = 0
            self.world.reset_worlds(ended)
            obs[ended] = self.world.observation.reshape(self.n_worlds, self.world.V, -1)[
                ended, self.slot
            ]
        return obs, rew, over.copy(), infos

    def close(self) -> None:
        """Close SUMO; safe to call twice."""
        self.world.close()
