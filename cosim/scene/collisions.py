"""Collision checks of vehicle rectangles against static segments (road borders, through a
`SegmentGrid`) and the other rectangles of the same world, on the geometry the rays see.

All shapes are closed sets: touching counts as a collision. Rectangles are given by their
corners (M, 4, 2) [m] in order around the rectangle (`cosim.scene.rectangles.rectangle_corners`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.scene.arrays import F64, as_array
from cosim.scene.grid import SegmentGrid
from cosim.scene.ray_hits import _rect_circles
from cosim.scene.rays import (
    GridArrays,
    Owners,
    Rects,
    checked_grid_arrays,
    checked_owners,
    checked_rects,
)

_INF = math.inf


@numba.njit(cache=True, inline="always")
def _cell_index(v: float, g0: float, cell: float, n: int) -> int:
    """Cell index of coordinate v [m], clamped to [-1, n] (safe for huge finite v)."""
    return int(min(max(math.floor((v - g0) / cell), -1.0), float(n)))


@numba.njit(cache=True, inline="always")
def _separated_on(
    ax: float, ay: float, q: np.ndarray, px: np.ndarray, py: np.ndarray, n_pts: int
) -> bool:
    """True if axis (ax, ay) separates quad q (4, 2) from the n_pts points (px, py)."""
    q_lo = _INF
    q_hi = -_INF
    for k in range(4):
        v = q[k, 0] * ax + q[k, 1] * ay
        q_lo = min(q_lo, v)
        q_hi = max(q_hi, v)
    p_lo = _INF
    p_hi = -_INF
    for k in range(n_pts):
        v = px[k] * ax + py[k] * ay
        p_lo = min(p_lo, v)
        p_hi = max(p_hi, v)
    return p_hi < q_lo or q_hi < p_lo


@numba.njit(cache=True)
def _segment_hits_rect(q: np.ndarray, seg: np.ndarray, px: np.ndarray, py: np.ndarray) -> bool:
    """Separating-axis test of rectangle q (4, 2) against segment (4,): True if they meet
    (crossing, touching, or the segment lying inside). px/py are (4,) scratch arrays."""
    px[0] = seg[0]
    py[0] = seg[1]
    px[1] = seg[2]
    py[1] = seg[3]
    for k in range(2):  # the rectangle's two edge directions
        ax = q[k + 1, 0] - q[k, 0]
        ay = q[k + 1, 1] - q[k, 1]
        if _separated_on(ax, ay, q, px, py, 2):
            return False
    # the segment's normal (a zero-length segment gives a zero axis: never separating)
    return not _separated_on(-(seg[3] - seg[1]), seg[2] - seg[0], q, px, py, 2)


@numba.njit(cache=True, inline="always")
def _edge_axis_separates(a: np.ndarray, b: np.ndarray, px: np.ndarray, py: np.ndarray) -> bool:
    """True if one of rectangle a's two edge directions separates it from rectangle b (both
    (4, 2)); px/py are (4,) scratch arrays (b's corners are written there)."""
    for k in range(4):
        px[k] = b[k, 0]
        py[k] = b[k, 1]
    for k in range(2):
        if _separated_on(a[k + 1, 0] - a[k, 0], a[k + 1, 1] - a[k, 1], a, px, py, 4):
            return True
    return False


@numba.njit(cache=True)
def _rects_overlap(a: np.ndarray, b: np.ndarray, px: np.ndarray, py: np.ndarray) -> bool:
    """Separating-axis test of two rectangles (4, 2): True if they overlap or touch."""
    return not (_edge_axis_separates(a, b, px, py) or _edge_axis_separates(b, a, px, py))


@numba.njit(cache=True)
def _collide_kernel(
    corners: np.ndarray,
    use_grid: bool,
    grid: GridArrays,
    rects: Rects,
    owners: Owners,
    out_static: np.ndarray,
    out_rect: np.ndarray,
) -> tuple[int, int]:
    """Fill out_static/out_rect; returns (0, -1) or (error code, index): 1 bad vehicle
    corners, 2 bad rectangle corners."""
    params, cell_start, cell_items, segs = grid
    rect_corners, rect_group, rect_owner = rects
    veh_group, veh_owner = owners
    circles, bad = _rect_circles(rect_corners)
    if bad >= 0:
        return 2, bad
    veh_circles, bad = _rect_circles(corners)
    if bad >= 0:
        return 1, bad
    px = np.empty(4, dtype=np.float64)
    py = np.empty(4, dtype=np.float64)
    gx0 = params[0]
    gy0 = params[1]
    cell = params[2]
    nx = int(params[3])
    ny = int(params[4])
    for i in range(corners.shape[0]):
        q = corners[i]
        hit_static = False
        if use_grid:
            x_lo = min(min(q[0, 0], q[1, 0]), min(q[2, 0], q[3, 0]))
            x_hi = max(max(q[0, 0], q[1, 0]), max(q[2, 0], q[3, 0]))
            y_lo = min(min(q[0, 1], q[1, 1]), min(q[2, 1], q[3, 1]))
            y_hi = max(max(q[0, 1], q[1, 1]), max(q[2, 1], q[3, 1]))
            # every segment lies inside the grid, so cells beyond it hold nothing
            ix_lo = max(_cell_index(x_lo, gx0, cell, nx), 0)
            ix_hi = min(_cell_index(x_hi, gx0, cell, nx), nx - 1)
            iy_lo = max(_cell_index(y_lo, gy0, cell, ny), 0)
            iy_hi = min(_cell_index(y_hi, gy0, cell, ny), ny - 1)
            for iy in range(iy_lo, iy_hi + 1):
                for ix in range(ix_lo, ix_hi + 1):
                    c = iy * nx + ix
                    for k in range(cell_start[c], cell_start[c + 1]):
                        if _segment_hits_rect(q, segs[cell_items[k]], px, py):
                            hit_static = True
                            break
                    if hit_static:
                        break
                if hit_static:
                    break
        else:
            for s in range(segs.shape[0]):
                if _segment_hits_rect(q, segs[s], px, py):
                    hit_static = True
                    break
        out_static[i] = hit_static
        out_rect[i] = -1
        g = veh_group[i]
        own = veh_owner[i]
        for m in range(rect_corners.shape[0]):
            if rect_group[m] != g or rect_owner[m] == own:
                continue
            ddx = circles[m, 0] - veh_circles[i, 0]
            ddy = circles[m, 1] - veh_circles[i, 1]
            reach = circles[m, 2] + veh_circles[i, 2]
            if ddx * ddx + ddy * ddy > reach * reach:
                continue
            if _rects_overlap(q, rect_corners[m], px, py):
                out_rect[i] = m
                break
    return 0, -1


def check_collisions(
    corners: np.ndarray,
    grid: SegmentGrid | None,
    static_segments: np.ndarray,
    rect_corners: np.ndarray,
    rect_group: np.ndarray,
    rect_owner: np.ndarray,
    veh_group: np.ndarray,
    veh_owner: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Collisions of N vehicle rectangles (N, 4, 2) [m]; returns ``(hit_static (N,) bool,
    hit_rect (N,) int64)``.

    ``hit_static[i]``: vehicle i touches or crosses a static segment, or one lies inside it
    (through ``grid`` built from ``static_segments``; all segments if ``grid`` is None).
    ``hit_rect[i]``: lowest index of a rectangle of group ``veh_group[i]`` and owner other
    than ``veh_owner[i]`` that overlaps or touches vehicle i, -1 if none.
    """
    corners = as_array("corners", corners, F64, (-1, 4, 2))
    n = corners.shape[0]
    segs = as_array("static_segments", static_segments, F64, (-1, 4))
    rects = checked_rects(rect_corners, rect_group, rect_owner)
    owners = checked_owners("veh", veh_group, veh_owner, n)
    grid_arr, use_grid = checked_grid_arrays(grid, segs)
    hit_static = np.empty(n, dtype=np.bool_)
    hit_rect = np.empty(n, dtype=np.int64)
    code, index = _collide_kernel(corners, use_grid, grid_arr, rects, owners, hit_static, hit_rect)
    raise_collision_error(code, index)
    return hit_static, hit_rect


def collide_into(
    corners: np.ndarray,
    grid: GridArrays,
    rects: Rects,
    owners: Owners,
    out_static: np.ndarray,
    out_rect: np.ndarray,
) -> None:
    """`check_collisions` for the per-step hot loop: no shape or dtype checks (the caller
    owns C-contiguous buffers); the grid's own segments (`grid_arrays`) are the static
    ones."""
    code, index = _collide_kernel(corners, True, grid, rects, owners, out_static, out_rect)
    raise_collision_error(code, index)


def raise_collision_error(code: int, index: int) -> None:
    """ValueError for a collision kernel's error code (1: vehicle corners, 2: rectangles)."""
    if code:
        what = "corners" if code == 1 else "rect_corners"
        raise ValueError(f"{what}[{index}] contain NaN or inf")


def point_in_rectangles(points: np.ndarray, rect_corners: np.ndarray) -> np.ndarray:
    """(P, M) bool: point p (P, 2) [m] lies in or on rectangle m (M, 4, 2) [m] (either
    winding order)."""
    pts = as_array("points", points, F64, (-1, 2))
    rc = as_array("rect_corners", rect_corners, F64, (-1, 4, 2))
    edge = np.roll(rc, -1, axis=1) - rc  # (M, 4, 2), edge k from corner k to k + 1
    rel = pts[:, None, None, :] - rc[None, :, :, :]  # (P, M, 4, 2)
    cross = edge[None, :, :, 0] * rel[..., 1] - edge[None, :, :, 1] * rel[..., 0]
    return np.all(cross >= 0.0, axis=2) | np.all(cross <= 0.0, axis=2)
