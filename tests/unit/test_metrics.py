"""agents.runs.metrics on hand-made trajectories: 2D constant-velocity TTC between rectangles,
close-call episodes, and the lane-keeping error on the urban track."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.runs.metrics import (
    CloseCall,
    close_calls,
    lane_keeping_error,
    pair_safety,
    time_to_collision,
)
from cosim.scene.track import load_track
from sumo_net import build, design


def traj(x, y, yaw, speed, status=0.0, t=None) -> np.ndarray:
    """(T, 6) trajectory from per-step (or constant) columns."""
    cols = np.broadcast_arrays(*(np.atleast_1d(np.asarray(c, float)) for c in (x, y, yaw, speed)))
    n = len(cols[0])
    time = np.arange(n) * 0.1 if t is None else np.asarray(t, float)
    return np.column_stack([time, *cols, np.broadcast_to(status, n)])


def rotate(a: np.ndarray, angle: float) -> np.ndarray:
    """The same scene turned by `angle` about the origin."""
    c, s = math.cos(angle), math.sin(angle)
    out = a.copy()
    out[:, 1], out[:, 2] = c * a[:, 1] - s * a[:, 2], s * a[:, 1] + c * a[:, 2]
    out[:, 3] = a[:, 3] + angle
    return out


def test_ttc_head_on_and_following() -> None:
    # head-on: fronts meet when the centres are one car length (3.6 m) apart
    a, b = traj(0.0, 0.0, 0.0, 10.0), traj(20.0, 0.0, math.pi, 0.0)
    assert time_to_collision(a, b)[0] == pytest.approx((20.0 - 3.6) / 10.0)
    # the same scene turned by 37 degrees: same TTC
    ang = math.radians(37)
    assert time_to_collision(rotate(a, ang), rotate(b, ang))[0] == pytest.approx(1.64)
    # following in one lane: 6.4 m bumper gap closed at 5 m/s
    lead = traj(10.0, 0.0, 0.0, 5.0)
    assert time_to_collision(a, lead)[0] == pytest.approx(6.4 / 5.0)
    assert time_to_collision(lead, a)[0] == pytest.approx(6.4 / 5.0)  # symmetric
    # the lead is faster: never
    assert time_to_collision(a, traj(10.0, 0.0, 0.0, 12.0))[0] == math.inf


def test_ttc_sideways_and_parallel() -> None:
    still = traj(0.0, 0.0, 0.0, 0.0)
    # a car beside it 3.5 m to the left, driving toward it (heading -y) at 1 m/s: its
    # half length (1.8) + the other's half width (0.8) = 2.6 m -> 0.9 m to go
    toward = traj(0.0, 3.5, -math.pi / 2, 1.0)
    assert time_to_collision(still, toward)[0] == pytest.approx(0.9)
    # side by side in two lanes at the same speed: never
    a, b = traj(0.0, 0.0, 0.0, 10.0), traj(0.0, 3.5, 0.0, 10.0)
    assert time_to_collision(a, b)[0] == math.inf
    # passing 3.5 m apart at different speeds: never (the lateral gap stays 1.9 m)
    assert time_to_collision(a, traj(-5.0, 3.5, 0.0, 15.0))[0] == math.inf
    # crossing paths that miss: b clears the crossing before a gets there
    cross = traj(30.0, -3.0, math.pi / 2, 10.0)
    assert time_to_collision(traj(0.0, 0.0, 0.0, 5.0), cross)[0] == math.inf


def test_ttc_touching_diverging_and_not_racing() -> None:
    a = traj(0.0, 0.0, 0.0, 1.0)
    assert time_to_collision(a, traj(3.0, 0.5, 0.3, 0.0))[0] == 0.0  # overlap now
    # behind and driving away from each other
    assert time_to_collision(traj(0, 0, math.pi, 3.0), traj(10, 0, 0, 3.0))[0] == math.inf
    b = traj(20.0, 0.0, math.pi, 0.0, status=2.0)  # finished: off the road
    assert time_to_collision(traj(0.0, 0.0, 0.0, 10.0), b)[0] == math.inf


def test_ttc_along_a_trajectory() -> None:
    # a closes on a stopped car from 20 m at 10 m/s: TTC falls by 0.1 s per 0.1 s step
    n = 10
    a = traj(np.arange(n) * 1.0, 0.0, 0.0, 10.0)
    b = traj(np.full(n, 20.0), 0.0, 0.0, 0.0)
    np.testing.assert_allclose(time_to_collision(a, b), 1.64 - 0.1 * np.arange(n), atol=1e-9)


def test_ttc_input_checks() -> None:
    a = traj(0.0, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"shape \(T, 6\)"):
        time_to_collision(a[:, :5], a)
    with pytest.raises(ValueError, match="same time grid"):
        time_to_collision(a, traj(0.0, 5.0, 0.0, 1.0, t=[7.0]))
    with pytest.raises(ValueError, match="must be > 0"):
        time_to_collision(a, a, length_m=0.0)


def test_close_call_episodes() -> None:
    t = np.arange(30) * 0.1
    ttc = np.full(30, 5.0)
    ttc[2:5] = [1.4, 0.8, 1.2]  # event 1: 0.2-0.4 s
    ttc[10:12] = [1.0, 1.1]  # 0.6 s after event 1: merged into it
    ttc[25] = 0.3  # 1.4 s after the last dip: a new event
    events = close_calls(t, ttc)
    assert events == [
        CloseCall(pytest.approx(0.2), pytest.approx(1.1), 0.8),
        CloseCall(pytest.approx(2.5), pytest.approx(2.5), 0.3),
    ]
    assert len(close_calls(t, ttc, merge_gap_s=0.5)) == 3
    assert close_calls(t, ttc, threshold_s=0.5) == [
        CloseCall(pytest.approx(2.5), pytest.approx(2.5), 0.3)
    ]
    assert close_calls(t, np.full(30, np.inf)) == []
    with pytest.raises(ValueError, match="1-D of one length"):
        close_calls(t, ttc[:-1])
    with pytest.raises(ValueError, match="threshold_s"):
        close_calls(t, ttc, threshold_s=0.0)


def test_pair_safety() -> None:
    n = 10
    a = traj(np.arange(n) * 1.0, 0.0, 0.0, 10.0)
    b = traj(np.full(n, 20.0), 0.0, 0.0, 0.0)
    m, count = pair_safety(a, b)
    assert m == pytest.approx(0.74) and count == 1  # below 1.5 s from 0.2 s on


@pytest.fixture(scope="module")
def track():
    return load_track(build.urban_track_net(), tuple(design.route()))


def _along_lane(track, lane: int, offset_m: float, s_m: np.ndarray, status=0.0) -> np.ndarray:
    x, y, yaw = track.pose_on_lane(lane, s_m, offset_m)
    return traj(x, y, yaw, 8.0, status=status)


def test_lane_keeping_error(track) -> None:
    s = np.linspace(20.0, 440.0, 400)  # through the S-bend and the four turns
    right = _along_lane(track, 0, 0.3, s)
    assert lane_keeping_error(track, right, "right") == pytest.approx(0.3, abs=0.01)
    assert lane_keeping_error(track, right, 0) == pytest.approx(0.3, abs=0.01)
    # the same path measured against the left lane: 3.5 - 0.3 m off
    assert lane_keeping_error(track, right, "left") == pytest.approx(3.2, abs=0.02)
    # a wave of amplitude 0.5 m: RMS 0.5 / sqrt(2)
    wave = _along_lane(track, 1, 0.5 * np.sin(s / 3.0), s)
    assert lane_keeping_error(track, wave, "left") == pytest.approx(0.5 / math.sqrt(2), abs=0.02)
    # steps that are not racing do not count; s_range_m keeps a part of the course
    mixed = np.concatenate([right, _along_lane(track, 0, 2.0, s, status=1.0)])
    assert lane_keeping_error(track, mixed, "right") == pytest.approx(0.3, abs=0.01)
    near, far = s[s < 200], s[s >= 200]
    two = np.concatenate([_along_lane(track, 0, 0.2, near), _along_lane(track, 0, 1.0, far)])
    assert lane_keeping_error(track, two, 0, s_range_m=(20, 190)) == pytest.approx(0.2, abs=0.01)
    assert math.isnan(lane_keeping_error(track, two, 0, s_range_m=(500, 520)))
    with pytest.raises(ValueError, match="lane must be"):
        lane_keeping_error(track, right, "middle")
    with pytest.raises(ValueError, match="low < high"):
        lane_keeping_error(track, right, 0, s_range_m=(100, 50))
