"""The caring ablation's curriculum is the paper curriculum with caring off and nothing
else changed: same seed, worlds, PPO and imitation settings, stage budgets, trainees and
partners; its training worlds differ from the paper's only in the caring weight."""

from __future__ import annotations

import dataclasses

from conftest import REPO

from agents.training.config import load_curriculum
from cosim.scenario.loader import load_scenario

PAPER = REPO / "scenarios" / "curriculum.toml"
NO_CARING = REPO / "scenarios" / "beyond" / "curriculum_no_caring.toml"
RENAMED = {"stage3_nocaring": "stage3", "stage4_nocaring": "stage4"}


def _without_paths(stage) -> dict:
    skip = ("name", "scenario", "eval_scenario", "partners")
    return {f.name: getattr(stage, f.name) for f in dataclasses.fields(stage) if f.name not in skip}


def test_no_caring_curriculum_differs_only_in_caring() -> None:
    paper, ablation = load_curriculum(PAPER), load_curriculum(NO_CARING)
    assert (ablation.seed, ablation.n_worlds) == (paper.seed, paper.n_worlds)
    assert ablation.ppo == paper.ppo and ablation.imitation == paper.imitation
    assert len(ablation.stages) == len(paper.stages)
    for ours, theirs in zip(ablation.stages, paper.stages, strict=True):
        assert RENAMED.get(ours.name, ours.name) == theirs.name
        assert _without_paths(ours) == _without_paths(theirs), ours.name
        assert ours.eval_scenario.resolve() == theirs.eval_scenario.resolve()
        assert {k: RENAMED.get(v, v) for k, v in ours.partners.items()} == theirs.partners
        a, b = load_scenario(ours.scenario), load_scenario(theirs.scenario)
        if ours.name in RENAMED:
            assert a.rewards.caring == 0.0 and b.rewards.caring > 0.0
            a = dataclasses.replace(a, rewards=dataclasses.replace(a.rewards, caring=0.0))
            b = dataclasses.replace(b, rewards=dataclasses.replace(b.rewards, caring=0.0))
        else:
            assert ours.scenario.resolve() == theirs.scenario.resolve()
        for field in ("name", "description", "file"):
            a, b = dataclasses.replace(a, **{field: None}), dataclasses.replace(b, **{field: None})
        assert a == b, ours.name
