"""A stable-baselines3 `VecEnv` whose worlds live in Ray actors (`train --backend ray`).

libsumo allows one simulation per process, so each actor is its own process holding one
`BatchedVecEnv` (its own SUMO with B worlds); `n_worlds` are split over `workers` actors
and PPO learns in the driver as usual. `step_async` sends each actor its slice of the
actions, `step_wait` gathers observations, rewards, dones and infos in actor order, so
the env is the concatenation of the actors' batches. Worker 0 uses the env seed itself
(one worker gives exactly the local env); worker i > 0 a seed derived from it. Ray
setup follows `agents.evaluation.ray_backend` (a local instance unless an address is
given or RAY_ADDRESS is set). Every node needs coopdrive installed and the scenario and
policy paths readable.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from agents.evaluation.ray_backend import import_ray
from cosim.envs.batched import trainee_names
from cosim.envs.course_groups import split_worlds
from cosim.errors import CoopDriveError

CLOSE_TIMEOUT_S = 10.0  # an actor that does not close SUMO within this is killed anyway


class RayWorkerError(CoopDriveError):
    """A Ray actor of the env failed or died (exit 1: a failure, not bad input)."""

    exit_status = 1


def worker_seed(seed: int, index: int) -> int:
    """The env seed of worker `index` (worker 0: `seed` itself)."""
    if index == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), index]).generate_state(1)[0] % (2**31 - 1))


class WorldsWorker:
    """Ray actor body: one `BatchedVecEnv` (one SUMO) in the actor's process."""

    def __init__(
        self,
        scenario: str,
        partners: dict[str, str],
        n_worlds: int,
        trainee: str | Sequence[str],
        seed: int,
    ):
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
        from agents.training.evaluation import with_policies
        from agents.training.remote_rollout import WorkerState
        from agents.training.vec_env import BatchedVecEnv
        from cosim.scenario.loader import load_scenario

        cfg = with_policies(load_scenario(scenario), {k: Path(v) for k, v in partners.items()})
        self.env = BatchedVecEnv(cfg, n_worlds, trainee, seed=seed)
        self.state = WorkerState(self.env)

    def describe(self) -> tuple[int, Any, Any]:
        """Process id, observation space, action space."""
        return os.getpid(), self.env.observation_space, self.env.action_space

    def reset(self) -> np.ndarray:
        return self.state.reset()

    def step(self, actions: np.ndarray) -> tuple:
        """The env's step and which entries are real (`BatchedVecEnv.active`)."""
        return (*self.state.step(actions), self.state.active.copy())

    def collect(self, policy: Any, n_steps: int, seed: int) -> Any:
        """A whole rollout of this actor's worlds (`agents.training.remote_rollout`)."""
        return self.state.collect(policy, n_steps, seed)

    def seed(self, seed: int) -> None:
        self.env.seed(seed)

    def get_attr(self, name: str) -> Any:
        return self.env.get_attr(name, [0])[0]

    def set_attr(self, name: str, value: Any) -> None:
        self.env.set_attr(name, value)

    def env_method(self, name: str, args: tuple, kwargs: dict) -> Any:
        return self.env.env_method(name, *args, indices=[0], **kwargs)[0]

    def close(self) -> None:
        self.env.close()


