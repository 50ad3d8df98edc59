"""`agents.training.vec_env.BatchedVecEnv`: B worlds in one SUMO behind SB3's `VecEnv` API."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, STAGE4, write_scenario

from agents.training.vec_env import BatchedVecEnv
from cosim.vehicle import dynamics

OBS_DIM = 37


@pytest.mark.parametrize("n_worlds", [4, 8])
@pytest.mark.parametrize("scenario", [STAGE1, STAGE4], ids=["stage1", "stage4"])
def test_shapes_dtypes_and_space(scenario, n_worlds, closer) -> None:
    env = closer(BatchedVecEnv(scenario, n_worlds, "blue", seed=1))
    assert env.num_envs == n_worlds
    obs = env.reset()
    assert obs.shape == (n_worlds, OBS_DIM) and obs.dtype == np.float32
    rng = np.random.default_rng(0)
    for _ in range(60):
        obs, rew, done, infos = env.step(rng.uniform(-1, 1, (n_worlds, 2)).astype(np.float32))
        assert obs.shape == (n_worlds, OBS_DIM) and obs.dtype == np.float32
        assert rew.shape == (n_worlds,) and rew.dtype == np.float32
        assert done.shape == (n_worlds,) and done.dtype == bool
        assert isinstance(infos, list) and len(infos) == n_worlds
        assert all(env.observation_space.contains(o) for o in obs)
        assert np.isfinite(rew).all()
    # the lane flag of the trainee (blue, right lane) in every world
    assert np.all(obs[:, 17] == 0.0)


def test_auto_reset_with_terminal_observation_and_episode(tmp_path, closer) -> None:
    """A 2 s limit: every world ends at step 20, reports its last observation and episode
    return / length, and starts again at once."""
    path = write_scenario(tmp_path, STAGE4, "[episode]\ntime_limit_s = 2.0\n")
    env = closer(BatchedVecEnv(path, 4, "blue", seed=3))
    env.reset()
    returns = np.zeros(4)
    last = None
    for k in range(1, 21):
        obs, rew, done, infos = env.step(np.tile([0.0, 1.0], (4, 1)))
        returns += rew
        if k < 20:
            assert not done.any()
            assert all(i == {} for i in infos)
            last = obs.copy()
    assert done.all()
    speeds_before = last[:, 16]
    assert np.all(speeds_before > 0.0)
    core = env.core.world
    for w, info in enumerate(infos):
        term = info["terminal_observation"]
        assert term.shape == (OBS_DIM,) and term.dtype == np.float32
        assert term[16] >= speeds_before[w]  # still accelerating at full throttle
        assert info["TimeLimit.truncated"] is True
        assert info["episode"]["l"] == 20
        assert info["episode"]["r"] == pytest.approx(returns[w], rel=1e-5)
        ep_terms = sum(info["episode_reward_terms"].values())
        assert info["episode"]["r"] == pytest.approx(ep_terms, rel=1e-5)
        # the observation returned is the first of the new episode: standing at the start
        assert obs[w, 16] == 0.0
        assert not np.array_equal(obs[w], term)
        assert core.steps[w] == 0
    assert np.all(core.episodes.number == 2)
    # each world's old obstacles left SUMO with its old episode: still two boxes per world
    assert len(core.sumo.bridge.vehicles.obstacle_ids) == 2 * 4
    obs, *_ = env.step(np.zeros((4, 2)))
    assert all(len(core.obstacle_boxes[w]) == 2 for w in range(4))


def test_worlds_are_independent(closer) -> None:
    """Per-world obstacle layouts and starts differ; an action sent to world 2 moves
    world 2's trainee only (everything else is identical to an all-zero run)."""
    env = closer(BatchedVecEnv(STAGE4, 4, "blue", seed=7))
    world = env.core.world

    def run(actions: np.ndarray) -> list[np.ndarray]:
        env.seed(7)
        env.reset()
        states = [world.vehicles.state.copy()]
        for _ in range(40):
            env.step(actions)
            states.append(world.vehicles.state.copy())
        return states

    zero = np.zeros((4, 2))
    base = run(zero)
    layouts = [tuple((b.lane, b.s_m) for b in lay) for lay in world.episodes.layouts]
    assert len(set(layouts)) > 1
    starts = world.vehicles.start_pose.reshape(4, 2, 3)[:, 0]  # blue's start pose in each world
    assert len({tuple(p) for p in starts}) == 4
    push = zero.copy()
    push[2] = (0.0, 1.0)
    pushed = run(push)
    blue = np.arange(4) * 2  # global index of blue in each world
    for a, b in zip(base, pushed, strict=True):
        others = np.ones(8, dtype=bool)
        others[blue[2]] = False
        assert np.array_equal(a[others], b[others])
    moved = pushed[-1][blue[2], :2] - pushed[0][blue[2], :2]
    assert np.hypot(*moved) > 2.0
    # with zero throttle blue stays where it started in the other worlds
    still = base[-1][blue, :2] - base[0][blue, :2]
    assert np.allclose(still, 0.0)
    assert pushed[-1][blue[2], dynamics.VX] > 1.0


def test_sb3_vecenv_api(closer) -> None:
    env = closer(BatchedVecEnv(STAGE1, 4, "blue", seed=0))
    assert env.get_attr("trainee") == ["blue"] * 4
    assert env.get_attr("n_worlds", indices=[1, 3]) == [4, 4]
    assert env.env_is_wrapped(object) == [False] * 4
    env.set_attr("trainee_note", "x")
    assert env.get_attr("trainee_note", indices=0) == ["x"]
    assert env.seed(21) == [21] * 4
    first = env.reset()
    assert env.seed(21) == [21] * 4
    again = env.reset()
    assert np.array_equal(first, again)
    third = env.reset()  # the seed moved on: another start
    assert not np.array_equal(first, third)
    out = env.env_method("reset", 21, indices=[0])
    assert len(out) == 1 and out[0].shape == (4, OBS_DIM)
    assert np.array_equal(out[0], first)
    with pytest.raises(RuntimeError):
        env.step_wait()


def test_ppo_smoke(tmp_path, closer) -> None:
    """A few hundred PPO steps on the batch (one rollout, one update) run end to end."""
    from stable_baselines3 import PPO

    path = write_scenario(tmp_path, STAGE1, NO_JITTER + "[episode]\ntime_limit_s = 5.0\n")
    env = closer(BatchedVecEnv(path, 4, "blue", seed=0))
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=2, device="cpu", seed=0)
    model.learn(256)
    assert model.num_timesteps == 256
    # 5 s episodes of 50 steps: episodes ended and were logged Monitor-style
    assert len(model.ep_info_buffer) >= 4
    assert all(ep["l"] == 50 for ep in model.ep_info_buffer)
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (4, 2)
