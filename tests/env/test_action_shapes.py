"""Actions of the wrong shape or for unknown agents are refused by every env, with a
message giving the expected shape (and the agent names), never reshaped silently."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import STAGE1, STAGE4

from cosim.envs.batched import BatchedCore
from cosim.envs.gym_env import CoopDriveEnv
from cosim.envs.parallel_env import CoopDriveParallelEnv
from cosim.scenario.loader import load_scenario

WRONG = [np.zeros(3), np.zeros((2, 1)), np.zeros((1, 2)), np.zeros(4), [[0.0, 0.0]], "up", None]


def test_gym_env_refuses_wrong_shapes(closer) -> None:
    env = closer(CoopDriveEnv(STAGE1, "blue"))
    env.reset(seed=0)
    for bad in WRONG:
        with pytest.raises(ValueError, match=r"action of 'blue': expected .*shape \(2,\)"):
            env.step(bad)
    env.step([0.0, 0.5])  # a list of two numbers is fine


def test_batched_core_refuses_wrong_shapes(closer) -> None:
    core = closer(BatchedCore(load_scenario(STAGE1), 2, "blue"))
    core.reset(seed=0)
    for bad in (np.zeros((1, 4)), np.zeros(4), np.zeros((2, 1, 2)), np.zeros((4, 1)), "x"):
        with pytest.raises(ValueError, match=r"actions of 2 worlds: expected .*shape \(2, 2\)"):
            core.step(bad)
    core.step(np.zeros((2, 2)))


def test_parallel_env_refuses_unknown_agents_and_wrong_shapes(closer) -> None:
    env = closer(CoopDriveParallelEnv(STAGE4))
    env.reset(seed=0)
    ok = {"blue": [0.0, 0.5], "red": [0.0, 0.5]}
    with pytest.raises(ValueError, match=r"unknown agents \['green'\]; agents: \['blue', 'red'\]"):
        env.step(ok | {"green": [np.nan, np.nan]})
    with pytest.raises(ValueError, match=r"missing for agents \['red'\]"):
        env.step({"blue": [0.0, 0.5]})
    with pytest.raises(ValueError, match=r"action of 'red': expected .*shape \(2,\)"):
        env.step({"blue": [0.0, 0.5], "red": np.zeros((2, 1))})
    with pytest.raises(ValueError, match="must be a dict"):
        env.step([[0.0, 0.5], [0.0, 0.5]])
    env.step(ok)