class RayVecEnv(VecEnv):
    """`n_worlds` worlds of `scenario` split over `workers` Ray actors, one SUMO each."""

    def __init__(
        self,
        scenario: str | Path,
        n_worlds: int,
        trainee: str | Sequence[str],
        *,
        workers: int,
        seed: int = 0,
        partners: dict[str, Path] | None = None,
        address: str | None = None,
    ):
        self.ray = ray = import_ray()
        self.sizes = split_worlds(n_worlds, workers, "workers")
        address = address or os.environ.get("RAY_ADDRESS") or None
        self._own = not ray.is_initialized()
        if self._own:
            try:
                ray.init(address=address, num_cpus=workers if address is None else None,
                         include_dashboard=False, log_to_driver=False)  # fmt: skip
            except (ConnectionError, RuntimeError, ValueError) as err:
                raise CoopDriveError(f"--ray-address {address}: cannot join the Ray cluster "
                                     f"({' '.join(str(err).split())[:200]})") from None  # fmt: skip
        remote = ray.remote(num_cpus=1, max_restarts=0)(WorldsWorker)
        parts = {k: str(Path(v).resolve()) for k, v in (partners or {}).items()}
        self.actors: list[Any] = []
        self._refs: list[Any] | None = None
        try:
            self.actors = [
                remote.remote(
                    str(Path(scenario).resolve()), parts, b, trainee, worker_seed(seed, i)
                )
                for i, b in enumerate(self.sizes)
            ]
            described = self._gather([a.describe.remote() for a in self.actors])
        except BaseException:
            self.close()
            raise
        self.pids = [d[0] for d in described]
        n_trainees = len(trainee_names(trainee))  # each world gives one entry per trainee
        self.bounds = np.cumsum([0, *self.sizes]) * n_trainees
        self.active = np.ones(n_worlds * n_trainees, dtype=bool)
        super().__init__(n_worlds * n_trainees, described[0][1], described[0][2])

    # -- the VecEnv API ----------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Reset every actor's worlds."""
        self.active[:] = True
        return np.concatenate(self._gather([a.reset.remote() for a in self.actors]))

    def step_async(self, actions: np.ndarray) -> None:
        """Send each actor its slice of the actions (n_worlds, 2)."""
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"expected {self.num_envs} actions, got {actions.shape[0]}")
        b = self.bounds
        self._refs = [a.step.remote(actions[b[i] : b[i + 1]]) for i, a in enumerate(self.actors)]

    def step_wait(self):
        """Gather every actor's step (worlds that end are reset at once, SB3 semantics)."""
        if self._refs is None:
            raise RuntimeError("step_async() must come before step_wait()")
        refs, self._refs = self._refs, None
        parts = self._gather(refs)
        obs = np.concatenate([p[0] for p in parts])
        rew = np.concatenate([p[1] for p in parts])
        done = np.concatenate([p[2] for p in parts])
        infos = [info for p in parts for info in p[3]]
        self.active = np.concatenate([p[4] for p in parts])
        return obs, rew, done, infos

    def collect(self, policy: Any, n_steps: int, seed: int, rollout: int) -> Any:
        """Every actor runs `n_steps` steps of its worlds with `policy` (a
        `remote_rollout.WorkerPolicy`); their `RolloutPart`s joined in actor order."""
        return self.collect_finish(self.collect_start(policy, n_steps, seed, rollout))

    def collect_start(self, policy: Any, n_steps: int, seed: int, rollout: int) -> list[Any]:
        """Start `collect` in every actor and return at once (the actors' pending results):
        the driver may update the policy meanwhile (`[ppo] overlap_rollouts`)."""
        from agents.training.remote_rollout import rollout_seed

        ref = self.ray.put(policy)  # a snapshot: later updates do not reach this rollout
        return [a.collect.remote(ref, n_steps, rollout_seed(seed, rollout, i))
                for i, a in enumerate(self.actors)]  # fmt: skip

    def collect_finish(self, pending: list[Any]) -> Any:
        """Wait for a started `collect` and join its parts in actor order."""
        from agents.training.remote_rollout import RolloutPart

        joined = RolloutPart.join(self._gather(pending))
        self.active = joined.last_active.copy()  # as after the last step
        return joined

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed the next reset of every actor (worker i: `worker_seed(seed, i)`)."""
        if seed is None:
            return [None] * self.num_envs
        seeds = [worker_seed(seed, i) for i in range(len(self.actors))]
        self._gather([a.seed.remote(s) for a, s in zip(self.actors, seeds, strict=True)])
        per_world = self.num_envs // sum(self.sizes)
        return [s for s, b in zip(seeds, self.sizes, strict=True) for _ in range(b * per_world)]

    def close(self) -> None:
        """Close every actor's SUMO, kill the actors, and stop Ray if this env started it;
        safe to call twice."""
        actors, self.actors = self.actors, []
        if actors:
            refs = [a.close.remote() for a in actors]
            with contextlib.suppress(Exception):  # dead actors: killed below anyway
                self.ray.wait(refs, num_returns=len(refs), timeout=CLOSE_TIMEOUT_S)
            for a in actors:
                self.ray.kill(a, no_restart=True)
        if self._own and self.ray.is_initialized():
            self.ray.shutdown()
        self._own = False

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """An attribute of each requested world's batched core."""
        return [self._gather([self._actor(i).get_attr.remote(attr_name)])[0]
                for i in self._get_indices(indices)]  # fmt: skip

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of every actor's batched core."""
        self._gather([a.set_attr.remote(attr_name, value) for a in self.actors])

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of each requested world's batched core."""
        return [self._gather([self._actor(i).env_method.remote(method_name, method_args,
                                                               method_kwargs)])[0]
                for i in self._get_indices(indices)]  # fmt: skip

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No gym wrappers inside: always False."""
        return [False] * len(self._get_indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering."""
        return [None] * self.num_envs

    # -- helpers -----------------------------------------------------------------------------
    def _actor(self, world: int) -> Any:
        return self.actors[int(np.searchsorted(self.bounds, world, side="right")) - 1]

    def _gather(self, refs: list[Any]) -> list[Any]:
        """`ray.get(refs)`; a failed actor closes the env and raises a one-line error."""
        try:
            return self.ray.get(refs)
        except self.ray.exceptions.RayError as err:
            self.close()
            cause = getattr(err, "cause", None) or err
            first = " ".join(str(cause).split())[:300]
            raise RayWorkerError(f"Ray worker failed ({type(err).__name__}): {first}") from None
