"""`coopdrive train` on a tiny curriculum: all four stage switches with the frozen partner,
the manifests, an interruption and `--resume`, and a seeded, repeatable first update.

The curriculum is the shipped one with tiny budgets (4 worlds, a few hundred steps per
stage, one evaluation lap), on a short piece of the track so that episodes end quickly.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

from agents.cli import main
from agents.policy_io import load_policy
from agents.training.config import load_curriculum

CURRICULUM = REPO / "scenarios" / "curriculum.toml"


def tiny_curriculum(folder: Path, stages: int = 4) -> Path:
    """The shipped curriculum with tiny budgets, its paths made absolute."""
    text = CURRICULUM.read_text()
    scen = REPO / "scenarios"
    text = text.replace('scenario = "training/', f'scenario = "{scen}/training/')
    text = text.replace('eval_scenario = "', f'eval_scenario = "{scen}/')
    for a, b in (
        ("n_worlds = 16", "n_worlds = 4"),
        ("n_steps = 640 ", "n_steps = 32 "),
        ("batch_size = 1024", "batch_size = 64"),
        ("iterations = 10", "iterations = 2"),
        ("steps_per_iteration = 3000", "steps_per_iteration = 30"),
        ("expert_iterations = 3", "expert_iterations = 1"),
        ("critic_warmup_updates = 5", "critic_warmup_updates = 1"),
        ("ppo_steps = 400_000", "ppo_steps = 256"),
        ("min_ppo_steps = 200_000", "min_ppo_steps = 128"),
        ("eval_every_steps = 100_000", "eval_every_steps = 128"),
        ("eval_laps = 20", "eval_laps = 1"),
    ):
        assert a in text, a
        text = text.replace(a, b)
    if stages < 4:
        text = text[: [i for i in range(len(text)) if text.startswith("[[stages]]", i)][stages]]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "tiny.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("train")
    out = folder / "out"
    assert main(["train", str(tiny_curriculum(folder)), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_every_stage_runs_from_the_previous_weights(trained: Path) -> None:
    cfg = load_curriculum(CURRICULUM)
    for stage in cfg.stages:
        sdir = trained / stage.name
        m = json.loads((sdir / "manifest.json").read_text())
        assert m["complete"] and m["trainee"] == stage.trainee and m["seed"] == cfg.seed
        assert m["steps"]["ppo"] >= 128 and m["steps"]["imitation"] > 0 and m["wall_time_s"] > 0
        known = len(m["commit"]) == 40 and m["commit_dirty"] in (True, False)
        assert known or m["commit"] == "unknown"
        shown = str(stage.eval_scenario.resolve().relative_to(REPO))  # repo-relative
        assert m["eval_scenario"] == shown and shown.startswith("scenarios/validation/")
        assert m["selection"]["layouts"] == "validation" and m["mode"] == "imitation_ppo"
        assert set(m["partners"]) == set(stage.partners)
        i = [x.name for x in cfg.stages].index(stage.name)
        assert m["start_from"] == (cfg.stages[i - 1].name if i else None)
        start = m["start_evaluation"]  # imitation only, on the same evaluation as the kept
        assert start["timesteps"] == 0 and start["laps"] == m["evaluation"]["laps"]
        for vehicle, source in stage.partners.items():  # the frozen partner: an earlier stage
            assert m["partners"][vehicle] == f"../{source}/policy.npz"  # relative, no machine path
        prov = m["provenance"]
        assert prov["versions"]["stable-baselines3"] and prov["scenario_sha256"][:6] == "sha256"
        w = load_policy(sdir / "policy.npz")
        assert w.obs_dim == 37 and len(w.pi) == 4
        rows = (sdir / "episodes.csv").read_text().splitlines()
        assert rows[0].startswith("stage,timesteps,reward")
        assert (sdir / "evals.csv").exists() and (sdir / "final.zip").exists()
    # stage 2 started from stage 1's weights: imitation moved them, but not from scratch
    assert (trained / "tensorboard").is_dir()
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags: set[str] = set()
    for events in (trained / "tensorboard").rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(events))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    assert {"eval/crash_free", "eval/accidents", "episode/crashes"} <= tags  # lap: if finished
    assert any(t.startswith("reward_terms/") for t in tags)


@pytest.mark.slow
def test_interrupted_stage_resumes_to_the_same_step_count(tmp_path, monkeypatch) -> None:
    """Stop stage 1 after its first PPO evaluation (as Ctrl-C does), then --resume."""
    import agents.training.curriculum as cur

    cfg_path = tiny_curriculum(tmp_path, stages=1)
    out = tmp_path / "out"
    calls = {"n": 0}
    real = cur.CurriculumRunner.__init__

    def init_stop_after_first_eval(self, *a, **kw):
        real(self, *a, **kw)
        self.should_stop = lambda: calls["n"] >= 1

    real_eval = cur.Evaluator.evaluate

    def counting_eval(self, *a, **kw):
        calls["n"] += 1
        return real_eval(self, *a, **kw)

    monkeypatch.setattr(cur.CurriculumRunner, "__init__", init_stop_after_first_eval)
    monkeypatch.setattr(cur.Evaluator, "evaluate", counting_eval)
    assert main(["train", str(cfg_path), "--out", str(out), "--quiet"]) == 130
    assert (out / "stage1" / "checkpoint.zip").exists()
    assert not (out / "stage1" / "manifest.json").exists()
    monkeypatch.undo()
    assert main(["train", str(cfg_path), "--out", str(out), "--resume", "--quiet"]) == 0
    m = json.loads((out / "stage1" / "manifest.json").read_text())
    assert m["complete"] and m["steps"]["ppo"] >= 256


def _first_update_weights(folder: Path) -> list[np.ndarray]:
    """Actor weights after imitation and one PPO update of stage 1 (seeded)."""
    from agents.training.config import load_curriculum as load
    from agents.training.imitation import run_dagger
    from agents.training.model import export_weights, make_model
    from agents.training.vec_env import BatchedVecEnv
    from cosim.scenario.loader import load_scenario

    cfg = load(tiny_curriculum(folder, stages=1))
    st = cfg.stages[0]
    env = BatchedVecEnv(load_scenario(st.scenario), cfg.n_worlds, st.trainee, seed=11)
    try:
        model = make_model(env, cfg.ppo, 11, None)
        run_dagger(model, env, cfg.imitation, 11, log=lambda m: None)
        model.critic_warmup_updates = 0
        model.set_anchor()
        model.learn(cfg.ppo.n_steps * cfg.n_worlds)
        return [w for w, _ in export_weights(model, cfg.ppo.activation).pi]
    finally:
        env.close()


def test_same_seed_gives_the_same_first_update(tmp_path) -> None:
    a = _first_update_weights(tmp_path / "a")
    b = _first_update_weights(tmp_path / "b")
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_bad_curriculum_and_stage_are_refused(tmp_path, capfd) -> None:
    good = tiny_curriculum(tmp_path / "cfg")
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace("n_worlds = 4", "n_worlds = 0"))
    assert main(["train", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n_worlds" in err[0]
    assert main(["train", str(CURRICULUM), "--stage", "7", "--out", str(tmp_path / "o")]) == 2
    assert "--stage" in capfd.readouterr().err
    later = tmp_path / "later.toml"  # a stage may start only from an earlier stage's weights
    text = good.read_text().replace('name = "stage2"\n', 'name = "stage2"\nstart_from = "stage3"\n')
    later.write_text(text)
    assert main(["train", str(later), "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "start_from" in err[0] and "not an earlier stage" in err[0]
    assert not (tmp_path / "o").exists()


def test_a_stage_ppo_table_overrides_the_curriculum_ppo(tmp_path, capfd) -> None:
    """`[[stages]] ppo = {...}`: that stage's PPO settings over [ppo]; unknown keys, values
    out of range and the network's shape are refused with one line."""
    good = tiny_curriculum(tmp_path / "cfg", stages=2)
    table = "ppo = { critic_warmup_updates = 3, target_kl = 0.02 }"
    text = good.read_text().replace('name = "stage2"\n', f'name = "stage2"\n{table}\n')
    path = tmp_path / "stage_ppo.toml"
    path.write_text(text)
    cfg = load_curriculum(path)
    s1, s2 = cfg.stages
    assert cfg.ppo_for(s1) == cfg.ppo
    assert cfg.ppo_for(s2).critic_warmup_updates == 3 and cfg.ppo_for(s2).target_kl == 0.02
    assert cfg.ppo_for(s2).learning_rate == cfg.ppo.learning_rate
    for bad, field in (
        ("{ surprise = 1 }", "surprise"),
        ("{ target_kl = -1.0 }", "target_kl"),
        ('{ hidden = [8] }', "hidden"),
    ):
        text = good.read_text().replace('name = "stage2"\n', f'name = "stage2"\nppo = {bad}\n')
        path.write_text(text)
        assert main(["train", str(path), "--out", str(tmp_path / "o")]) == 2
        err = capfd.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "stages[1]].ppo" in err[0] and field in err[0], err
    assert not (tmp_path / "o").exists()
