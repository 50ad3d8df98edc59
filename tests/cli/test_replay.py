"""`coopdrive replay` (GIF of a recorded race) and the top-down renderer it draws with."""

from __future__ import annotations

import io

import numpy as np
import pytest
from conftest import STAGE4, write_scenario
from PIL import Image

from agents.cli import main
from agents.viz.frames import Camera, Frame, TrackLines, follow_camera
from agents.viz.render import BACKGROUND, OBSTACLE, ROAD, SUMO_CAR, Renderer

BLUE = (0x1F, 0x5F, 0xD6)  # agents.viz.plots.PAPER_COLOURS
RED = (0xD6, 0x27, 0x28)
LIMIT_S = 20.0  # a short race: 200 steps, 201 recorded frames


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 1-race `coopdrive run` of stage 4 (blue and red) cut to 20 s."""
    tmp = tmp_path_factory.mktemp("replay")
    scenario = write_scenario(tmp, STAGE4, f"[episode]\ntime_limit_s = {LIMIT_S}\n")
    out = tmp / "run"
    capture = pytest.MonkeyPatch()
    capture.setattr("sys.stdout", io.StringIO())
    capture.setattr("sys.stderr", io.StringIO())
    try:
        rc = main(["run", str(scenario), "--laps", "1", "--out", str(out), "--quiet"])
    finally:
        capture.undo()
    assert rc == 0
    return out


def test_gif_follows_the_first_vehicle(run_dir, tmp_path, capsys) -> None:
    gif = tmp_path / "race.gif"
    rc = main(["replay", str(run_dir), "--out", str(gif), "--size", "320x240", "--rays"])
    assert rc == 0, capsys.readouterr().err
    assert "101 frames" in capsys.readouterr().out
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.size == (320, 240)
        assert im.n_frames == 101  # steps 0, 2, ..., 200
        assert im.info["duration"] == 100  # 10 fps
        frames = []
        for k in (0, 50, 100):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    for rgb in frames:  # the camera follows blue: its body is at the centre of every frame
        assert tuple(rgb[120, 160]) == BLUE
    assert not np.array_equal(frames[0], frames[1])  # it moves


def test_gif_of_the_whole_track(run_dir, tmp_path, capsys) -> None:
    gif = tmp_path / "whole.gif"
    argv = ["replay", str(run_dir), "--out", str(gif), "--whole-track", "--every", "5"]
    assert main([*argv, "--fps", "5", "--size", "400x200"]) == 0
    with Image.open(gif) as im:
        assert im.size == (400, 200)
        assert im.n_frames == 41  # steps 0, 5, ..., 200
        assert im.info["duration"] == 200
        im.seek(20)
        rgb = np.asarray(im.convert("RGB"))
    colours = {tuple(c) for c in rgb.reshape(-1, 3)}
    assert {BLUE, RED, ROAD, BACKGROUND} <= colours


def test_follow_names_a_vehicle(run_dir, tmp_path) -> None:
    gif = tmp_path / "red.gif"
    argv = ["replay", str(run_dir), "--out", str(gif), "--follow", "red", "--every", "20"]
    assert main([*argv, "--size", "320x240"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 11
        im.seek(5)
        assert tuple(np.asarray(im.convert("RGB"))[120, 160]) == RED


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--race", "2"], "race 2 not found"),
        (["--size", "640by480"], "--size"),
        (["--size", "10x10"], "--size"),
        (["--follow", "green"], "--follow"),
        (["--every", "0"], "--every"),
    ],
)
def test_bad_options(run_dir, tmp_path, capsys, extra, word) -> None:
    gif = tmp_path / "x.gif"
    assert main(["replay", str(run_dir), "--out", str(gif), *extra]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1
    assert not gif.exists()


def test_missing_folder_and_corrupt_recording(tmp_path, capsys) -> None:
    gif = tmp_path / "x.gif"
    assert main(["replay", str(tmp_path / "nope"), "--out", str(gif)]) == 2
    err = capsys.readouterr().err
    assert "is not a folder" in err and len(err.strip().splitlines()) == 1
    bad = tmp_path / "run" / "replays" / "race_0001.npz"
    bad.parent.mkdir(parents=True)
    bad.write_bytes(b"not a zip file")
    assert main(["replay", str(tmp_path / "run"), "--out", str(gif)]) == 2
    err = capsys.readouterr().err
    assert "not a coopdrive replay" in err and len(err.strip().splitlines()) == 1
    assert not gif.exists()


def test_help_mentions_sumo_fcd_output(capsys) -> None:
    assert main(["replay", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "fcd_output = true" in text and "sumo-gui" in text


def _straight_frame(**kw) -> Frame:
    """A 100 m straight road along +x (borders at y = -3.5 and +3.5) with one red car."""
    x = np.linspace(0.0, 100.0, 11)
    track = TrackLines(
        right_border=np.column_stack([x, np.full_like(x, -3.5)]),
        left_border=np.column_stack([x, np.full_like(x, 3.5)]),
        divider=np.column_stack([x, np.zeros_like(x)]),
        start_line=np.array([5.0, -3.5, 5.0, 3.5]),
        finish_line=np.array([90.0, -3.5, 90.0, 3.5]),
    )
    base = dict(
        scenario="unit", time_s=1.0, names=("red",), kinds=("av",), colours=("#d62728",),
        poses=np.array([[50.0, -1.75, 0.0, 10.0, 0.0]]), vehicle_size_m=(3.6, 1.6),
        sumo_cars=np.array([[30.0, 1.75, 0.0, 4.0, 1.8, 5.0]]),
        obstacles=np.array([[70.0, -1.75, 0.0, 2.0, 2.0]]), lap_times_s=(None,), track=track,
    )  # fmt: skip
    return Frame(**(base | kw))


def test_render_puts_each_thing_where_it_is() -> None:
    frame = _straight_frame()
    cam = Camera(50.0, 0.0, 6.0)  # 6 px/m, centred on (50, 0): x -> 320 + 6 (x - 50)
    surf = Renderer((640, 480), hud=False).draw(frame, cam)

    def at(x_m: float, y_m: float) -> tuple[int, int, int]:
        px, py = cam.to_screen(np.array([x_m, y_m]), (640, 480))
        return tuple(surf.get_at((int(px), int(py))))[:3]

    assert cam.to_screen(np.array([50.0, -1.75]), (640, 480)).tolist() == [320.0, 250.5]
    assert at(49.0, -1.75) == RED  # body (the white nose is ahead of the centre)
    assert at(50.0 - 1.5, -1.75) == RED  # inside the 3.6 m long body
    assert at(50.0 - 2.3, -1.75) == ROAD  # just behind it
    assert at(50.0, -1.75 + 1.2) == ROAD  # beside it (half width 0.8 m)
    assert at(30.0, 1.75) == SUMO_CAR
    assert at(70.0, -1.75) == OBSTACLE
    assert at(50.0, 6.0) == BACKGROUND  # off the road
    # follow_camera centres the car: its body is at the middle of the surface
    follow = Renderer((200, 100), hud=False).draw(frame, follow_camera(frame, 0))
    assert tuple(follow.get_at((100 - 6, 50)))[:3] == RED


def test_finished_and_waiting_cars_are_drawn_differently() -> None:
    cam = Camera(50.0, 0.0, 6.0)
    r = Renderer((640, 480), hud=False)
    finished = _straight_frame(poses=np.array([[50.0, -1.75, 0.0, 0.0, 2.0]]), lap_times_s=(61.5,))
    surf = r.draw(finished, cam)
    assert tuple(surf.get_at((320 - 6, 250)))[:3] == ROAD  # outline only
    waiting = _straight_frame(poses=np.array([[50.0, -1.75, 0.0, 0.0, 1.0]]))
    surf = r.draw(waiting, cam)
    assert RED not in {tuple(surf.get_at((x, 250)))[:3] for x in range(300, 340)}
