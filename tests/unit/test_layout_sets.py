"""Three disjoint obstacle-layout sets by construction: test (held-out), validation (model
selection) and training; and model selection is refused on anything but validation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import REPO

from agents.cli import main
from agents.training.config import load_curriculum
from cosim.scenario.loader import load_scenario
from cosim.scenario.placement_tables import ObstacleConfig
from cosim.world.layout import (
    HELDOUT_SEED,
    VALIDATION_SEED,
    draw_layout,
    heldout_layouts,
    layout_key,
    validation_layouts,
)

CURRICULA = [
    REPO / "scenarios" / "curriculum.toml",
    REPO / "scenarios" / "curriculum_pure_ppo.toml",
    REPO / "scenarios" / "beyond" / "curriculum_no_caring.toml",
]
TESTS = {  # the paper's test scenario each validation scenario is drawn apart from
    "stage1_val": "stage1_blue_solo",
    "stage2_val": "stage2_red_solo",
    "stage3_val": "stage3_unidirectional",
    "stage4_val": "stage4_bidirectional",
}


def keys(layouts) -> set:
    return {layout_key(x) for x in layouts}


@pytest.mark.parametrize(
    "cfg",
    [
        ObstacleConfig(),
        ObstacleConfig(count=1, s_range_m=(470.0, 480.0), heldout_layouts=8, validation_layouts=6),
        ObstacleConfig(count=3, min_gap_m=20.0, s_range_m=(400.0, 570.0)),
    ],
    ids=["default", "small", "three_boxes"],
)
def test_test_validation_and_training_sets_are_disjoint(cfg: ObstacleConfig) -> None:
    assert HELDOUT_SEED != VALIDATION_SEED  # separate seed streams
    test = keys(heldout_layouts(replace(cfg, layout_set="heldout")))
    val = keys(validation_layouts(replace(cfg, layout_set="validation")))
    assert len(test) == min(cfg.heldout_layouts, len(test)) and val and not test & val
    rng = np.random.default_rng(5)
    train_cfg = replace(cfg, layout_set="train")
    train = {layout_key(draw_layout(train_cfg, rng)) for _ in range(2000)}
    assert not train & test and not train & val
    # a validation scenario draws only validation layouts
    vcfg = replace(cfg, layout_set="validation")
    drawn = {layout_key(draw_layout(vcfg, rng)) for _ in range(300)}
    assert drawn <= val


def test_the_shipped_validation_scenarios_differ_from_their_tests_only_in_layouts() -> None:
    for val_name, test_name in TESTS.items():
        val = load_scenario(REPO / "scenarios" / "validation" / f"{val_name}.toml")
        test = load_scenario(REPO / "scenarios" / f"{test_name}.toml")
        assert val.obstacles.layout_set == "validation" and test.obstacles.layout_set == "heldout"
        assert replace(val.obstacles, layout_set="heldout") == test.obstacles
        assert val.vehicles == test.vehicles and val.v2v == test.v2v and val.start == test.start
        assert not keys(validation_layouts(val.obstacles)) & keys(heldout_layouts(test.obstacles))


@pytest.mark.parametrize("path", CURRICULA, ids=[p.stem for p in CURRICULA])
def test_shipped_curricula_select_weights_on_validation_layouts(path) -> None:
    for stage in load_curriculum(path).stages:
        assert stage.eval_scenario.parent.name == "validation"
        assert load_scenario(stage.eval_scenario).obstacles.layout_set == "validation"
        train = load_scenario(stage.scenario).obstacles
        assert train.layout_set == "train"


def test_selection_on_the_test_layouts_is_refused(tmp_path, capfd) -> None:
    scen = REPO / "scenarios"
    text = CURRICULA[0].read_text()
    text = text.replace('eval_scenario = "validation/stage2_val.toml"', 'eval_scenario = "X"')
    text = text.replace('scenario = "', f'scenario = "{scen}/')
    text = text.replace(f'"{scen}/X"', f'"{scen}/stage2_red_solo.toml"')  # a test scenario
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    assert main(["train", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[stages[1]].eval_scenario" in err[0] and "heldout" in err[0]
    assert not (tmp_path / "o").exists()


def test_selection_on_zoo_test_courses_is_refused() -> None:
    from agents.training.evaluation import check_selection
    from cosim.errors import ConfigError
    from cosim.scenario.schema import CourseGeneratorConfig

    val = load_scenario(REPO / "scenarios" / "validation" / "stage1_val.toml")
    check_selection(val, "c.toml", "[stages[0]].eval_scenario")  # validation layouts: fine
    on_test = replace(val, track=replace(val.track, generator=CourseGeneratorConfig(zoo="test")))
    with pytest.raises(ConfigError, match="track zoo's test set"):
        check_selection(on_test, "c.toml", "[stages[0]].eval_scenario")
    heldout = replace(val, obstacles=replace(val.obstacles, layout_set="heldout"))
    with pytest.raises(ConfigError, match="layout_set 'heldout'"):
        check_selection(heldout, "c.toml", "[stages[0]].eval_scenario")


def test_models_say_which_set_selected_the_shipped_weights(capsys) -> None:
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    said = {lines[i - 2].split()[0]: ln for i, ln in enumerate(lines) if "weights selected" in ln}
    # every stage model, the no-caring pair included, was selected on validation layouts
    for stage in ("stage1", "stage2", "stage3", "stage4", "stage3_nocaring", "stage4_nocaring"):
        val = stage.removesuffix("_nocaring")
        assert f"selected on validation layouts of scenarios/validation/{val}_val.toml" in (
            said[stage]
        )


def test_models_say_plainly_when_a_manifest_has_no_selection_record(
    tmp_path, monkeypatch, capsys
) -> None:
    """A model made before validation layouts existed names its evaluation scenario and
    says that the test layouts picked it; its imitation-only row comes from evals.csv."""
    import json

    import agents.policy_io as pio

    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "policy.npz").write_bytes(b"")
    (folder / "manifest.json").write_text(
        json.dumps({"trainee": "red", "eval_scenario": "scenarios/stage3_unidirectional.toml",
                    "evaluation": {"crash_free": 1.0, "laps": 20, "timesteps": 200000}})
    )  # fmt: skip
    (folder / "evals.csv").write_text(
        "stage,timesteps,crash_free,mean_lap_time_s\nold,0,0.6,73.4\nold,200000,1.0,69.6\n"
    )
    monkeypatch.setattr(pio, "shipped_models", lambda: {"old": folder / "policy.npz"})
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    assert "weights selected on scenarios/stage3_unidirectional.toml (no selection record" in out
    assert "imitation only (PPO step 0) 60 % crash-free, lap 73.40 s" in out
