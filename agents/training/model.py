"""The PPO model of the curriculum: SB3 PPO with separate 3 x 256 actor and critic.

`WarmupPPO` trains only the value function during its first updates, so a critic that
starts from scratch can catch up with an actor that comes from imitation before the
actor's gradient depends on it. It collects with `agents.training.rollout` (one fused
forward for all B x T entries, no per-step distribution objects, padding of trainees
already out left out of the update) and may give the update more torch threads than
the collection (`update_threads`: the SUMO core is idle while PPO updates). Weights
move between stages and to disk as `agents.policy_io.PolicyWeights`.
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.policy_io import PolicyWeights
from agents.training.config import PPOConfig
from agents.training.remote_rollout import collect_remote, worker_policy
from agents.training.rollout import MaskedRolloutBuffer, collect_rollouts, supports_fast_collection
from cosim.observation import ObservationLayout

ACTIVATION_FNS = {"silu": torch.nn.SiLU, "tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


class WarmupPPO(PPO):
    """PPO whose first `critic_warmup_updates` calls of train() leave the actor alone,
    and whose actor is pulled back towards an anchor (the imitated policy) after each
    update: `anchor_coef` * mean squared distance of the mean actions on the rollout's
    states (behaviour-regularised PPO: it improves the policy without forgetting how to
    drive)."""

    critic_warmup_updates = 0
    anchor_coef = 0.0
    update_threads = 0  # torch threads of the update (0: as many as the collection)
    fast_collection = True  # False: SB3's own collect_rollouts (the benchmark's baseline)
    remote_collection = True  # False: Ray actors step by step (the benchmark's baseline)
    overlap_rollouts = False  # Ray actors collect rollout k + 1 while the driver trains on k
    _ahead: tuple[int, Any, Any] | None = None  # (rollout index, env, pending) started early
    _anchor: torch.nn.Module | None = None

    def _setup_model(self) -> None:
        """SB3's setup with a rollout buffer that can leave out padding samples."""
        self.rollout_buffer_class = MaskedRolloutBuffer
        super()._setup_model()

    def _excluded_save_params(self) -> list[str]:
        """The buffer class stays out of the zip (a plain `PPO.load` reads it as before), and
        so does a rollout started ahead (the actors' pending results)."""
        return [*super()._excluded_save_params(), "rollout_buffer_class", "_ahead"]

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps) -> bool:
        """The fast collection (`agents.training.rollout`) where it applies, else SB3's;
        worlds in Ray actors collect whole rollouts there (`remote_rollout`)."""
        fast = self.fast_collection and supports_fast_collection(self)
        remote = self._remote_rollout(env, n_rollout_steps) if fast else None
        if remote is None and self.overlap_rollouts:  # never on-policy without a word
            raise ValueError(
                "overlap_rollouts needs worlds in Ray actors that collect whole rollouts "
                "(train --backend ray); this env steps in the process that updates"
            )
        if remote is not None:
            return collect_remote(self, env, remote, callback, rollout_buffer)
        if fast:
            return collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps)
        return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)

    def _remote_rollout(self, env: VecEnv, n_steps: int) -> Any:
        """The rollout of an env whose actors collect it themselves (`RayVecEnv.collect`,
        under any `ScaledReward`s), or None for a local env. With `overlap_rollouts` the
        actors start the next rollout at once, with the weights of now (before this
        rollout's update): one update of policy lag, as APPO's, which PPO's clipped ratio
        to the stored log-probabilities accounts for."""
        scales: list[float] = []
        inner = env
        while isinstance(inner, ScaledReward):
            scales.append(inner.scale)
            inner = inner.venv
        if getattr(inner, "collect", None) is None or not self.remote_collection:
            return None
        policy = worker_policy(self, tuple(reversed(scales)))
        if policy is None:
            return None
        size = max(1, n_steps * env.num_envs)
        rollout = self.num_timesteps // size
        seed = self.seed or 0
        ahead = self._ahead
        if ahead is not None and ahead[:2] == (rollout, inner):
            self._ahead = None
            part = inner.collect_finish(ahead[2])
        else:
            self._drop_ahead()
            part = inner.collect(policy, n_steps, seed, rollout)
        # the next rollout runs only if learn() goes on after this one (SB3's loop condition)
        if self.overlap_rollouts and self.num_timesteps + size < self._total_timesteps:
            pending = inner.collect_start(policy, n_steps, seed, rollout + 1)
            self._ahead = (rollout + 1, inner, pending)
        return part

    def _drop_ahead(self) -> None:
        """Wait for (and drop) a rollout started ahead that will not be trained on, so that
        the actors are idle again (a stop or promotion during the rollout before it)."""
        ahead, self._ahead = self._ahead, None
        if ahead is not None:
            ahead[1].collect_finish(ahead[2])

    def learn(self, *args: Any, **kwargs: Any) -> Any:
        """SB3's learn; a rollout started ahead and not used is dropped at the end (after
        an error too, whose own message is the one raised)."""
        try:
            result = super().learn(*args, **kwargs)
        except BaseException:
            with contextlib.suppress(Exception):  # e.g. the actors died with the error
                self._drop_ahead()
            raise
        self._drop_ahead()
        return result

    def set_anchor(self, source: PPO | None = None) -> None:
        """Freeze a copy of `source`'s actor (default: this model's) as the anchor."""
        pol = (source or self).policy
        self._anchor = copy.deepcopy(
            torch.nn.Sequential(pol.mlp_extractor.policy_net, pol.action_net)
        )
        for p in self._anchor.parameters():
            p.requires_grad_(False)

    def _pull_to_anchor(self) -> None:
        if self._anchor is None or self.anchor_coef <= 0.0:
            return
        pol = self.policy
        for data in self.rollout_buffer.get(self.batch_size):
            obs = data.observations
            mean = pol.action_net(
                pol.mlp_extractor.forward_actor(
                    pol.extract_features(obs, pol.pi_features_extractor)
                )
            )
            with torch.no_grad():
                target = self._anchor(obs)
            loss = self.anchor_coef * torch.mean((mean - target) ** 2)
            pol.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(pol.parameters(), self.max_grad_norm)
            pol.optimizer.step()
        self.logger.record("train/anchor_loss", loss.item())

    def train(self) -> None:
        """One PPO update; during the warm-up only the value net learns."""
        calls = getattr(self, "_train_calls", 0)
        self._train_calls = calls + 1
        frozen = calls < self.critic_warmup_updates
        actor = [
            *self.policy.mlp_extractor.policy_net.parameters(),
            *self.policy.action_net.parameters(),
            self.policy.log_std,
        ]
        for p in actor:
            p.requires_grad_(not frozen)
        threads = torch.get_num_threads()
        if self.update_threads:
            torch.set_num_threads(self.update_threads)
        if isinstance(self.rollout_buffer, MaskedRolloutBuffer):  # padding is left out
            self.logger.record("train/active_samples", self.rollout_buffer.n_active())
        try:
            super().train()
            if not frozen:
                self._pull_to_anchor()
        finally:
            torch.set_num_threads(threads)
            for p in actor:
                p.requires_grad_(True)


