"""Pure-PPO mode of the curriculum (`mode = "pure_ppo"`): validated, and a tiny run trains
with PPO alone, never building the scripted expert or running the imitation."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from conftest import REPO
from test_train import tiny_curriculum

from agents.cli import main
from agents.training.config import load_curriculum
from cosim.errors import ConfigError


def pure_text(folder: Path) -> str:
    """The tiny one-stage curriculum switched to pure PPO."""
    text = tiny_curriculum(folder, stages=1).read_text()
    text = text.replace('name = "paper_curriculum"', 'name = "tiny_pure"\nmode = "pure_ppo"')
    text = re.sub(r"\[imitation\].*?(?=\[\[stages\]\])", "", text, flags=re.S)
    return re.sub(r"anchor_coef = [0-9.]+", "anchor_coef = 0", text)


def write(folder: Path, text: str) -> Path:
    path = folder / "pure.toml"
    path.write_text(text)
    return path


def test_pure_ppo_is_validated(tmp_path: Path) -> None:
    cfg = load_curriculum(write(tmp_path, pure_text(tmp_path)))
    assert cfg.mode == "pure_ppo" and not cfg.uses_imitation
    shipped = load_curriculum(REPO / "scenarios" / "curriculum_pure_ppo.toml")
    assert shipped.mode == "pure_ppo" and shipped.ppo.anchor_coef == 0
    assert load_curriculum(REPO / "scenarios" / "curriculum.toml").uses_imitation
    text = pure_text(tmp_path)
    cases = {
        "[ppo].anchor_coef": text.replace("anchor_coef = 0", "anchor_coef = 0.1"),
        "[imitation]": text.replace("[[stages]]", "[imitation]\niterations = 2\n\n[[stages]]"),
        "mode": text.replace('mode = "pure_ppo"', 'mode = "pure"'),
    }
    for field, bad in cases.items():
        with pytest.raises(ConfigError, match=re.escape(field)):
            load_curriculum(write(tmp_path, bad))


@pytest.mark.slow  # ~30 s on the loaded 2-core machine (SUMO, evaluation worker, one update)
def test_pure_ppo_trains_without_the_expert(tmp_path: Path, monkeypatch) -> None:
    import agents.training.curriculum as cur
    import agents.training.imitation as imitation

    def no_expert(*a, **kw):
        raise AssertionError("pure PPO must not build the expert or run the imitation")

    monkeypatch.setattr(imitation.ExpertPanel, "__init__", no_expert)
    monkeypatch.setattr(cur, "run_dagger", no_expert)
    out = tmp_path / "out"
    text = pure_text(tmp_path).replace("ppo_steps = 256", "ppo_steps = 128")  # one update
    assert main(["train", str(write(tmp_path, text)), "--out", str(out), "--quiet"]) == 0
    sdir = out / "stage1"
    m = json.loads((sdir / "manifest.json").read_text())
    assert m["complete"] and m["mode"] == "pure_ppo" and m["imitation"] == {}
    assert m["steps"]["imitation"] == 0 and m["steps"]["ppo"] >= 128
    assert m["ppo"]["anchor_coef"] == 0
    assert not (sdir / "imitation.csv").exists() and not (sdir / "imitation_state.pt").exists()
