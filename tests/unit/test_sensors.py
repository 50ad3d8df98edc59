"""Raycasts and the segment grid against hand-computed geometry and brute force."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from cosim.scene.grid import SegmentGrid
from cosim.scene.rays import (
    DEFAULT_RAY_ANGLES_DEG,
    HIT_NONE,
    HIT_STATIC,
    cast_rays,
)
from cosim.scene.rectangles import rectangle_corners

NO_RECTS = np.zeros((0, 4, 2))
NO_IDS = np.zeros(0, dtype=np.int64)


def winding_road(
    length_m: float = 600.0, half_width_m: float = 3.5, step_m: float = 0.5
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed winding loop: centre points (K, 2), left normals (K, 2), both borders as
    segments (S, 4) resampled at step_m (~2400 segments for 600 m)."""
    th = np.linspace(0.0, 2.0 * np.pi, 20001)
    r = 1.0 + 0.18 * np.sin(3 * th) + 0.07 * np.cos(5 * th)
    pts = np.c_[r * np.cos(th), r * np.sin(th)]
    pts *= length_m / np.sum(np.hypot(*np.diff(pts, axis=0).T))
    tan = np.gradient(pts, axis=0)
    tan /= np.hypot(tan[:, 0], tan[:, 1])[:, None]
    nrm = np.c_[-tan[:, 1], tan[:, 0]]
    borders = []
    for side in (1.0, -1.0):
        b = pts + side * half_width_m * nrm
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(b, axis=0).T))]
        ss = np.linspace(0.0, s[-1], round(s[-1] / step_m) + 1)
        bb = np.c_[np.interp(ss, s, b[:, 0]), np.interp(ss, s, b[:, 1])]
        borders.append(np.c_[bb[:-1], bb[1:]])
    return pts, nrm, np.vstack(borders)


