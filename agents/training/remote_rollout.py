"""PPO rollouts collected where the worlds are (`train --backend ray`), not step by step.

With the worlds in Ray actors, a step of `RayVecEnv` costs a round trip to every actor,
more than the step itself on a small machine. Here each actor runs a whole rollout of its
worlds with a copy of the policy (`WorkerState.collect`: the loop of
`agents.training.rollout.collect_rollouts`, the same forward, sample, clip, time-limit
bootstrap and buffer rows) and sends the arrays back once; `collect_remote` then replays
the steps' callbacks in the driver (step counts, episode logs, evaluations, stop
requests) and fills SB3's buffer. Each worker draws its action noise from its own torch
generator, seeded from the model's seed, the rollout's index and the worker's index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from agents.training.rollout import MaskedRolloutBuffer, StackedActorCritic, bootstrapped

ROWS = ("observations", "actions", "rewards", "episode_starts", "values", "log_probs",
        "active", "dones")  # fmt: skip  # RolloutPart's (T, n, ...) arrays


@dataclass
class RolloutPart:
    """One worker's rollout: (T, n, ...) buffer rows of its n entries, the infos and dones
    of every step, and what the next rollout starts from."""

    observations: np.ndarray  # (T, n, D) float32
    actions: np.ndarray  # (T, n, A) the unclipped Gaussian samples
    rewards: np.ndarray  # (T, n) float32, scaled, time limits bootstrapped
    episode_starts: np.ndarray  # (T, n)
    values: np.ndarray  # (T, n)
    log_probs: np.ndarray  # (T, n)
    active: np.ndarray  # (T, n) bool
    dones: np.ndarray  # (T, n) bool
    infos: list[list[dict]]  # T lists of n info dicts
    last_obs: np.ndarray  # (n, D) the observation after the last step
    last_values: np.ndarray  # (n,) the critic's value of it
    last_active: np.ndarray  # (n,) which entries are real after the last step

    @staticmethod
    def join(parts: list[RolloutPart]) -> RolloutPart:
        """The parts of several workers side by side (entries in worker order)."""
        cat = {name: np.concatenate([getattr(p, name) for p in parts], axis=1) for name in ROWS}
        infos = [[i for p in parts for i in p.infos[t]] for t in range(len(parts[0].infos))]
        return RolloutPart(
            **cat,
            infos=infos,
            last_obs=np.concatenate([p.last_obs for p in parts]),
            last_values=np.concatenate([p.last_values for p in parts]),
            last_active=np.concatenate([p.last_active for p in parts]),
        )


@dataclass
class WorkerPolicy:
    """What a worker needs of the policy for one rollout (sent with it)."""

    net: StackedActorCritic
    log_std: torch.Tensor
    low: np.ndarray
    high: np.ndarray
    gamma: float
    reward_scales: tuple[float, ...]  # the driver's ScaledReward wrappers, inner first


def rollout_seed(seed: int, rollout: int, worker: int) -> int:
    """The torch seed of worker `worker`'s action noise in rollout number `rollout`."""
    return int(np.random.SeedSequence([int(seed), int(rollout), int(worker)]).generate_state(1)[0])


