"""Scenario loading: the shipped files, `extends` merging, error attribution, frozen configs."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import pytest
from conftest import REPO, SCENARIOS, time_limit

from cosim.drivers import has_driver
from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.scenario.validate import Context
from sumo_net import design

NET = REPO / "sumo_net" / "urban_track.net.xml"
# scenario files: every TOML under scenarios/ except the shared base (no name, no vehicles)
# and curricula (a list of [[stages]] naming scenarios, read by `coopdrive train`)
SHIPPED = sorted(
    p
    for p in SCENARIOS.rglob("*.toml")
    if p.name != "base_urban_track.toml"
    and "matrices" not in p.parts  # evaluation matrices, not scenarios
    and "[[stages]]" not in p.read_text(encoding="utf-8")  # curricula
)


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _base(folder: Path, extra: str = "") -> Path:
    """A self-contained base scenario; its net path is relative to its own folder."""
    net = os.path.relpath(NET, folder)
    return _write(
        folder / "base.toml",
        f"""name = "base"
laps = 4
[track]
net = "{net}"
route = {json.dumps(design.route())}
[physics]
control_dt_s = 0.1
substeps = 5
[sensors]
ray_angles_deg = [-10.0, 0.0, 10.0]
[[vehicles]]
name = "blue"
lane = "right"
[[vehicles]]
name = "red"
lane = "left"
driver_options = {{ speed_factor = 0.9 }}
{extra}""",
    )


def test_the_shipped_scenarios_are_found() -> None:
    names = {p.stem for p in SHIPPED}
    assert {"stage1_blue_solo", "stage2_red_solo", "stage2_two_avs_no_v2v",
            "stage3_unidirectional", "stage4_bidirectional"} <= names  # fmt: skip


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_every_shipped_scenario_loads(path: Path) -> None:
    cfg = load_scenario(path)
    assert cfg.name == path.stem
    assert cfg.file == path.resolve()
    if cfg.track.generator is None:  # else a generated course (tests/net)
        assert cfg.track.net == NET.resolve()
        assert cfg.track.route == tuple(design.route())
    # the paper's numbers, from the base file
    assert cfg.physics.friction_peak == 0.3 and cfg.physics.friction_slide == 0.25
    assert cfg.physics.top_speed_kmh == 40.0 and cfg.physics.max_steer_deg == 25.0
    assert cfg.sensors.range_m == 50.0
    assert cfg.rewards.hit_vehicle == -20.0 and cfg.rewards.hit_border == -10.0
    assert cfg.obstacles.layout_set in ("heldout", "validation", "train")
    assert cfg.start.s_jitter_m == 20.0
    assert all(has_driver(v.driver) for v in cfg.vehicles)
    assert len(set(cfg.vehicle_names)) == len(cfg.vehicles) >= 1


def test_shipped_stage_details() -> None:
    s4 = load_scenario(SCENARIOS / "stage4_bidirectional.toml")
    assert s4.v2v.topology == "bidirectional" and s4.rewards.caring == 100.0
    assert [(v.name, v.lane) for v in s4.vehicles] == [("blue", "right"), ("red", "left")]
    s3 = load_scenario(SCENARIOS / "stage3_unidirectional.toml")
    assert (s3.v2v.topology, s3.v2v.sender, s3.v2v.receiver) == ("unidirectional", "blue", "red")
    s2 = load_scenario(SCENARIOS / "stage2_two_avs_no_v2v.toml")
    assert s2.laps == 20 and s2.v2v.topology == "none" and s2.rewards.caring == 0.0
    s1 = load_scenario(SCENARIOS / "stage1_blue_solo.toml")
    assert s1.vehicle_names == ("blue",) and s1.vehicle("blue").lane == "right"
    with pytest.raises(KeyError):
        s1.vehicle("red")


def test_extends_merges_tables_key_by_key_and_arrays_replace(tmp_path) -> None:
    base = _base(tmp_path / "a")
    top = _write(
        tmp_path / "b" / "top.toml",
        f"""extends = "{os.path.relpath(base, tmp_path / "b")}"
