"""Gymnasium ids, the spec, render modes and RecordVideo (issue 14)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import STAGE1

import coopdrive
from cosim.envs.gym_env import CoopDriveEnv


def test_ids_are_registered_on_import() -> None:
    gym.register_envs(coopdrive)
    for env_id in ("coopdrive/Stage1-v0", "coopdrive/Stage4-v0", "coopdrive/Scenario-v0"):
        assert env_id in gym.registry
    assert set(coopdrive.ENV_IDS) <= set(gym.registry)


def test_make_by_id_and_scenario_name(closer) -> None:
    env = closer(gym.make("coopdrive/Scenario-v0", scenario="stage4_bidirectional"))
    assert env.spec is not None and env.spec.id == "coopdrive/Scenario-v0"
    assert env.unwrapped.cfg.name == "stage4_bidirectional"
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and info["vehicle"] == "blue"
    obs, reward, terminated, truncated, _ = env.step(np.zeros(2, dtype=np.float32))
    assert np.isfinite(reward) and not (terminated or truncated)


def test_module_prefix_in_the_id(closer) -> None:
    env = closer(gym.make("coopdrive:coopdrive/Stage1-v0"))
    assert env.unwrapped.cfg.name == "stage1_train" and env.unwrapped.trainee == "blue"


def test_check_env_without_warnings(closer) -> None:
    """Through gym.make the env has a spec: check_env also tests both render modes and
    warns about nothing (its extra envs take the one simulation over in turn)."""
    from gymnasium.utils.env_checker import check_env

    env = closer(gym.make("coopdrive/Stage1-v0"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_sb3_check_env_without_warnings(closer) -> None:
    from stable_baselines3.common.env_checker import check_env

    env = closer(gym.make("coopdrive/Stage1-v0"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, warn=True)


def test_rgb_array_frame_follows_the_trainee(closer) -> None:
    env = closer(CoopDriveEnv(STAGE1, render_mode="rgb_array", render_size=(320, 240)))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    centre = frame[110:130, 150:170].reshape(-1, 3)
    blue = (centre[:, 2] > 150) & (centre[:, 0] < 100)  # the blue AV in the middle
    assert blue.any()
    for _ in range(5):
        env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert env.render().shape == (240, 320, 3)


def test_no_render_mode_renders_nothing_and_bad_mode_is_refused(closer) -> None:
    env = closer(CoopDriveEnv(STAGE1))
    assert env.render() is None
    with pytest.raises(ValueError, match="render_mode 'rgb'"):
        CoopDriveEnv(STAGE1, render_mode="rgb")


def test_a_second_env_takes_the_simulation_over(closer) -> None:
    first = closer(CoopDriveEnv(STAGE1))
    first.reset(seed=0)
    second = closer(CoopDriveEnv(STAGE1))
    second.reset(seed=0)
    with pytest.raises(RuntimeError, match="took over SUMO"):
        first.step(np.zeros(2, dtype=np.float32))
    second.step(np.zeros(2, dtype=np.float32))
    second.close()
    first.reset(seed=1)  # takes it back
    first.step(np.zeros(2, dtype=np.float32))


def test_record_video_writes_a_video(tmp_path, closer) -> None:
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    base = gym.make("coopdrive/Stage1-v0", render_mode="rgb_array")
    env = closer(RecordVideo(base, str(tmp_path / "videos"), episode_trigger=lambda k: True,
                             video_length=15, disable_logger=True))  # fmt: skip
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.array([0.0, 0.5], dtype=np.float32))
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_parallel_env_renders_rgb_array(closer) -> None:
    from conftest import STAGE4

    from cosim.envs.parallel_env import CoopDriveParallelEnv

    env = closer(CoopDriveParallelEnv(STAGE4, render_mode="rgb_array", render_size=(200, 150)))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 200, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_dummy_vec_env_with_two_envs_says_what_to_use_instead() -> None:
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env("coopdrive/Stage1-v0", n_envs=2, seed=0)  # DummyVecEnv
    try:
        with pytest.raises(RuntimeError, match="SubprocVecEnv"):
            venv.reset()
            venv.step(np.zeros((2, 2), dtype=np.float32))
    finally:
        venv.close()


@pytest.mark.slow
def test_subproc_vec_env_by_id() -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("coopdrive:coopdrive/Stage1-v0", n_envs=2, seed=0,
                        vec_env_cls=SubprocVecEnv)  # fmt: skip
    try:
        venv.reset()
        obs, rewards, _, _ = venv.step(np.zeros((2, 2), dtype=np.float32))
        assert obs.shape == (2, 37) and np.isfinite(rewards).all()
    finally:
        venv.close()


def test_direct_construction_has_a_spec_too(closer) -> None:
    """An env built by its class (a path or a name) carries a spec, so check_env is
    clean without gym.make as well; a ScenarioConfig object gets none (no file to name)."""
    from gymnasium.utils.env_checker import check_env

    from cosim.scenario.loader import load_scenario

    env = closer(CoopDriveEnv(STAGE1, trainee="blue"))
    assert env.spec.id == "coopdrive/Scenario-v0" and env.spec.kwargs["scenario"] == str(STAGE1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)
    env.close()
    assert closer(CoopDriveEnv(load_scenario(STAGE1))).spec is None
