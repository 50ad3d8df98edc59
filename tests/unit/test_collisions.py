"""Collision checks against hand-computed geometry and an independent brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.scene.collisions import check_collisions, point_in_rectangles
from cosim.scene.grid import SegmentGrid
from cosim.scene.rectangles import rectangle_corners

NO_RECTS = np.zeros((0, 4, 2))
NO_IDS = np.zeros(0, dtype=np.int64)
NO_SEGS = np.zeros((0, 4))


def winding_road(half_width_m: float = 3.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed ~600 m winding loop: centre points, left normals, both borders as 0.5 m
    segments (S, 4)."""
    th = np.linspace(0.0, 2.0 * np.pi, 20001)
    r = 1.0 + 0.18 * np.sin(3 * th) + 0.07 * np.cos(5 * th)
    pts = np.c_[r * np.cos(th), r * np.sin(th)]
    pts *= 600.0 / np.sum(np.hypot(*np.diff(pts, axis=0).T))
    tan = np.gradient(pts, axis=0)
    tan /= np.hypot(tan[:, 0], tan[:, 1])[:, None]
    nrm = np.c_[-tan[:, 1], tan[:, 0]]
    borders = []
    for side in (1.0, -1.0):
        b = pts + side * half_width_m * nrm
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(b, axis=0).T))]
        ss = np.linspace(0.0, s[-1], round(s[-1] / 0.5) + 1)
        bb = np.c_[np.interp(ss, s, b[:, 0]), np.interp(ss, s, b[:, 1])]
        borders.append(np.c_[bb[:-1], bb[1:]])
    return pts, nrm, np.vstack(borders)


def collide_one(
    corners: np.ndarray,
    segs: np.ndarray | list = NO_SEGS,
    rects: np.ndarray = NO_RECTS,
    rect_group: list[int] | np.ndarray = NO_IDS,
    rect_owner: list[int] | np.ndarray = NO_IDS,
    group: int = 0,
    owner: int = 0,
    use_grid: bool = True,
) -> tuple[bool, int]:
    """(hit_static, hit_rect) of one vehicle given by its corners (1, 4, 2)."""
    segs = np.asarray(segs, dtype=np.float64).reshape(-1, 4)
    grid = SegmentGrid.build(segs) if use_grid else None
    hs, hr = check_collisions(
        corners, grid, segs, rects, rect_group, rect_owner, np.array([group]), np.array([owner])
    )
    return bool(hs[0]), int(hr[0])


CAR = rectangle_corners(0.0, 0.0, 0.0, 4.0, 2.0)  # x in [-2, 2], y in [-1, 1]


@pytest.mark.parametrize("use_grid", [True, False])
def test_touching_and_crossing_a_wall(use_grid: bool) -> None:
    assert collide_one(CAR, [[2.0, -5.0, 2.0, 5.0]], use_grid=use_grid) == (True, -1)  # touch
    assert collide_one(CAR, [[2.001, -5.0, 2.001, 5.0]], use_grid=use_grid) == (False, -1)
    assert collide_one(CAR, [[1.0, -5.0, 3.0, 5.0]], use_grid=use_grid)[0]  # crossing, slanted
    assert collide_one(CAR, [[-1.0, 0.5, 1.0, -0.5]], use_grid=use_grid)[0]  # fully inside
    assert not collide_one(CAR, [[3.0, 0.0, 9.0, 0.0]], use_grid=use_grid)[0]  # collinear, apart


def test_rotated_car_against_a_wall() -> None:
    # a 4 x 2 car turned 90 deg reaches 2 m along y
    car = rectangle_corners(0.0, 0.0, math.pi / 2, 4.0, 2.0)
    assert collide_one(car, [[-5.0, 1.9, 5.0, 1.9]])[0]
    assert not collide_one(car, [[-5.0, 2.1, 5.0, 2.1]])[0]
    # turned 45 deg: the farthest corner is at x = (4 + 2) / 2 / sqrt(2) = 2.1213
    car = rectangle_corners(0.0, 0.0, math.pi / 4, 4.0, 2.0)
    assert collide_one(car, [[2.12, -5.0, 2.12, 5.0]])[0]
    assert not collide_one(car, [[2.125, -5.0, 2.125, 5.0]])[0]


