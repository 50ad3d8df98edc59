"""The zoo's validation courses: disjoint from the training and test sets, the only
generated courses that may select weights; training never drives them or a test course."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import REPO

from agents.training.evaluation import check_selection, check_training_courses
from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import CourseGeneratorConfig
from cosim.scene.courses import zoo_sets_drawn
from sumo_net import zoo

VAL = REPO / "scenarios" / "validation" / "stage1_val.toml"


def test_three_disjoint_sets() -> None:
    seeds = {name: {e.seed for e in zoo.zoo_entries(name)} for name in zoo.SETS}
    assert len(seeds["validation"]) == 20
    assert not seeds["train"] & seeds["validation"]
    assert not seeds["test"] & seeds["validation"]
    assert not seeds["train"] & seeds["test"]
    assert zoo.zoo_set_of(5003) == "validation" and zoo.zoo_set_of(9000) == "test"
    assert zoo.zoo_set_of(1000) == "train" and zoo.zoo_set_of(7) is None


def test_overlapping_sets_are_refused(monkeypatch) -> None:
    """A seed committed to two sets is an error whenever a set is read."""
    real = zoo._read_set

    def leaky(name: str):
        out = real(name)
        return out + real("test")[:1] if name == "validation" else out

    monkeypatch.setattr(zoo, "_read_set", leaky)
    zoo._all_sets.cache_clear()
    try:
        with pytest.raises(ValueError, match="share seeds \\[9000\\]"):
            zoo.zoo_entries("train")
    finally:
        zoo._all_sets.cache_clear()


@pytest.mark.parametrize(
    ("gen", "sets"),
    [
        (CourseGeneratorConfig(zoo="validation"), {"validation"}),
        (CourseGeneratorConfig(seeds=(5000, 9001)), {"validation", "test"}),
        (CourseGeneratorConfig(seed=1000), {"train"}),
        (CourseGeneratorConfig(seeds=(3, 4)), set()),
    ],
)
def test_sets_a_generator_draws_from(gen, sets) -> None:
    assert zoo_sets_drawn(gen) == sets


def test_selection_only_on_validation_courses_training_never_on_them() -> None:
    val = load_scenario(VAL)
    on = lambda g: replace(val, track=replace(val.track, generator=g))  # noqa: E731
    check_selection(on(CourseGeneratorConfig(zoo="validation")), "c.toml", "f")
    check_selection(on(CourseGeneratorConfig(seeds=(3, 4))), "c.toml", "f")  # outside the zoo
    refused = (
        CourseGeneratorConfig(zoo="test"),
        CourseGeneratorConfig(zoo="train"),
        CourseGeneratorConfig(seeds=(5000, 9001)),
        CourseGeneratorConfig(seed=1005),
    )
    for g in refused:
        with pytest.raises(ConfigError, match="never on test or training courses"):
            check_selection(on(g), "c.toml", "f")
    check_training_courses(on(CourseGeneratorConfig(zoo="train")), "c.toml", "f")
    for g in (CourseGeneratorConfig(zoo="validation"), CourseGeneratorConfig(seed=9004)):
        with pytest.raises(ConfigError, match="training draws from"):
            check_training_courses(on(g), "c.toml", "f")


def test_shipped_curricula_select_apart_from_the_test_sets() -> None:
    """Every stage of every shipped curriculum: evaluation on validation layouts/courses,
    training on neither validation nor test courses."""
    from agents.training.config import load_curriculum

    files = [REPO / "scenarios" / "curriculum.toml", *(REPO / "scenarios").glob("curriculum_*")]
    for f in files:
        cur = load_curriculum(f)
        for i, st in enumerate(cur.stages):
            check_selection(load_scenario(st.eval_scenario), str(f), f"[stages[{i}]]")
            check_training_courses(load_scenario(st.scenario), str(f), f"[stages[{i}]]")


def test_distribution_scenarios_train_and_select_on_their_own_sets() -> None:
    """The training distributions draw zoo training courses, their validation twins the
    validation courses (with validation box layouts)."""
    for stem in ("dist_stage1", "dist_pairs"):
        train = load_scenario(REPO / "scenarios" / "training" / f"{stem}_train.toml")
        val = load_scenario(REPO / "scenarios" / "validation" / f"{stem}_val.toml")
        check_training_courses(train, "c.toml", "f")
        check_selection(val, "c.toml", "f")
        assert zoo_sets_drawn(train.track.generator) == {"train"}
        assert zoo_sets_drawn(val.track.generator) == {"validation"}
        assert train.obstacles.layout_set == "train" and val.obstacles.layout_set == "validation"