def cast_one(
    x: float,
    y: float,
    yaw: float,
    angles_deg: list[float],
    segs: np.ndarray | list[list[float]],
    rects: np.ndarray = NO_RECTS,
    rect_group: np.ndarray | list[int] = NO_IDS,
    rect_owner: np.ndarray | list[int] = NO_IDS,
    group: int = 0,
    owner: int = 0,
    range_m: float = 50.0,
    use_grid: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Rays of one vehicle; returns (dist (R,), hit (R,))."""
    segs = np.asarray(segs, dtype=np.float64).reshape(-1, 4)
    grid = SegmentGrid.build(segs) if use_grid else None
    d, h = cast_rays(
        np.array([[x, y]]), np.array([yaw]), np.deg2rad(angles_deg), range_m, grid, segs,
        rects, rect_group, rect_owner, np.array([group]), np.array([owner]),
    )
    return d[0], h[0]


WALL_X10 = [[10.0, -20.0, 10.0, 20.0]]


@pytest.mark.parametrize("use_grid", [True, False])
def test_axis_aligned_wall_distance(use_grid: bool) -> None:
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], WALL_X10, use_grid=use_grid)
    assert d[0] == pytest.approx(10.0, abs=1e-12)
    assert h[0] == HIT_STATIC
    # heading north, ray 90 deg to the right (-90) looks east: same wall
    d, h = cast_one(0.0, 0.0, math.pi / 2, [-90.0], WALL_X10, use_grid=use_grid)
    assert d[0] == pytest.approx(10.0, abs=1e-12)
    # positive angle = left: heading east, +90 looks north at a wall y = 7
    d, h = cast_one(0.0, 0.0, 0.0, [90.0, -90.0], [[-5.0, 7.0, 5.0, 7.0]], use_grid=use_grid)
    assert d[0] == pytest.approx(7.0, abs=1e-12)
    assert h.tolist() == [HIT_STATIC, HIT_NONE]


def test_wall_at_an_angle() -> None:
    d, _ = cast_one(0.0, 0.0, 0.0, [30.0, -30.0], WALL_X10)
    np.testing.assert_allclose(d, 10.0 / math.cos(math.radians(30.0)), atol=1e-12)
    # diagonal wall on the line x + y = 10
    diag = [[0.0, 10.0, 10.0, 0.0]]
    d, h = cast_one(0.0, 0.0, 0.0, [45.0, 0.0, 90.0, -1.0], diag)
    np.testing.assert_allclose(d[:3], [10.0 / math.sqrt(2.0), 10.0, 10.0], atol=1e-12)
    assert h.tolist() == [HIT_STATIC, HIT_STATIC, HIT_STATIC, HIT_NONE]  # endpoints count


def test_miss_and_range_clamp() -> None:
    d, h = cast_one(0.0, 0.0, 0.0, [180.0, 90.0, 63.0], WALL_X10)
    np.testing.assert_array_equal(d[:2], [50.0, 50.0])
    assert h[:2].tolist() == [HIT_NONE, HIT_NONE]  # away from it / parallel to it
    assert d[2] == pytest.approx(10.0 / math.cos(math.radians(63.0)))  # 22.03 m
    far = [[60.0, -5.0, 60.0, 5.0]]
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], far)
    assert (d[0], h[0]) == (50.0, HIT_NONE)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], far, range_m=70.0)
    assert (d[0], h[0]) == (pytest.approx(60.0), HIT_STATIC)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], [[50.0, -5.0, 50.0, 5.0]])
    assert (d[0], h[0]) == (50.0, HIT_STATIC)  # exactly at range: a hit


def test_nearest_of_two_hits() -> None:
    segs = [[30.0, -5.0, 30.0, 5.0], [20.0, -5.0, 20.0, 5.0], [25.0, 1.0, 25.0, 5.0]]
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], segs)
    assert d[0] == pytest.approx(20.0) and h[0] == HIT_STATIC
    d, _ = cast_one(0.0, 0.0, 0.0, [0.0], segs, use_grid=False)
    assert d[0] == pytest.approx(20.0)


def test_rectangle_distance_plain_and_rotated() -> None:
    box = rectangle_corners(10.0, 0.0, 0.0, 2.0, 2.0)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], [[40.0, -5, 40, 5]], box, [0], [7])
    assert d[0] == pytest.approx(9.0, abs=1e-12) and h[0] == 0
    diamond = rectangle_corners(10.0, 0.0, math.pi / 4, 2.0, 2.0)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], [[40.0, -5, 40, 5]], diamond, [0], [7])
    assert d[0] == pytest.approx(10.0 - math.sqrt(2.0), abs=1e-12) and h[0] == 0
    # seen from the side: heading north, the box is 90 deg to the right
    d, h = cast_one(0.0, 0.0, math.pi / 2, [-90.0, 90.0], np.zeros((0, 4)), box, [0], [7])
    assert d[0] == pytest.approx(9.0) and h.tolist() == [0, HIT_NONE]


def test_rect_index_and_occlusion() -> None:
    rects = rectangle_corners([30.0, 10.0, 20.0], [0.0, 0.0, 0.0], 0.0, 2.0, 2.0)
    ids = np.array([5, 6, 7])
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], [[15.0, -5, 15, 5]], rects, [0, 0, 0], ids)
    assert d[0] == pytest.approx(9.0) and h[0] == 1  # the nearest box, by its index
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], [[5.0, -5, 5, 5]], rects, [0, 0, 0], ids)
    assert d[0] == pytest.approx(5.0) and h[0] == HIT_STATIC  # the wall hides the boxes


def test_own_rectangle_ignored() -> None:
    own = rectangle_corners(0.0, 0.0, 0.0, 4.5, 1.9)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], WALL_X10, own, [0], [3], owner=3)
    assert d[0] == pytest.approx(10.0) and h[0] == HIT_STATIC
    # the same box with another owner is seen: the ray leaves it through its front edge
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], WALL_X10, own, [0], [4], owner=3)
    assert d[0] == pytest.approx(2.25) and h[0] == 0


def test_other_world_rectangle_ignored() -> None:
    box = rectangle_corners(5.0, 0.0, 0.0, 2.0, 2.0)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], WALL_X10, box, [1], [9], group=0)
    assert d[0] == pytest.approx(10.0) and h[0] == HIT_STATIC
    d, h = cast_one(0.0, 0.0, 0.0, [0.0], WALL_X10, box, [1], [9], group=1)
    assert d[0] == pytest.approx(4.0) and h[0] == 0


def test_batched_worlds_each_see_their_own() -> None:
    rects = rectangle_corners([10.0, 20.0], [0.0, 0.0], 0.0, 2.0, 2.0)
    segs = np.array([[45.0, -5.0, 45.0, 5.0]])
    d, h = cast_rays(
        np.zeros((3, 2)), np.zeros(3), np.zeros(1), 50.0, SegmentGrid.build(segs), segs,
        rects, np.array([0, 1]), np.array([10, 11]), np.array([0, 1, 2]), np.array([0, 1, 2]),
    )
    np.testing.assert_allclose(d[:, 0], [9.0, 19.0, 45.0])
    assert h[:, 0].tolist() == [0, 1, HIT_STATIC]


def random_scene(seed: int, n_rays: int) -> dict[str, np.ndarray]:
    """Random vehicles on and around a winding road with boxes of two worlds, plus clutter:
    random static segments 0.1-30 m long, so that rays often have several hits close by."""
    rng = np.random.default_rng(seed)
    pts, nrm, segs = winding_road()
    kc = rng.integers(0, len(pts), size=300)
    a = pts[kc] + rng.uniform(-8.0, 8.0, size=(300, 1)) * nrm[kc]
    ang = rng.uniform(-np.pi, np.pi, 300)
    length = np.exp(rng.uniform(np.log(0.1), np.log(30.0), 300))
    clutter = np.c_[a, a + length[:, None] * np.c_[np.cos(ang), np.sin(ang)]]
    segs = np.vstack((segs, clutter))
    k = rng.integers(0, len(pts), size=n_rays)
    origins = pts[k] + rng.uniform(-6.0, 6.0, size=(n_rays, 1)) * nrm[k]
    kb = rng.integers(0, len(pts), size=40)
    centres = pts[kb] + rng.uniform(-2.5, 2.5, size=(40, 1)) * nrm[kb]
    rects = rectangle_corners(
        centres[:, 0], centres[:, 1], rng.uniform(-np.pi, np.pi, 40), 4.5, 1.9
    )
    return {
        "origins": origins,
        "yaws": rng.uniform(-np.pi, np.pi, n_rays),
        "segs": segs,
        "rects": rects,
        "rect_group": rng.integers(0, 2, 40),
        "rect_owner": np.arange(40),
        "group": rng.integers(0, 2, n_rays),
        "owner": rng.integers(0, 40, n_rays),
    }


def cast_scene(sc: dict[str, np.ndarray], grid: SegmentGrid | None) -> tuple[np.ndarray, ...]:
    """All 16 default rays of every origin in the scene."""
    return cast_rays(
        sc["origins"], sc["yaws"], np.deg2rad(DEFAULT_RAY_ANGLES_DEG), 50.0, grid, sc["segs"],
        sc["rects"], sc["rect_group"], sc["rect_owner"], sc["group"], sc["owner"],
    )


@pytest.mark.parametrize("cell_m", [2.5, 7.0])
def test_grid_equals_brute_force_on_winding_road(cell_m: float) -> None:
    sc = random_scene(seed=1234, n_rays=300)
    d_grid, h_grid = cast_scene(sc, SegmentGrid.build(sc["segs"], cell_m=cell_m))
    d_all, h_all = cast_scene(sc, None)
    np.testing.assert_array_equal(h_grid, h_all)
    np.testing.assert_array_equal(d_grid, d_all)
    # the scene exercises every outcome
    assert (h_all == HIT_STATIC).mean() > 0.5 and (h_all >= 0).any() and (h_all == -1).any()


def reference_rays(sc: dict[str, np.ndarray], range_m: float = 50.0) -> tuple[np.ndarray, ...]:
    """Independent numpy brute force: every ray against every static segment and every
    edge of the rectangles the ray may see."""
    angles = np.deg2rad(DEFAULT_RAY_ANGLES_DEG)
    edges = np.concatenate((sc["rects"], np.roll(sc["rects"], -1, axis=1)), axis=2)  # (M,4,4)
    n = len(sc["origins"])
    dist = np.full((n, 16), range_m)
    hit = np.full((n, 16), HIT_NONE)
    for i in range(n):
        seen = (sc["rect_group"] == sc["group"][i]) & (sc["rect_owner"] != sc["owner"][i])
        segs = np.vstack((sc["segs"], edges[seen].reshape(-1, 4)))
        code = np.r_[np.full(len(sc["segs"]), HIT_STATIC), np.repeat(np.flatnonzero(seen), 4)]
        th = sc["yaws"][i] + angles
        d = np.c_[np.cos(th), np.sin(th)][:, None, :]  # (16, 1, 2)
        e = (segs[:, 2:] - segs[:, :2])[None]
        w = (segs[:, :2] - sc["origins"][i])[None]
        den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / den
            u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
        t = np.where((den != 0) & (t >= 0) & (u >= 0) & (u <= 1) & (t <= range_m), t, np.inf)
        k = np.argmin(t, axis=1)
        found = np.isfinite(t[np.arange(16), k])
        dist[i, found] = t[np.arange(16), k][found]
        hit[i, found] = code[k][found]
    return dist, hit


def test_rays_equal_independent_reference() -> None:
    sc = random_scene(seed=777, n_rays=80)
    d, h = cast_scene(sc, SegmentGrid.build(sc["segs"]))
    d_ref, h_ref = reference_rays(sc)
    np.testing.assert_allclose(d, d_ref, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(h, h_ref)
    assert (h_ref >= 0).sum() > 30 and (h_ref == HIT_STATIC).sum() > 300


def test_rays_from_outside_the_grid() -> None:
    sc = random_scene(seed=99, n_rays=200)
    grid = SegmentGrid.build(sc["segs"])
    x0, y0, x1, y1 = grid.bounds
    rng = np.random.default_rng(5)
    # origins up to 40 m outside the grid, aimed roughly at its centre
    side = rng.integers(0, 4, 200)
    u = rng.uniform(0.0, 1.0, 200)
    ox = np.where(side == 0, x0 - 30, np.where(side == 1, x1 + 30, x0 + u * (x1 - x0)))
    oy = np.where(side == 2, y0 - 30, np.where(side == 3, y1 + 30, y0 + u * (y1 - y0)))
    sc["origins"] = np.c_[ox, oy]
    assert all(grid.cell_of(x, y) is None for x, y in sc["origins"])
    sc["yaws"] = np.arctan2(0.5 * (y0 + y1) - oy, 0.5 * (x0 + x1) - ox)
    d_grid, h_grid = cast_scene(sc, grid)
    d_all, h_all = cast_scene(sc, None)
    np.testing.assert_array_equal(h_grid, h_all)
    np.testing.assert_array_equal(d_grid, d_all)
    assert (h_all == HIT_STATIC).sum() > 20
    # and by hand: 20 m left of a wall whose grid ends at x = 10
    d, h = cast_one(-20.0, 3.0, 0.0, [0.0, 180.0], WALL_X10)
    assert d[0] == pytest.approx(30.0) and h.tolist() == [HIT_STATIC, HIT_NONE]


@pytest.mark.parametrize("reach_m", [0.0, 1e-3])
def test_grid_exact_on_cell_lines_and_corners(reach_m: float) -> None:
    # segments, origins and rays all along cell lines or through cell corners
    rng = np.random.default_rng(3)
    a = rng.integers(0, 9, (120, 2)) * 2.5
    horiz = rng.random(120) < 0.5
    b = a + np.where(horiz[:, None], [2.5, 0.0], [0.0, 2.5]) * rng.integers(1, 4, (120, 1))
    segs = np.c_[a, b]
    origins = rng.integers(-2, 11, (150, 2)) * 2.5
    yaws = rng.integers(0, 8, 150) * (np.pi / 4)
    angles = np.deg2rad([0.0, 45.0, 90.0, 135.0, 180.0, -45.0, -90.0, -135.0])
    z = np.zeros(150, dtype=np.int64)
    args = (origins, yaws, angles, 50.0)
    tail = (segs, NO_RECTS, NO_IDS, NO_IDS, z, z)
    grid = SegmentGrid.build(segs, cell_m=2.5, reach_m=reach_m)
    d_grid, h_grid = cast_rays(*args, grid, *tail)
    d_all, h_all = cast_rays(*args, None, *tail)
    np.testing.assert_array_equal(h_grid, h_all)
    np.testing.assert_array_equal(d_grid, d_all)
    assert (h_all == HIT_STATIC).mean() > 0.3


def test_grid_lists_every_segment_of_every_cell_it_crosses() -> None:
    _, _, segs = winding_road()
    grid = SegmentGrid.build(segs, cell_m=2.5)
    u = np.linspace(0.0, 1.0, 11)
    for s in range(0, len(segs), 7):
        xs = segs[s, 0] + u * (segs[s, 2] - segs[s, 0])
        ys = segs[s, 1] + u * (segs[s, 3] - segs[s, 1])
        for x, y in zip(xs, ys, strict=True):
            cell = grid.cell_of(x, y)
            assert cell is not None and s in grid.segments_in_cell(*cell)
    # and not much more: a 0.5 m segment meets at most 4 cells of 2.5 m
    assert grid.cell_items.size <= 4 * len(segs)
    assert grid.cell_start[-1] == grid.cell_items.size and grid.cell_start[0] == 0


def test_grid_small_by_hand() -> None:
    grid = SegmentGrid.build(np.array([[0.0, 0.0, 10.0, 0.0]]), cell_m=2.5, reach_m=0.0)
    assert (grid.nx, grid.ny) == (5, 1) and grid.bounds == (0.0, 0.0, 12.5, 2.5)
    assert [list(grid.segments_in_cell(ix, 0)) for ix in range(5)] == [[0]] * 5
    with pytest.raises(IndexError):
        grid.segments_in_cell(5, 0)


def test_grid_build_time_for_4k_segments() -> None:
    _, _, segs = winding_road(length_m=1000.0)
    assert len(segs) > 3900
    SegmentGrid.build(segs[:10])  # compile / load the cached kernel first
    t0 = time.perf_counter()
    SegmentGrid.build(segs)
    assert time.perf_counter() - t0 < 1.0


def test_no_static_segments() -> None:
    segs = np.zeros((0, 4))
    box = rectangle_corners(10.0, 0.0, 0.0, 2.0, 2.0)
    d, h = cast_one(0.0, 0.0, 0.0, [0.0, 90.0], segs, box, [0], [1])
    assert d.tolist() == [pytest.approx(9.0), 50.0] and h.tolist() == [0, HIT_NONE]


def test_out_arrays_reused_and_inputs_checked() -> None:
    segs = np.array(WALL_X10)
    grid = SegmentGrid.build(segs)
    args = (np.zeros((2, 2)), np.zeros(2), np.zeros(3), 50.0, grid, segs, NO_RECTS, NO_IDS,
            NO_IDS, np.zeros(2, dtype=np.int64), np.arange(2))
    out_d = np.full((2, 3), -7.0)
    out_h = np.full((2, 3), 99, dtype=np.int64)
    d, h = cast_rays(*args, out_dist=out_d, out_hit=out_h)
    assert d is out_d and h is out_h and np.all(out_d == 10.0) and np.all(out_h == HIT_STATIC)
    with pytest.raises(ValueError, match="out_dist"):
        cast_rays(*args, out_dist=np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"origins must have shape \(\*, 2\)"):
        cast_rays(np.zeros((2, 3)), *args[1:])
    with pytest.raises(ValueError, match="yaws"):
        cast_rays(args[0], np.zeros(3), *args[2:])
    with pytest.raises(ValueError, match="vehicle 1"):
        cast_rays(np.array([[0.0, 0.0], [np.nan, 0.0]]), *args[1:])
    with pytest.raises(ValueError, match="range_m"):
        cast_rays(*args[:3], 0.0, *args[4:])
    with pytest.raises(ValueError, match="same segments"):
        cast_rays(*args[:5], np.zeros((2, 4)), *args[6:])
    with pytest.raises(ValueError, match=r"rect_corners\[0\]"):
        cast_rays(*args[:6], np.full((1, 4, 2), np.inf), np.zeros(1), np.zeros(1), *args[9:])


def test_rectangle_corners_order() -> None:
    c = rectangle_corners(1.0, 2.0, 0.0, 4.0, 2.0)
    np.testing.assert_allclose(c[0], [[3, 3], [-1, 3], [-1, 1], [3, 1]])  # FL, RL, RR, FR
    c = rectangle_corners([0.0, 0.0], 0.0, [math.pi / 2, math.pi], 4.0, 2.0)
    assert c.shape == (2, 4, 2)
    np.testing.assert_allclose(c[0], [[-1, 2], [-1, -2], [1, -2], [1, 2]], atol=1e-12)
    np.testing.assert_allclose(c[1], [[-2, -1], [2, -1], [2, 1], [-2, 1]], atol=1e-12)
    with pytest.raises(ValueError, match="length"):
        rectangle_corners(0.0, 0.0, 0.0, -1.0, 2.0)


def test_default_ray_layout() -> None:
    a = DEFAULT_RAY_ANGLES_DEG
    assert a.shape == (16,) and len(set(a.tolist())) == 16
    assert a[7] == 0.0 and a[-1] == 180.0 and np.all(np.diff(a) > 0)
    np.testing.assert_array_equal(a[:15], -a[14::-1])  # mirror-symmetric but for 180
    # a 2 m wide car centred between the 0 and 4 deg rays is seen 28 m ahead, not 40 m
    for dist_m, seen in ((28.0, True), (40.0, False)):
        y = dist_m * math.tan(math.radians(2.0))
        car = rectangle_corners(dist_m + 2.25, y, 0.0, 4.5, 2.0)
        _, h = cast_one(0.0, 0.0, 0.0, list(a), np.zeros((0, 4)), car, [0], [1])
        assert bool((h == 0).any()) is seen
