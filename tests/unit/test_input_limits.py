"""Limits that keep any input from hanging a command or exhausting memory: capped,
regular-file reads, bounded nesting, bounded numbers and strings, cut messages, strict
JSON and finite CSV."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from conftest import STAGE1

from agents.runs.results_io import finite, strict_json
from cosim.errors import ConfigError, clip, one_line
from cosim.scenario.loader import load_scenario
from cosim.scenario.validate import MAX_FILE_BYTES, read_toml


def _scenario(tmp_path, body: str, name: str = "s.toml"):
    path = tmp_path / name
    path.write_text(f'extends = "{STAGE1}"\n{body}', encoding="utf-8")
    return path


def test_a_file_over_the_cap_is_refused_before_parsing(tmp_path) -> None:
    path = _scenario(tmp_path, "#" * (MAX_FILE_BYTES + 10) + "\n")
    with pytest.raises(ConfigError, match="larger than 1 MiB"):
        load_scenario(path)


@pytest.mark.parametrize("target", ["/dev/zero", "fifo", "folder"])
def test_special_files_are_not_read(tmp_path, target) -> None:
    if target == "fifo":
        os.mkfifo(tmp_path / "fifo")
        where, what = str(tmp_path / "fifo"), "not a regular file"
    elif target == "folder":
        (tmp_path / "folder").mkdir()
        where, what = str(tmp_path / "folder"), "is a directory"
    else:
        where, what = target, "not a regular file"
    with pytest.raises(ConfigError, match=what):
        read_toml(Path(where), where)
    path = tmp_path / "top.toml"
    path.write_text(f'extends = "{where}"\nname = "x"\n')
    with pytest.raises(ConfigError, match=f"extends: .*{what}"):
        load_scenario(path)


def test_symlink_loops_and_deep_nesting(tmp_path) -> None:
    loop = tmp_path / "loop.toml"
    os.symlink(loop, loop)
    with pytest.raises(ConfigError, match="cannot be read"):
        load_scenario(loop)
    deep = _scenario(tmp_path, "x = " + "[" * 200 + "]" * 200 + "\n")
    with pytest.raises(ConfigError, match="nested more than 32 levels"):
        load_scenario(deep)


@pytest.mark.parametrize(
    ("body", "expect"),
    [("[track]\nstart_s_m = 1e7\n", "[track].start_s_m: must be at most 1000000 m"),
     ("[rewards]\nfinish = 1e5\n", "[rewards].finish: must be at most 10000"),
     ("[rewards]\nprogress_per_m = -inf\n", "[rewards].progress_per_m: must be finite"),
     ("[obstacles]\nheldout_layouts = 5000\n", "heldout_layouts: must be at most 1000"),
     ('[population]\nvehicle = "blue"\nseed = 4294967296\n', "[population].seed: must be at"),
     ('name = "' + "n" * 2000 + '"\n', "name: must be at most 1000 characters, got 2000")],
)  # fmt: skip
def test_fields_without_their_own_bound_are_bounded(tmp_path, body, expect) -> None:
    with pytest.raises(ConfigError) as err:
        load_scenario(_scenario(tmp_path, body))
    assert expect in str(err.value)
    assert len(str(err.value)) < 400


def test_model_path_is_relative_to_the_scenario_file(tmp_path, monkeypatch) -> None:
    (tmp_path / "sub").mkdir()
    body = ('[[vehicles]]\nname = "blue"\nlane = "right"\ndriver = "policy"\n'
            'driver_options = { model_path = "models/p.npz" }\n')  # fmt: skip
    path = _scenario(tmp_path / "sub", body)
    monkeypatch.chdir(tmp_path)  # not where the scenario is
    cfg = load_scenario(path)
    assert cfg.vehicles[0].driver_options["model_path"] == str(tmp_path / "sub/models/p.npz")


def test_clip_and_one_line() -> None:
    assert clip("a" * 10) == "'aaaaaaaaaa'"
    assert clip("a" * 500).endswith("... (500 characters)") and len(clip("a" * 500)) < 110
    assert one_line("x\ny\n" + "z" * 1000, 50).count("\n") == 0
    assert len(one_line("z" * 1000, 50)) == 50


def test_results_json_is_strict_and_csv_finite() -> None:
    doc = {"a": math.inf, "b": [1.0, math.nan, {"c": -math.inf}], "d": 2.5}
    text = strict_json(doc)
    assert json.loads(text) == {"a": None, "b": [1.0, None, {"c": None}], "d": 2.5}
    assert finite((1.0, math.nan)) == [1.0, None]
    from agents.runs.results_io import _fmt

    assert _fmt(math.inf) == "" and _fmt(math.nan) == "" and _fmt(1.23456) == "1.235"
