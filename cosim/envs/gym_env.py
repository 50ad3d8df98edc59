"""Gymnasium environment: one trainee; every other vehicle is driven by its named driver.

An episode is one race of the trainee from the start line: it terminates when the
trainee reaches the finish (or crashes, with ``[episode] end_on_crash``) and is
truncated at the time limit. Each reset restarts SUMO with a seed drawn from the
env's RNG, so ``reset(seed=s)`` fixes the whole episode (SUMO included).

libsumo runs one simulation per process: use one of these per process (SubprocVecEnv,
or the batched VecEnv, for many; DummyVecEnv / ``make_vec_env`` with several envs cannot
work). A second env that resets in the same process takes the simulation over: the first
is closed and says so if it is stepped again (its own reset takes it back). That is what
lets Gymnasium's ``check_env`` make its extra envs from the spec.

A scenario that draws its course (``[track] generator`` with seeds or zoo) drives course
``course_index``'s pick (``draw = "world"``: pass each env its rank) or a new course at
every reset (``draw = "episode"``: the world is rebuilt on it).
"""

from __future__ import annotations

import weakref
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec

from cosim.drivers import AGENT
from cosim.envs import common
from cosim.envs.registration import ENTRY_POINT, GENERIC_ID
from cosim.scenario.schema import ScenarioConfig
from cosim.scene.courses import episode_course_seed, is_distribution, with_course, world_course_seed
from cosim.world.batch import WorldBatch

_owner: weakref.ref | None = None  # the env whose world holds this process's SUMO


def _claim(env: CoopDriveEnv) -> None:
    """Make `env` the holder of the process's simulation, closing another env's."""
    global _owner
    other = _owner() if _owner is not None else None
    if other is not None and other is not env:
        other.world.close()
        other._over = True
        other._taken_over = True
    _owner = weakref.ref(env)


class CoopDriveEnv(gym.Env):
    """One AV learns; the rest of the scenario drives itself (frozen policies, scripts)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig,
        trainee: str | None = None,
        *,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 480),
        course_index: int = 0,
    ):
        cfg = common.as_config(scenario)
        self._course_cfg = cfg if is_distribution(cfg) else None  # draws its course
        if self._course_cfg is not None and cfg.track.generator.draw == "world":
            cfg = with_course(cfg, world_course_seed(cfg, course_index))
        if trainee is None:
            agents = [v.name for v in cfg.vehicles if v.driver == AGENT]
            trainee = agents[0] if agents else cfg.vehicles[0].name
        if trainee not in cfg.vehicle_names:
            raise ValueError(f"trainee {trainee!r} is not a vehicle of the scenario {cfg.name}")
        others = [v.name for v in cfg.vehicles if v.driver == AGENT and v.name != trainee]
        if others:
            raise ValueError(
                f"vehicles {others} have driver 'agent' too; this env trains one vehicle "
                "(use CoopDriveParallelEnv for several)"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not supported; use one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.cfg = cfg
        self.trainee = trainee
        self.render_mode = render_mode
        self.world = WorldBatch(cfg, 1, agents=(trainee,))
        self.slot = cfg.vehicle_names.index(trainee)
        self.observation_space = common.observation_space(self.world.snapshot().obs_dim)
        self.action_space = common.action_space()
        self._over = True
        self._taken_over = False
        self._frames = common.EnvFrames(render_size)
        self.metadata = dict(self.metadata, render_fps=round(1.0 / cfg.physics.control_dt_s))
        if not isinstance(scenario, ScenarioConfig):  # gym.make replaces it with its own
            self.spec = EnvSpec(
                id=GENERIC_ID,
                entry_point=ENTRY_POINT,
                kwargs={"scenario": str(scenario), "trainee": trainee, "render_mode": render_mode},
            )

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a new race; returns (observation, info)."""
        super().reset(seed=seed)
        _claim(self)
        self._taken_over = False
        world_seed = int(self.np_random.integers(0, 2**31 - 1))
        if self._course_cfg is not None and self._course_cfg.track.generator.draw == "episode":
            self._switch_course(np.random.default_rng(world_seed))
        obs = self.world.reset(world_seed)
        self._over = False
        if self.render_mode == "human":
            self.render()
        return obs[0, self.slot].copy(), common.vehicle_info(self.world.snapshot(), 0, self.slot)

    def _switch_course(self, rng: np.random.Generator) -> None:
        """Rebuild the world on a course drawn from `rng` (if it is not the current one)."""
        cfg = with_course(self._course_cfg, episode_course_seed(self._course_cfg, rng))
        if cfg.track.net != self.cfg.track.net:
            self.world.close()
            self.cfg = cfg
            self.world = WorldBatch(cfg, 1, agents=(self.trainee,))

    def step(self, action):
        """Apply (steer, throttle); returns obs, reward, terminated, truncated, info."""
        if self._over:
            if self._taken_over:
                raise RuntimeError(
                    "another CoopDriveEnv reset in this process and took over SUMO (libsumo "
                    "runs one simulation per process): call reset() again, or use one env per "
                    "process (SubprocVecEnv) or BatchedVecEnv"
                )
            raise RuntimeError("the episode is over: call reset() first")
        act = common.action_array(action, (2,), f"action of {self.trainee!r}").reshape(1, 1, 2)
        res = self.world.step(act)
        terminated = bool(res.done[0, self.slot])
        truncated = bool(res.truncated[0]) and not terminated
        self._over = terminated or truncated or bool(res.over[0])
        info = common.vehicle_info(self.world.snapshot(), 0, self.slot, res)
        obs = res.observation[0, self.slot].copy()
        if self.render_mode == "human":
            self.render()
        return obs, float(res.reward[0, self.slot]), terminated, truncated, info

    def render(self):
        """The top-down frame following the trainee: an (H, W, 3) uint8 array for
        ``rgb_array``; ``human`` draws it into a window at the control rate."""
        fps = self.metadata["render_fps"]
        return self._frames.draw(self.render_mode, self.world, self.slot, fps)

    def close(self) -> None:
        """Close SUMO and any window; safe to call twice."""
        self._frames.close()
        self.world.close()
