"""Worlds on several courses at once (`[track] generator` courses_at_once): the batched
env's worlds split into processes, each group on its own course; seeded, SB3-shaped."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, STAGE4, write_scenario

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


def test_two_groups_with_two_trainees_each(tmp_path, closer) -> None:
    """A shared policy on several courses at once: B x T entries world-major across the
    groups; a trainee out early is padding (zeros, inactive) until its world resets, as in
    one process, and the same seed repeats."""
    from agents.training.vec_env import BatchedVecEnv

    cfg = load_scenario(write_scenario(tmp_path, STAGE4, BODY.format(draw="world")))
    env = closer(BatchedVecEnv(cfg, 2, ("blue", "red"), seed=5))
    assert env.num_envs == 4 and env.core.bounds.tolist() == [0, 2, 4]
    acts = np.tile([[0.0, 0.6], [1.0, 1.0]], (2, 1))  # red (odd entries) steers off the road

    def run() -> tuple[np.ndarray, list]:
        env.seed(5)
        obs, seen = [env.reset()], []
        for _ in range(35):
            env.step_async(acts)
            o, _, d, infos = env.step_wait()
            active = env.active.copy()
            assert not o[~active].any()  # padding observations are zeros
            obs.append(o)
            seen.append((d.tolist(), active.tolist(), [sorted(i) for i in infos]))
        return np.stack(obs), seen

    first, seen = run()
    assert any(not all(a) for _, a, _ in seen)  # red crashed out before its world ended
    assert not any(a[e] is False for _, a, _ in seen for e in (0, 2))  # blue never
    assert any("inactive" in i for _, _, infos in seen for i in infos)  # padding's reset
    again, seen_again = run()
    np.testing.assert_array_equal(first, again)
    assert seen == seen_again