def test_on_the_winding_road() -> None:
    pts, nrm, segs = winding_road()
    grid = SegmentGrid.build(segs)
    k = np.arange(0, len(pts), 500)
    yaw = np.arctan2(nrm[k, 0], -nrm[k, 1])  # heading along the road
    centred = rectangle_corners(pts[k, 0], pts[k, 1], yaw, 4.5, 1.9)
    hs, hr = check_collisions(centred, grid, segs, NO_RECTS, NO_IDS, NO_IDS, 0 * k, k)
    assert not hs.any() and (hr == -1).all()  # inside the road: no border touched
    # 2.6 m to the left: the car's left side (at 3.55 m) is past the border at 3.5 m
    off = pts[k] + 2.6 * nrm[k]
    shifted = rectangle_corners(off[:, 0], off[:, 1], yaw, 4.5, 1.9)
    hs, _ = check_collisions(shifted, grid, segs, NO_RECTS, NO_IDS, NO_IDS, 0 * k, k)
    assert hs.all()


def test_rotated_rectangles_overlap_by_sat() -> None:
    # a 2 x 2 diamond's corner reaches 3.2 - sqrt(2) = 1.786 < 2: overlap; from 3.5: 2.086
    diamond = rectangle_corners([3.2, 3.5], 0.0, math.pi / 4, 2.0, 2.0)
    assert collide_one(CAR, rects=diamond[:1], rect_group=[0], rect_owner=[1]) == (False, 0)
    assert collide_one(CAR, rects=diamond[1:], rect_group=[0], rect_owner=[1]) == (False, -1)
    # two parallel thin boxes at 45 deg whose bounding boxes overlap but that do not touch:
    # the centre offset (1, -1) is sqrt(2) = 1.41 m apart across their 1 m widths
    a = rectangle_corners(0.0, 0.0, math.pi / 4, 4.0, 1.0)
    b = rectangle_corners([1.0, 0.5], [-1.0, -0.5], math.pi / 4, 4.0, 1.0)
    assert collide_one(a, rects=b[:1], rect_group=[0], rect_owner=[1])[1] == -1
    assert collide_one(a, rects=b[1:], rect_group=[0], rect_owner=[1])[1] == 0  # 0.71 m


def test_touching_corners_and_edges() -> None:
    sq = rectangle_corners(1.0, 1.0, 0.0, 2.0, 2.0)  # [0, 2] x [0, 2]
    corner = rectangle_corners(3.0, 3.0, 0.0, 2.0, 2.0)  # [2, 4] x [2, 4]
    assert collide_one(sq, rects=corner, rect_group=[0], rect_owner=[1])[1] == 0
    apart = rectangle_corners(3.0, 3.0 + 1e-9, 0.0, 2.0, 2.0)
    assert collide_one(sq, rects=apart, rect_group=[0], rect_owner=[1])[1] == -1
    edge = rectangle_corners(3.0, 1.5, 0.0, 2.0, 2.0)  # shares the edge x = 2
    assert collide_one(sq, rects=edge, rect_group=[0], rect_owner=[1])[1] == 0
    inside = rectangle_corners(1.0, 1.0, 0.3, 0.5, 0.5)  # wholly inside sq
    assert collide_one(sq, rects=inside, rect_group=[0], rect_owner=[1])[1] == 0


def test_own_and_other_world_rectangles_ignored() -> None:
    rects = np.concatenate((CAR, rectangle_corners(1.0, 0.0, 0.0, 4.0, 2.0), CAR))
    # rect 0 is the car itself (owner 5), rect 1 is in world 1, rect 2 is in world 0
    got = collide_one(CAR, rects=rects, rect_group=[0, 1, 0], rect_owner=[5, 6, 7], owner=5)
    assert got == (False, 2)
    got = collide_one(CAR, rects=rects[:2], rect_group=[0, 1], rect_owner=[5, 6], owner=5)
    assert got == (False, -1)
    got = collide_one(CAR, rects=rects[:2], rect_group=[0, 1], rect_owner=[5, 6], group=1)
    assert got == (False, 1)  # a car of world 1 sees only rect 1


