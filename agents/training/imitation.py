"""DAgger warm-up: the policy learns the lane-keeping driver's actions from its own states.

Each iteration drives the batched worlds with a mix of expert and policy actions (the
expert's share falls from 1 to 0 over `expert_iterations`), labels every visited state
with the expert's action, and fits the actor's mean to the aggregated labels (MSE).
Executed actions get a little Gaussian noise (`action_noise`, the DART idea) so that the
data also holds the recoveries from small mistakes. With several trainees (one shared
policy) every trainee has its own expert and every one's states are labelled; samples of
a trainee already out (padding until its world resets) are left out. On a scenario that
draws its course per episode (the track zoo), every iteration starts on a newly drawn
course. It stops early once the policy's own episodes end crash-free often enough, and
keeps the iterate whose own episodes were cleanest (DAgger iterates can swing). Only the
actor is trained here; PPO's value function is warmed up afterwards.

A stop request (Ctrl-C, SIGTERM) is honoured within one env step or one minibatch: the
run saves its state (`agents.training.dagger_state`) and returns; called again with the
same state file it continues from that iteration and step. A stop during a fit discards
the unfinished fit and redoes it on resume (it is seeded, so the same fit results); a
stop during collection keeps the data gathered so far, and the worlds restart on resume
(their SUMO state cannot be saved), so a resumed run is repeatable from its state file
but not identical to one that was never stopped.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO

from agents.training.config import ImitationConfig
from agents.training.dagger_state import (
    DaggerProgress,
    DaggerSnapshot,
    load_snapshot,
    save_snapshot,
)
from agents.training.expert import ExpertPanel
from agents.training.vec_env import BatchedVecEnv


@dataclass
class ImitationReport:
    """What the warm-up did."""

    iterations: int
    env_steps: int  # trainee steps driven (all worlds)
    samples: int
    last_loss: float
    last_crash_free: float  # share of the policy's own episodes that ended crash-free
    wall_s: float
    interrupted: bool = False  # stopped on request; the state file holds the rest


def _actor_params(model: PPO) -> list[torch.nn.Parameter]:
    pol = model.policy
    return [*pol.mlp_extractor.policy_net.parameters(), *pol.action_net.parameters()]


def _mean_actions(model: PPO, obs: torch.Tensor) -> torch.Tensor:
    pol = model.policy
    latent = pol.mlp_extractor.forward_actor(pol.extract_features(obs, pol.pi_features_extractor))
    return pol.action_net(latent)


def _clone(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in state.items()}


class _Dagger:
    """One DAgger run: collect, fit, keep the best iterate; can save and restore itself."""

    def __init__(self, model: PPO, env: BatchedVecEnv, cfg: ImitationConfig, seed: int):
        self.model, self.env, self.cfg, self.seed = model, env, cfg, seed
        self.panel = ExpertPanel(env.core.world, env.core.slots)
        self.rng = np.random.default_rng(seed)
        self.opt = torch.optim.Adam(_actor_params(model), lr=cfg.learning_rate)
        self.p = DaggerProgress()
        obs_dim = int(np.prod(env.observation_space.shape))
        self.x0 = np.zeros((0, obs_dim), np.float32)  # aggregated data of finished iterations
        self.y0 = np.zeros((0, 2), np.float32)
        self.xs: list[np.ndarray] = []  # this iteration's data
        self.ys: list[np.ndarray] = []
        self.previous = _clone(model.policy.state_dict())
        self.best: dict[str, torch.Tensor] | None = None
        self.obs: np.ndarray | None = None

    # -- saving ----------------------------------------------------------------------
    def data(self) -> tuple[np.ndarray, np.ndarray]:
        """All data gathered so far (finished iterations, then the current one)."""
        return np.concatenate([self.x0, *self.xs]), np.concatenate([self.y0, *self.ys])

    def snapshot(self, wall_s: float) -> DaggerSnapshot:
        self.p.rng_state = self.rng.bit_generator.state
        self.p.wall_s = wall_s
        x, y = self.data()
        return DaggerSnapshot(
            self.p,
            x,
            y,
            _clone(self.model.policy.state_dict()),
            copy.deepcopy(self.opt.state_dict()),
            self.previous,
            self.best,
        )

    def restore(self, snap: DaggerSnapshot) -> None:
        self.p = snap.progress
        self.p.resumed += 1
        self.rng.bit_generator.state = self.p.rng_state
        self.model.policy.load_state_dict(snap.policy)
        self.opt.load_state_dict(snap.optimizer)
        self.previous, self.best = snap.previous, snap.best
        n_this = self.p.samples_in_iteration
        if n_this is None:  # a file from before shared-policy DAgger: one trainee, no padding
            n_this = self.p.step_in_iteration * self.env.num_envs
        keep = max(0, len(snap.x) - n_this)
        self.x0, self.y0 = snap.x[:keep], snap.y[:keep]
        self.xs, self.ys = [snap.x[keep:]], [snap.y[keep:]]

    # -- the two halves of an iteration -----------------------------------------------
    def beta(self) -> float:
        """The expert's share of the executed actions in the current iteration."""
        if self.cfg.expert_iterations <= 0:
            return 0.0
        return max(0.0, 1.0 - (self.p.iteration - 1) / self.cfg.expert_iterations)

    def collect(self, stop: Callable[[], bool], on_episode: Callable[[dict, int], None]) -> bool:
        """Drive the worlds to the end of this iteration's steps; False if asked to stop."""
        cfg, env, p = self.cfg, self.env, self.p
        beta = self.beta()
        if self.obs is None:
            self.obs = env.reset()
            if self.panel.world is not env.core.world:  # a new course: new worlds
                self.panel = ExpertPanel(env.core.world, env.core.slots)
        while p.step_in_iteration < cfg.steps_per_iteration:
            if stop():
                return False
            expert = self.panel.actions()
            live = env.active.copy()  # padding of trainees already out trains nothing
            self.xs.append(self.obs[live].astype(np.float32))
            self.ys.append(np.clip(expert[live], -1.0, 1.0).astype(np.float32))
            p.samples_in_iteration = (p.samples_in_iteration or 0) + int(live.sum())
            with torch.no_grad():
                mine = _mean_actions(self.model, torch.as_tensor(self.obs)).numpy()
            use_expert = self.rng.random(env.num_envs) < beta
            act = np.where(use_expert[:, None], expert, np.clip(mine, -1.0, 1.0))
            if cfg.action_noise > 0:
                noise = self.rng.normal(0.0, cfg.action_noise, act.shape)
                act = np.clip(act + noise, -1.0, 1.0)
            self.obs, _r, _done, infos = env.step(act)
            p.env_steps += env.num_envs
            p.step_in_iteration += 1
            for info in infos:
                if not info or info.get("inactive"):  # padding's reset: no episode
                    continue
                if "episode" in info:
                    on_episode(info, p.env_steps)
                if beta == 0.0:
                    p.episodes += 1
                    p.clean += info.get("crashes", 0) == 0 and info.get("status") == "finished"
        p.phase = "fit"
        return True

    def fit(self, stop: Callable[[], bool]) -> bool:
        """Fit the actor to the aggregated labels; False (fit undone) if asked to stop."""
        cfg = self.cfg
        x, y = self.data()
        x, y = x[-cfg.max_samples :], y[-cfg.max_samples :]
        self.x0, self.y0, self.xs, self.ys = x, y, [], []
        before_opt, before_loss = copy.deepcopy(self.opt.state_dict()), self.p.loss
        xt, yt = torch.as_tensor(x), torch.as_tensor(y)
        gen = torch.Generator().manual_seed(self.seed + self.p.iteration)
        for _ in range(cfg.epochs):
            perm = torch.randperm(len(xt), generator=gen)
            for i in range(0, len(xt), cfg.batch_size):
                if stop():  # undo the unfinished fit: the resumed run redoes it, seeded
                    self.model.policy.load_state_dict(self.previous)
                    self.opt.load_state_dict(before_opt)
                    self.p.loss = before_loss
                    return False
                j = perm[i : i + cfg.batch_size]
                loss = torch.mean((_mean_actions(self.model, xt[j]) - yt[j]) ** 2)
                self.opt.zero_grad()
                loss.backward()
                self.opt.step()
                self.p.loss = loss.item()
        return True

    def end_iteration(self) -> tuple[float, bool]:
        """Judge and keep the best iterate; (crash-free share, whether to stop early)."""
        p, cfg = self.p, self.cfg
        beta = self.beta()
        crash_free = p.clean / p.episodes if p.episodes else 0.0
        # the data of this iteration judged the weights fitted after the previous one
        better = p.best_crash_free is None or crash_free > p.best_crash_free
        if beta == 0.0 and p.episodes and better:
            p.best_crash_free, self.best = crash_free, self.previous
        self.previous = _clone(self.model.policy.state_dict())
        done = beta == 0.0 and p.episodes >= cfg.min_episodes and crash_free >= cfg.stop_crash_free
        return crash_free, done


