"""`start_log_std`: a stage may restart the policy's action noise (fine-tuning beside
another car wants less noise than learning from nothing); the loader bounds it."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch
from stable_baselines3 import PPO

from agents.training.model import set_log_std


def test_set_log_std_sets_every_action_dimension() -> None:
    model = PPO("MlpPolicy", gym.make("Pendulum-v1"), n_steps=64, batch_size=32, seed=0)
    set_log_std(model, -1.5)
    assert torch.all(model.policy.log_std == -1.5)
    dist = model.policy.get_distribution(torch.zeros(1, 3))
    assert torch.allclose(dist.distribution.stddev, torch.exp(torch.tensor(-1.5)))


@pytest.mark.parametrize(("value", "ok"), [("-1.6", True), ("-7", False), ("2", False)])
def test_the_curriculum_bounds_it(tmp_path, value: str, ok: bool) -> None:
    from conftest import REPO

    from agents.training.config import load_curriculum
    from cosim.errors import ConfigError

    text = (REPO / "scenarios" / "curriculum_pure_ppo_shaped.toml").read_text()
    text = text.replace('name = "stage3"\n', f'name = "stage3"\nstart_log_std = {value}\n', 1)
    text = text.replace('scenario = "', f'scenario = "{REPO}/scenarios/')
    (tmp_path / "c.toml").write_text(text)
    if ok:
        assert load_curriculum(tmp_path / "c.toml").stage("stage3").start_log_std == -1.6
    else:
        with pytest.raises(ConfigError, match="start_log_std"):
            load_curriculum(tmp_path / "c.toml")
