"""Every script in examples/ runs (tiny budgets), from an empty folder (issue 14)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ARGS = {  # short runs: what each script's optional argument allows
    "train_sb3.py": "128",
    "pettingzoo_loop.py": "30",
    "custom_scenario.py": "1",
    "evaluate_matrix.py": "1",
}


def test_every_example_is_tested() -> None:
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(ARGS)


@pytest.mark.parametrize("script", sorted(ARGS))
def test_example_runs(script, tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [script, ARGS[script]])
    try:
        runpy.run_path(str(EXAMPLES / script), run_name="__main__")
    except SystemExit as stop:
        assert stop.code in (0, None)
    out = capsys.readouterr().out
    expected = {
        "train_sb3.py": "saved ppo_stage1.zip",
        "pettingzoo_loop.py": "blue: return",
        "custom_scenario.py": "my_scenario",
        "evaluate_matrix.py": "failed 0",
    }[script]
    assert expected in out
    if script == "evaluate_matrix.py":  # the evaluation's files carry their provenance
        import json

        for name in ("summary.json", "matrix.json"):
            prov = json.loads((tmp_path / "eval_out" / name).read_text())["provenance"]
            assert prov["versions"]["libsumo"] and prov["scenario_sha256"].startswith("sha256:")
