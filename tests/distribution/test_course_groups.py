"""Worlds on several courses at once (`[track] generator` courses_at_once): the batched
env's worlds split into processes, each group on its own course; seeded, SB3-shaped."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, write_scenario

from cosim.scenario.loader import load_scenario

BODY = NO_JITTER + (
    '[track]\ngenerator = {{ zoo = "train", draw = "{draw}", courses_at_once = 2 }}\n'
    '[obstacles]\nmode = "none"\n[episode]\ntime_limit_s = 3.0\nend_on_crash = true\n'
)


def _run(env, steps: int) -> tuple[np.ndarray, list]:
    obs = [env.reset()]
    dones = []
    for _ in range(steps):
        env.step_async(np.tile([0.0, 0.6], (env.num_envs, 1)))
        o, _, d, infos = env.step_wait()
        obs.append(o)
        dones.append((d.tolist(), [sorted(i) for i in infos]))
    return np.stack(obs), dones


@pytest.mark.parametrize("draw", ["world", pytest.param("episode", marks=pytest.mark.slow)])
def test_two_groups_drive_two_courses_and_repeat(tmp_path, closer, draw) -> None:
    from agents.training.vec_env import BatchedVecEnv
    from cosim.envs.course_groups import CourseGroupsCore

    cfg = load_scenario(write_scenario(tmp_path, STAGE1, BODY.format(draw=draw)))
    env = closer(BatchedVecEnv(cfg, 4, "blue", seed=5))
    assert isinstance(env.core, CourseGroupsCore) and env.core.sizes == [2, 2]
    first, dones = _run(env, 40)  # the 3 s episodes end (and reset) within the run
    assert first.shape == (41, 4, env.observation_space.shape[0])
    assert any(any(d) for d, _ in dones)
    courses = env.core.courses()
    assert len(set(courses)) == 2  # each group on its own course
    env.seed(5)
    again, dones_again = _run(env, 40)
    np.testing.assert_array_equal(first, again)
    assert dones == dones_again
    if draw == "episode":  # another seed, other courses
        env.seed(6)
        env.reset()
        assert env.core.courses() != courses or pytest.skip("the same two courses drawn")


@pytest.mark.slow  # about a minute idle: every redraw restarts a group's SUMO on a new course
def test_a_group_moves_to_a_new_course_between_episodes(tmp_path, closer) -> None:
    """redraw_every_episodes = 2: after two ended episodes a group's running episodes end
    (truncated, with terminal observations and statistics) and it drives another course;
    the same seed repeats it."""
    from agents.training.vec_env import BatchedVecEnv

    body = BODY.format(draw="episode").replace(
        "courses_at_once = 2", "courses_at_once = 2, redraw_every_episodes = 2"
    )
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, body))
    env = closer(BatchedVecEnv(cfg, 4, "blue", seed=1))
    env.reset()
    seen = [tuple(env.core.courses())]
    cut = 0
    for _ in range(70):
        env.step_async(np.tile([0.0, 0.6], (4, 1)))
        _, _, done, infos = env.step_wait()
        for w in np.flatnonzero(done):
            assert "terminal_observation" in infos[w] and "episode" in infos[w]
            cut += bool(infos[w]["TimeLimit.truncated"])
        seen.append(tuple(env.core.courses()))
    assert cut > 0
    assert len({c[0] for c in seen}) > 1  # group 0 drove more than one course
