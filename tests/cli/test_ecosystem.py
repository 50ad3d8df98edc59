"""Named scenarios, `coopdrive scenarios`, SUMO outputs and options, provenance,
--ship outside a checkout, --delay, -q (issue 14)."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

from conftest import NO_JITTER, STAGE1, write_scenario

from agents.cli import main
from cosim.catalog import bundled, is_source_checkout, resolve_file


def test_bundled_names_resolve_from_any_folder(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    found = resolve_file("stage4_bidirectional")
    assert found.is_file() and found.name == "stage4_bidirectional.toml"
    assert resolve_file("beyond/four_avs_two_pairs").is_file()
    assert resolve_file("scenarios/stage1_blue_solo.toml").is_file()  # the README's form
    assert resolve_file("nosuch") == Path("nosuch")
    assert {"stage1_blue_solo", "training/stage1_train"} <= set(bundled())


def test_scenarios_command_lists_the_bundled_files(capsys) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "stage4_bidirectional" in out and "sharing and caring" in out
    assert "base_urban_track" not in out  # not a scenario by itself
    assert "matrices/paper" in out


def test_check_by_name_and_unknown_name(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["check", "stage4_bidirectional"]) == 0
    assert "stage4_bidirectional" in capsys.readouterr().out
    assert main(["check", "nosuch_scenario"]) == 2
    assert "nosuch_scenario: file not found" in capsys.readouterr().err


def test_ship_refused_outside_a_checkout(tmp_path, monkeypatch, capsys) -> None:
    import agents.policy_io

    assert is_source_checkout(agents.policy_io.MODELS_DIR)
    fake = tmp_path / "site-packages" / "agents" / "models"
    fake.mkdir(parents=True)
    monkeypatch.setattr(agents.policy_io, "MODELS_DIR", fake)
    assert main(["train", "curriculum", "--ship", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert "--ship" in err and "installed package" in err
    assert not (tmp_path / "t").exists()


def test_ship_refuses_to_replace_another_curriculums_models(tmp_path, capsys) -> None:
    """A copy of the paper's curriculum (stages stage1..4) must not overwrite the shipped
    models of scenarios/curriculum.toml; the zoo curriculum's stages have their own names."""
    from conftest import REPO

    from agents.training.config import load_curriculum

    scen = (REPO / "scenarios").as_posix()
    text = (REPO / "scenarios" / "curriculum.toml").read_text()
    copy = tmp_path / "my_curriculum.toml"
    copy.write_text(text.replace('"training/', f'"{scen}/training/').replace(
        '"validation/', f'"{scen}/validation/'))  # fmt: skip
    assert main(["train", str(copy), "--ship", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert "--ship" in err
    assert "agents/models/stage1/ holds the model of scenarios/curriculum.toml" in err
    assert not (tmp_path / "t").exists()
    names = [s.name for s in load_curriculum(REPO / "scenarios" / "curriculum_dist.toml").stages]
    assert names == ["dist_stage1", "dist_stage2", "dist_stage3", "dist_stage4"]


def test_delay_needs_gui_and_quiet_flag(capsys) -> None:
    assert main(["run", "stage1_blue_solo", "--delay", "50"]) == 2
    assert "--delay: only applies with --gui" in capsys.readouterr().err
    assert main(["-q", "scenarios"]) == 0
    assert main(["--version"]) == 0
    assert "coopdrive" in capsys.readouterr().out


def test_bad_sumo_option_is_refused(tmp_path, capsys) -> None:
    path = write_scenario(tmp_path, STAGE1, '[sumo]\noptions = { "remote-port" = 1 }\n')
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "[sumo].options" in err and "'remote-port' is not allowed" in err
    path = write_scenario(tmp_path, STAGE1, '[sumo]\noutputs = ["netstate"]\n', "b.toml")
    assert main(["check", str(path)]) == 2
    assert "[sumo].outputs" in capsys.readouterr().err


def test_sumo_outputs_provenance_and_one_based_races(tmp_path, capsys) -> None:
    body = (
        NO_JITTER
        + '[sumo]\noutputs = ["fcd", "tripinfo", "summary", "collisions"]\n'
        + 'options = { "tripinfo-output.write-unfinished" = true }\n'
    )
    scenario = write_scenario(tmp_path, STAGE1, body)
    out = tmp_path / "out"
    rc = main(["run", str(scenario), "--laps", "1", "--out", str(out), "--quiet", "--no-record"])
    assert rc == 0, capsys.readouterr().err
    for output in ("fcd", "tripinfo", "summary", "collisions"):
        text = (out / "sumo" / f"race_0001.{output}.xml").read_text()
        assert text.rstrip().endswith(">"), output
    assert 'id="w0_blue"' in (out / "sumo" / "race_0001.fcd.xml").read_text()
    with (out / "results.csv").open() as fh:
        assert [r["race"] for r in csv.DictReader(fh)] == ["1"]
    doc = json.loads((out / "results.json").read_text())
    prov = doc["meta"]["provenance"]
    assert prov["coopdrive"] and prov["versions"]["libsumo"] == "1.28.0"
    assert prov["versions"]["torch"] and prov["versions"]["stable-baselines3"]
    assert prov["scenario_sha256"].startswith("sha256:") and len(prov["commit"]) == 40
    assert doc["races"][0]["race"] == 1 and doc["races"][0]["records"][0]["race"] == 1


def test_shipped_manifests_name_no_machine_paths() -> None:
    from agents.policy_io import shipped_models

    for name, path in shipped_models().items():
        text = path.with_name("manifest.json").read_text()
        for root in ("/work/", "/tmp/", "/home/", os.path.expanduser("~") + "/"):
            assert f'"{root}' not in text, (name, root)


def test_ship_writes_the_sb3_zip_too(tmp_path, monkeypatch) -> None:
    import shutil

    import agents.policy_io
    from agents.commands.train import ship
    from agents.policy_formats import load_weights

    src = agents.policy_io.shipped_models()["stage1"].parent
    run = tmp_path / "run" / "stage1"
    run.mkdir(parents=True)
    for f in ("policy.npz", "manifest.json", "episodes.csv", "evals.csv"):
        shutil.copyfile(src / f, run / f)
    monkeypatch.setattr(agents.policy_io, "MODELS_DIR", tmp_path / "models")
    (dst,) = ship(tmp_path / "run", ["stage1"])
    zipped = load_weights(dst / "policy.zip")
    assert all(
        (a == c).all() for (a, _), (c, _) in zip(zipped.pi, load_weights(dst / "policy.npz").pi,
                                                 strict=True)
    )  # fmt: skip


def test_networks_and_matrix_scenarios_by_name(tmp_path, capsys) -> None:
    path = write_scenario(tmp_path, STAGE1, '[track]\nnet = "urban_track"\n')
    assert main(["check", str(path)]) == 0
    assert "urban_track.net.xml" in capsys.readouterr().out
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\nraces = 1\nseeds = [0]\n[[cells]]\nlabel = "a"\n'
                      'scenario = "stage1_blue_solo"\n')  # fmt: skip
    from agents.evaluation.matrix import load_matrix

    (cell,) = load_matrix(matrix).cells
    assert cell.scenario.endswith("stage1_blue_solo.toml")


def test_sumo_args_and_gui_delay() -> None:
    from dataclasses import replace

    from agents.runs.checks import with_gui_delay
    from cosim.scenario.loader import load_scenario
    from cosim.sumo.outputs import output_args, sumo_option_args

    cfg = load_scenario(STAGE1)
    assert sumo_option_args(cfg.sumo) == ()  # plain SUMO never gets --delay
    assert sumo_option_args(cfg.sumo, gui=True) == ("--delay", "100.0")  # real time
    slow = with_gui_delay(cfg, 250.0, gui=True)
    assert sumo_option_args(slow.sumo, gui=True) == ("--delay", "250.0")
    sumo = replace(cfg.sumo, outputs=("tripinfo", "fcd"), options={"default.speeddev": 0.0})
    assert sumo_option_args(sumo) == ("--default.speeddev", "0.0")
    args = output_args(sumo, Path("o"), 3)
    assert args == ("--tripinfo-output", "o/race_0003.tripinfo.xml",
                    "--fcd-output", "o/race_0003.fcd.xml")  # fmt: skip
