"""`[ppo] reward_scale`: PPO learns from reward * scale while the episode logs keep the
scenario's units; the default (1) changes nothing; out-of-range values are refused."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from conftest import REPO
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.training.config import PPOConfig, load_curriculum
from agents.training.model import ScaledReward
from cosim.errors import ConfigError


class _Constant(gym.Env):
    """Reward 100 per step, episode of 3 steps, the Monitor-like info at the end."""

    observation_space = gym.spaces.Box(-1, 1, (2,))
    action_space = gym.spaces.Box(-1, 1, (2,))

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.t += 1
        done = self.t == 3
        info = {"episode": {"r": 300.0, "l": 3}} if done else {}
        return np.zeros(2, np.float32), 100.0, done, False, info


def test_rewards_are_scaled_and_the_episode_info_is_not() -> None:
    env = ScaledReward(DummyVecEnv([_Constant, _Constant]), 0.1)
    env.reset()
    for _ in range(3):
        _, rew, done, infos = env.step(np.zeros((2, 2), np.float32))
        np.testing.assert_allclose(rew, [10.0, 10.0])
    assert done.all() and infos[0]["episode"]["r"] == 300.0


def test_default_is_one_and_bad_values_are_refused(tmp_path) -> None:
    assert PPOConfig().reward_scale == 1.0
    assert load_curriculum(REPO / "scenarios" / "curriculum.toml").ppo.reward_scale == 1.0
    text = (REPO / "scenarios" / "curriculum_pure_ppo_stage1.toml").read_text()
    for bad in ("0", "-1", "2"):
        path = tmp_path / "c.toml"
        path.write_text(re.sub(r"reward_scale = [0-9.]+", f"reward_scale = {bad}", text))
        with pytest.raises(ConfigError, match=re.escape("reward_scale")):
            load_curriculum(path)