def _reference(
    q: np.ndarray, segs: np.ndarray, rects: np.ndarray, seen: np.ndarray
) -> tuple[bool, int]:
    """Independent brute force: edge-crossing and point-in-rectangle tests."""

    def cross_segments(p: np.ndarray, r: np.ndarray) -> np.ndarray:
        """(A, B) bool: segment p[a] (x0,y0,x1,y1) properly or improperly meets r[b]."""

        def orient(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray,
                   cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
            return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))

        a0, a1 = p[:, None, :2], p[:, None, 2:]
        b0, b1 = r[None, :, :2], r[None, :, 2:]
        d1 = orient(a0[..., 0], a0[..., 1], a1[..., 0], a1[..., 1], b0[..., 0], b0[..., 1])
        d2 = orient(a0[..., 0], a0[..., 1], a1[..., 0], a1[..., 1], b1[..., 0], b1[..., 1])
        d3 = orient(b0[..., 0], b0[..., 1], b1[..., 0], b1[..., 1], a0[..., 0], a0[..., 1])
        d4 = orient(b0[..., 0], b0[..., 1], b1[..., 0], b1[..., 1], a1[..., 0], a1[..., 1])
        return (d1 * d2 <= 0) & (d3 * d4 <= 0)

    edges = np.concatenate((q, np.roll(q, -1, axis=0)), axis=1)  # (4, 4)
    inside = point_in_rectangles(segs[:, :2], q[None])[:, 0]
    static = bool(inside.any() or cross_segments(edges, segs).any())
    for m in np.flatnonzero(seen):
        e_m = np.concatenate((rects[m], np.roll(rects[m], -1, axis=0)), axis=1)
        if (
            cross_segments(edges, e_m).any()
            or point_in_rectangles(rects[m], q[None]).any()
            or point_in_rectangles(q, rects[m][None]).any()
        ):
            return static, int(m)
    return static, -1


def test_grid_and_brute_force_equal_reference_on_winding_road() -> None:
    rng = np.random.default_rng(2024)
    pts, nrm, segs = winding_road()
    grid = SegmentGrid.build(segs)
    n, m = 300, 60
    k = rng.integers(0, len(pts), n)
    c = pts[k] + rng.uniform(-4.5, 4.5, (n, 1)) * nrm[k]
    cars = rectangle_corners(c[:, 0], c[:, 1], rng.uniform(-np.pi, np.pi, n), 4.5, 1.9)
    # obstacles sit near the cars so that rectangles overlap often
    kr = rng.integers(0, n, m)
    oc = c[kr] + rng.uniform(-4.0, 4.0, (m, 2))
    rects = rectangle_corners(oc[:, 0], oc[:, 1], rng.uniform(-np.pi, np.pi, m), 3.0, 2.0)
    rgroup, rowner = rng.integers(0, 2, m), np.arange(m)
    vgroup, vowner = rng.integers(0, 2, n), rng.integers(0, m, n)
    hs, hr = check_collisions(cars, grid, segs, rects, rgroup, rowner, vgroup, vowner)
    hs_all, hr_all = check_collisions(cars, None, segs, rects, rgroup, rowner, vgroup, vowner)
    np.testing.assert_array_equal(hs, hs_all)
    np.testing.assert_array_equal(hr, hr_all)
    ref = [
        _reference(cars[i], segs, rects, (rgroup == vgroup[i]) & (rowner != vowner[i]))
        for i in range(n)
    ]
    np.testing.assert_array_equal(hs, [r[0] for r in ref])
    np.testing.assert_array_equal(hr, [r[1] for r in ref])
    assert 30 < hs.sum() < n - 30 and 20 < (hr >= 0).sum() < n - 20


def test_point_in_rectangles() -> None:
    rects = np.concatenate(
        (rectangle_corners(0.0, 0.0, math.pi / 4, 2.0, 2.0), rectangle_corners(5, 0, 0, 2, 2))
    )
    # the diamond is |x| + |y| <= sqrt(2); (6, 1) is a corner of the square [4, 6] x [-1, 1]
    pts = np.array([[0.0, 0.0], [0.0, 1.4], [0.0, 1.5], [1.0, 0.3], [1.0, 0.5], [6.0, 1.0]])
    got = point_in_rectangles(pts, rects)
    np.testing.assert_array_equal(got[:, 0], [True, True, False, True, False, False])
    np.testing.assert_array_equal(got[:, 1], [False, False, False, False, False, True])
    # either winding order
    np.testing.assert_array_equal(point_in_rectangles(pts, rects[:, ::-1]), got)


def test_inputs_checked() -> None:
    with pytest.raises(ValueError, match="corners must have shape"):
        check_collisions(np.zeros((1, 3, 2)), None, NO_SEGS, NO_RECTS, NO_IDS, NO_IDS, [0], [0])
    with pytest.raises(ValueError, match="veh_group"):
        check_collisions(CAR, None, NO_SEGS, NO_RECTS, NO_IDS, NO_IDS, [0, 1], [0])
    with pytest.raises(ValueError, match=r"corners\[0\] contain NaN"):
        check_collisions(CAR * np.nan, None, NO_SEGS, NO_RECTS, NO_IDS, NO_IDS, [0], [0])
    segs = np.array([[0.0, 0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="same segments"):
        check_collisions(CAR, SegmentGrid.build(segs), NO_SEGS, NO_RECTS, NO_IDS, NO_IDS, [0], [0])
