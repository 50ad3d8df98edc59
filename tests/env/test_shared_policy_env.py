"""Several trainees of one shared policy: the B x T entries of `BatchedVecEnv`, padding of
a trainee already out, K partner slots, and PPO's fast collection and masked update."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import NO_JITTER, STAGE1, STAGE4, write_scenario

from agents.training.config import PPOConfig
from agents.training.model import make_model
from agents.training.rollout import MaskedRolloutBuffer, fused_forward
from agents.training.vec_env import BatchedVecEnv
from cosim.envs.batched import trainee_names
from cosim.world.status import FINISHED, OUT

CRASHING = "[episode]\nend_on_crash = true\n"


def test_entries_are_world_major_and_match_the_world(closer) -> None:
    env = closer(BatchedVecEnv(STAGE4, 3, ("blue", "red"), seed=4))
    obs = env.reset()
    assert env.num_envs == 6 and obs.shape == (6, 37) and env.active.all()
    world = env.core.world
    full = world.observation.reshape(3, 2, -1)
    assert np.array_equal(obs.reshape(3, 2, -1), full)  # entry w * 2 + t: trainee t of world w
    act = np.zeros((6, 2))
    act[:, 1] = 0.5
    obs, rew, done, _infos = env.step(act)
    full = world.observation.reshape(3, 2, -1)
    assert np.array_equal(obs.reshape(3, 2, -1), full) and rew.shape == (6,)
    assert not done.any()
    with pytest.raises(ValueError, match=r"3 worlds x 2 trainees: expected .*\(6, 2\)"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="distinct"):
        trainee_names(["blue", "blue"])


def test_a_trainee_out_is_padding_until_its_world_resets(tmp_path, closer) -> None:
    """Red steers into the border and leaves (end_on_crash); blue drives on: red's entry
    is done once with its episode, then inactive (zeros, reward 0) while blue races, and
    active again with blue's at the world's reset."""
    path = write_scenario(tmp_path, STAGE4, NO_JITTER + CRASHING)
    env = closer(BatchedVecEnv(path, 1, ("blue", "red"), seed=0))
    env.reset()
    world = env.core.world
    red_done_at = None
    for k in range(400):
        act = np.array([[0.0, 0.3], [1.0, 0.6]])  # red: full left
        obs, rew, done, infos = env.step(act)
        if red_done_at is None and done[1]:
            red_done_at = k
            assert "episode" in infos[1] and infos[1]["vehicle"] == "red"
            assert world.vehicles.status[1] == OUT and not done[0] and env.active[0]
            assert not env.active[1] and np.all(obs[1] == 0.0)
            continue
        if red_done_at is not None and not done[0]:
            assert not env.active[1] and not done[1] and rew[1] == 0.0
            assert np.all(obs[1] == 0.0) and infos[1] == {}
        if done[0]:  # blue ends (a crash or the time limit): the world resets
            assert red_done_at is not None and done[1] and infos[1]["inactive"]
            assert "episode" in infos[0] and "episode" not in infos[1]
            assert env.active.all() and world.vehicles.status[0] not in (OUT, FINISHED)
            break
    else:
        pytest.fail("blue never ended its episode")
    assert red_done_at is not None and k > red_done_at


def test_four_avs_with_three_partner_slots(tmp_path, closer) -> None:
    """Four AVs, V2V between all, K = 3: 18 + 3 x 19 = 75 numbers, slots nearest first."""
    body = NO_JITTER + "[obstacles]\nmode = 'none'\n[v2v]\ntopology = 'all'\npartner_slots = 3\n"
    for name, lane, ahead in (("a", "right", 0), ("b", "left", 30), ("c", "left", 10),
                              ("d", "right", 20)):  # fmt: skip
        body += f'[[vehicles]]\nname = "{name}"\nlane = "{lane}"\nstart_offset_m = {ahead}.0\n'
    path = write_scenario(tmp_path, STAGE1, body)
    env = closer(BatchedVecEnv(path, 2, ("a", "b", "c", "d"), seed=0))
    env.reset()
    obs, *_ = env.step(np.tile([0.0, 0.5], (8, 1)))
    assert obs.shape == (8, 75) and env.observation_space.shape == (75,)
    lay = env.core.world.layout
    ahead_x = [obs[0, lay.slot_start(k) + 17] for k in range(3)]  # a's partners: c, d, b
    assert ahead_x == sorted(ahead_x) and 0.09 < ahead_x[0] < 0.11
    for k, partner in enumerate((2, 3, 1)):
        s = lay.slot_start(k)
        assert np.array_equal(obs[0, s : s + 17], obs[partner, :17])


def _small_ppo(env, n_steps: int = 16):
    cfg = PPOConfig(n_steps=n_steps, batch_size=32, n_epochs=1, hidden=(32, 32), target_kl=1.0)
    return make_model(env, cfg, 0, None)


def test_fast_collection_stores_what_the_policy_says(closer) -> None:
    """One fast rollout: the stored values and log-probabilities are SB3's
    evaluate_actions of the stored observations and actions (same policy, no update)."""
    env = closer(BatchedVecEnv(STAGE4, 2, ("blue", "red"), seed=1))
    model = _small_ppo(env)
    _total, callback = model._setup_learn(64)
    buf = model.rollout_buffer
    assert model.collect_rollouts(env, callback, buf, 16)
    assert isinstance(buf, MaskedRolloutBuffer) and model.num_timesteps == 64 and buf.full
    obs = torch.as_tensor(buf.observations.reshape(-1, 37))
    act = torch.as_tensor(buf.actions.reshape(-1, 2))
    with torch.no_grad():
        values, logp, _ent = model.policy.evaluate_actions(obs, act)
        _mean, fused = fused_forward(model.policy, obs)
    assert np.allclose(buf.values.reshape(-1), values.numpy().ravel(), atol=1e-5)
    assert np.allclose(buf.values.reshape(-1), fused.numpy(), atol=1e-5)
    assert np.allclose(buf.log_probs.reshape(-1), logp.numpy(), atol=1e-4)
    assert np.isfinite(buf.advantages).all() and buf.observations.shape == (16, 4, 37)


def test_padding_samples_stay_out_of_the_update(tmp_path, closer) -> None:
    path = write_scenario(tmp_path, STAGE4, NO_JITTER + CRASHING)
    env = closer(BatchedVecEnv(path, 2, ("blue", "red"), seed=2))
    model = _small_ppo(env, n_steps=64)
    model.policy.log_std.data.fill_(0.5)  # wild driving: trainees leave early
    model.learn(64 * 4)
    buf = model.rollout_buffer
    n_active = buf.n_active()
    assert 0 < n_active < buf.buffer_size * buf.n_envs  # some padding was collected
    seen = sum(len(b.observations) for b in buf.get(32))
    assert seen == n_active


def test_fast_collection_matches_sb3_on_logprob_formula() -> None:
    """The Gaussian's closed-form log-probability is torch's Normal log_prob."""
    torch.manual_seed(0)
    mean = torch.randn(5, 2)
    log_std = torch.tensor([-0.3, 0.2])
    noise = torch.randn(5, 2)
    act = mean + noise * log_std.exp()
    const = float(-log_std.sum() - 0.5 * 2 * np.log(2 * np.pi))
    mine = const - 0.5 * (noise * noise).sum(1)
    ref = torch.distributions.Normal(mean, log_std.exp()).log_prob(act).sum(1)
    assert torch.allclose(mine, ref, atol=1e-5)


def test_stacked_actor_critic_is_the_two_nets(closer) -> None:
    from agents.training.rollout import StackedActorCritic

    env = closer(BatchedVecEnv(STAGE1, 1, "blue", seed=0))
    for hidden, act in (((32, 32), "silu"), ((16,), "tanh")):
        cfg = PPOConfig(n_steps=16, batch_size=16, hidden=hidden, activation=act)
        pol = make_model(env, cfg, 0, None).policy
        stacked = StackedActorCritic.of(pol)
        assert stacked is not None and len(stacked.weights) == len(hidden) + 1
        obs = torch.rand(7, 37) * 2 - 1
        with torch.no_grad():
            mean, value = stacked(obs)
            ref_mean, ref_value = fused_forward(pol, obs)
            sb3_value = pol.predict_values(obs).reshape(-1)
        assert torch.allclose(mean, ref_mean, atol=1e-6)
        assert torch.allclose(value, ref_value, atol=1e-6)
        assert torch.allclose(value, sb3_value, atol=1e-6)


def test_same_seed_same_shared_rollout(tmp_path, closer) -> None:
    """Determinism: two runs of the two-trainee env with one seed give the same arrays."""
    path = write_scenario(tmp_path, STAGE4, CRASHING)
    runs = []
    for _ in range(2):
        env = BatchedVecEnv(path, 2, ("blue", "red"), seed=9)
        try:
            rng = np.random.default_rng(0)
            out = [env.reset()]
            for _ in range(80):
                obs, rew, done, _ = env.step(rng.uniform(-1, 1, (4, 2)))
                out += [obs, rew[:, None], done[:, None], env.active[:, None]]
        finally:
            env.close()
        runs.append(np.concatenate([o.reshape(len(o), -1) for o in out], axis=1))
    np.testing.assert_array_equal(runs[0], runs[1])