class ScaledReward(VecEnvWrapper):
    """The rewards PPO learns from, times a constant `scale` (a fixed value scale: the
    critic fits returns of O(1) instead of O(100)); ``info["episode"]`` and the reward
    terms are left unscaled, so logs and curves read in the scenario's units."""

    def __init__(self, venv: VecEnv, scale: float):
        super().__init__(venv)
        self.scale = float(scale)

    def reset(self) -> np.ndarray:
        """Reset the wrapped env."""
        return self.venv.reset()

    def step_wait(self):
        """Step the wrapped env; rewards scaled."""
        obs, rew, done, infos = self.venv.step_wait()
        return obs, rew * self.scale, done, infos


def linear_schedule(start: float):
    """Learning rate falling linearly to 0 over the learn() call (ML-Agents: linear)."""

    def rate(progress_remaining: float) -> float:
        return start * progress_remaining

    return rate


def make_model(env: VecEnv, cfg: PPOConfig, seed: int, tensorboard_dir: Path | None) -> WarmupPPO:
    """A fresh PPO model on `env` with the curriculum's settings."""
    torch.set_num_threads(cfg.torch_threads)
    model = WarmupPPO(
        "MlpPolicy",
        env,
        learning_rate=linear_schedule(cfg.learning_rate),
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        target_kl=cfg.target_kl,
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=str(tensorboard_dir) if tensorboard_dir else None,
        policy_kwargs={
            "net_arch": {"pi": list(cfg.hidden), "vf": list(cfg.hidden)},
            "activation_fn": ACTIVATION_FNS[cfg.activation],
            "log_std_init": cfg.log_std_init,
            # SB3's Adam (eps 1e-5) in torch's fused CPU kernel: one call per step instead
            # of a loop over the parameters (about 8 % of the update here)
            "optimizer_kwargs": {"eps": 1e-5, "fused": True},
        },
    )
    model.critic_warmup_updates = cfg.critic_warmup_updates
    model.anchor_coef = cfg.anchor_coef
    model.update_threads = cfg.update_threads
    model.overlap_rollouts = cfg.overlap_rollouts
    return model


