"""Hand-computed checks of the heading and front-bumper conversions in cosim.sumo.coords."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.sumo.coords import (
    centre_to_front_bumper,
    front_bumper_to_centre,
    sumo_angle_deg_to_yaw,
    wrap_angle_rad,
    yaw_to_sumo_angle_deg,
)


@pytest.mark.parametrize(
    ("yaw", "nav"),
    [
        (0.0, 90.0),  # east
        (math.pi / 2, 0.0),  # north
        (math.pi, 270.0),  # west
        (-math.pi / 2, 180.0),  # south
        (math.pi / 4, 45.0),  # north-east
        (-3 * math.pi / 4, 225.0),  # south-west
        (2 * math.pi + math.pi / 2, 0.0),  # unwrapped input
    ],
)
def test_yaw_to_sumo_angle_hand_values(yaw: float, nav: float) -> None:
    got = yaw_to_sumo_angle_deg(yaw)
    assert isinstance(got, float)
    assert got == pytest.approx(nav, abs=1e-9)


@pytest.mark.parametrize(
    ("nav", "yaw"),
    [
        (90.0, 0.0),
        (0.0, math.pi / 2),
        (360.0, math.pi / 2),
        (270.0, math.pi),  # west is +pi, never -pi
        (180.0, -math.pi / 2),
        (135.0, -math.pi / 4),
        (-45.0, 3 * math.pi / 4),
    ],
)
def test_sumo_angle_to_yaw_hand_values(nav: float, yaw: float) -> None:
    got = sumo_angle_deg_to_yaw(nav)
    assert isinstance(got, float)
    assert got == pytest.approx(yaw, abs=1e-12)


def test_wrap_angle_range_and_pi() -> None:
    assert wrap_angle_rad(math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    just_above_pi = float(np.nextafter(math.pi, 4.0))  # (pi - a) % 2pi rounds to 2pi here
    for a in (just_above_pi, np.array([just_above_pi])):
        w = np.asarray(wrap_angle_rad(a))
        assert np.all(w > -math.pi) and np.all(w <= math.pi)
        assert np.allclose(w, math.pi)
    values = np.linspace(-20.0, 20.0, 4001)
    wrapped = wrap_angle_rad(values)
    assert np.all(wrapped > -math.pi) and np.all(wrapped <= math.pi)
    assert np.allclose(np.cos(wrapped), np.cos(values)) and np.allclose(
        np.sin(wrapped), np.sin(values)
    )


def test_angle_round_trip_arrays() -> None:
    yaw = np.linspace(-math.pi + 1e-6, math.pi, 101)
    nav = yaw_to_sumo_angle_deg(yaw)
    assert isinstance(nav, np.ndarray) and nav.shape == (101,)
    assert np.all(nav >= 0.0) and np.all(nav < 360.0)
    assert np.allclose(sumo_angle_deg_to_yaw(nav), yaw, atol=1e-12)


def test_tiny_negative_yaw_never_gives_360() -> None:
    # 90 - degrees(yaw) is -1.4e-14 here, and np.mod(-1.4e-14, 360) rounds to 360.0
    yaw = float(np.nextafter(math.pi / 2, 4.0))
    nav = yaw_to_sumo_angle_deg(yaw)
    assert 0.0 <= nav < 360.0
    assert nav == pytest.approx(0.0, abs=1e-9)
    assert np.all(yaw_to_sumo_angle_deg(np.array([yaw, yaw])) < 360.0)


def test_front_bumper_hand_values() -> None:
    # car 4 m long, centre (10, 5), heading north-east: front is 2 m ahead along 45 deg
    xf, yf = centre_to_front_bumper(10.0, 5.0, math.pi / 4, 4.0)
    assert (xf, yf) == pytest.approx((10.0 + math.sqrt(2.0), 5.0 + math.sqrt(2.0)))
    # heading west: front is at smaller x
    assert centre_to_front_bumper(0.0, 0.0, math.pi, 4.5) == pytest.approx((-2.25, 0.0))
    assert front_bumper_to_centre(-2.25, 0.0, math.pi, 4.5) == pytest.approx((0.0, 0.0))
    # heading south
    assert front_bumper_to_centre(3.0, 1.0, -math.pi / 2, 5.0) == pytest.approx((3.0, 3.5))


def test_bumper_round_trip_arrays_and_numpy_scalars() -> None:
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-100, 100, 50), rng.uniform(-100, 100, 50)
    yaw, length = rng.uniform(-math.pi, math.pi, 50), rng.uniform(2.0, 12.0, 50)
    xf, yf = centre_to_front_bumper(x, y, yaw, length)
    assert isinstance(xf, np.ndarray)
    assert np.allclose(np.hypot(xf - x, yf - y), length / 2)
    xc, yc = front_bumper_to_centre(xf, yf, yaw, length)
    assert np.allclose(xc, x) and np.allclose(yc, y)
    got = centre_to_front_bumper(np.float32(1.0), np.int64(2), np.float64(0.0), np.float32(4.0))
    assert all(type(v) is float for v in got)
    assert got == pytest.approx((3.0, 2.0))


def test_bad_length_rejected() -> None:
    with pytest.raises(ValueError, match="length_m"):
        centre_to_front_bumper(0.0, 0.0, 0.0, -1.0)
    with pytest.raises(ValueError, match="length_m"):
        front_bumper_to_centre(0.0, 0.0, 0.0, np.array([4.0, np.nan]))


def test_scalar_fast_path_agrees_with_the_checked_conversions() -> None:
    """pose_to_sumo (the bridge's per-step path) = centre_to_front_bumper + yaw_to_sumo."""
    from cosim.sumo.coords import pose_to_sumo

    rng = np.random.default_rng(3)
    for x, y, yaw, length in zip(
        rng.uniform(-500, 500, 200),
        rng.uniform(-500, 500, 200),
        np.concatenate([rng.uniform(-4, 4, 196), [0.0, -1e-17, math.pi, -math.pi]]),
        rng.uniform(0, 6, 200),
        strict=True,
    ):
        xf, yf, nav = pose_to_sumo(float(x), float(y), float(yaw), float(length))
        assert (xf, yf) == centre_to_front_bumper(float(x), float(y), float(yaw), float(length))
        assert nav == yaw_to_sumo_angle_deg(float(yaw)) and 0.0 <= nav < 360.0


def test_bulk_conversions_match_the_scalar_and_numpy_paths_bit_for_bit() -> None:
    """The numba passes of the per-step hot path give exactly what the reference
    functions give (the world's results must not move by one bit)."""
    from cosim.sumo.coords import (
        front_bumper_to_centre,
        front_poses_into,
        pose_to_sumo,
        sumo_angle_deg_to_yaw,
        sumo_poses_to_centres,
    )

    rng = np.random.default_rng(5)
    n = 5000
    ang = np.concatenate([rng.uniform(0.0, 360.0, n - 6), [0.0, 90.0, 180.0, 270.0, 360.0, -0.0]])
    xy = rng.uniform(-800.0, 800.0, (n, 2))
    lw = np.column_stack([rng.uniform(0.0, 12.0, n), rng.uniform(0.5, 3.0, n)])
    x, y, yaw, length, width = sumo_poses_to_centres(xy, ang, lw)
    yaw_ref = sumo_angle_deg_to_yaw(ang)
    x_ref, y_ref = front_bumper_to_centre(xy[:, 0], xy[:, 1], yaw_ref, lw[:, 0].copy())
    pairs = ((x, x_ref), (y, y_ref), (yaw, yaw_ref), (length, lw[:, 0]), (width, lw[:, 1]))
    for got, want in pairs:
        assert got.tobytes() == np.ascontiguousarray(want).tobytes()
    with pytest.raises(ValueError):
        sumo_poses_to_centres(xy[:2], ang[:2], np.array([[1.0, 1.0], [-1.0, 1.0]]))

    state = np.zeros((n, 7))
    state[:, :2] = xy
    state[:, 2] = rng.uniform(-np.pi, np.pi, n)
    half = 0.5 * lw[:, 0]
    moved = rng.random(n) < 0.8
    offsets = np.array([[0.0, 0.0], [1000.0, -250.5]])
    world = rng.integers(0, 2, n)
    out = np.full((n, 3), -7.0)
    assert front_poses_into(state, moved, half, offsets, world, out) == -1
    for i in range(n):
        if not moved[i]:
            assert (out[i] == -7.0).all()
            continue
        sx, sy = state[i, 0] + offsets[world[i], 0], state[i, 1] + offsets[world[i], 1]
        assert tuple(out[i]) == pose_to_sumo(float(sx), float(sy), float(state[i, 2]), lw[i, 0])
    state[3, 1] = np.nan
    moved[3] = True
    assert front_poses_into(state, moved, half, np.zeros((0, 2)), world, out) == 3
