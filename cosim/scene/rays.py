"""Raycast distance sensors: rays from each vehicle centre against static segments (road
borders, walked cell by cell through a `SegmentGrid`) and the oriented rectangles of the
other vehicles and obstacles of the same world.

Hit codes: ``HIT_NONE`` (-1) nothing within range, ``HIT_STATIC`` (-2) a static segment,
``>= 0`` the index of the rectangle hit. Distances are in metres, ``range_m`` on a miss;
normalising (``dist / range_m``) is the observation's job. See ``docs/sensors.md``.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numba
import numpy as np

from cosim.scene.arrays import F64, I64, as_array, out_array
from cosim.scene.grid import SegmentGrid, grid_kernel_args
from cosim.scene.ray_hits import (
    _INF,
    HIT_NONE,
    HIT_STATIC,
    _candidates,
    _rect_circles,
    _rect_first_hit,
    _static_brute,
    _static_first_hit,
)

# 16 rays [deg] relative to the heading, positive = left (counter-clockwise), ascending from
# rear-right to rear; index 7 looks straight ahead. Dense ahead (4 deg apart within +-8 deg,
# so a 2 m wide car is hit by at least one ray up to ~28 m ahead), sparse behind.
DEFAULT_RAY_ANGLES_DEG = np.array(
    [-135, -90, -45, -25, -15, -8, -4, 0, 4, 8, 15, 25, 45, 90, 135, 180], dtype=np.float64
)
DEFAULT_RAY_ANGLES_DEG.flags.writeable = False


# The kernels here and in `cosim.scene.collisions` take their arrays in these groups, as
# plain tuples: numba's dispatcher types a plain tuple of arrays in C at about the cost of
# its arrays, a namedtuple costs about 1 us more per argument and call.
GridArrays: TypeAlias = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""A `SegmentGrid`'s arrays as the kernels read them: ``(params, cell_start, cell_items,
segments)`` (see `grid_arrays`); with ``use_grid`` False only ``segments`` is read."""
Rects: TypeAlias = tuple[np.ndarray, np.ndarray, np.ndarray]
"""The rectangles rays and collisions see: ``(corners (M, 4, 2) [m], group (M,), owner
(M,))``, group and owner int64."""
Owners: TypeAlias = tuple[np.ndarray, np.ndarray]
"""The querying vehicles' ``(group (N,), owner (N,))`` int64: vehicle i sees the rectangles
of group ``group[i]`` whose owner differs from ``owner[i]``."""


def grid_arrays(grid: SegmentGrid) -> GridArrays:
    """The grid's arrays for the hot-loop wrappers (take them once, they never change)."""
    return grid.params, grid.cell_start, grid.cell_items, grid.segments


def checked_grid_arrays(grid: SegmentGrid | None, segs: np.ndarray) -> tuple[GridArrays, bool]:
    """``(grid arrays, use_grid)`` over the checked static segments `segs`; `grid` None means
    brute force. ValueError if the grid was built from other segments."""
    params, cell_start, cell_items, use_grid = grid_kernel_args(grid, segs.shape[0])
    return (params, cell_start, cell_items, segs), use_grid


def checked_rects(corners: np.ndarray, group: np.ndarray, owner: np.ndarray) -> Rects:
    """`Rects` as C-contiguous float64 / int64 arrays of matching shapes (else ValueError)."""
    corners = as_array("rect_corners", corners, F64, (-1, 4, 2))
    m = corners.shape[0]
    return (
        corners,
        as_array("rect_group", group, I64, (m,)),
        as_array("rect_owner", owner, I64, (m,)),
    )


def checked_owners(who: str, group: np.ndarray, owner: np.ndarray, n: int) -> Owners:
    """`Owners` of n vehicles as C-contiguous int64 arrays (ValueError naming `who`_group or
    `who`_owner)."""
    return as_array(f"{who}_group", group, I64, (n,)), as_array(f"{who}_owner", owner, I64, (n,))