def _linears(module: torch.nn.Module) -> list[torch.nn.Linear]:
    return [m for m in module.modules() if isinstance(m, torch.nn.Linear)]


def export_weights(model: PPO, activation: str) -> PolicyWeights:
    """The model's actor and critic as numpy arrays (W stored as (in, out))."""
    pol = model.policy

    def layers(mods: list[torch.nn.Linear]) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        return tuple(
            (
                m.weight.detach().numpy().T.astype(np.float32).copy(),
                m.bias.detach().numpy().astype(np.float32).copy(),
            )
            for m in mods
        )

    pi = layers([*_linears(pol.mlp_extractor.policy_net), pol.action_net])
    vf = layers([*_linears(pol.mlp_extractor.value_net), pol.value_net])
    log_std = pol.log_std.detach().numpy().astype(np.float32).copy()
    return PolicyWeights(pi, vf, log_std, activation)


def import_weights(model: PPO, weights: PolicyWeights) -> None:
    """Load actor (and critic, if present) weights into the model (transfer learning)."""
    pol = model.policy
    targets = [
        ([*_linears(pol.mlp_extractor.policy_net), pol.action_net], weights.pi),
        ([*_linears(pol.mlp_extractor.value_net), pol.value_net], weights.vf),
    ]
    with torch.no_grad():
        for mods, layers in targets:
            if not layers:
                continue
            if len(mods) != len(layers):
                raise ValueError(f"the weights have {len(layers)} layers, the model {len(mods)}")
            for m, (w, b) in zip(mods, layers, strict=True):
                if m.weight.shape != (w.shape[1], w.shape[0]):
                    raise ValueError(f"layer shape {tuple(m.weight.shape)} != {w.T.shape}")
                m.weight.copy_(torch.as_tensor(w.T))
                m.bias.copy_(torch.as_tensor(b))
        pol.log_std.copy_(torch.as_tensor(weights.log_std))


def set_log_std(model: PPO, log_std: float) -> None:
    """Set every action dimension's log std of the Gaussian policy to `log_std`."""
    with torch.no_grad():
        model.policy.log_std.fill_(float(log_std))


def silence_inputs(weights: PolicyWeights, rows: Sequence[int]) -> PolicyWeights:
    """`weights` with the first-layer weights of observation entries `rows` set to 0 in the
    actor and the critic: those inputs then change nothing until PPO learns to use them."""
    if not rows:
        return weights
    idx = np.asarray(rows, dtype=np.int64)

    def silenced(layers: tuple) -> tuple:
        if not layers:
            return layers
        (w, b), rest = layers[0], layers[1:]
        w = np.array(w, copy=True)
        w[idx] = 0.0
        return ((w, b), *rest)

    return replace(weights, pi=silenced(weights.pi), vf=silenced(weights.vf))


def input_rows(layout: ObservationLayout, blocks: Sequence[str]) -> list[int]:
    """Observation entries of the named blocks: 'lane_flag', 'partner' (every slot)."""
    rows: list[int] = []
    if "lane_flag" in blocks:
        rows.append(layout.own_dim)
    if "partner" in blocks:
        rows += list(range(layout.slot_start(0), layout.dim))
    return rows
