"""`CoopDriveEnv` (Gymnasium): API conformance and the reward / observation contract."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, STAGE4, LaneKeepingPilot, write_scenario
from gymnasium.utils.env_checker import check_env

from cosim.envs.gym_env import CoopDriveEnv
from cosim.errors import SimulationError
from cosim.rewards import TERMS

OBS_DIM = 37  # 16 rays + speed + lane flag + one partner block of 19


def _check_step(env: CoopDriveEnv, obs: np.ndarray, reward: float, info: dict) -> None:
    """The per-step contract: obs in the space, reward = sum of the named terms."""
    assert obs.dtype == np.float32 and obs.shape == (OBS_DIM,)
    assert env.observation_space.contains(obs)
    assert set(info["reward_terms"]) == set(TERMS)
    assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-9)
    assert math.isfinite(reward)


def _run_episode(env: CoopDriveEnv, policy, seed: int, max_steps: int = 3000):
    """Run one episode; returns (per-step term dicts, rewards, last info, flags)."""
    obs, info = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    terms, rewards = [], []
    for _ in range(max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        _check_step(env, obs, reward, info)
        terms.append(info["reward_terms"])
        rewards.append(reward)
        if terminated or truncated:
            return terms, rewards, info, (terminated, truncated)
    raise AssertionError(f"episode did not end within {max_steps} steps")


def _assert_episode_sums(terms: list[dict], info: dict) -> None:
    for name in TERMS:
        total = sum(t[name] for t in terms)
        assert info["episode_reward_terms"][name] == pytest.approx(total, abs=1e-6), name


@pytest.mark.parametrize("scenario", [STAGE1, STAGE4], ids=["stage1", "stage4"])
def test_check_env_passes(scenario, closer) -> None:
    env = closer(CoopDriveEnv(scenario, trainee="blue"))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == (OBS_DIM,)
    assert env.action_space.shape == (2,)
    assert obs[17] == 0.0  # blue's lane flag: right lane


def test_random_actions_reward_is_sum_of_terms(closer) -> None:
    """Stage 4 with random actions for 300 steps: every reward is the sum of its terms."""
    env = closer(CoopDriveEnv(STAGE4, trainee="blue"))
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    terms = []
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        _check_step(env, obs, reward, info)
        terms.append(info["reward_terms"])
        assert not (terminated or truncated)
    _assert_episode_sums(terms, info)
    # the time term is charged every step the trainee drives: -1 /s * 0.1 s
    assert all(t["time"] == pytest.approx(-0.1) for t in terms)


def test_crash_terms_and_end_on_crash(tmp_path, closer) -> None:
    """Full throttle, full left lock: a border crash, its -10 term, and (end_on_crash) the end."""
    path = write_scenario(
        tmp_path, STAGE1, NO_JITTER + "[obstacles]\nmode = 'none'\n[episode]\nend_on_crash = true\n"
    )
    env = closer(CoopDriveEnv(path))
    terms, rewards, info, (terminated, truncated) = _run_episode(
        env, lambda obs: np.array([1.0, 1.0], dtype=np.float32), seed=0, max_steps=300
    )
    assert terminated and not truncated
    assert info["crash"] == "border" and info["status"] == "out" and info["crashes"] == 1
    assert terms[-1]["hit_border"] == -10.0
    assert rewards[-1] == pytest.approx(-10.0 - 0.1 + terms[-1]["checkpoint_own"]
                                        + terms[-1]["checkpoint_other"] + terms[-1]["smooth"])
    assert sum(t["hit_border"] for t in terms) == -10.0
    _assert_episode_sums(terms, info)
    with pytest.raises(RuntimeError):
        env.step(np.zeros(2, dtype=np.float32))


def test_crash_without_end_on_crash_restarts(tmp_path, closer) -> None:
    """A crash with end_on_crash = false sends the trainee back to the start line."""
    path = write_scenario(tmp_path, STAGE1, NO_JITTER + "[obstacles]\nmode = 'none'\n")
    env = closer(CoopDriveEnv(path))
    _, info0 = env.reset(seed=0)
    s_start = info0["s_m"]
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 1.0]))
        _check_step(env, obs, reward, info)
        assert not (terminated or truncated)
        if info["crash"]:
            break
    else:
        raise AssertionError("no crash with full left lock")
    assert info["crash"] == "border" and info["status"] == "racing"
    assert info["reward_terms"]["hit_border"] == -10.0
    assert info["s_m"] == pytest.approx(s_start, abs=1e-6)
    assert obs[16] == 0.0  # standing at the start again


def test_finish_with_lane_keeping_actions(tmp_path, closer) -> None:
    """The trainee driven by lane_keeping's actions reaches the finish: +100 once, the
    episode terminates, and the terms still add up."""
    path = write_scenario(tmp_path, STAGE1, "[obstacles]\nmode = 'none'\n")
    env = closer(CoopDriveEnv(path))
    env.reset(seed=1)
    pilot = LaneKeepingPilot(env.world, env.slot)
    pilot.reset()
    terms, rewards = [], []
    for _ in range(1500):
        obs, reward, terminated, truncated, info = env.step(pilot.actions()[0])
        _check_step(env, obs, reward, info)
        terms.append(info["reward_terms"])
        rewards.append(reward)
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["status"] == "finished" and info["crashes"] == 0
    assert terms[-1]["finish"] == 100.0
    assert sum(t["finish"] for t in terms) == 100.0
    assert info["lap_time_s"] == pytest.approx(len(terms) * 0.1)
    assert 55.0 < info["lap_time_s"] < 90.0
    # the time term sums to minus the lap time
    assert info["episode_reward_terms"]["time"] == pytest.approx(-info["lap_time_s"])
    # driving the right lane: every gate (5 m apart) in the own lane, none in the other
    assert info["episode_reward_terms"]["checkpoint_other"] == 0.0
    n_gates = len(env.world.track.gate_s_m)
    assert info["episode_reward_terms"]["checkpoint_own"] >= n_gates - 5
    _assert_episode_sums(terms, info)
    assert sum(rewards) == pytest.approx(sum(info["episode_reward_terms"].values()), abs=1e-6)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))


def test_time_limit_truncates(tmp_path, closer) -> None:
    path = write_scenario(tmp_path, STAGE1, "[episode]\ntime_limit_s = 3.0\n")
    env = closer(CoopDriveEnv(path))
    env.reset(seed=0)
    for k in range(1, 31):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        assert not terminated
        assert truncated == (k == 30), k
    assert info["time_s"] == pytest.approx(3.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_action_raises_naming_vehicle(bad, closer) -> None:
    env = closer(CoopDriveEnv(STAGE4, trainee="blue"))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="blue"):
        env.step(np.array([0.0, bad]))
    with pytest.raises(ValueError, match="blue"):
        env.step(np.array([bad, 0.0]))
    # the env is still usable
    obs, *_ = env.step(np.zeros(2))
    assert env.observation_space.contains(obs)


def test_step_before_reset_raises(closer) -> None:
    env = closer(CoopDriveEnv(STAGE1))
    with pytest.raises(RuntimeError):
        env.step(np.zeros(2))


def test_reset_with_seed_is_reproducible(closer) -> None:
    env = closer(CoopDriveEnv(STAGE4, trainee="blue"))
    first, info_a = env.reset(seed=11)
    second, info_b = env.reset(seed=11)
    assert np.array_equal(first, second)
    assert info_a["s_m"] == info_b["s_m"] and info_a["d_m"] == info_b["d_m"]
    _other, info_c = env.reset(seed=12)
    # the start is moved by up to 20 m from the seed: another seed, another start
    assert info_c["s_m"] != info_a["s_m"]
    # the first observation of a race: standing still, nothing over V2V yet
    assert first[16] == 0.0
    assert np.all(first[18:] == 0.0)


def test_standing_still_earns_no_smooth_bonus(closer) -> None:
    """Throttle 0 from the start: no smooth bonus, the reward is the time term only."""
    env = closer(CoopDriveEnv(STAGE1))
    env.reset(seed=3)
    for _ in range(50):
        obs, reward, _terminated, _truncated, info = env.step(np.array([0.0, 0.0]))
        assert info["reward_terms"]["smooth"] == 0.0
        assert reward == pytest.approx(-0.1)
        assert reward < 0.0
    assert obs[16] == 0.0
    assert info["episode_reward_terms"]["smooth"] == 0.0


def test_actions_are_clipped(closer) -> None:
    """An action of 5 drives exactly like 1 (clipped to [-1, 1])."""
    env = closer(CoopDriveEnv(STAGE1))
    env.reset(seed=4)
    big = [env.step(np.array([0.0, 5.0]))[0] for _ in range(20)]
    env.reset(seed=4)
    one = [env.step(np.array([0.0, 1.0]))[0] for _ in range(20)]
    assert all(np.array_equal(a, b) for a, b in zip(big, one, strict=True))
    assert one[-1][16] > 0.0


def test_red_as_trainee_with_blue_on_lane_keeping(closer) -> None:
    env = closer(CoopDriveEnv(STAGE4, trainee="red"))
    obs, info = env.reset(seed=2)
    assert info["vehicle"] == "red" and obs[17] == 1.0  # left lane flag
    for _ in range(30):
        obs, *_ = env.step(np.array([0.0, 0.0]))
    # blue drives off on its own (lane_keeping); red stands: blue's message says it moves
    assert obs[16] == 0.0 and obs[18 + 16] > 0.0


def test_one_live_simulation_per_process(closer) -> None:
    """libsumo runs one simulation per process: a second env that resets takes it over
    (the first is closed, never silently replaced) and the first says so when stepped."""
    first = closer(CoopDriveEnv(STAGE1))
    second = closer(CoopDriveEnv(STAGE1))
    first.reset(seed=0)
    second.reset(seed=0)
    with pytest.raises(RuntimeError, match="one simulation per process"):
        first.step(np.zeros(2))
    obs, *_ = second.step(np.zeros(2))
    assert second.observation_space.contains(obs)
    second.close()
    second.close()  # closing twice is safe


def test_env_recovers_after_a_failed_start(closer) -> None:
    """A live world that is not an env is never taken over: the env's start fails."""
    from cosim.scenario.loader import load_scenario
    from cosim.world.batch import WorldBatch

    first = closer(WorldBatch(load_scenario(STAGE1), 1, agents=("blue",)))
    second = closer(CoopDriveEnv(STAGE1))
    first.reset(0)
    with pytest.raises(SimulationError, match="one simulation per process"):
        second.reset(seed=0)
    first.close()
    obs, _ = second.reset(seed=0)  # SUMO is free now
    assert second.observation_space.contains(obs)
