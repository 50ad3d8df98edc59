"""`train --backend ray` collects whole rollouts in the actors (`remote_rollout`): one
worker's rollout, replayed in the driver, fills PPO's buffer exactly as the local
collection does for the same action noise (crashes, padding of trainees already out and
time-limit bootstraps included). Checked here without Ray: the actor's code on a local env."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import STAGE4, write_scenario

from agents.training.config import PPOConfig
from agents.training.model import ScaledReward, make_model
from agents.training.remote_rollout import (
    RolloutPart,
    WorkerState,
    collect_remote,
    rollout_seed,
    worker_policy,
)
from agents.training.vec_env import BatchedVecEnv

CRASHING = "[episode]\nend_on_crash = true\n"
SHORT_AND_CRASHING = "[episode]\nend_on_crash = true\ntime_limit_s = 4.0\n"
FIELDS = ("observations", "actions", "rewards", "episode_starts", "values", "log_probs",
          "advantages", "returns", "active")  # fmt: skip
N_STEPS = 64


def _rollout(
    path, remote: bool, scale: float = 1.0, n_steps: int = N_STEPS
) -> dict[str, np.ndarray]:
    """One rollout of 2 worlds x 2 trainees, noise seeded with 123; the buffer's arrays."""
    env = BatchedVecEnv(path, 2, ("blue", "red"), seed=9)
    try:
        venv = ScaledReward(env, scale) if scale != 1.0 else env
        cfg = PPOConfig(n_steps=n_steps, batch_size=32, n_epochs=1, hidden=(32, 32))
        model = make_model(venv, cfg, 0, None)
        model.policy.log_std.data.fill_(0.5)  # wild driving: crashes and padding
        _total, callback = model._setup_learn(n_steps * 4)
        buf = model.rollout_buffer
        if remote:
            state = WorkerState(env)
            state.obs = model._last_obs  # the reset of _setup_learn, as the actor's own
            policy = worker_policy(model, (scale,) if scale != 1.0 else ())
            assert policy is not None
            part = RolloutPart.join([state.collect(policy, n_steps, 123)])
            assert collect_remote(model, venv, part, callback, buf)
        else:
            torch.manual_seed(123)
            assert model.collect_rollouts(venv, callback, buf, n_steps)
        out = {k: np.array(getattr(buf, k)) for k in FIELDS}
        out["timesteps"] = np.array(model.num_timesteps)
        out["last_obs"] = np.array(model._last_obs)
        return out
    finally:
        env.close()


@pytest.mark.parametrize(("body", "n_steps"), [(SHORT_AND_CRASHING, N_STEPS), (CRASHING, 240)])
def test_a_worker_rollout_fills_the_buffer_as_the_local_one(tmp_path, body, n_steps) -> None:
    path = write_scenario(tmp_path, STAGE4, body)
    local, remote = _rollout(path, False, n_steps=n_steps), _rollout(path, True, n_steps=n_steps)
    for k in local:
        np.testing.assert_array_equal(remote[k], local[k], err_msg=k)
    assert local["timesteps"] == n_steps * 4
    assert local["episode_starts"][1:].sum() >= 2  # episodes ended (time limit, crashes)
    if body is not SHORT_AND_CRASHING:
        assert not local["active"].all()  # padding: a trainee out while its world goes on


def test_reward_scale_is_applied_in_the_worker(tmp_path) -> None:
    path = write_scenario(tmp_path, STAGE4, SHORT_AND_CRASHING)
    local, remote = _rollout(path, False, 0.1), _rollout(path, True, 0.1)
    np.testing.assert_array_equal(remote["rewards"], local["rewards"])
    np.testing.assert_array_equal(remote["returns"], local["returns"])


def test_rollout_seeds_differ_per_worker_and_rollout() -> None:
    seeds = {rollout_seed(0, r, w) for r in range(4) for w in range(3)}
    assert len(seeds) == 12 and rollout_seed(0, 1, 2) == rollout_seed(0, 1, 2)


def test_overlap_on_a_local_env_is_an_error(tmp_path) -> None:
    """`overlap_rollouts` on worlds that step in the updating process is refused by the
    model itself (not only by the train command): never on-policy PPO without a word."""
    env = BatchedVecEnv(write_scenario(tmp_path, STAGE4), 1, "blue", seed=1)
    try:
        cfg = PPOConfig(n_steps=8, batch_size=8, n_epochs=1, hidden=(16,), overlap_rollouts=True)
        model = make_model(env, cfg, 0, None)
        with pytest.raises(ValueError, match="overlap_rollouts needs worlds in Ray actors"):
            model.learn(16)
        assert model.num_timesteps == 0
    finally:
        env.close()