@numba.njit(cache=True)
def _cast_kernel(
    origins: np.ndarray,
    yaws: np.ndarray,
    angles: np.ndarray,
    range_m: float,
    use_grid: bool,
    grid: GridArrays,
    rects: Rects,
    owners: Owners,
    out_dist: np.ndarray,
    out_hit: np.ndarray,
) -> tuple[int, int]:
    """Fill out_dist/out_hit; returns (0, -1) or (error code, index): 1 bad origin or yaw,
    2 bad rectangle, 3 bad angle."""
    params, cell_start, cell_items, segs = grid
    rect_corners, rect_group, rect_owner = rects
    origin_group, origin_owner = owners
    n_veh = origins.shape[0]
    n_ray = angles.shape[0]
    for r in range(n_ray):
        if not math.isfinite(angles[r]):
            return 3, r
    circles, bad = _rect_circles(rect_corners)
    if bad >= 0:
        return 2, bad
    cos_a = np.cos(angles)
    sin_a = np.sin(angles)
    cand = np.empty(rect_corners.shape[0], dtype=np.int64)
    for i in range(n_veh):
        ox = origins[i, 0]
        oy = origins[i, 1]
        yaw = yaws[i]
        if not (math.isfinite(ox) and math.isfinite(oy) and math.isfinite(yaw)):
            return 1, i
        n_cand = _candidates(
            ox, oy, origin_group[i], origin_owner[i], range_m, circles, rect_group,
            rect_owner, cand,
        )  # fmt: skip
        cos_yaw = math.cos(yaw)
        sin_yaw = math.sin(yaw)
        for r in range(n_ray):
            dx = cos_yaw * cos_a[r] - sin_yaw * sin_a[r]
            dy = sin_yaw * cos_a[r] + cos_yaw * sin_a[r]
            best, hit = _rect_first_hit(
                ox, oy, dx, dy, range_m, circles, rect_corners, cand, n_cand
            )
            if best > range_m:
                best = _INF
                hit = HIT_NONE
            t_max = min(best, range_m)
            if use_grid:
                ts = _static_first_hit(ox, oy, dx, dy, t_max, params, cell_start, cell_items, segs)
            else:
                ts = _static_brute(ox, oy, dx, dy, t_max, segs)
            if ts <= t_max:  # a tie goes to the static segment
                best = ts
                hit = HIT_STATIC
            out_dist[i, r] = best if hit != HIT_NONE else range_m
            out_hit[i, r] = hit
    return 0, -1


def cast_rays(
    origins: np.ndarray,
    yaws: np.ndarray,
    angles_rad: np.ndarray,
    range_m: float,
    grid: SegmentGrid | None,
    static_segments: np.ndarray,
    rect_corners: np.ndarray,
    rect_group: np.ndarray,
    rect_owner: np.ndarray,
    origin_group: np.ndarray,
    origin_owner: np.ndarray,
    out_dist: np.ndarray | None = None,
    out_hit: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Cast R rays from each of N vehicle centres; returns ``(dist (N, R) [m], hit (N, R))``.

    Ray r of vehicle i points at ``yaws[i] + angles_rad[r]``; it sees the static segments
    (through ``grid`` built from ``static_segments``, or all of them if ``grid`` is None) and
    the rectangles (M, 4, 2) [m] whose group equals ``origin_group[i]`` and whose owner
    differs from ``origin_owner[i]``. ``dist`` is ``range_m`` and ``hit`` is -1 on a miss.
    """
    origins = as_array("origins", origins, F64, (-1, 2))
    n = origins.shape[0]
    yaws = as_array("yaws", yaws, F64, (n,))
    angles = as_array("angles_rad", angles_rad, F64, (-1,))
    segs = as_array("static_segments", static_segments, F64, (-1, 4))
    rects = checked_rects(rect_corners, rect_group, rect_owner)
    owners = checked_owners("origin", origin_group, origin_owner, n)
    range_m = float(range_m)
    if not (range_m > 0.0 and math.isfinite(range_m)):
        raise ValueError(f"range_m must be a positive finite number of metres, got {range_m}")
    r = angles.shape[0]
    out_dist = out_array("out_dist", out_dist, F64, (n, r))
    out_hit = out_array("out_hit", out_hit, I64, (n, r))
    grid_arr, use_grid = checked_grid_arrays(grid, segs)
    code, index = _cast_kernel(
        origins, yaws, angles, range_m, use_grid, grid_arr, rects, owners, out_dist, out_hit
    )
    _raise_bad_input(code, index)
    return out_dist, out_hit


def cast_rays_into(
    origins: np.ndarray,
    yaws: np.ndarray,
    angles_rad: np.ndarray,
    range_m: float,
    grid: GridArrays,
    rects: Rects,
    owners: Owners,
    out_dist: np.ndarray,
    out_hit: np.ndarray,
) -> None:
    """`cast_rays` for the per-step hot loop: no shape or dtype checks (the caller owns
    C-contiguous float64 / int64 buffers of the right shapes); the grid's own segments
    (`grid_arrays`) are the static ones. NaN / inf inputs still raise."""
    code, index = _cast_kernel(
        origins, yaws, angles_rad, range_m, True, grid, rects, owners, out_dist, out_hit
    )
    _raise_bad_input(code, index)


def _raise_bad_input(code: int, index: int) -> None:
    """ValueError for the ray kernel's error (1: a vehicle's pose, 2: rectangles, 3: angles)."""
    if code == 1:
        raise ValueError(f"origin/yaw of vehicle {index} is NaN or inf")
    if code == 2:
        raise ValueError(f"rect_corners[{index}] contain NaN or inf")
    if code == 3:
        raise ValueError(f"angles_rad[{index}] is NaN or inf")
