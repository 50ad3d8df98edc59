"""The trajectory plot: a path breaks where the vehicle respawned (no line back to the start),
and the overview panel is sized to the track so that it keeps the track's aspect."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

from agents.runs.races import LapRecord, RaceResult
from agents.viz.plots import overview_width_in, path_with_breaks, plot_trajectories
from cosim.scene.track import load_track
from sumo_net import build, design


def _traj(points: np.ndarray, dt: float = 0.1, speed: float = 8.0) -> np.ndarray:
    n = len(points)
    return np.column_stack(
        [np.arange(n) * dt, points[:, 0], points[:, 1], np.zeros(n), np.full(n, speed), np.zeros(n)]
    )


def test_path_breaks_at_a_respawn() -> None:
    drive = np.column_stack([np.linspace(0.0, 80.0, 101), np.zeros(101)])  # 0.8 m per step
    back = np.column_stack([np.linspace(5.0, 30.0, 31), np.zeros(31)])
    x, y = path_with_breaks(_traj(np.concatenate([drive, back])))
    assert np.isnan(x).sum() == 1 and np.isnan(y).sum() == 1
    cut = int(np.flatnonzero(np.isnan(x))[0])
    assert x[cut - 1] == 80.0 and x[cut + 1] == 5.0
    x, _ = path_with_breaks(_traj(drive))
    assert not np.isnan(x).any() and len(x) == len(drive)


def test_overview_keeps_the_track_aspect(tmp_path: Path) -> None:
    track = load_track(build.urban_track_net(), tuple(design.route()))
    pts = np.concatenate([track.right_border, track.left_border])
    dx, dy = np.ptp(pts, axis=0) + 20.0
    assert overview_width_in(track, 5.5) == np.clip(5.5 * dx / dy, 3.0, 16.0)
    pts_xy = track.lane_centres[0][::4]
    rec = LapRecord(0, 1, "blue", "av", "right", "lane_keeping", True, 60.0, 1, 1, 0, 0,
                    True, 0.0, "finished")  # fmt: skip
    lap = np.concatenate([pts_xy[:100], pts_xy[:40]])  # a crash at 100, back to the start
    race = RaceResult(0, 1, [rec], "blue", False, 60.0, np.zeros((0, 5)), {"blue": _traj(lap)})
    out = plot_trajectories(track, [race], tmp_path / "t.png")
    img = mpimg.imread(out)
    assert img.shape[1] > img.shape[0]  # the overview and the zoom side by side
