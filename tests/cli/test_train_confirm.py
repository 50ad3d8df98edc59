"""`confirm_top`: after PPO the K best evaluated weights race again on `confirm_laps`
fresh validation races, and the best of that round is the stage's policy; the manifest
says which and how each did. A fresh (non-resume) run into a used folder starts clean."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from test_train import tiny_curriculum

from agents.cli import main


def _confirming(folder: Path) -> Path:
    cur = tiny_curriculum(folder, stages=1)
    text = cur.read_text().replace(
        "eval_laps = 1", "eval_laps = 1\nconfirm_top = 2\nconfirm_laps = 2", 1
    )
    cur.write_text(text)
    return cur


@pytest.mark.slow  # ~40 s: imitation, 256 PPO steps, 3 evaluations and 2 confirmations
def test_the_confirmation_round_picks_the_policy(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main(["train", str(_confirming(tmp_path)), "--out", str(out), "--quiet"]) == 0
    sdir = out / "stage1"
    m = json.loads((sdir / "manifest.json").read_text())
    conf = m["confirmation"]
    assert m["selection"]["confirm_top"] == 2 and conf["races"] == 2 and conf["seed"] == 8
    steps = [c["timesteps"] for c in conf["candidates"]]
    assert len(steps) == 2 and conf["kept_timesteps"] in steps
    with (sdir / "confirm.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(int(r["timesteps"]) for r in rows) == sorted(steps)
    kept = sdir / f"top_{conf['kept_timesteps']}.npz"
    assert (sdir / "policy.npz").read_bytes() == kept.read_bytes()
    assert m["evaluation"]["timesteps"] == conf["kept_timesteps"]  # its own periodic result
    with (sdir / "evals.csv").open() as fh:
        periodic = {int(r["timesteps"]) for r in csv.DictReader(fh)}
    assert set(steps) <= periodic and len(list(sdir.glob("top_*.npz"))) == 2

    # a second run without --resume into the same folder: nothing of the first is reused
    assert main(["train", str(_confirming(tmp_path)), "--out", str(out), "--quiet"]) == 0
    with (sdir / "evals.csv").open() as fh:
        again = [int(r["timesteps"]) for r in csv.DictReader(fh)]
    assert len(again) == len(periodic)  # not appended to the first run's rows
    assert len(list(sdir.glob("top_*.npz"))) == 2


def test_top_candidates_and_the_round_without_training(tmp_path: Path) -> None:
    """The K best by the periodic rule are kept (files of the others removed); the round
    races each once more, resumes where a stop cut it, and keeps its own best."""
    from dataclasses import replace

    from agents.training.config import load_curriculum
    from agents.training.stage_eval import StageEvaluation

    cfg = load_curriculum(_confirming(tmp_path))
    stage = replace(cfg.stages[0], confirm_top=2, confirm_laps=5)
    confirm_rates = {"top_100.npz": 0.4, "top_200.npz": 0.8, "top_300.npz": 0.6}
    raced: list[str] = []
    stop = {"now": False}

    class FakeEvaluator:
        def evaluate(self, scenario, models, trainee, laps, seed, should_stop):
            assert laps == 5 and seed == cfg.seed + 8
            name = Path(models[trainee]).name
            if stop["now"]:
                return None
            raced.append(name)
            return {"laps": 5, "crash_free": confirm_rates[name], "accidents": 0,
                    "mean_lap_time_s": 70.0, "own_lane_share": 1.0}  # fmt: skip

    ev = StageEvaluation(cfg, stage, None, tmp_path, {}, FakeEvaluator(), {},  # type: ignore[arg-type]
                         lambda d, s: None, lambda: False, lambda m: None)  # fmt: skip
    for steps, rate in ((100, 0.9), (200, 0.5), (300, 0.7)):  # periodic: 100 > 300 > 200
        cand = tmp_path / "candidate.npz"
        cand.write_bytes(f"weights {steps}".encode())
        ev._keep_top(cand, {"crash_free": rate, "mean_lap_time_s": 70.0, "timesteps": steps})
    assert [t["timesteps"] for t in ev.state["tops"]] == [100, 300]
    assert sorted(p.name for p in tmp_path.glob("top_*.npz")) == ["top_100.npz", "top_300.npz"]
    stop["now"] = True
    assert ev.confirm() is None and raced == []
    stop["now"] = False
    kept = ev.confirm()
    assert raced == ["top_100.npz", "top_300.npz"]
    assert kept == tmp_path / "top_300.npz" and kept.read_bytes() == b"weights 300"
    assert ev.state["confirmation"]["kept_timesteps"] == 300  # 0.6 of 5 beats 0.4 of 5
    assert ev.state["kept"]["crash_free"] == 0.7  # its periodic evaluation, for the manifest
    assert ev.confirm() == kept and raced == ["top_100.npz", "top_300.npz"]  # not raced again


def test_a_stage_may_skip_the_warm_up() -> None:
    """`imitate = false`: PPO straight from the start weights in an imitation curriculum."""
    from conftest import REPO

    from agents.training.config import load_curriculum

    cfg = load_curriculum(REPO / "scenarios" / "curriculum_dist_shared_chain.toml")
    assert cfg.uses_imitation
    assert [cfg.imitates(s) for s in cfg.stages] == [True] * 5 + [False]
    last = cfg.stages[-1]
    assert last.confirm_top == 3 and cfg.ppo_for(last).anchor_coef == 0.0
