"""The first hit of one ray (numba): against a segment, the static segments (a grid walk
or all of them) and the candidate rectangles of a world, which `cosim.scene.rays` casts
for every vehicle and ray. Distances in metres, inf where nothing is hit."""

from __future__ import annotations

import math

import numba
import numpy as np

HIT_NONE = -1
HIT_STATIC = -2

_INF = math.inf


@numba.njit(cache=True, inline="always")
def _ray_segment_t(
    ox: float, oy: float, dx: float, dy: float, x0: float, y0: float, x1: float, y1: float
) -> float:
    """Ray parameter t >= 0 where ray o + t d first meets segment (x0,y0)-(x1,y1), else inf.

    Exact parametric test on closed sets (endpoints count); with a unit d, t is metres.
    A collinear overlapping segment gives its nearest point ahead (0 if o lies on it).
    """
    ex = x1 - x0
    ey = y1 - y0
    wx = x0 - ox
    wy = y0 - oy
    denom = dx * ey - dy * ex
    if denom == 0.0:
        if wx * dy - wy * dx != 0.0:
            return _INF  # parallel, apart
        t0 = wx * dx + wy * dy
        t1 = (x1 - ox) * dx + (y1 - oy) * dy
        if t0 < 0.0 and t1 < 0.0:
            return _INF
        return max(min(t0, t1), 0.0)
    tn = wx * ey - wy * ex  # t * denom
    un = wx * dy - wy * dx  # u * denom
    if denom < 0.0:
        denom = -denom
        tn = -tn
        un = -un
    if tn < 0.0 or un < 0.0 or un > denom:
        return _INF
    return tn / denom


@numba.njit(cache=True)
def _rect_circles(rect_corners: np.ndarray) -> tuple[np.ndarray, int]:
    """Bounding circles (M, 3) ``cx, cy, r`` [m] of the rectangles, and the index of the
    first rectangle with a non-finite corner (-1 if none)."""
    m_count = rect_corners.shape[0]
    circles = np.empty((m_count, 3), dtype=np.float64)
    bad = -1
    for m in range(m_count):
        cx = 0.25 * (
            rect_corners[m, 0, 0]
            + rect_corners[m, 1, 0]
            + rect_corners[m, 2, 0]
            + rect_corners[m, 3, 0]
        )
        cy = 0.25 * (
            rect_corners[m, 0, 1]
            + rect_corners[m, 1, 1]
            + rect_corners[m, 2, 1]
            + rect_corners[m, 3, 1]
        )
        r2 = 0.0
        for k in range(4):
            ddx = rect_corners[m, k, 0] - cx
            ddy = rect_corners[m, k, 1] - cy
            r2 = max(r2, ddx * ddx + ddy * ddy)
        r = math.sqrt(r2)
        finite = math.isfinite(cx) and math.isfinite(cy) and math.isfinite(r)
        if bad < 0 and not finite:
            bad = m
        circles[m, 0] = cx
        circles[m, 1] = cy
        circles[m, 2] = r * (1.0 + 1e-12) + 1e-12  # rounding margin: never cull a touch
    return circles, bad


@numba.njit(cache=True, inline="always")
def _slab(o: float, d: float, g0: float, g1: float, t_lo: float, t_hi: float):
    """One axis of the ray's entry into the grid: (inside, t_lo, t_hi) with [t_lo, t_hi]
    narrowed to where o + t d lies in [g0, g1]; inside is False for a ray parallel to
    the axis that runs outside (it never enters)."""
    if d != 0.0:
        ta = (g0 - o) / d
        tb = (g1 - o) / d
        return True, max(t_lo, min(ta, tb)), min(t_hi, max(ta, tb))
    return not (o < g0 or o > g1), t_lo, t_hi


@numba.njit(cache=True, inline="always")
def _axis_step(o: float, d: float, g0: float, i: int, cell: float):
    """One axis of the grid walk from cell i: (step, t of the next cell border, t per
    cell); a ray parallel to the axis never crosses one (0, inf, inf)."""
    if d > 0.0:
        return 1, (g0 + (i + 1) * cell - o) / d, cell / d
    if d < 0.0:
        return -1, (g0 + i * cell - o) / d, -cell / d
    return 0, _INF, _INF