name = "top"
[physics]
substeps = 3
[sensors]
ray_angles_deg = [0.0]
[[vehicles]]
name = "green"
lane = "left"
""",
    )
    cfg = load_scenario(top)
    assert cfg.name == "top" and cfg.laps == 4  # laps inherited
    assert cfg.physics.substeps == 3 and cfg.physics.control_dt_s == 0.1  # key by key
    assert cfg.sensors.ray_angles_deg == (0.0,)  # arrays replace
    assert cfg.vehicle_names == ("green",)  # arrays of tables replace too
    assert cfg.track.net == NET.resolve()  # relative to the base file, not the top file


def test_three_level_chain_and_inline_table_merge(tmp_path) -> None:
    base = _base(tmp_path)
    _write(tmp_path / "mid.toml", 'extends = "base.toml"\nlaps = 7\n[physics]\nsubsteps = 2\n')
    top = _write(
        tmp_path / "top.toml",
        'extends = "mid.toml"\nname = "top3"\n[physics]\ncontrol_dt_s = 0.2\n',
    )
    cfg = load_scenario(top)
    assert (cfg.name, cfg.laps) == ("top3", 7)
    assert (cfg.physics.substeps, cfg.physics.control_dt_s) == (2, 0.2)
    assert cfg.vehicle("red").driver_options["speed_factor"] == 0.9
    assert base.exists()


def test_error_names_the_base_file_for_an_inherited_field(tmp_path) -> None:
    base = _base(tmp_path / "a", "[obstacles]\ncount = 99\n")
    rel = os.path.relpath(base, tmp_path)
    top = _write(
        tmp_path / "top.toml", f'extends = "{rel}"\nname = "top"\n[obstacles]\nmode = "none"\n'
    )
    with pytest.raises(ConfigError) as err:
        load_scenario(top)
    assert err.value.file == str(base.resolve())
    assert err.value.field == "[obstacles].count"
    assert "at most 20" in err.value.problem
    # the same value in the top file is blamed on the top file
    top2 = _write(
        tmp_path / "top2.toml",
        f'extends = "{os.path.relpath(base, tmp_path)}"\nname = "top"\n[obstacles]\ncount = 30\n',
    )
    with pytest.raises(ConfigError) as err:
        load_scenario(top2)
    assert err.value.file == str(top2) and err.value.field == "[obstacles].count"


def test_error_in_an_inherited_vehicle_names_the_base(tmp_path) -> None:
    base = _base(tmp_path / "a")
    text = base.read_text().replace('lane = "left"', 'lane = "centre"')
    base.write_text(text)
    top = _write(tmp_path / "top.toml", f'extends = "{base}"\nname = "t"\n')
    with pytest.raises(ConfigError) as err:
        load_scenario(top)
    assert err.value.file == str(base.resolve()) and err.value.field == "[vehicles[1]].lane"


def test_overrides_are_validated_as_the_command_line(tmp_path) -> None:
    base = _base(tmp_path)
    assert load_scenario(base, overrides={"laps": 2}).laps == 2
    with pytest.raises(ConfigError) as err:
        load_scenario(base, overrides={"laps": 0})
    assert err.value.file == "command line" and err.value.field == "laps"


def test_extends_cycle_and_bad_extends(tmp_path) -> None:
    _write(tmp_path / "a.toml", 'extends = "b.toml"\nname = "a"\n')
    _write(tmp_path / "b.toml", 'extends = "a.toml"\n')
    with pytest.raises(ConfigError, match="cycle"):
        load_scenario(tmp_path / "a.toml")
    _write(tmp_path / "c.toml", "extends = 3\n")
    with pytest.raises(ConfigError, match="extends: must be a file path string"):
        load_scenario(tmp_path / "c.toml")


def test_config_is_frozen(tmp_path) -> None:
    cfg = load_scenario(_base(tmp_path))
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.name = "other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.physics.substeps = 9  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.vehicles[0].lane = "left"  # type: ignore[misc]
    with pytest.raises(TypeError):
        cfg.vehicle("red").driver_options["speed_factor"] = 2.0  # type: ignore[index]
    assert isinstance(cfg.vehicles, tuple) and isinstance(cfg.track.route, tuple)
    assert isinstance(cfg.sensors.ray_angles_deg, tuple)


def test_defaults_of_an_unset_table(tmp_path) -> None:
    cfg = load_scenario(_base(tmp_path))
    assert cfg.v2v.topology == "none" and math.isinf(cfg.v2v.range_m)
    assert cfg.v2v.partner_slots == 1 and cfg.episode.end_on_crash is False
    assert cfg.rewards.finish == 100.0 and cfg.rewards.checkpoint_other == -2.0


def test_origin_of_an_unset_top_level_key_is_the_top_file(tmp_path) -> None:
    with time_limit(1):
        assert Context("top.toml", tmp_path, {}).origin_of("name") == "top.toml"
