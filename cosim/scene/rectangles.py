"""Corners of oriented rectangles (centre x, y [m], yaw [rad], length, width [m]): what rays
and collisions test against."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def fill_rectangle_corners(
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    length: np.ndarray,
    width: np.ndarray,
    out: np.ndarray,
) -> bool:
    """Write the corners of M rectangles into `out` (M, 4, 2) [m] (numba, no allocation);
    returns False if a length or width is negative."""
    fwd = (1.0, -1.0, -1.0, 1.0)
    left = (1.0, 1.0, -1.0, -1.0)
    for i in range(x.shape[0]):
        if length[i] < 0.0 or width[i] < 0.0:
            return False
        c = math.cos(yaw[i])
        s = math.sin(yaw[i])
        hl = 0.5 * length[i]
        hw = 0.5 * width[i]
        for k in range(4):
            bx = fwd[k] * hl
            by = left[k] * hw
            out[i, k, 0] = x[i] + c * bx - s * by
            out[i, k, 1] = y[i] + s * bx + c * by
    return True


def rectangle_corners(
    x: np.ndarray | float,
    y: np.ndarray | float,
    yaw: np.ndarray | float,
    length: np.ndarray | float,
    width: np.ndarray | float,
) -> np.ndarray:
    """Corners (M, 4, 2) [m] of oriented rectangles (centre x, y [m], yaw [rad], length,
    width [m]; broadcast, flattened), counter-clockwise: front-left, rear-left, rear-right,
    front-right."""
    xb, yb, yawb, lb, wb = (
        np.ascontiguousarray(np.ravel(a), dtype=np.float64)
        for a in np.broadcast_arrays(x, y, yaw, length, width)
    )
    out = np.empty((xb.shape[0], 4, 2), dtype=np.float64)
    if not fill_rectangle_corners(xb, yb, yawb, lb, wb, out):
        raise ValueError("length and width must be >= 0 [m]")
    return out
