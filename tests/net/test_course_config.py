"""`[track] generator`: a generated course in a scenario, or one drawn per env / episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cosim.envs.gym_env import CoopDriveEnv
from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.scene.courses import world_course_seed
from cosim.scene.track import Track

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "base_urban_track.toml"
CAR = '\n[[vehicles]]\nname = "blue"\nlane = "right"\n'
BOXES = '\n[obstacles]\nplacement = "course"\ncount = 0\nmax_count = 3\n'


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COOPDRIVE_CACHE", str(tmp_path / "cache"))


def _write(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(f'name = "t"\n{body}{CAR}', encoding="utf-8")
    return path


def test_a_generated_course_is_built_into_the_cache(tmp_path: Path) -> None:
    cfg = load_scenario(_write(tmp_path, "[track]\ngenerator = { seed = 7 }\n" + BOXES))
    assert cfg.track.net.is_relative_to(tmp_path / "cache")
    assert Track.from_net(cfg.track.net, cfg.track.route).n_lanes == 2
    again = load_scenario(_write(tmp_path, "[track]\ngenerator = { seed = 7 }\n", "b.toml"))
    assert again.track.net == cfg.track.net


def test_a_child_generator_replaces_the_parents_net(tmp_path: Path) -> None:
    body = f'extends = "{BASE}"\n[track]\ngenerator = {{ seed = 7 }}\n{BOXES}'
    cfg = load_scenario(_write(tmp_path, body))
    assert cfg.track.net.name == "course.net.xml" and cfg.track.route[0] == "e1"


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("generator = { seed = 7, zoo = 'test' }", "exactly one of seed, seeds or zoo"),
        ("generator = { seed = 7, min_length_m = 200 }", "at least 400"),
        ("generator = { seed = 7, colour = 1 }", "unknown key"),
        ("generator = { seeds = [1, 2], draw = 'race' }", "must be one of"),
        ('generator = { seed = 7 }\nnet = "x.net.xml"', "file not found"),
        ("start_s_m = 5.0", "net: is required but missing"),
    ],
)
def test_bad_generators_are_one_line(tmp_path: Path, body: str, words: str) -> None:
    with pytest.raises(ConfigError, match=words) as info:
        load_scenario(_write(tmp_path, f"[track]\n{body}\n"))
    assert "\n" not in str(info.value) and str(tmp_path) in str(info.value)


def test_generator_and_net_in_one_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "x.net.xml").write_text("<net/>")
    body = '[track]\ngenerator = { seed = 7 }\nnet = "x.net.xml"\nroute = ["a"]\n'
    with pytest.raises(ConfigError, match="not both"):
        load_scenario(_write(tmp_path, body))


def test_world_draw_is_seeded_per_index(tmp_path: Path) -> None:
    cfg = load_scenario(_write(tmp_path, "[track]\ngenerator = { zoo = 'train' }\n" + BOXES))
    picks = [world_course_seed(cfg, i) for i in range(6)]
    assert picks == [world_course_seed(cfg, i) for i in range(6)]
    assert len(set(picks)) >= 4 and all(1000 <= p < 1200 for p in picks)


def test_episode_draw_rebuilds_the_world_on_new_courses(tmp_path: Path, closer) -> None:
    body = "[track]\ngenerator = { seeds = [7, 22], draw = 'episode' }\n" + BOXES
    env = closer(CoopDriveEnv(_write(tmp_path, body)))
    nets = []
    for seed in range(4):
        env.reset(seed=seed)
        env.step(np.zeros(2))
        nets.append(env.world.track.net_file)
        assert env.world.track.length_m == pytest.approx(
            Track.from_net(nets[-1], env.cfg.track.route).length_m
        )
    assert len(set(nets)) == 2
    env.close()
    other = closer(CoopDriveEnv(_write(tmp_path, body, "c.toml")))
    again = []
    for seed in range(4):
        other.reset(seed=seed)
        again.append(other.world.track.net_file)
    assert again == nets


def test_races_move_to_the_course_drawn_per_race(tmp_path: Path) -> None:
    from agents.runs.races import run_races

    body = "[track]\ngenerator = { seeds = [7, 22], draw = 'episode' }\n" + BOXES
    body += "[episode]\ntime_limit_s = 1.0\n"
    cfg = load_scenario(_write(tmp_path, body))
    nets: list[Path] = []

    def seen(world) -> None:
        if not nets or nets[-1] != world.track.net_file:
            nets.append(world.track.net_file)

    results = run_races(cfg, 4, 0, record=False, on_step=seen)
    assert len(results) == 4 and len(set(nets)) == 2


def test_batched_core_world_pick_and_episode_redraw(tmp_path: Path, closer) -> None:
    from cosim.envs.batched import BatchedCore

    world = "[track]\ngenerator = { seeds = [7, 22], draw = 'world' }\n" + BOXES
    cfg = load_scenario(_write(tmp_path, world))
    picks = {world_course_seed(cfg, i) for i in range(8)}
    assert picks == {7, 22}
    index = next(i for i in range(8) if world_course_seed(cfg, i) == 22)
    core = closer(BatchedCore(cfg, 2, "blue", course_index=index))
    assert core.world.track.net_file.parent.name.startswith("seed22_")
    core.close()
    episode = "[track]\ngenerator = { seeds = [7, 22], draw = 'episode' }\n" + BOXES
    core = closer(BatchedCore(load_scenario(_write(tmp_path, episode, "e.toml")), 2, "blue"))
    nets = set()
    for seed in range(4):
        obs = core.reset(seed)
        assert obs.shape[0] == 2
        core.step(np.zeros((2, 2)))
        nets.add(core.world.track.net_file)
    assert len(nets) == 2
