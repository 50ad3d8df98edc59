"""`coopdrive drive` headless (SDL's dummy video driver, injected keys) and the keyboard
driver's key mapping and ramps."""

from __future__ import annotations

import csv
import json
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import STAGE1, STAGE4, write_scenario

from agents.cli import main
from agents.drivers.keyboard import KeyboardDriver, key_targets, make_keyboard, use_key_source
from agents.runs.replay_io import load_replay, replay_path
from cosim.drivers import make_driver
from cosim.errors import CoopDriveError

LIMIT_S = 4.0  # each race is cut to 4 s (40 steps)


@pytest.fixture
def short_stage4(tmp_path):
    """Stage 4 (blue and red, lane keeping) with races cut to 4 s."""
    return write_scenario(tmp_path, STAGE4, f"[episode]\ntime_limit_s = {LIMIT_S}\n")


@pytest.fixture
def headless(monkeypatch):
    """SDL without a screen: the window exists but is never shown."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")


def test_key_mapping() -> None:
    assert key_targets(set()) == (0.0, 0.0)
    assert key_targets({"left"}) == (1.0, 0.0)  # + steer = left (cosim.drivers)
    assert key_targets({"right"}) == (-1.0, 0.0)
    assert key_targets({"up"}) == (0.0, 1.0)
    assert key_targets({"down"}) == (0.0, -1.0)
    assert key_targets({"left", "right", "up", "down"}) == (0.0, 0.0)  # opposites cancel
    assert key_targets({"up", "left"}) == (1.0, 1.0)
    with pytest.raises(ValueError, match="unknown key"):
        key_targets({"jump"})


def test_pygame_keys_maps_arrows_and_wasd(monkeypatch) -> None:
    import pygame

    from agents.drivers import keyboard

    pygame.display.quit()
    with pytest.raises(CoopDriveError, match="coopdrive drive"):  # no window: `run` refuses
        keyboard.pygame_keys()
    held = {pygame.K_a, pygame.K_UP}
    monkeypatch.setattr(pygame.display, "get_init", lambda: True)
    monkeypatch.setattr(pygame.key, "get_pressed", lambda: _Pressed(held))
    assert keyboard.pygame_keys() == {"left", "up"}
    held.clear()
    held.update({pygame.K_d, pygame.K_s})
    assert keyboard.pygame_keys() == {"right", "down"}


class _Pressed:
    def __init__(self, held: set[int]):
        self.held = held

    def __getitem__(self, key: int) -> bool:
        return key in self.held


def test_ramps_are_rate_limited() -> None:
    keys: set[str] = set()
    drv = KeyboardDriver(3.0, 5.0, 4.0, key_source=lambda: keys)  # steer, centre, throttle
    drv.reset(SimpleNamespace(dt_s=0.1))
    keys |= {"left", "up"}
    out = [drv.act(None) for _ in range(4)]  # steer +0.3 a step, throttle +0.4 a step
    assert [round(s, 6) for s, _ in out] == [0.3, 0.6, 0.9, 1.0]
    assert [round(t, 6) for _, t in out] == [0.4, 0.8, 1.0, 1.0]
    keys.discard("left")
    keys.add("right")  # reversing: back to 0 at the centring rate (0.5 a step), then build up
    steer = [round(drv.act(None)[0], 6) for _ in range(4)]
    assert steer == [0.5, 0.0, -0.3, -0.6]
    keys.clear()
    s, t = drv.act(None)
    assert (round(s, 6), round(t, 6)) == (-0.1, 0.6)  # released: both ease back to 0
    drv.reset(SimpleNamespace(dt_s=0.05))
    assert drv.act(None) == (0.0, 0.0)


def test_registered_with_checked_options() -> None:
    drv = make_driver("keyboard", {"steer_rate": 2})
    assert isinstance(drv, KeyboardDriver) and drv.steer_rate == 2.0
    for bad, word in (
        ({"steer": 1.0}, "unknown"),
        ({"steer_rate": 0}, r"\(0, 100\]"),
        ({"throttle_rate": float("nan")}, "throttle_rate"),
        ({"centre_rate": True}, "number"),
        ({"steer_rate": "fast"}, "number"),
    ):
        with pytest.raises(ValueError, match=word):
            make_keyboard(bad)


def test_drive_headless_records_like_run(short_stage4, tmp_path, headless, capsys) -> None:
    out = tmp_path / "drive"
    argv = ["drive", str(short_stage4), "--vehicle", "red", "--speed", "50", "--out", str(out)]
    with use_key_source(lambda: {"up"}):  # full throttle, wheel straight
        assert main([*argv, "--rays"]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [
        "replays", "results.csv", "results.json", "trajectories.png"
    ]  # fmt: skip
    with (out / "results.csv").open() as fh:
        rows = {r["vehicle"]: r for r in csv.DictReader(fh)}
    assert rows["red"]["driver"] == "keyboard" and rows["blue"]["driver"] == "lane_keeping"
    assert rows["red"]["status"] == "racing" and rows["red"]["finished"] == "0"  # 4 s: no finish
    meta = json.loads((out / "results.json").read_text())["meta"]
    assert meta["command"] == "drive" and meta["keyboard_vehicle"] == "red"
    assert meta["vehicles"]["red"]["driver"] == "keyboard"
    rep = load_replay(replay_path(out, 1))
    assert rep.n_steps == 41 and rep.names == ("blue", "red")
    red = rep.poses[1]
    moved = np.hypot(*(red[-1, 1:3] - red[0, 1:3]))
    assert moved > 5.0  # held throttle for 4 s from rest
    assert abs(red[-1, 2] - red[0, 2]) < 0.5  # wheel straight: no drift across the lane
    assert np.all(np.diff(red[:, 4]) >= -1e-6)  # the speed only grows


def test_escape_keeps_the_finished_races(short_stage4, tmp_path, headless, capsys) -> None:
    import pygame

    calls = [0]

    def keys() -> set[str]:
        calls[0] += 1
        if calls[0] == 45:  # 40 steps of race 1, then 5 into race 2: press Esc
            pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_ESCAPE))
        return {"up", "left"} if calls[0] % 3 else {"up"}

    out = tmp_path / "drive"
    with use_key_source(keys):
        rc = main(["drive", str(short_stage4), "--laps", "3", "--speed", "50", "--out", str(out)])
    assert rc == 0
    assert "stopped after 1 of 3 races" in capsys.readouterr().err
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["races"]) == 1 and doc["meta"]["keyboard_vehicle"] == "blue"  # no human
    assert sorted(p.name for p in (out / "replays").iterdir()) == ["race_0001.npz"]


def test_no_display_is_one_line(short_stage4, tmp_path, monkeypatch, capsys) -> None:
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(var, raising=False)
    out = tmp_path / "drive"
    assert main(["drive", str(short_stage4), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "display" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--vehicle", "green"], "--vehicle"),
        (["--speed", "0"], "--speed"),
        (["--laps", "0"], "--laps"),
    ],
)
def test_bad_options(short_stage4, tmp_path, headless, capsys, extra, word) -> None:
    out = tmp_path / "drive"
    assert main(["drive", str(short_stage4), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_run_refuses_a_keyboard_vehicle(tmp_path, capsys) -> None:
    body = '[[vehicles]]\nname = "you"\nlane = "right"\nkind = "human"\ndriver = "keyboard"\n'
    scenario = write_scenario(tmp_path, STAGE1, body)
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--laps", "1", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "coopdrive drive" in err[0]  # refused before anything runs
    assert not out.exists()
