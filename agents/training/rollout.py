"""PPO's rollout collection without SB3's per-step Python, and a buffer that drops padding.

`collect_rollouts` does what stable-baselines3's `OnPolicyAlgorithm.collect_rollouts`
does (same buffer contents, the same callback calls with the same local names, time-limit
bootstrapping), but per step it runs one forward of the actor and critic stacked
(`StackedActorCritic`) for every entry of the VecEnv (B worlds x T trainees), samples
the Gaussian and its log-probability in closed form instead of building a distribution
object, bootstraps all truncated entries in one critic call, and writes the arrays
straight into the buffer. `MaskedRolloutBuffer`
leaves out of the update the samples a multi-trainee env marks as padding
(`BatchedVecEnv.active` False: a trainee already out while its world goes on).
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.type_aliases import RolloutBufferSamples
from stable_baselines3.common.vec_env import VecEnv


class MaskedRolloutBuffer(RolloutBuffer):
    """A `RolloutBuffer` whose minibatches hold only the samples marked active."""

    def reset(self) -> None:
        """Empty the buffer; every sample counts until marked otherwise."""
        super().reset()
        self.active = np.ones((self.buffer_size, self.n_envs), dtype=bool)

    def n_active(self) -> int:
        """Samples that enter the update."""
        return int(self.active.sum())

    def get(self, batch_size: int | None = None) -> Generator[RolloutBufferSamples, None, None]:
        """Shuffled minibatches of the active samples (SB3's own draw when all are)."""
        if self.active.all():
            yield from super().get(batch_size)
            return
        keep = np.flatnonzero(self.active.swapaxes(0, 1).reshape(-1))  # swap_and_flatten order
        if not self.generator_ready:
            for name in ("observations", "actions", "values", "log_probs", "advantages", "returns"):
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
            self.generator_ready = True
        indices = keep[np.random.permutation(len(keep))]
        size = batch_size or len(indices)
        for start in range(0, len(indices), size):
            yield self._get_samples(indices[start : start + size])


def fused_forward(policy: Any, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean action and value of every row (MlpPolicy with flat observations)."""
    ext = policy.mlp_extractor
    mean = policy.action_net(ext.policy_net(obs))
    value = policy.value_net(ext.value_net(obs))
    return mean, value.reshape(-1)


class StackedActorCritic:
    """A snapshot of the actor and critic stacked into one network of batched matmuls:
    each layer is one ``baddbmm`` over both nets (the critic's 1-wide head padded to the
    actor's width), so a step of the collection runs half as many small torch ops.
    Valid while the weights do not change (one rollout); None where the nets differ in
    shape or structure."""

    def __init__(self, weights: list[torch.Tensor], biases: list[torch.Tensor], acts: list):
        self.weights, self.biases, self.acts = weights, biases, acts

    @classmethod
    def of(cls, policy: Any) -> StackedActorCritic | None:
        """Stack `policy`'s nets, or None if they are not two MLPs of the same shape."""
        pi = [*policy.mlp_extractor.policy_net, policy.action_net]
        vf = [*policy.mlp_extractor.value_net, policy.value_net]
        if len(pi) != len(vf):
            return None
        weights: list[torch.Tensor] = []
        biases: list[torch.Tensor] = []
        acts: list[Any] = []
        with torch.no_grad():
            for a, c in zip(pi, vf, strict=True):
                if isinstance(a, torch.nn.Linear) and isinstance(c, torch.nn.Linear):
                    wa, wc = a.weight.T, c.weight.T
                    ba: torch.Tensor = a.bias
                    bc: torch.Tensor = c.bias
                    if wa.shape[0] != wc.shape[0] or wc.shape[1] > wa.shape[1]:
                        return None
                    pad = wa.shape[1] - wc.shape[1]  # only the critic's head is narrower
                    wc = torch.nn.functional.pad(wc, (0, pad))
                    bc = torch.nn.functional.pad(bc, (0, pad))
                    weights.append(torch.stack([wa, wc]).contiguous())
                    biases.append(torch.stack([ba, bc])[:, None, :].contiguous())
                    acts.append(None)
                elif type(a) is type(c) and not list(a.parameters()) and acts and not acts[-1]:
                    acts[-1] = a  # the (parameter-free) activation after that layer
                else:
                    return None
        return cls(weights, biases, acts)

    def __call__(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean action (N, A) and value (N,) of every row."""
        h = obs.expand(2, *obs.shape)
        for w, b, act in zip(self.weights, self.biases, self.acts, strict=True):
            h = torch.baddbmm(b, h, w)
            if act is not None:
                h = act(h)
        return h[0], h[1, :, 0]


def bootstrapped(
    rewards: np.ndarray, dones: np.ndarray, infos: list[dict], forward: Any, gamma: float
) -> np.ndarray:
    """This step's rewards as float32, plus gamma x the critic's value of the terminal
    observation where an episode hit its time limit (SB3 issue #633)."""
    rewards = np.asarray(rewards, dtype=np.float32)
    timeouts = [
        i
        for i in np.flatnonzero(dones)
        if infos[i].get("TimeLimit.truncated", False)
        and infos[i].get("terminal_observation") is not None
    ]
    if timeouts:
        terminal = np.stack([infos[i]["terminal_observation"] for i in timeouts])
        with torch.inference_mode():
            _m, tv = forward(torch.as_tensor(terminal, dtype=torch.float32))
        rewards[timeouts] += gamma * tv.numpy()
    return rewards


def supports_fast_collection(model: Any) -> bool:
    """The fast path covers a Gaussian MlpPolicy on flat observations without gSDE."""
    pol = model.policy
    return (
        not model.use_sde
        and not pol.squash_output
        and isinstance(pol.features_extractor, FlattenExtractor)
        and len(model.observation_space.shape) == 1
        and hasattr(pol, "log_std")
    )


def collect_rollouts(
    model: Any,
    env: VecEnv,
    callback: BaseCallback,
    rollout_buffer: RolloutBuffer,
    n_rollout_steps: int,
) -> bool:
    """Fill `rollout_buffer` with `n_rollout_steps` steps of every entry of `env` (see the
    module docstring); False if the callback stopped the rollout."""
    assert model._last_obs is not None, "No previous observation was provided"
    pol = model.policy
    pol.set_training_mode(False)
    rollout_buffer.reset()
    callback.on_rollout_start()
    n_envs = env.num_envs
    low, high = model.action_space.low, model.action_space.high
    masked = isinstance(rollout_buffer, MaskedRolloutBuffer)
    active = np.array(getattr(env, "active", np.ones(n_envs, dtype=bool)), dtype=bool)
    with torch.no_grad():
        log_std = pol.log_std.detach()
        std = torch.exp(log_std)
        logp_const = float(-log_std.sum() - 0.5 * log_std.numel() * math.log(2.0 * math.pi))
    buf = rollout_buffer
    forward = StackedActorCritic.of(pol) or (lambda obs: fused_forward(pol, obs))
    n_steps = 0
    new_obs, dones = model._last_obs, model._last_episode_starts
    while n_steps < n_rollout_steps:
        with torch.inference_mode():
            obs_tensor = torch.as_tensor(model._last_obs, dtype=torch.float32)
            mean, values = forward(obs_tensor)
            noise = torch.randn_like(mean)
            actions_t = mean + noise * std
            log_probs = logp_const - 0.5 * (noise * noise).sum(dim=1)
        actions = actions_t.numpy()
        clipped_actions = np.clip(actions, low, high)
        new_obs, rewards, dones, infos = env.step(clipped_actions)
        model.num_timesteps += n_envs
        callback.update_locals(locals())
        if not callback.on_step():
            return False
        model._update_info_buffer(infos, dones)
        n_steps += 1
        rewards = bootstrapped(rewards, dones, infos, forward, model.gamma)
        p = buf.pos
        buf.observations[p] = model._last_obs
        buf.actions[p] = actions
        buf.rewards[p] = rewards
        buf.episode_starts[p] = model._last_episode_starts
        buf.values[p] = values.numpy()
        buf.log_probs[p] = log_probs.numpy()
        if masked:
            buf.active[p] = active  # type: ignore[attr-defined]  # MaskedRolloutBuffer
        buf.pos += 1
        buf.full = buf.pos == buf.buffer_size
        model._last_obs = new_obs
        model._last_episode_starts = dones
        if masked:
            active = np.array(getattr(env, "active", active), dtype=bool)
    with torch.inference_mode():
        _m, last_values = forward(torch.as_tensor(new_obs, dtype=torch.float32))
    rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=dones)
    callback.update_locals(locals())
    callback.on_rollout_end()
    return True