def run_dagger(
    model: PPO,
    env: BatchedVecEnv,
    cfg: ImitationConfig,
    seed: int,
    log: Callable[[str], None] = print,
    stop: Callable[[], bool] = lambda: False,
    *,
    state_file: Path | None = None,
    on_episode: Callable[[dict, int], None] = lambda info, steps: None,
    on_iteration: Callable[[dict[str, Any]], None] = lambda row: None,
) -> ImitationReport:
    """Fit the actor of `model` to the expert on the states of `env`'s worlds.

    With `state_file`, the run continues from it when it exists, saves it at the end of
    every iteration and on a stop request, and returns ``interrupted=True`` on a stop.
    `on_episode(info, env_steps)` sees every finished episode, `on_iteration(row)` each
    finished iteration (its step count, expert share, loss, clean share).
    """
    run = _Dagger(model, env, cfg, seed)
    if state_file is not None and state_file.exists():
        run.restore(load_snapshot(state_file))
        log(
            f"  imitation resumed at iteration {run.p.iteration} ({run.p.phase}, step "
            f"{run.p.step_in_iteration}/{cfg.steps_per_iteration}, {run.p.env_steps} env steps)"
        )
    p = run.p
    t0 = time.perf_counter() - p.wall_s  # wall time counts the runs before a resume too
    crash_free = 0.0
    while p.iteration <= cfg.iterations:
        ok = (p.phase == "fit" or run.collect(stop, on_episode)) and run.fit(stop)
        if not ok:
            if state_file is not None:
                save_snapshot(state_file, run.snapshot(time.perf_counter() - t0))
            log(f"  imitation stopped in iteration {p.iteration} ({p.phase}); state saved")
            return ImitationReport(
                p.iteration, p.env_steps, len(run.x0), p.loss, crash_free,
                time.perf_counter() - t0, interrupted=True,
            )  # fmt: skip
        beta = run.beta()
        crash_free, done = run.end_iteration()
        row = {
            "iteration": p.iteration,
            "env_steps": p.env_steps,
            "expert_share": beta,
            "samples": len(run.x0),
            "loss": p.loss,
            "own_episodes": p.episodes,
            "clean_share": crash_free,
        }
        on_iteration(row)
        log(
            f"  imitation {p.iteration}/{cfg.iterations}: expert share {beta:.2f}, "
            f"{len(run.x0)} samples, loss {p.loss:.4f}, own episodes {p.episodes} "
            f"({100 * crash_free:.0f} % clean), {time.perf_counter() - t0:.0f} s"
        )
        p.iteration += 1
        p.phase, p.step_in_iteration, p.episodes, p.clean = "collect", 0, 0, 0
        p.samples_in_iteration = 0
        if env.core.course_per_reset:  # a course drawn per episode: a new one per iteration
            run.obs = None
        if done:
            break
        if state_file is not None and p.iteration <= cfg.iterations:  # survives a kill -9
            save_snapshot(state_file, run.snapshot(time.perf_counter() - t0))
        if p.iteration <= cfg.iterations and stop():  # after the last one: done, not stopped
            log(f"  imitation stopped after iteration {p.iteration - 1}; state saved")
            return ImitationReport(
                p.iteration - 1, p.env_steps, len(run.x0), p.loss, crash_free,
                time.perf_counter() - t0, interrupted=True,
            )  # fmt: skip
    if run.best is not None:
        model.policy.load_state_dict(run.best)
        crash_free = float(p.best_crash_free)
        log(f"  imitation keeps the iterate with {100 * crash_free:.0f} % clean own episodes")
    return ImitationReport(
        p.iteration - 1, p.env_steps, len(run.x0), p.loss, crash_free, time.perf_counter() - t0
    )
