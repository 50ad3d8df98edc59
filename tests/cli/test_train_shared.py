"""Stages with several trainees of one shared policy (`trainees`): validated, the DAgger
warm-up labels every trainee's states with its own expert, and a tiny pure-PPO run trains
one network on both AVs' samples."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest
from conftest import NO_JITTER, REPO, STAGE4, write_scenario
from test_train_pure_ppo import pure_text, write

from agents.cli import main
from agents.training.config import load_curriculum
from cosim.errors import ConfigError

SHARED = REPO / "scenarios" / "beyond" / "curriculum_shared_policy.toml"


def shared_text(folder: Path) -> str:
    """The tiny pure-PPO stage 1 on the stage-4 pair, blue and red both trainees."""
    text = pure_text(folder).replace("stage1_train.toml", "stage4_train.toml")
    text = text.replace("stage1_val.toml", "stage4_val.toml")
    return text.replace('trainee = "blue"', 'trainee = "blue"\ntrainees = ["blue", "red"]')


def test_trainees_are_validated(tmp_path: Path) -> None:
    cfg = load_curriculum(write(tmp_path, shared_text(tmp_path)))
    assert cfg.stages[0].learners == ("blue", "red")
    shipped = load_curriculum(SHARED)
    assert [s.learners for s in shipped.stages] == [
        ("blue", "red"),
        ("blue", "red", "blue2", "red2"),
    ]
    assert load_curriculum(REPO / "scenarios" / "curriculum.toml").stages[0].learners == ("blue",)
    text = shared_text(tmp_path)
    imitation = re.sub('mode = "pure_ppo"\n', "", text).replace(
        "anchor_coef = 0", "anchor_coef = 0.1"
    )
    assert load_curriculum(write(tmp_path, imitation)).stages[0].learners == ("blue", "red")
    cases = {
        "must include the trainee": text.replace('["blue", "red"]', '["red"]'),
        "twice": text.replace('["blue", "red"]', '["blue", "blue"]'),
        "frozen partners": text.replace(
            'trainees = ["blue", "red"]', 'trainees = ["blue", "red"]\npartners = { red = "x" }'
        ),
    }
    for words, bad in cases.items():
        with pytest.raises(ConfigError, match=r"trainees|partners"):
            try:
                load_curriculum(write(tmp_path, bad))
            except ConfigError as err:
                assert words in str(err) or "partners.red" in str(err), str(err)
                raise


def test_a_trainee_not_in_the_scenario_is_refused(tmp_path: Path, capsys) -> None:
    text = shared_text(tmp_path).replace('["blue", "red"]', '["blue", "green"]')
    assert main(["train", str(write(tmp_path, text)), "--out", str(tmp_path / "o")]) == 2
    assert "trainees" in capsys.readouterr().err


@pytest.mark.slow  # ~30 s on the loaded 2-core machine (SUMO, evaluation worker, one update)
def test_both_avs_train_one_network(tmp_path: Path) -> None:
    out = tmp_path / "out"
    short = tmp_path / "short.toml"  # episodes of 10 s: both AVs end some in the run
    short.write_text(
        f'extends = "{REPO}/scenarios/training/stage4_train.toml"\n[episode]\ntime_limit_s = 10.0\n'
    )
    text = shared_text(tmp_path).replace(f"{REPO}/scenarios/training/stage4_train.toml", str(short))
    text = text.replace("ppo_steps = 256", "ppo_steps = 2048")
    text = text.replace("eval_every_steps = 128", "eval_every_steps = 2048")  # one at the end
    assert main(["train", str(write(tmp_path, text)), "--out", str(out), "--quiet"]) == 0
    sdir = out / "stage1"
    m = json.loads((sdir / "manifest.json").read_text())
    assert m["complete"] and m["trainees"] == ["blue", "red"] and m["partners"] == {}
    assert m["steps"]["ppo"] == 2048  # 4 worlds x 2 trainees x 32 steps: 8 updates
    with (sdir / "episodes.csv").open() as fh:
        vehicles = {row["vehicle"] for row in csv.DictReader(fh)}
    assert vehicles == {"blue", "red"}


def test_the_expert_shadows_every_trainee(tmp_path: Path) -> None:
    """One expert per world and trainee, entries world-major: each row is what a panel of
    that trainee alone says."""
    import numpy as np

    from agents.training.expert import ExpertPanel
    from agents.training.vec_env import BatchedVecEnv

    env = BatchedVecEnv(write_scenario(tmp_path, STAGE4, NO_JITTER), 2, ("blue", "red"))
    try:
        env.reset()
        world, slots = env.core.world, list(env.core.slots)
        driving = ExpertPanel(world, slots)
        for _ in range(150):  # into the first bend, where the two lanes' experts differ
            env.step(driving.actions())
        both = ExpertPanel(world, slots).actions()
        alone = [ExpertPanel(world, [s]).actions() for s in slots]
        assert both.shape == (4, 2)
        np.testing.assert_array_equal(both[0::2], alone[0])
        np.testing.assert_array_equal(both[1::2], alone[1])
        assert not np.array_equal(alone[0], alone[1])  # two cars, two lanes
    finally:
        env.close()


def test_dagger_fits_one_network_on_both_trainees(tmp_path: Path, monkeypatch) -> None:
    """Shared-policy DAgger: every active entry's state is a sample (padding is not), and a
    run stopped mid-collection continues with the same data."""

    from agents.training.config import ImitationConfig, PPOConfig
    from agents.training.dagger_state import load_snapshot
    from agents.training.imitation import run_dagger
    from agents.training.model import make_model
    from agents.training.vec_env import BatchedVecEnv

    body = NO_JITTER + "[episode]\ntime_limit_s = 2.0\n"
    env = BatchedVecEnv(write_scenario(tmp_path, STAGE4, body), 2, ("blue", "red"), seed=1)
    live: list[int] = []
    step = env.step
    monkeypatch.setattr(env, "step", lambda a: (live.append(int(env.active.sum())), step(a))[1])
    try:
        model = make_model(env, PPOConfig(hidden=(16,)), 1, None)
        imit = ImitationConfig(iterations=2, steps_per_iteration=30, expert_iterations=1,
                               epochs=1, min_episodes=1000)  # fmt: skip
        calls = {"n": 0}

        def stop() -> bool:  # once, in the second iteration's collection
            calls["n"] += 1
            return calls["n"] == 45

        state = tmp_path / "dagger.pt"
        first = run_dagger(model, env, imit, 1, log=lambda m: None, stop=stop, state_file=state)
        assert first.interrupted
        snap = load_snapshot(state)
        assert len(snap.x) == sum(live) and len(snap.y) == len(snap.x)
        rep = run_dagger(model, env, imit, 1, log=lambda m: None, state_file=state)
        assert not rep.interrupted and rep.iterations == 2
        assert rep.samples == sum(live)  # every trainee's active states, both iterations
        assert rep.env_steps == 2 * 30 * 4  # 60 batched steps of 2 worlds x 2 trainees
    finally:
        env.close()
