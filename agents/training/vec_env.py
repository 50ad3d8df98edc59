"""stable-baselines3 `VecEnv` over B batched worlds in this process (one SUMO).

libsumo allows one simulation per process, and measured here PPO runs faster with many
in-process envs than with SubprocVecEnv on 2 cores; `BatchedVecEnv` hosts B worlds of
one scenario in one SUMO simulation (each on its own copy of the network). With several
trainees (one shared policy) the env has B x T entries, world-major; `active` says which
of the observations just returned belong to a trainee still racing (see
`cosim.envs.batched`). Episode statistics are reported in ``info["episode"]`` like
SB3's Monitor (do not wrap it in VecMonitor as well).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from cosim.envs.batched import BatchedCore
from cosim.envs.common import as_config
from cosim.envs.course_groups import CourseGroupsCore
from cosim.scenario.schema import ScenarioConfig


class BatchedVecEnv(VecEnv):
    """`n_worlds` worlds x the trainees in one process and one SUMO; one entry per trainee
    of each world."""

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig,
        n_worlds: int,
        trainee: str | Sequence[str],
        seed: int = 0,
        *,
        course_index: int = 0,
    ):
        cfg = as_config(scenario)
        gen = cfg.track.generator
        groups = min(n_worlds, gen.courses_at_once) if gen is not None and gen.seed is None else 1
        if groups > 1:  # worlds on several courses at once: one process (SUMO) per course
            self.core: Any = CourseGroupsCore(
                cfg, n_worlds, trainee, groups=groups, course_index=course_index
            )
        else:
            self.core = BatchedCore(cfg, n_worlds, trainee, course_index=course_index)
        super().__init__(
            self.core.n_entries, self.core.observation_space, self.core.action_space
        )
        self._seed = int(seed)
        self._actions: np.ndarray | None = None
        self._started = False

    def reset(self) -> np.ndarray:
        """Reset every world; SUMO restarts with a seed drawn from the env seed."""
        obs = self.core.reset(self._seed)
        self._seed = int(np.random.default_rng(self._seed).integers(0, 2**31 - 1))
        self._started = True
        return obs

    @property
    def active(self) -> np.ndarray:
        """(num_envs,) bool: which entries of the last observations are real (a trainee
        racing), not padding of a trainee already out while its world goes on."""
        return self.core.active

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (B x T, 2) for `step_wait`."""
        self._actions = np.asarray(actions, dtype=np.float64)

    def step_wait(self):
        """Step every world once; worlds that end are reset at once (SB3 semantics)."""
        if self._actions is None:
            raise RuntimeError("step_async() must come before step_wait()")
        obs, rew, done, infos = self.core.step(self._actions)
        self._actions = None
        return obs, rew, done, infos

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed for the next reset (the whole batch shares one SUMO and one RNG)."""
        if seed is not None:
            self._seed = int(seed)
        return [self._seed] * self.num_envs

    def close(self) -> None:
        """Close SUMO; safe to call twice."""
        self.core.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attributes of the batched core (the same object for every world)."""
        return [getattr(self.core, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the batched core."""
        setattr(self.core, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of the batched core once (it serves every index) and return its
        result for each requested index."""
        result = getattr(self.core, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No gym wrappers inside: always False."""
        return [False] * len(self._get_indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering from the batch."""
        return [None] * self.num_envs
