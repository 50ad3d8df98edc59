"""Uniform grid over static segments (road borders) in CSR form, built once per track.

The grid spans the segments' bounding box (padded by ``reach_m``); cell ``(ix, iy)`` has
flat index ``iy * nx + ix`` and lists, in ``cell_items[cell_start[c]:cell_start[c + 1]]``,
every segment that comes within ``reach_m`` of the cell's closed square. The ray caster
(`cosim.scene.rays`) walks a ray through the cells it crosses and stops at the first cell
holding a hit, so a small ``reach_m`` (a rounding margin) is all it needs; a larger one
stays correct, only slower. Nothing lies outside the grid, so a query point outside it
only needs the part of its ray (or box) that enters the grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

DEFAULT_CELL_M = 2.5  # [m] cell side; near the fastest measured for 0.5 m border segments
DEFAULT_REACH_M = 1e-3  # [m] margin so float rounding at cell edges never drops a segment


@numba.njit(cache=True)
def _segment_touches_box(
    x0: float, y0: float, x1: float, y1: float, bx0: float, by0: float, bx1: float, by1: float
) -> bool:
    """Liang-Barsky clip: True if segment (x0,y0)-(x1,y1) meets the closed box."""
    u_lo = 0.0
    u_hi = 1.0
    dx = x1 - x0
    dy = y1 - y0
    for k in range(4):
        if k == 0:
            p, q = -dx, x0 - bx0
        elif k == 1:
            p, q = dx, bx1 - x0
        elif k == 2:
            p, q = -dy, y0 - by0
        else:
            p, q = dy, by1 - y0
        if p == 0.0:
            if q < 0.0:
                return False
        else:
            r = q / p
            if p < 0.0:
                u_lo = max(u_lo, r)
            else:
                u_hi = min(u_hi, r)
            if u_lo > u_hi:
                return False
    return True


@numba.njit(cache=True)
def _cell_range(lo: float, hi: float, g0: float, cell_m: float, n: int) -> tuple[int, int]:
    """Inclusive range of cell indices covering [lo, hi], clamped to [0, n - 1]."""
    i_lo = max(0, int(np.floor((lo - g0) / cell_m)))
    i_hi = min(n - 1, int(np.floor((hi - g0) / cell_m)))
    return i_lo, i_hi


@numba.njit(cache=True)
def _fill_cells(
    segments: np.ndarray,
    gx0: float,
    gy0: float,
    cell_m: float,
    nx: int,
    ny: int,
    reach: float,
    counts: np.ndarray,
    cursor: np.ndarray,
    cell_items: np.ndarray,
    fill: bool,
) -> None:
    """One pass over the cells each segment meets: count them, or write the items."""
    for s in range(segments.shape[0]):
        x0, y0, x1, y1 = segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3]
        ix_lo, ix_hi = _cell_range(min(x0, x1) - reach, max(x0, x1) + reach, gx0, cell_m, nx)
        iy_lo, iy_hi = _cell_range(min(y0, y1) - reach, max(y0, y1) + reach, gy0, cell_m, ny)
        for iy in range(iy_lo, iy_hi + 1):
            by0 = gy0 + iy * cell_m - reach
            by1 = gy0 + (iy + 1) * cell_m + reach
            for ix in range(ix_lo, ix_hi + 1):
                bx0 = gx0 + ix * cell_m - reach
                bx1 = gx0 + (ix + 1) * cell_m + reach
                # Exact for the padded square; the rounded corners of a true "within
                # reach" region are kept too (conservative, still correct).
                if _segment_touches_box(x0, y0, x1, y1, bx0, by0, bx1, by1):
                    c = iy * nx + ix
                    if fill:
                        cell_items[cursor[c]] = s
                        cursor[c] += 1
                    else:
                        counts[c] += 1


@numba.njit(cache=True)
def _build_csr(
    segments: np.ndarray, gx0: float, gy0: float, cell_m: float, nx: int, ny: int, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """CSR arrays ``(cell_start, cell_items)``: count per cell, prefix-sum, fill."""
    ncells = nx * ny
    counts = np.zeros(ncells, dtype=np.int64)
    dummy = np.zeros(1, dtype=np.int64)
    _fill_cells(segments, gx0, gy0, cell_m, nx, ny, reach, counts, dummy, dummy, False)
    cell_start = np.zeros(ncells + 1, dtype=np.int64)
    for c in range(ncells):
        cell_start[c + 1] = cell_start[c] + counts[c]
    cell_items = np.empty(cell_start[ncells], dtype=np.int64)
    cursor = cell_start[:-1].copy()
    _fill_cells(segments, gx0, gy0, cell_m, nx, ny, reach, counts, cursor, cell_items, True)
    return cell_start, cell_items


@dataclass(frozen=True, eq=False)
class SegmentGrid:
    """CSR uniform grid over static segments (S, 4) ``x0, y0, x1, y1`` [m].

    Build with `SegmentGrid.build`; the arrays are read-only. ``origin_x/origin_y`` [m] is
    the lower-left corner, cells are ``cell_m`` [m] squares, ``nx`` by ``ny`` of them.
    """

    segments: np.ndarray  # (S, 4) float64 [m], the segments the grid was built from
    origin_x: float  # [m]
    origin_y: float  # [m]
    cell_m: float  # [m]
    nx: int
    ny: int
    reach_m: float  # [m] a cell lists every segment within this distance of its square
    cell_start: np.ndarray  # (nx * ny + 1,) int64
    cell_items: np.ndarray  # (cell_start[-1],) int64 segment indices
    params: np.ndarray  # (5,) float64 [origin_x, origin_y, cell_m, nx, ny] for the kernels

    @classmethod
    def build(
        cls,
        segments: np.ndarray,
        cell_m: float = DEFAULT_CELL_M,
        reach_m: float = DEFAULT_REACH_M,
    ) -> SegmentGrid:
        """Grid the segments (S, 4) [m] into ``cell_m`` squares; each cell lists those within
        ``reach_m`` [m] of it. An empty segment set gives a one-cell empty grid."""
        segs = np.array(segments, dtype=np.float64, order="C", copy=True)
        if segs.ndim != 2 or segs.shape[1] != 4:
            raise ValueError(f"segments must have shape (S, 4), got {segs.shape}")
        if not np.all(np.isfinite(segs)):
            raise ValueError("segments contain NaN or inf")
        if not (math.isfinite(cell_m) and cell_m > 0.0):
            raise ValueError(f"cell_m must be a positive finite number of metres, got {cell_m}")
        if not (math.isfinite(reach_m) and reach_m >= 0.0):
            raise ValueError(f"reach_m must be a finite number >= 0 [m], got {reach_m}")
        if segs.shape[0] == 0:
            gx0 = gy0 = 0.0
            nx = ny = 1
        else:
            xs = np.concatenate((segs[:, 0], segs[:, 2]))
            ys = np.concatenate((segs[:, 1], segs[:, 3]))
            gx0 = float(xs.min()) - reach_m
            gy0 = float(ys.min()) - reach_m
            # +1 cell of slack so the top/right edges (and their rounding) stay inside.
            nx = math.floor((float(xs.max()) + reach_m - gx0) / cell_m) + 1
            ny = math.floor((float(ys.max()) + reach_m - gy0) / cell_m) + 1
        if nx * ny > 50_000_000:
            raise ValueError(
                f"grid of {nx} x {ny} cells is too large; increase cell_m (now {cell_m} m)"
            )
        cell_start, cell_items = _build_csr(segs, gx0, gy0, float(cell_m), nx, ny, reach_m)
        params = np.array([gx0, gy0, float(cell_m), nx, ny], dtype=np.float64)
        for arr in (segs, cell_start, cell_items, params):
            arr.flags.writeable = False
        return cls(
            segs, gx0, gy0, float(cell_m), nx, ny, float(reach_m), cell_start, cell_items, params
        )

    @property
    def n_segments(self) -> int:
        """Number of segments the grid was built from."""
        return int(self.segments.shape[0])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Grid extent ``(x_min, y_min, x_max, y_max)`` [m]."""
        return (
            self.origin_x,
            self.origin_y,
            self.origin_x + self.nx * self.cell_m,
            self.origin_y + self.ny * self.cell_m,
        )

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """Cell ``(ix, iy)`` holding point (x, y) [m], or None if it lies outside the grid."""
        ix = math.floor((x - self.origin_x) / self.cell_m)
        iy = math.floor((y - self.origin_y) / self.cell_m)
        if 0 <= ix < self.nx and 0 <= iy < self.ny:
            return int(ix), int(iy)
        return None

    def segments_in_cell(self, ix: int, iy: int) -> np.ndarray:
        """Indices of the segments listed in cell (ix, iy)."""
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            raise IndexError(f"cell ({ix}, {iy}) outside the {self.nx} x {self.ny} grid")
        c = iy * self.nx + ix
        return self.cell_items[self.cell_start[c] : self.cell_start[c + 1]]


_NO_GRID = (np.zeros(5, dtype=np.float64), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64))


def grid_kernel_args(
    grid: SegmentGrid | None, n_segments: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(params, cell_start, cell_items, use_grid) for the ray / collision kernels; `grid`
    None means brute force. ValueError if the grid was built from other segments."""
    if grid is None:
        return (*_NO_GRID, False)
    if grid.n_segments != n_segments:
        raise ValueError(
            f"grid was built from {grid.n_segments} segments, static_segments has "
            f"{n_segments}; build the grid from the same segments"
        )
    return grid.params, grid.cell_start, grid.cell_items, True