class WorkerState:
    """What a worker keeps between rollouts: its last observation, episode starts and
    which entries are real (`BatchedVecEnv.active`)."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.obs: np.ndarray | None = None
        self.starts = np.ones(env.num_envs, dtype=bool)
        self.active = np.ones(env.num_envs, dtype=bool)

    def reset(self) -> np.ndarray:
        """Reset the worlds (a new learn() call)."""
        self.obs = self.env.reset()
        self.starts = np.ones(self.env.num_envs, dtype=bool)
        self.active = np.array(getattr(self.env, "active", self.active), dtype=bool)
        return self.obs

    def step(self, actions: np.ndarray) -> tuple:
        """One env step; the state follows it (observation, episode starts, real entries)."""
        obs, rewards, dones, infos = self.env.step(actions)
        self.obs, self.starts = obs, np.asarray(dones, dtype=bool)
        self.active = np.array(getattr(self.env, "active", self.active), dtype=bool)
        return obs, rewards, dones, infos

    def collect(self, policy: WorkerPolicy, n_steps: int, seed: int) -> RolloutPart:
        """Run `n_steps` steps of every entry with `policy` (see the module docstring)."""
        if self.obs is None:
            self.reset()
        assert self.obs is not None
        gen = torch.Generator().manual_seed(seed)
        with torch.no_grad():
            std = torch.exp(policy.log_std)
            logp_const = float(
                -policy.log_std.sum() - 0.5 * policy.log_std.numel() * math.log(2.0 * math.pi)
            )
        rows: dict[str, list[np.ndarray]] = {k: [] for k in ROWS}
        infos_all: list[list[dict]] = []
        forward = policy.net
        for _ in range(n_steps):
            with torch.inference_mode():
                mean, values = forward(torch.as_tensor(self.obs, dtype=torch.float32))
                noise = torch.randn(mean.shape, generator=gen)
                actions_t = mean + noise * std
                log_probs = logp_const - 0.5 * (noise * noise).sum(dim=1)
            actions = actions_t.numpy()
            obs, starts, active = self.obs, self.starts, self.active  # this step's rows
            _new, rewards, dones, infos = self.step(np.clip(actions, policy.low, policy.high))
            for scale in policy.reward_scales:  # as the wrappers would, one after the other
                rewards = rewards * scale
            rewards = bootstrapped(rewards, dones, infos, forward, policy.gamma)
            for key, value in (("observations", obs), ("actions", actions),
                               ("rewards", rewards), ("episode_starts", starts),
                               ("values", values.numpy()), ("log_probs", log_probs.numpy()),
                               ("active", active), ("dones", dones)):  # fmt: skip
                rows[key].append(np.array(value))
            infos_all.append(list(infos))
        with torch.inference_mode():
            _m, last = forward(torch.as_tensor(self.obs, dtype=torch.float32))
        stacked = {k: np.stack(v) for k, v in rows.items()}
        return RolloutPart(
            **stacked,
            infos=infos_all,
            last_obs=np.array(self.obs),
            last_values=last.numpy(),
            last_active=self.active.copy(),
        )


def worker_policy(model: Any, reward_scales: tuple[float, ...]) -> WorkerPolicy | None:
    """The policy snapshot workers collect with; None where the fast path does not apply
    (the actor and critic cannot be stacked)."""
    pol = model.policy
    net = StackedActorCritic.of(pol)
    if net is None:
        return None
    return WorkerPolicy(
        net=net,
        log_std=pol.log_std.detach().clone(),
        low=model.action_space.low,
        high=model.action_space.high,
        gamma=float(model.gamma),
        reward_scales=tuple(float(s) for s in reward_scales),
    )


def collect_remote(
    model: Any,
    env: VecEnv,
    part: RolloutPart,
    callback: BaseCallback,
    rollout_buffer: Any,
) -> bool:
    """Replay the steps of `part` (every worker's rollout, joined) through `callback` as
    `collect_rollouts` would have called it, then fill `rollout_buffer`; False if the
    callback stopped the rollout (the part is then dropped, as a local stop drops the rest
    of its rollout)."""
    pol = model.policy
    pol.set_training_mode(False)
    rollout_buffer.reset()
    callback.on_rollout_start()
    n_steps, n_envs = part.rewards.shape
    for t in range(n_steps):
        infos, dones = part.infos[t], part.dones[t]
        model.num_timesteps += n_envs
        callback.update_locals({"infos": infos, "dones": dones, "env": env})
        if not callback.on_step():
            return False
        model._update_info_buffer(infos, dones)
    buf = rollout_buffer
    buf.observations[:] = part.observations.reshape(buf.observations.shape)
    buf.actions[:] = part.actions.reshape(buf.actions.shape)
    buf.rewards[:] = part.rewards
    buf.episode_starts[:] = part.episode_starts
    buf.values[:] = part.values
    buf.log_probs[:] = part.log_probs
    if isinstance(buf, MaskedRolloutBuffer):
        buf.active[:] = part.active
    buf.pos, buf.full = n_steps, True
    model._last_obs = part.last_obs
    model._last_episode_starts = part.dones[-1]
    buf.compute_returns_and_advantage(
        last_values=torch.as_tensor(part.last_values), dones=part.dones[-1]
    )
    callback.update_locals({"infos": part.infos[-1], "dones": part.dones[-1], "env": env})
    callback.on_rollout_end()
    return True
