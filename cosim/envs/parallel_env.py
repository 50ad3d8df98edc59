"""PettingZoo `ParallelEnv`: every AV of the scenario is an agent.

Human-driven vehicles (``kind = "human"``) keep their named drivers. An agent leaves
`agents` when it reaches the finish (terminated) or, with ``end_on_crash``, crashes;
everyone is truncated at the time limit. One simulation per process (libsumo).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from cosim.envs import common
from cosim.scenario.schema import ScenarioConfig
from cosim.world.batch import WorldBatch


class CoopDriveParallelEnv(ParallelEnv):
    """All AVs act at once; observations, rewards and flags are dicts by vehicle name."""

    metadata = {
        "name": "coopdrive_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 480),
    ):
        cfg = common.as_config(scenario)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self._frames = common.EnvFrames(render_size)
        self.cfg = cfg
        self.render_mode = render_mode
        self.possible_agents = [v.name for v in cfg.vehicles if v.kind == "av"]
        if not self.possible_agents:
            raise ValueError(f"scenario {cfg.name} has no AV (kind = 'av') to be an agent")
        self.world = WorldBatch(cfg, 1, agents=self.possible_agents)
        self._slot = {a: cfg.vehicle_names.index(a) for a in self.possible_agents}
        self._obs_space = common.observation_space(self.world.snapshot().obs_dim)
        self._act_space = common.action_space()
        self.agents: list[str] = []
        self._rng = np.random.default_rng()

    @functools.cache  # noqa: B019 - spaces must be the same objects
    def observation_space(self, agent: str):
        """Box(-1, 1, (obs_dim,), float32) for every agent."""
        return self._obs_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str):
        """Box(-1, 1, (2,), float32): steering, throttle."""
        return self._act_space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a race; returns (observations, infos)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        obs = self.world.reset(int(self._rng.integers(0, 2**31 - 1)))
        self.agents = list(self.possible_agents)
        observations = {a: obs[0, self._slot[a]].copy() for a in self.agents}
        infos = {
            a: common.vehicle_info(self.world.snapshot(), 0, self._slot[a]) for a in self.agents
        }
        if self.render_mode == "human":
            self.render()
        return observations, infos

    def step(self, actions: dict[str, Any]):
        """Apply every live agent's action; returns obs, rewards, terms, truncs, infos."""
        if not self.agents:
            raise RuntimeError("no live agents: call reset() first")
        if not isinstance(actions, dict):
            raise ValueError(
                f"actions must be a dict agent name -> (steer, throttle), got "
                f"{type(actions).__name__}; agents: {self.agents}"
            )
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}; live agents: {self.agents}")
        unknown = [str(a)[:40] for a in actions if a not in self._slot]
        if unknown:
            raise ValueError(
                f"actions for unknown agents {unknown[:5]}; agents: {self.possible_agents}"
            )
        acts = np.zeros((1, len(self.possible_agents), 2))
        for i, a in enumerate(self.possible_agents):
            if a in self.agents:  # an agent that has left may be given an action: unused
                acts[0, i] = common.action_array(actions[a], (2,), f"action of {a!r}")
        res = self.world.step(acts)
        live = list(self.agents)
        obs, rew, term, trunc, infos = {}, {}, {}, {}, {}
        for a in live:
            v = self._slot[a]
            obs[a] = res.observation[0, v].copy()
            rew[a] = float(res.reward[0, v])
            term[a] = bool(res.done[0, v])
            trunc[a] = bool(res.truncated[0]) and not term[a]
            infos[a] = common.vehicle_info(self.world.snapshot(), 0, v, res)
        self.agents = [a for a in live if not (term[a] or trunc[a])]
        if self.render_mode == "human":
            self.render()
        return obs, rew, term, trunc, infos

    def render(self):
        """The top-down frame following the first agent (the replay's drawing): an
        (H, W, 3) uint8 array for ``rgb_array``; ``human`` draws it into a window."""
        follow = self._slot[self.possible_agents[0]]
        fps = round(1.0 / self.cfg.physics.control_dt_s)
        return self._frames.draw(self.render_mode, self.world, follow, fps)

    def close(self) -> None:
        """Close SUMO and any window; safe to call twice."""
        self._frames.close()
        self.world.close()
