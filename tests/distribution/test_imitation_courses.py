"""The imitation warm-up on a scenario that draws its course per episode: its worlds run in
this process (`in_one_process`), each DAgger iteration starts on a newly drawn course and
the expert follows the new worlds; seeded, so the same run repeats."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, write_scenario

from cosim.scenario.loader import load_scenario
from cosim.scene.courses import in_one_process

BODY = NO_JITTER + (
    '[track]\ngenerator = { zoo = "train", draw = "episode", courses_at_once = 4 }\n'
    '[obstacles]\nmode = "none"\n[episode]\ntime_limit_s = 3.0\nend_on_crash = true\n'
)


def test_in_one_process_keeps_everything_but_the_groups(tmp_path) -> None:
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, BODY))
    one = in_one_process(cfg)
    assert one.track.generator.courses_at_once == 1
    assert replace(one.track.generator, courses_at_once=4) == cfg.track.generator
    assert in_one_process(one) is one


def _dagger_courses(folder, seed: int) -> tuple[list[str], list[float]]:
    from agents.training.config import ImitationConfig, PPOConfig
    from agents.training.imitation import run_dagger
    from agents.training.model import make_model
    from agents.training.vec_env import BatchedVecEnv

    folder.mkdir()
    cfg = in_one_process(load_scenario(write_scenario(folder, STAGE1, BODY)))
    env = BatchedVecEnv(cfg, 2, "blue", seed=seed)
    courses: list[str] = []
    losses: list[float] = []

    def on_iteration(row: dict) -> None:
        courses.append(str(env.core.cfg.track.net))
        losses.append(row["loss"])

    try:
        assert env.core.course_per_reset
        model = make_model(env, PPOConfig(hidden=(16,)), seed, None)
        imit = ImitationConfig(iterations=3, steps_per_iteration=12, expert_iterations=1,
                               epochs=1, min_episodes=1000)  # fmt: skip
        run_dagger(model, env, imit, seed, log=lambda m: None, on_iteration=on_iteration)
    finally:
        env.close()
    return courses, losses


@pytest.mark.slow  # about a minute: three courses built and driven
def test_each_iteration_drives_a_new_course_and_repeats(tmp_path) -> None:
    courses, losses = _dagger_courses(tmp_path / "a", 3)
    assert len(courses) == 3 and len(set(courses)) >= 2  # the course moved between iterations
    again, losses_again = _dagger_courses(tmp_path / "b", 3)
    assert [c.split("/")[-1] for c in again] == [c.split("/")[-1] for c in courses]
    np.testing.assert_allclose(losses_again, losses)