@numba.njit(cache=True)
def _static_first_hit(
    ox: float,
    oy: float,
    dx: float,
    dy: float,
    t_max: float,
    params: np.ndarray,
    cell_start: np.ndarray,
    cell_items: np.ndarray,
    segs: np.ndarray,
) -> float:
    """Distance [m] to the first static segment on the ray within t_max, inf if none.

    Walks the grid cells the ray crosses (Amanatides-Woo) from where it enters the grid and
    stops after the first cell whose extent along the ray holds the nearest hit so far.
    """
    gx0 = params[0]
    gy0 = params[1]
    cell = params[2]
    nx = int(params[3])
    ny = int(params[4])
    gx1 = gx0 + nx * cell
    gy1 = gy0 + ny * cell
    inside, t_lo, t_hi = _slab(ox, dx, gx0, gx1, 0.0, t_max)
    if not inside:
        return _INF
    inside, t_lo, t_hi = _slab(oy, dy, gy0, gy1, t_lo, t_hi)
    if not inside or t_lo > t_hi:
        return _INF
    ix = min(max(int(np.floor((ox + dx * t_lo - gx0) / cell)), 0), nx - 1)
    iy = min(max(int(np.floor((oy + dy * t_lo - gy0) / cell)), 0), ny - 1)
    step_x, t_next_x, t_dx = _axis_step(ox, dx, gx0, ix, cell)
    step_y, t_next_y, t_dy = _axis_step(oy, dy, gy0, iy, cell)
    best = _INF
    while True:
        c = iy * nx + ix
        for k in range(cell_start[c], cell_start[c + 1]):
            s = cell_items[k]
            t = _ray_segment_t(ox, oy, dx, dy, segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3])
            if t < best:
                best = t
        t_exit = min(t_next_x, t_next_y)
        if best <= t_exit or t_exit >= t_hi:
            break
        if t_next_x < t_next_y:
            ix += step_x
            if ix < 0 or ix >= nx:
                break
            t_next_x += t_dx
        else:
            iy += step_y
            if iy < 0 or iy >= ny:
                break
            t_next_y += t_dy
    return best if best <= t_max else _INF


@numba.njit(cache=True)
def _static_brute(
    ox: float, oy: float, dx: float, dy: float, t_max: float, segs: np.ndarray
) -> float:
    """Distance [m] to the first static segment within t_max over all segments, inf if none."""
    best = _INF
    for s in range(segs.shape[0]):
        t = _ray_segment_t(ox, oy, dx, dy, segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3])
        if t < best:
            best = t
    return best if best <= t_max else _INF


@numba.njit(cache=True)
def _candidates(
    ox: float,
    oy: float,
    group: int,
    own: int,
    range_m: float,
    circles: np.ndarray,
    rect_group: np.ndarray,
    rect_owner: np.ndarray,
    cand: np.ndarray,
) -> int:
    """Rectangles of world `group`, not `own`, whose bounding circle a ray from (ox, oy)
    can reach within range_m: their indices into `cand`; returns how many."""
    n_cand = 0
    for m in range(circles.shape[0]):
        if rect_group[m] != group or rect_owner[m] == own:
            continue
        cdx = circles[m, 0] - ox
        cdy = circles[m, 1] - oy
        reach = range_m + circles[m, 2]
        if cdx * cdx + cdy * cdy <= reach * reach:
            cand[n_cand] = m
            n_cand += 1
    return n_cand


@numba.njit(cache=True)
def _rect_first_hit(
    ox: float,
    oy: float,
    dx: float,
    dy: float,
    range_m: float,
    circles: np.ndarray,
    rect_corners: np.ndarray,
    cand: np.ndarray,
    n_cand: int,
) -> tuple[float, int]:
    """(distance [m], rectangle) of the first candidate rectangle on the ray; (inf,
    HIT_NONE) if none (a hit beyond range_m is returned as found)."""
    best = _INF
    hit = HIT_NONE
    for j in range(n_cand):
        m = cand[j]
        cdx = circles[m, 0] - ox
        cdy = circles[m, 1] - oy
        rad = circles[m, 2]
        along = cdx * dx + cdy * dy
        perp = cdy * dx - cdx * dy
        if abs(perp) > rad or along < -rad or along - rad > min(best, range_m):
            continue
        for k in range(4):
            k1 = (k + 1) % 4
            t = _ray_segment_t(
                ox,
                oy,
                dx,
                dy,
                rect_corners[m, k, 0],
                rect_corners[m, k, 1],
                rect_corners[m, k1, 0],
                rect_corners[m, k1, 1],
            )
            if t < best:
                best = t
                hit = m
    return best, hit
